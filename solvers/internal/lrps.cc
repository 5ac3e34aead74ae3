#include "solvers/internal/lrps.h"

#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <utility>

#include "problems/core.h"
#include "problems/math.h"
#include "solvers/internal/ziggurat.h"

namespace nsfg::internal {
namespace {

// rwalk: a walk with no acceptance after kMaxWalkFactor * walks steps gives
// up (dynesty instead shrinks the scale and restarts, unboundedly).
constexpr int kMaxWalkFactor = 50;
// slice: caps on stepping-out steps per side and on contractions per move.
// With the scale adaptation the typical numbers are 1-3 each.
constexpr int kMaxStepOut = 1000;
constexpr int kMaxContract = 200;

inline bool InCube(const double* u, int d) {
  for (int k = 0; k < d; ++k) {
    if (!(u[k] > 0.0 && u[k] < 1.0)) return false;
  }
  return true;
}

// Wraps the periodic coordinates of u into [0, 1); false if one is not
// finite.
inline bool WrapPeriodic(double* u, const std::vector<int>& periodic) {
  for (int k : periodic) {
    if (!std::isfinite(u[k])) return false;
    u[k] = Wrap01(u[k]);
  }
  return true;
}

// Wraps the periodic coordinates of u into [0, 1) and checks that the
// others are inside (0, 1).
inline bool WrapAndCheck(double* u, int d, const std::vector<int>& periodic) {
  if (!WrapPeriodic(u, periodic)) return false;
  if (periodic.empty()) return InCube(u, d);
  for (int k = 0; k < d; ++k) {
    if (!(u[k] >= 0.0 && u[k] < 1.0)) return false;
    if (u[k] == 0.0 && !std::binary_search(periodic.begin(), periodic.end(), k)) {
      return false;
    }
  }
  return true;
}

// out = base + t * v (element-wise, fixed operation order).
inline void Axpy(int d, double t, const double* v, const double* base, double* out) {
  for (int k = 0; k < d; ++k) out[k] = base[k] + t * v[k];
}

// out = s * A * z for a column-major, lower-triangular d x d matrix A (the
// ellipsoid's axes). Eigen's vectorised triangular product (half the flops
// of a full one); its rounding depends on the alignment of `out` and `z`,
// which is the same (64 bytes) for every worker's scratch.
inline void ScaledMatVec(int d, double s, const double* a, double* z, double* out) {
  Eigen::Map<Eigen::VectorXd> zv(z, d);
  zv *= s;
  Eigen::Map<Eigen::VectorXd>(out, d).noalias() =
      Eigen::Map<const Eigen::MatrixXd>(a, d, d).triangularView<Eigen::Lower>() * zv;
}

// The spread2 of the ellipsoid `ell` of the context (see BatchContext);
// falls back to 2 d / (d + 2), the value for points uniform in the unit
// ball, if none is given.
double Spread2(const BatchContext& context, const Ellipsoid& ell) {
  const int d = ell.dim();
  const double ball = 2.0 * d / (d + 2.0);
  if (context.spread2 == nullptr || context.ellipsoids == nullptr) return ball;
  const std::ptrdiff_t k = &ell - context.ellipsoids->data();
  NSFG_CHECK(k >= 0 && k < static_cast<std::ptrdiff_t>(context.spread2->size()))
      << "ellipsoid without spread2";
  const double v = (*context.spread2)[k];
  return v > 0.0 && std::isfinite(v) ? v : ball;
}

// The live-rank (#sorted values below v, ties counted half) / n of v.
double LiveRank(const BatchContext& context, double v) {
  const double* first = context.sorted_logl;
  const double* last = first + context.num_sorted;
  const double* lo = std::lower_bound(first, last, v);
  const double* hi = std::upper_bound(lo, last, v);
  return (static_cast<double>(lo - first) + 0.5 * static_cast<double>(hi - lo)) /
         context.num_sorted;
}

}  // namespace

AlignedArray::AlignedArray(std::size_t n)
    : data_(static_cast<double*>(
          ::operator new[]((n == 0 ? 1 : n) * sizeof(double), std::align_val_t{64}))) {
  for (std::size_t i = 0; i < n; ++i) data_[i] = 0.0;
}

double RankPairSums::Correlation() const {
  if (!(n > 0.0)) return std::numeric_limits<double>::quiet_NaN();
  const double ma = a / n, mb = b / n;
  const double va = aa / n - ma * ma, vb = bb / n - mb * mb;
  if (!(va > 0.0 && vb > 0.0)) return std::numeric_limits<double>::quiet_NaN();
  return (ab / n - ma * mb) / std::sqrt(va * vb);
}

double NormalCdf(double z) { return 0.5 * std::erfc(-z * 0.70710678118654752440); }

void RandomOnSphere(int dim, Rng* rng, double* out) {
  double norm2 = 0.0;
  do {
    norm2 = 0.0;
    for (int k = 0; k < dim; ++k) {
      out[k] = ZigguratNormal(rng);
      norm2 += out[k] * out[k];
    }
  } while (!(norm2 > 0.0));
  const double inv = 1.0 / std::sqrt(norm2);
  for (int k = 0; k < dim; ++k) out[k] *= inv;
}

void RandomInBall(int dim, Rng* rng, double* out) {
  RandomOnSphere(dim, rng, out);
  // Radius U^(1/dim) = exp(-E / dim), E ~ Exp(1).
  const double r = std::exp(-ZigguratExponential(rng) / dim);
  for (int k = 0; k < dim; ++k) out[k] *= r;
}

ProposalWorker::ProposalWorker(const LrpsConfig& config)
    : config_(config),
      u_cur_(config.dim),
      x_cur_(config.dim),
      u_eval_(config.dim),
      x_eval_(config.dim),
      dir_(config.dim),
      step_(config.dim),
      cube_(config.gaussian || !config.periodic.empty() ? config.dim : 0),
      basis_(config.method != LrpsMethod::kRwalk ? static_cast<std::size_t>(config.dim) * config.dim
                                                 : 0),
      loo_(config.dim),
      dots_(config.method != LrpsMethod::kRwalk ? config.dim : 0),
      basis_a_(config.method != LrpsMethod::kRwalk
                   ? static_cast<std::size_t>(config.dim) * config.dim
                   : 0),
      loo_a_(config.dim),
      sweep_order_(config.method != LrpsMethod::kRwalk ? config.dim : 0),
      latent_mask_(config.gaussian ? config.dim : 0) {
  NSFG_CHECK(config.dim >= 1 && config.problem != nullptr) << "bad config";
  for (int k : config.gaussian_coords) latent_mask_[k] = 1.0;
}

bool ProposalWorker::InSupport(double* v) const {
  if (!config_.gaussian) return WrapAndCheck(v, config_.dim, config_.periodic);
  if (!WrapPeriodic(v, config_.periodic)) return false;
  // The support is |z| < 8, inside the range where 0 < Phi(z) < 1 in
  // double precision (Phi rounds to 1 above z ~ 8.2); the prior mass cut
  // (~1e-15 per coordinate) is below any reported error.
  for (int k : config_.gaussian_coords) {
    if (!(std::abs(v[k]) < kLatentSupport)) return false;
  }
  return true;
}

bool ProposalWorker::InSupportUnwrapped(const double* v) const {
  if (!config_.gaussian) return InCube(v, config_.dim);
  for (int k : config_.periodic) {
    if (!(v[k] >= 0.0 && v[k] < 1.0)) return false;
  }
  for (int k : config_.gaussian_coords) {
    if (!(std::abs(v[k]) < kLatentSupport)) return false;
  }
  return true;
}

void ProposalWorker::LatentLine(LatentLineCoefficients* line) const {
  // Over all d coordinates with the 0/1 mask of the latents (vectorised,
  // and the same sums as over the latents alone, up to their order).
  const double* u = u_cur_.data();
  const double* v = step_.data();
  const double* m = latent_mask_.data();
  double sa = 0.0, sb = 0.0, sc = 0.0, umax = 0.0, vmax = 0.0;
  for (int k = 0; k < config_.dim; ++k) {
    const double mu = m[k] * u[k], mv = m[k] * v[k];
    sa += mu * mu;
    sb += mu * mv;
    sc += mv * mv;
    umax = std::max(umax, std::abs(mu));
    vmax = std::max(vmax, std::abs(mv));
  }
  line->a = sa;
  line->b = sb;
  line->c = sc;
  line->u_max = umax;
  line->v_max = vmax;
}

double ProposalWorker::LatentNorm2(const double* v) const {
  double s = 0.0;
  for (int k : config_.gaussian_coords) s += v[k] * v[k];
  return s;
}

bool ProposalWorker::Evaluate(double* logl, ProposalResult* result) {
  const NestedSamplerProblem& p = *config_.problem;
  const bool rotated = config_.periodic_shift != nullptr && !config_.periodic.empty();
  if (config_.gaussian || rotated) {
    for (int k = 0; k < config_.dim; ++k) cube_[k] = u_eval_[k];
    if (rotated) UnrotatePeriodic(config_.periodic, *config_.periodic_shift, cube_.data());
  }
  if (config_.gaussian) {
    for (int k : config_.cdf_coords) cube_[k] = NormalCdf(u_eval_[k]);
    if (config_.from_normals) {
      p.prior_transform_from_normals(cube_.data(), x_eval_.data());
    } else {
      p.prior_transform(cube_.data(), x_eval_.data());
    }
  } else {
    p.prior_transform(rotated ? cube_.data() : u_eval_.data(), x_eval_.data());
  }
  double value;
  if (config_.measure_time) {
    const auto t0 = std::chrono::steady_clock::now();
    value = p.log_likelihood(x_eval_.data());
    const auto t1 = std::chrono::steady_clock::now();
    result->likelihood_seconds += std::chrono::duration<double>(t1 - t0).count();
  } else {
    value = p.log_likelihood(x_eval_.data());
  }
  ++result->ncall;
  if (std::isnan(value) || value == std::numeric_limits<double>::infinity()) {
    result->outcome = ProposalOutcome::kNonFinite;
    result->bad_logl = value;
    return false;
  }
  *logl = value;
  return true;
}

void ProposalWorker::CopyEval(double* u_out, double* x_out) const {
  for (int k = 0; k < config_.dim; ++k) {
    u_out[k] = u_eval_[k];
    x_out[k] = x_eval_[k];
  }
}

void ProposalWorker::CopyOut(double* u_out, double* x_out) const {
  for (int k = 0; k < config_.dim; ++k) {
    u_out[k] = u_cur_[k];
    x_out[k] = x_cur_[k];
  }
}

void ProposalWorker::EvaluatePoint(const double* u, double* x_out, ProposalResult* result) {
  *result = ProposalResult{};
  try {
    for (int k = 0; k < config_.dim; ++k) u_eval_[k] = u[k];
    double logl = kNegInf;
    const bool ok = Evaluate(&logl, result);
    for (int k = 0; k < config_.dim; ++k) x_out[k] = x_eval_[k];
    if (ok) result->logl = logl;
  } catch (...) {
    result->outcome = ProposalOutcome::kException;
    result->error = std::current_exception();
  }
}

void ProposalWorker::Propose(const BatchContext& context, Rng* rng, double* u_out, double* x_out,
                             ProposalResult* result) {
  *result = ProposalResult{};
  try {
    if (context.uniform) {
      Uniform(context, rng, u_out, x_out, result);
    } else if (config_.method == LrpsMethod::kUnif) {
      UniformInBound(context, rng, u_out, x_out, result);
    } else if (config_.method == LrpsMethod::kRwalk) {
      Rwalk(context, rng, u_out, x_out, result);
    } else {
      Slice(context, rng, u_out, x_out, result);
    }
  } catch (...) {
    result->outcome = ProposalOutcome::kException;
    result->error = std::current_exception();
  }
}

void ProposalWorker::Uniform(const BatchContext& /*context*/, Rng* rng, double* u_out,
                             double* x_out, ProposalResult* result) {
  const int d = config_.dim;
  for (int k = 0; k < d; ++k) u_eval_[k] = rng->UniformOpen();
  for (int k : config_.gaussian_coords) u_eval_[k] = NormalQuantile(u_eval_[k]);
  double logl = kNegInf;
  const bool ok = Evaluate(&logl, result);
  for (int k = 0; k < d; ++k) {
    u_out[k] = u_eval_[k];
    x_out[k] = x_eval_[k];
  }
  if (ok) result->logl = logl;
}

// dynesty 1.1 `sample_unif` with its multi-ellipsoid bound (`MultiEllipsoid.sample`
// with `return_q`): an ellipsoid k is drawn with probability V_k / sum V, a
// point uniformly inside it, and the point is kept with probability 1 / q,
// q the number of ellipsoids that contain it, so the kept points are
// uniform on the union. Points outside the cube are redrawn without a
// likelihood call (the prior is uniform on the cube and periodic
// coordinates need no wrapping: the union is cut by the cube, not folded).
// Unlike rwalk and slice, the new point does not start from a live point,
// so it lands in each mode in proportion to the mode's share of the bound's
// volume, not of the live points (no mode-weight noise from the lineage).
// Draws are made until one has L > L* (the batch's), at most
// kUnifCallsPerDim (d + 3) likelihood calls; then the proposal is a slice
// walk from a live point instead (context.moves moves, the window's scale
// 1). The bound's excess volume explodes when a mode holds too few live
// points to get an ellipsoid of its own (fewer than 2 d: one ellipsoid then
// spans both modes; 6-D, two modes of sd 0.02: 18.6 M calls without the
// fallback, in the last 170 of 4700 iterations). Which of the two a proposal
// uses depends on the bound and the random numbers, not on where the
// result lands, and each gives a point of the constrained prior, so the
// mixture does too.
void ProposalWorker::UniformInBound(const BatchContext& context, Rng* rng, double* u_out,
                                    double* x_out, ProposalResult* result) {
  const int d = config_.dim;
  constexpr std::int64_t kUnifCallsPerDim = 4;
  const std::int64_t max_calls = kUnifCallsPerDim * (d + 3);
  NSFG_CHECK(context.ellipsoids != nullptr && !context.ellipsoids->empty()) << "no bound";
  const std::vector<Ellipsoid>& ells = *context.ellipsoids;
  const std::size_t m = ells.size();
  double log_total = kNegInf;
  for (const Ellipsoid& e : ells) log_total = LogAddExp(log_total, e.log_volume());
  // A bound almost entirely outside the cube would loop for long: give up
  // (kStuck) after this many draws, like a walk that cannot move.
  constexpr std::int64_t kMaxDraws = 1000000;
  for (std::int64_t draw = 0; draw < kMaxDraws; ++draw) {
    std::size_t k = 0;
    if (m > 1) {
      double r = rng->Uniform();
      for (k = 0; k + 1 < m; ++k) {
        r -= std::exp(ells[k].log_volume() - log_total);
        if (r < 0.0) break;
      }
    }
    const Ellipsoid& ell = ells[k];
    RandomInBall(d, rng, dir_.data());
    const double* axes = ell.axes().data();
    bool inside = true;
    for (int i = 0; i < d && inside; ++i) {
      double v = ell.center()[i];
      for (int j = 0; j <= i; ++j) v += axes[static_cast<std::ptrdiff_t>(j) * d + i] * dir_[j];
      u_eval_[i] = v;
      inside = v > 0.0 && v < 1.0;
    }
    if (!inside) continue;
    if (m > 1) {
      int q = 0;
      for (const Ellipsoid& e : ells) q += e.Contains(u_eval_.data());
      if (q > 1 && rng->Uniform() * q >= 1.0) continue;
    }
    double logl = kNegInf;
    const bool ok = Evaluate(&logl, result);
    if (!ok || logl > context.logl_star) {
      CopyEval(u_out, x_out);
      if (ok) result->logl = logl;
      result->moves = 1;
      return;
    }
    if (result->ncall >= max_calls) break;
  }
  Slice(context, rng, u_out, x_out, result);
}

// Mode jumps (Tjelmeland & Hegstad 2001, Scand. J. Stat. 28, 205: mode
// jumping proposals). A walk from a live point stays in that point's mode,
// so each mode's share of the live points drifts like an urn (see kUnif in
// nested_sampler.h) and its posterior weight scatters between runs. When
// the bound has split into ellipsoids (clusters of live points), a jump
// takes the current point u from an ellipsoid i that contains it (one of
// the n(u) containing it, uniformly) to the same whitened position in
// another ellipsoid j (one of the m - 1 others, uniformly):
//   u' = c_j + A_j A_i^-1 (u - c_i),
// so a point at some depth in one Gaussian-like mode lands at the same
// depth in another. The reverse jump (j -> i from u') maps u' back to u, so
// with the Jacobian |det A_j / det A_i| = V_j / V_i the move is accepted
// with probability
//   min(1, [pi(u') / pi(u)] (V_j / V_i) n(u) / n(u'))
// if L(u') > L* (pi the prior density: uniform in the cube, N(0, I) in the
// Gaussian space); a u outside every ellipsoid has no jump (none can reach
// it either). The kernel preserves the constrained prior whatever the
// bound, and its moves carry points between modes in proportion to the
// modes' constrained prior mass, not to their live points: a restoring
// pull on the urn. Proposals outside the support (periodic coordinates are
// not wrapped: u' must lie in [0, 1) there) or rejected by the ratio
// before the constraint cost no call.
bool ProposalWorker::ModeJumps(const BatchContext& context, Rng* rng, double* logl,
                               ProposalResult* result) {
  const std::vector<Ellipsoid>& ells = *context.ellipsoids;
  const int m = static_cast<int>(ells.size());
  if (config_.mode_jumps <= 0 || m < 2) return true;
  const int d = config_.dim;
  if (jump_which_.size() < ells.size()) {
    jump_which_.resize(ells.size());
    jump_other_.resize(ells.size());
  }
  auto containing = [&](const double* u, int* which) {
    int n = 0;
    for (int k = 0; k < m; ++k) {
      if (ells[k].Contains(u)) which[n++] = k;
    }
    return n;
  };
  // The ellipsoids containing the current point: counted once, then taken
  // over from an accepted jump's target.
  int n_from = containing(u_cur_.data(), jump_which_.data());
  for (int jump = 0; jump < config_.mode_jumps && n_from > 0; ++jump) {
    const int i = jump_which_[rng->UniformInt(static_cast<std::uint64_t>(n_from))];
    int j = static_cast<int>(rng->UniformInt(static_cast<std::uint64_t>(m - 1)));
    if (j >= i) ++j;
    ++result->jump_proposals;
    ells[i].Whiten(u_cur_.data(), dir_.data());
    const double* axes = ells[j].axes().data();
    for (int r = 0; r < d; ++r) {
      double v = ells[j].center()[r];
      for (int c = 0; c <= r; ++c) v += axes[static_cast<std::ptrdiff_t>(c) * d + r] * dir_[c];
      u_eval_[r] = v;
    }
    if (!InSupportUnwrapped(u_eval_.data())) continue;
    // Accept if log U < log_ratio - log n(u'). n(u') >= 1, so a U above the
    // ratio at n(u') = 1 rejects without counting the ellipsoids around u'.
    double log_ratio = ells[j].log_volume() - ells[i].log_volume() + std::log(n_from);
    if (config_.gaussian) {
      log_ratio += 0.5 * (LatentNorm2(u_cur_.data()) - LatentNorm2(u_eval_.data()));
    }
    const double log_u = -ZigguratExponential(rng);
    if (log_u >= log_ratio) continue;
    // u' is in ellipsoid j up to rounding; if rounding put it outside, the
    // reverse jump could not be proposed: reject.
    const int n_to = containing(u_eval_.data(), jump_other_.data());
    if (n_to == 0 || log_u >= log_ratio - std::log(n_to)) continue;
    double value = kNegInf;
    ++result->jump_calls;
    if (!Evaluate(&value, result)) return false;
    if (value > context.logl_star) {
      std::swap(u_cur_, u_eval_);
      std::swap(x_cur_, x_eval_);
      std::swap(jump_which_, jump_other_);
      n_from = n_to;
      *logl = value;
      ++result->jump_accepts;
    }
  }
  return true;
}

const Ellipsoid& ProposalWorker::Start(const BatchContext& context, Rng* rng, double* logl) {
  const int d = config_.dim;
  NSFG_CHECK(context.num_eligible > 0 && context.ellipsoids != nullptr &&
             !context.ellipsoids->empty())
      << "no start point or bound";
  const int i = context.eligible[rng->UniformInt(static_cast<std::uint64_t>(context.num_eligible))];
  const double* u = context.live_u + static_cast<std::ptrdiff_t>(i) * d;
  const double* x = context.live_x + static_cast<std::ptrdiff_t>(i) * d;
  for (int k = 0; k < d; ++k) {
    u_cur_[k] = u[k];
    x_cur_[k] = x[k];
  }
  *logl = context.live_logl[i];

  // The proposal shape is drawn independently of the start point. dynesty
  // picks one of the ellipsoids containing the start point; that makes the
  // walk's kernel depend on where it starts, so a finite walk no longer
  // preserves the constrained prior and log Z is biased upwards (measured:
  // +0.6 nats, 3 sigma, on a two-pose SE(2) odometry chain under a uniform
  // prior; the authors' NS(UnifPr) runs show the same bias). With a shape
  // drawn independently of the start point, every walk is a mixture of
  // kernels that each preserve the constrained prior, and a start point drawn
  // from the live points stays exactly distributed as the constrained prior
  // after any number of steps.
  const std::vector<Ellipsoid>& ells = *context.ellipsoids;
  if (ells.size() == 1) return ells[0];
  return ells[rng->UniformInt(static_cast<std::uint64_t>(ells.size()))];
}

// dynesty 1.1 `sample_rwalk`, except for proposals outside the cube: dynesty
// redraws them, which makes the walk's stationary density proportional to
// pi(u) P(proposal from u stays in the cube) -- too few points near the
// faces of the cube, and a log Z biased upwards whenever the constrained
// prior touches a face. Here they are Metropolis rejections (the prior
// density is 0 there): the chain stays, no likelihood call is made, and the
// step counts towards `walks`.
void ProposalWorker::Rwalk(const BatchContext& context, Rng* rng, double* u_out, double* x_out,
                           ProposalResult* result) {
  const int d = config_.dim;
  double logl = kNegInf;
  const Ellipsoid& ell = Start(context, rng, &logl);
  const LeaveOneOut loo = LeaveOneOut::Make(
      ell, u_cur_.data(),
      context.loo_factor != nullptr ? (*context.loo_factor)[&ell - context.ellipsoids->data()]
                                    : 0.0,
      loo_.data());
  if (!ModeJumps(context, rng, &logl, result)) {
    CopyEval(u_out, x_out);
    return;
  }
  const double* axes = ell.axes().data();
  const double logl_star = context.logl_star;
  const double scale = context.scale;
  const double inv_spread2 = 1.0 / Spread2(context, ell);
  const std::int64_t walks = context.moves;
  const std::int64_t max_steps = kMaxWalkFactor * walks;
  std::int64_t steps = 0, accept = 0, reject = 0;
  bool stuck = false;
  while (steps < walks || accept == 0) {
    if (steps >= max_steps) {
      stuck = true;
      break;
    }
    ++steps;
    ++result->moves;
    RandomInBall(d, rng, dir_.data());
    // The whitened step is scale * r (the ball point, before ScaledMatVec
    // scales it in place), with the start's own direction damped (see
    // LeaveOneOut).
    double r2 = 0.0;
    for (int k = 0; k < d; ++k) r2 += dir_[k] * dir_[k];
    r2 *= loo.Apply(loo_.data(), d, dir_.data(), r2);
    ScaledMatVec(d, scale, axes, dir_.data(), step_.data());
    Axpy(d, 1.0, step_.data(), u_cur_.data(), u_eval_.data());
    if (!InSupport(u_eval_.data())) {
      ++reject;
      continue;
    }
    // kGaussian: Metropolis on the latent prior N(0, I) first, the
    // likelihood constraint only if the prior accepts (no call otherwise).
    if (config_.gaussian) {
      const double log_ratio = 0.5 * (LatentNorm2(u_cur_.data()) - LatentNorm2(u_eval_.data()));
      if (log_ratio < 0.0 && -ZigguratExponential(rng) > log_ratio) {
        ++reject;
        continue;
      }
    }
    double logl_prop = kNegInf;
    if (!Evaluate(&logl_prop, result)) {
      CopyEval(u_out, x_out);
      result->accept = accept;
      result->reject = reject;
      return;
    }
    if (logl_prop > logl_star) {
      std::swap(u_cur_, u_eval_);
      std::swap(x_cur_, x_eval_);
      logl = logl_prop;
      ++accept;
      result->jump2 += scale * scale * r2 * inv_spread2;
    } else {
      ++reject;
    }
  }
  result->accept = accept;
  result->reject = reject;
  if (stuck) {
    result->outcome = ProposalOutcome::kStuck;
    return;
  }
  CopyOut(u_out, x_out);
  result->logl = logl;
}

LeaveOneOut LeaveOneOut::Make(const Ellipsoid& ell, const double* x0, double factor, double* e) {
  LeaveOneOut loo;
  if (!(factor > 0.0)) return loo;
  const int d = ell.dim();
  ell.Whiten(x0, e);
  double z2 = 0.0;
  for (int i = 0; i < d; ++i) z2 += e[i] * e[i];
  if (!(z2 <= 1.0 && z2 > 0.0)) return loo;  // not among the points
  loo.w2 = std::min(factor * z2, 0.99);
  loo.g = 1.0 - std::sqrt(1.0 - loo.w2);
  const double inv = 1.0 / std::sqrt(z2);
  for (int i = 0; i < d; ++i) e[i] *= inv;
  return loo;
}

void WhitenedSpread(const Ellipsoid& ell, const Eigen::Ref<const Eigen::MatrixXd>& points,
                    double* spread2, double* loo_factor) {
  // With D2(u) = |A^-1 (u - c)|^2, the mean over the m contained points of
  // D2(u_i) - D2(mean) is the trace of their whitened covariance (times
  // (m - 1) / m).
  *spread2 = 0.0;
  *loo_factor = 0.0;
  const int d = ell.dim();
  const Eigen::VectorXd dist2 = ell.Distances2(points);
  Eigen::VectorXd mean = Eigen::VectorXd::Zero(d);
  double sum_d2 = 0.0;
  int m = 0;
  for (int i = 0; i < points.cols(); ++i) {
    if (dist2[i] <= 1.0) {
      mean += points.col(i);
      sum_d2 += dist2[i];
      ++m;
    }
  }
  if (m < 2) return;
  mean /= m;
  const double tr = (sum_d2 / m - ell.Distance2(mean.data())) * m / (m - 1.0);
  *spread2 = 2.0 * tr;
  if (tr > 0.0 && m > d) {
    const double alpha = d / (tr * (m - 1.0));
    *loo_factor = alpha * m / (m - 1.0);
  }
}

void NextSweepDirection(int dim, int j, Rng* rng, double* basis, double* scratch) {
  const int d = dim;
  double* b = basis + static_cast<std::ptrdiff_t>(j) * d;
  Eigen::Map<Eigen::VectorXd> bv(b, d);
  const Eigen::Map<const Eigen::MatrixXd> q(basis, d, j);
  Eigen::Map<Eigen::VectorXd> dots(scratch, j);
  for (;;) {
    for (int k = 0; k < d; ++k) b[k] = ZigguratNormal(rng);
    double norm2 = bv.squaredNorm();
    // Classical Gram-Schmidt against the sweep's earlier directions as two
    // matrix-vector products (vectorised; the modified variant's scalar dot
    // products took 45 % of a 90-D run's time in a perf profile), a second
    // pass when
    // cancellation lost more than half of the norm ("twice is enough":
    // CGS2 is as orthogonal as modified Gram-Schmidt with
    // re-orthogonalisation). Eigen's rounding depends on alignment, which is
    // the same for every worker (64-byte aligned basis), so results do not
    // depend on the thread.
    for (int pass = 0; pass < 2 && j > 0; ++pass) {
      dots.noalias() = q.transpose() * bv;
      bv.noalias() -= q * dots;
      const double rest2 = bv.squaredNorm();
      const bool enough = rest2 > 0.25 * norm2;
      norm2 = rest2;
      if (enough) break;
    }
    if (norm2 > 1e-200) {
      bv *= 1.0 / std::sqrt(norm2);
      return;
    }
  }
}

void RandomOrthonormalBasis(int dim, Rng* rng, double* basis, double* scratch) {
  for (int j = 0; j < dim; ++j) NextSweepDirection(dim, j, rng, basis, scratch);
}

void LowerTimesColumnBlock(int dim, const double* a, const double* q, int block, double* out) {
  const int first = kSweepColumnBlock * block;
  const int cols = std::min(dim - first, kSweepColumnBlock);
  if (cols <= 0) return;
  const std::ptrdiff_t offset = static_cast<std::ptrdiff_t>(first) * dim;
  Eigen::Map<Eigen::MatrixXd>(out + offset, dim, cols).noalias() =
      Eigen::Map<const Eigen::MatrixXd>(a, dim, dim).triangularView<Eigen::Lower>() *
      Eigen::Map<const Eigen::MatrixXd>(q + offset, dim, cols);
}

void ReflectBasis(int d, const double* hv, const double* src, const double* src_a, double* dst,
                  double* dst_a, double* y) {
  const Eigen::Map<const Eigen::VectorXd> h(hv, d);
  Eigen::Map<Eigen::VectorXd> yv(y, d);
  yv.noalias() = Eigen::Map<const Eigen::MatrixXd>(src, d, d) * h;
  Eigen::Map<Eigen::MatrixXd>(dst, d, d) =
      Eigen::Map<const Eigen::MatrixXd>(src, d, d) - 2.0 * yv * h.transpose();
  yv.noalias() = Eigen::Map<const Eigen::MatrixXd>(src_a, d, d) * h;
  Eigen::Map<Eigen::MatrixXd>(dst_a, d, d) =
      Eigen::Map<const Eigen::MatrixXd>(src_a, d, d) - 2.0 * yv * h.transpose();
}

// dynesty `sample_rslice` with Neal's (2003) stepping-out and shrinkage.
void ProposalWorker::Slice(const BatchContext& context, Rng* rng, double* u_out, double* x_out,
                           ProposalResult* result) {
  const int d = config_.dim;
  double logl = kNegInf;
  const Ellipsoid& ell = Start(context, rng, &logl);
  const double* axes = ell.axes().data();
  const double logl_star = context.logl_star;
  const double scale = context.scale;
  const double inv_spread2 = 1.0 / Spread2(context, ell);

  // Log-likelihood at u_cur + t * step (into u_eval_/x_eval_); -inf outside
  // the cube without a call. Returns false on a non-finite value.
  // kGaussian: the slice of the latent prior N(0, I) at the level drawn for
  // the move, |z|^2 < norm2_max, intersected with L > L*; points outside
  // it cost no call.
  double norm2_max = std::numeric_limits<double>::infinity();
  // kGaussian: per move, the line u_cur + t step in closed form (LatentLine):
  // |z|^2 = a + t (2 b + t c), so a point outside the latent slice is
  // rejected without touching its d coordinates.
  LatentLineCoefficients line;
  auto eval_at = [&](double t, double* value) -> bool {
    *value = kNegInf;
    if (config_.gaussian && !(line.a + t * (2.0 * line.b + t * line.c) < norm2_max)) return true;
    Axpy(d, t, step_.data(), u_cur_.data(), u_eval_.data());
    // kGaussian: every latent is inside |z| < 8 when max |u| + |t| max |v|
    // is; the coordinates are checked one by one only near that edge.
    const bool inside = config_.gaussian && line.u_max + std::abs(t) * line.v_max < kLatentSupport
                            ? WrapPeriodic(u_eval_.data(), config_.periodic)
                            : InSupport(u_eval_.data());
    if (!inside) return true;
    return Evaluate(value, result);
  };
  auto fail_non_finite = [&]() { CopyEval(u_out, x_out); };

  const LeaveOneOut loo = LeaveOneOut::Make(
      ell, u_cur_.data(),
      context.loo_factor != nullptr ? (*context.loo_factor)[&ell - context.ellipsoids->data()]
                                    : 0.0,
      loo_.data());
  // The leave-one-out direction is the live start's, taken before a jump:
  // the bound's metric holds that point whether or not the walk leaves it.
  if (!ModeJumps(context, rng, &logl, result)) return fail_non_finite();
  const bool ranks = context.sorted_logl != nullptr && context.num_sorted > 0;
  double rank_start = ranks ? LiveRank(context, logl) : 0.0;
  if (loo.g != 0.0) {
    std::copy(loo_.data(), loo_.data() + d, dir_.data());
    ScaledMatVec(d, 1.0, axes, dir_.data(), loo_a_.data());
  }
  // With a batch basis (BatchContext::sweep_basis), the walk's basis is Q
  // times kSweepReflections random reflections, A times it by the same
  // reflections of A Q; without one, the first sweep draws its orthonormal
  // directions one by one.
  const bool batch_basis = context.sweep_basis != nullptr;
  if (batch_basis) {
    const double* q = context.sweep_basis;
    const double* qa = (*context.sweep_basis_a)[&ell - context.ellipsoids->data()].data();
    for (int k = 0; k < kSweepReflections; ++k) {
      RandomOnSphere(d, rng, dir_.data());
      ReflectBasis(d, dir_.data(), k == 0 ? q : basis_.data(), k == 0 ? qa : basis_a_.data(),
                   basis_.data(), basis_a_.data(), dots_.data());
    }
  }
  for (int s = 0; s < context.moves; ++s) {
    ++result->moves;
    // Every sweep after the first drawn one (all of them with a batch basis)
    // reuses the walk's orthonormal directions in a fresh random order (a
    // systematic Gibbs scan in a fixed random rotation, its order shuffled
    // per sweep), which saves the Gram-Schmidt products while every
    // direction stays independent of the walk's state, so each move still
    // preserves the constrained prior.
    const int j = s % d;
    int column = j;
    const bool draw = !batch_basis && s < d;
    if (draw) {
      NextSweepDirection(d, j, rng, basis_.data(), dots_.data());
    } else {
      if (j == 0) {
        for (int k = 0; k < d; ++k) sweep_order_[k] = k;
        for (int k = d - 1; k > 0; --k)
          std::swap(sweep_order_[k],
                    sweep_order_[rng->UniformInt(static_cast<std::uint64_t>(k) + 1)]);
      }
      column = sweep_order_[j];
    }
    // The u-space step for the whitened direction n (column `column` of
    // the basis) less the start's own direction (LeaveOneOut): n' = n - g
    // (e . n) e, so scale A n' = scale (A n - g (e . n) A e); A n is kept
    // from the first sweep for the later ones, A e from the walk's start.
    // |n'|^2 = 1 - |w|^2 (e . n)^2 is the direction's whitened length in
    // A's coordinates, where spread2 is measured.
    const double* n = basis_.data() + static_cast<std::ptrdiff_t>(column) * d;
    double* an = basis_a_.data() + static_cast<std::ptrdiff_t>(column) * d;
    if (draw) {
      std::copy(n, n + d, dir_.data());
      ScaledMatVec(d, 1.0, axes, dir_.data(), an);
    }
    double dir2 = 1.0, gen = 0.0;
    if (loo.g != 0.0) {
      double en = 0.0;
      for (int k = 0; k < d; ++k) en += loo_[k] * n[k];
      dir2 = 1.0 - loo.w2 * en * en;
      gen = loo.g * en;
    }
    for (int k = 0; k < d; ++k) step_[k] = scale * (an[k] - gen * loo_a_[k]);
    if (config_.gaussian) {
      LatentLine(&line);
      norm2_max = line.a + 2.0 * ZigguratExponential(rng);
    }
    const double r = rng->Uniform();
    double t_left = -r;
    double t_right = 1.0 - r;
    double l_left = kNegInf, l_right = kNegInf;
    if (config_.slice_step_out) {
      if (!eval_at(t_left, &l_left)) return fail_non_finite();
      if (!eval_at(t_right, &l_right)) return fail_non_finite();
      result->nexpand += 2;
    }
    int steps = 0;
    while (l_left > logl_star) {
      if (++steps > kMaxStepOut) {
        result->outcome = ProposalOutcome::kStuck;
        return;
      }
      t_left -= 1.0;
      if (!eval_at(t_left, &l_left)) return fail_non_finite();
      ++result->nexpand;
    }
    steps = 0;
    while (l_right > logl_star) {
      if (++steps > kMaxStepOut) {
        result->outcome = ProposalOutcome::kStuck;
        return;
      }
      t_right += 1.0;
      if (!eval_at(t_right, &l_right)) return fail_non_finite();
      ++result->nexpand;
    }
    // Shrinkage towards t = 0 (the current point, inside the slice).
    for (int c = 0;; ++c) {
      if (c >= kMaxContract) {
        result->outcome = ProposalOutcome::kStuck;
        return;
      }
      const double t = t_left + rng->Uniform() * (t_right - t_left);
      double l_prop;
      if (!eval_at(t, &l_prop)) return fail_non_finite();
      ++result->ncontract;
      if (l_prop > logl_star) {
        std::swap(u_cur_, u_eval_);
        std::swap(x_cur_, x_eval_);
        logl = l_prop;
        // The direction is a unit vector in whitened coordinates, so the
        // whitened jump is |t| * scale.
        result->jump2 += t * t * scale * scale * dir2 * inv_spread2;
        break;
      }
      if (t < 0.0) {
        t_left = t;
      } else if (t > 0.0) {
        t_right = t;
      } else {
        result->outcome = ProposalOutcome::kStuck;
        return;
      }
    }
    if (ranks && (s + 1) % d == 0) {
      const double r = LiveRank(context, logl);
      result->rank_pairs.Add(rank_start, r);
      rank_start = r;
    }
  }
  CopyOut(u_out, x_out);
  result->logl = logl;
}

}  // namespace nsfg::internal
