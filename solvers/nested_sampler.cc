#include "solvers/nested_sampler.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <memory>
#include <numeric>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

#include "problems/core.h"
#include "problems/math.h"
#include "solvers/internal/ellipsoid.h"
#include "solvers/internal/lrps.h"
#include "solvers/internal/worker_pool.h"
#include "solvers/internal/ziggurat.h"

namespace nsfg {
namespace {

using internal::BatchContext;
using internal::Ellipsoid;
using internal::ProposalOutcome;
using internal::ProposalResult;

// Stand-in for log L = -inf in the live set, so that such points are ordered
// and die first (dynesty); they carry zero weight (treated as -inf in every
// evidence sum) and are reported as -inf.
constexpr double kLogLFloor = -1e300;
// The run fails if every proposal of this many consecutive batches gave up.
constexpr int kMaxFailedBatches = 100;
// The run fails if the LRPS scale falls below this (relative to the bound).
constexpr double kMinScale = 1e-10;
// Slice scale adaptation: per-batch factor limits and an upper bound.
constexpr double kMaxSliceScaleStep = 5.0;
constexpr double kMaxSliceScale = 100.0;

inline double EffectiveLogL(double logl) { return logl <= kLogLFloor ? kNegInf : logl; }

std::string FormatPoint(const double* u, int d) {
  std::ostringstream os;
  os.precision(6);
  os << "(";
  const int shown = std::min(d, 8);
  for (int k = 0; k < shown; ++k) os << (k ? ", " : "") << u[k];
  if (shown < d) os << ", ...";
  os << ")";
  return os.str();
}

std::string FormatLogL(double v) {
  if (std::isnan(v)) return "NaN";
  if (v > 0 && std::isinf(v)) return "+inf";
  std::ostringstream os;
  os << v;
  return os.str();
}

[[noreturn]] void InvalidOption(const std::string& field, const std::string& what) {
  throw std::invalid_argument("NestedSamplerOptions." + field + " " + what);
}

template <typename T>
std::string Got(T value) {
  std::ostringstream os;
  os << ", got " << value;
  return os.str();
}

// Append-only storage of dead points in fixed-size blocks: growing never
// copies (or re-faults) what is already stored.
class PointStore {
 public:
  explicit PointStore(int dim) : dim_(dim) {}
  void Append(const double* u, const double* x, double logl) {
    if (size_ % kBlock == 0) {
      u_.emplace_back();
      x_.emplace_back();
      u_.back().reserve(static_cast<std::size_t>(kBlock) * dim_);
      x_.back().reserve(static_cast<std::size_t>(kBlock) * dim_);
    }
    u_.back().insert(u_.back().end(), u, u + dim_);
    x_.back().insert(x_.back().end(), x, x + dim_);
    logl_.push_back(logl);
    ++size_;
  }
  int size() const { return size_; }
  double logl(int i) const { return logl_[i]; }
  // Copies the points into rows [0, size) of u and x.
  void CopyRows(Eigen::MatrixXd* u, Eigen::MatrixXd* x) const {
    for (std::size_t b = 0; b < u_.size(); ++b) {
      const int count = static_cast<int>(u_[b].size()) / dim_;
      const int row = static_cast<int>(b) * kBlock;
      u->middleRows(row, count) =
          Eigen::Map<const Eigen::MatrixXd>(u_[b].data(), dim_, count).transpose();
      x->middleRows(row, count) =
          Eigen::Map<const Eigen::MatrixXd>(x_[b].data(), dim_, count).transpose();
    }
  }

 private:
  static constexpr int kBlock = 4096;
  int dim_;
  int size_ = 0;
  std::vector<std::vector<double>> u_, x_;
  std::vector<double> logl_;
};

class Sampler {
 public:
  Sampler(const NestedSamplerProblem& problem, const NestedSamplerOptions& options)
      : problem_(problem),
        options_(options),
        d_(problem.dim),
        n_(options.nlive),
        pool_(options.threads),
        dead_(problem.dim) {
    slices_ = options.slices > 0 ? options.slices : std::max(5, d_ + 3);
    constexpr std::int64_t kUnlimited = std::numeric_limits<std::int64_t>::max();
    max_iterations_ = options.max_iterations > 0 ? options.max_iterations : kUnlimited;
    max_calls_ = options.max_calls > 0 ? options.max_calls : kUnlimited;
    // unif: the moves of its slice fallback (fixed, not adapted).
    floor_moves_ = options.method == LrpsMethod::kRwalk ? options.walks : slices_;
    cap_moves_ = options.max_moves > 0 ? options.max_moves : std::max(floor_moves_, 10 * (d_ + 3));
    cap_moves_ = std::max(cap_moves_, floor_moves_);
    moves_ = ScaledMoves(floor_moves_);
    UpdateIntervalCalls();
    dlv_ = std::log1p(1.0 / n_);
    log_half_dvol_ = std::log(0.5) + std::log(-std::expm1(-dlv_));

    internal::LrpsConfig config;
    config.dim = d_;
    config.method = options.method;
    config.measure_time = options.measure_likelihood_time;
    config.slice_step_out = options.slice_step_out;
    config.mode_jumps = options.method == LrpsMethod::kUnif ? 0 : options.mode_jumps;
    config.problem = &problem_;
    config.periodic = problem.periodic;
    std::sort(config.periodic.begin(), config.periodic.end());
    periodic_ = config.periodic;
    periodic_shift_.assign(periodic_.size(), 0.0);
    config.periodic_shift = &periodic_shift_;
    // unif draws from the bound in the cube, where the prior is uniform.
    config.gaussian = options.method != LrpsMethod::kUnif &&
                      ResolveLrpsSpace(options.space, d_) == LrpsSpace::kGaussian;
    if (config.gaussian) {
      for (int k = 0; k < d_; ++k) {
        if (!std::binary_search(config.periodic.begin(), config.periodic.end(), k)) {
          config.gaussian_coords.push_back(k);
        }
      }
    }
    gaussian_coords_ = config.gaussian_coords;
    // The latent coordinates the transform takes as they are (the problem's
    // normal_coords); the others go through Phi.
    if (config.gaussian && !problem.normal_coords.empty()) {
      config.from_normals = true;
      for (int k : config.gaussian_coords) {
        if (!std::binary_search(problem.normal_coords.begin(), problem.normal_coords.end(), k))
          config.cdf_coords.push_back(k);
      }
    } else {
      config.cdf_coords = config.gaussian_coords;
    }
    // As FitBound: the correlation shrinkage applies only in the cube.
    leave_one_out_ =
        options.leave_one_out_whitening && !(options.shrink_bound_correlations && !config.gaussian);
    for (int w = 0; w < pool_.num_threads(); ++w) {
      workers_.push_back(std::make_unique<internal::ProposalWorker>(config));
    }
    if (options.method == LrpsMethod::kSlice && options.sweep_basis_per_batch) {
      const std::size_t dd = static_cast<std::size_t>(d_) * d_;
      sweep_q_ = internal::AlignedArray(dd);
      next_sweep_q_ = internal::AlignedArray(dd);
      sweep_scratch_ = internal::AlignedArray(d_);
    }
    const int q = options.queue_size;
    batch_u_.assign(static_cast<std::size_t>(q) * d_, 0.0);
    batch_x_.assign(static_cast<std::size_t>(q) * d_, 0.0);
    batch_.resize(q);
  }

  NestedSamplerResult Run();

 private:
  bool InitLivePoints();
  // Finds a batch proposal with logl > logl_star; false if the run must
  // stop (status_/message_ set).
  bool NextReplacement(double logl_star, int* slot);
  bool GenerateBatch(double logl_star);
  void MaybeUpdateBound();
  // Before each bound fit: rotates every periodic coordinate's circle so
  // that the widest gap between the live points is at the cut 0 = 1, and
  // the live points are one piece that the ellipsoids can fit (without it a
  // posterior at the cut, e.g. a heading near +-pi, is fitted as one
  // ellipsoid across the whole [0, 1), and 54-D multi-robot references
  // failed marginal_ks and posterior_c2st). The prior on the circle is
  // uniform, so a rotation changes nothing else; live_u_ holds the rotated
  // coordinates, periodic_shift_ the rotation (LrpsConfig::periodic_shift),
  // and dead points and results are stored unrotated.
  void RecenterPeriodic();
  void FitBound();
  void AdaptScale();
  void AdaptWork();
  // ceil(work_factor * base), at least 1.
  int ScaledMoves(int base) const {
    const double m = std::ceil(options_.work_factor * base - 1e-9);
    return static_cast<int>(std::clamp(m, 1.0, 1e9));
  }
  // The bound-update interval in calls (update_interval, or the automatic
  // rule for the current moves per point).
  void UpdateIntervalCalls() {
    double interval = options_.update_interval;
    if (interval <= 0.0) {
      // dynesty 1.1's defaults: 1.5 (unif), 0.15 walks (rwalk), 0.9 slices.
      interval = options_.method == LrpsMethod::kUnif    ? 1.5
                 : options_.method == LrpsMethod::kRwalk ? 0.15 * moves_
                                                         : 0.9 * moves_;
    }
    update_interval_calls_ = std::max<std::int64_t>(1, std::llround(interval * n_));
  }
  void RecordDeath(int worst);
  void ReportProgress(double delta_logz);
  void Finalize(bool include_live);
  void SimulateShrinkage(const std::vector<double>& logl, const std::vector<double>& log_x,
                         const std::vector<int>& divisor, int num_dead);
  double Elapsed() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_time_).count();
  }
  // True (status_ and message_ set) if the call or time budget is spent.
  bool BudgetSpent() {
    if (ncall_ >= max_calls_) {
      status_ = NestedSamplerStatus::kMaxCalls;
      message_ = "reached max_calls = " + std::to_string(max_calls_);
      return true;
    }
    if (options_.time_limit_seconds > 0.0 && Elapsed() >= options_.time_limit_seconds) {
      status_ = NestedSamplerStatus::kTimeLimit;
      std::ostringstream os;
      os << "reached time_limit_seconds = " << options_.time_limit_seconds;
      message_ = os.str();
      return true;
    }
    return false;
  }
  void Fail(std::string message) {
    status_ = NestedSamplerStatus::kFailed;
    message_ = std::move(message);
  }

  const NestedSamplerProblem& problem_;
  const NestedSamplerOptions& options_;
  const int d_;
  const int n_;
  int slices_ = 5;
  // Moves per new point: the floor (walks or slices), the adaptive cap and
  // the current value (work_factor included).
  int floor_moves_ = 1;
  int cap_moves_ = 1;
  int moves_ = 1;
  // Exponentially forgotten sums of the normalised squared jumps and of the
  // moves of past batches (AdaptWork), and totals for the result.
  double jump2_sum_ = 0.0;
  double moves_sum_ = 0.0;
  double lag1_correlation_ = 1.0;
  // Slice: pooled sums of the live-ranks of log L at the ends of consecutive
  // sweeps (see AdaptWork) and their last correlation (NaN: none yet).
  std::vector<double> sorted_logl_;  // live_logl_ sorted, kept in step with it
  internal::RankPairSums rank_pairs_;
  double sweep_logl_correlation_ = std::numeric_limits<double>::quiet_NaN();
  // Walks use the leave-one-out metric (the Gaussian space, no correlation
  // shrinkage), and slice then sets its work by sweeps (AdaptWork).
  bool leave_one_out_ = false;
  std::int64_t bound_proposals_ = 0;
  std::int64_t bound_moves_ = 0;
  std::int64_t mode_jump_proposals_ = 0, mode_jump_accepts_ = 0;
  std::vector<double> spread2_;
  std::vector<double> loo_factor_;  // see BatchContext::loo_factor
  // Slice with sweep_basis_per_batch: the batch's basis Q and A Q per
  // ellipsoid; the next batch's, made by an extra task of the current batch
  // (ready or not) with the bound of the fit numbered next_sweep_fit_ (A Q
  // is redone if the bound is refitted before that batch); and the number
  // of bases drawn (the n-th uses stream kNestedSamplerBasisStreamBase + n).
  internal::AlignedArray sweep_q_, next_sweep_q_, sweep_scratch_;
  std::vector<internal::AlignedArray> sweep_qa_, next_sweep_qa_;
  bool next_sweep_ready_ = false;
  std::int64_t next_sweep_fit_ = -1;
  std::uint64_t sweep_bases_drawn_ = 0;
  // Draws the next batch's basis into next_sweep_q_.
  void DrawNextSweepQ() {
    Rng rng(options_.seed, kNestedSamplerBasisStreamBase + sweep_bases_drawn_);
    internal::RandomOrthonormalBasis(d_, &rng, next_sweep_q_.data(), sweep_scratch_.data());
  }
  // DrawNextSweepQ, and next_sweep_q_ times the current ellipsoids' axes
  // into next_sweep_qa_.
  void MakeNextSweepBasis() {
    DrawNextSweepQ();
    const int blocks = internal::SweepColumnBlocks(d_);
    for (std::size_t e = 0; e < ellipsoids_.size(); ++e) {
      for (int b = 0; b < blocks; ++b) {
        internal::LowerTimesColumnBlock(d_, ellipsoids_[e].axes().data(), next_sweep_q_.data(), b,
                                        next_sweep_qa_[e].data());
      }
    }
    next_sweep_fit_ = num_bound_updates_;
  }
  // Makes the next basis the batch's (drawing it first if it is not ready,
  // redoing A Q in parallel over the column blocks if the bound changed).
  void PrepareSweepBasis();
  std::int64_t max_iterations_ = 0;
  std::int64_t max_calls_ = 0;
  std::int64_t update_interval_calls_ = 1;
  double dlv_ = 0.0;            // log((n + 1) / n)
  double log_half_dvol_ = 0.0;  // log((1 - e^-dlv) / 2)

  internal::WorkerPool pool_;
  std::vector<std::unique_ptr<internal::ProposalWorker>> workers_;

  // Live points, row-major n x d; logl clamped to kLogLFloor.
  std::vector<double> live_u_, live_x_, live_logl_;
  std::vector<std::pair<double, int>> heap_;  // min-heap of (logl, index)
  double lmax_ = kLogLFloor;                  // largest live logl
  // Dead points in death order, with their slots.
  PointStore dead_;
  std::vector<int> dead_thread_;
  std::vector<int> insertion_index_;
  // LrpsSpace::kGaussian: the latent coordinates (live_u_ and dead_ hold z
  // there; the result holds u = Phi(z)).
  std::vector<int> gaussian_coords_;
  std::vector<int> periodic_;           // sorted periodic coordinates
  std::vector<double> periodic_shift_;  // their rotations (RecenterPeriodic)
  std::vector<double> unrotated_;       // scratch: one point unrotated

  bool bound_active_ = false;
  std::vector<Ellipsoid> ellipsoids_;
  std::int64_t since_update_ = 0;
  int num_bound_updates_ = 0;
  double scale_ = 1.0;

  // The current batch of proposals and the next one to consume.
  std::vector<double> batch_u_, batch_x_;
  std::vector<ProposalResult> batch_;
  int batch_size_ = 0;
  int batch_next_ = 0;
  std::vector<int> eligible_;
  std::uint64_t proposal_counter_ = 0;

  std::int64_t ncall_ = 0;
  std::int64_t niter_ = 0;
  double log_volume_ = 0.0;     // log X after the last death
  double log_z_ = kNegInf;      // running evidence of the dead points
  double logl_prev_ = kNegInf;  // effective logl of the last dead point
  double likelihood_seconds_ = 0.0;

  NestedSamplerStatus status_ = NestedSamplerStatus::kConverged;
  std::string message_;
  std::chrono::steady_clock::time_point start_time_;
  NestedSamplerResult result_;
};

NestedSamplerResult Sampler::Run() {
  start_time_ = std::chrono::steady_clock::now();
  result_.dim = d_;
  result_.nlive = n_;
  result_.seed = options_.seed;
  const int progress_interval = options_.progress_interval > 0 ? options_.progress_interval : n_;

  if (!InitLivePoints()) {
    Finalize(/*include_live=*/false);
    return std::move(result_);
  }

  double delta_logz = std::numeric_limits<double>::infinity();
  while (true) {
    const int worst = heap_.front().second;
    const double lmin = heap_.front().first;
    const double lmax = lmax_;
    // log(Z + L_max X) - log Z; infinite while Z = 0.
    delta_logz = log_z_ == kNegInf ? std::numeric_limits<double>::infinity()
                                   : LogAddExp(log_z_, EffectiveLogL(lmax) + log_volume_) - log_z_;
    if (delta_logz < options_.dlogz) {
      status_ = NestedSamplerStatus::kConverged;
      message_ = "converged: delta log Z = " + FormatLogL(delta_logz) + " < dlogz";
      break;
    }
    if (niter_ >= max_iterations_) {
      status_ = NestedSamplerStatus::kMaxIterations;
      message_ = "reached max_iterations = " + std::to_string(max_iterations_);
      break;
    }
    if (BudgetSpent()) break;
    int slot = -1;
    if (!NextReplacement(lmin, &slot)) break;
    RecordDeath(worst);
    // The replacement takes the dead point's place.
    const ProposalResult& r = batch_[slot];
    {
      // Insertion index among the other live points (the dead slot still
      // holds the old point, whose logl is the minimum: exclude it).
      const double new_logl = std::max(r.logl, kLogLFloor);
      const auto below = std::lower_bound(sorted_logl_.begin(), sorted_logl_.end(), new_logl);
      insertion_index_.push_back(static_cast<int>(below - sorted_logl_.begin()) - 1);
      // sorted_logl_ follows live_logl_: the old value out, the new one in.
      sorted_logl_.erase(
          std::lower_bound(sorted_logl_.begin(), sorted_logl_.end(), live_logl_[worst]));
      sorted_logl_.insert(std::upper_bound(sorted_logl_.begin(), sorted_logl_.end(), new_logl),
                          new_logl);
    }
    std::copy_n(&batch_u_[static_cast<std::size_t>(slot) * d_], d_,
                &live_u_[static_cast<std::size_t>(worst) * d_]);
    std::copy_n(&batch_x_[static_cast<std::size_t>(slot) * d_], d_,
                &live_x_[static_cast<std::size_t>(worst) * d_]);
    live_logl_[worst] = std::max(r.logl, kLogLFloor);
    lmax_ = std::max(lmax_, live_logl_[worst]);
    std::pop_heap(heap_.begin(), heap_.end(), std::greater<>());
    heap_.back() = {live_logl_[worst], worst};
    std::push_heap(heap_.begin(), heap_.end(), std::greater<>());
    if (options_.progress && niter_ % progress_interval == 0) {
      ReportProgress(delta_logz);
    }
  }
  if (options_.progress) ReportProgress(delta_logz);
  Finalize(options_.add_live);
  return std::move(result_);
}

bool Sampler::InitLivePoints() {
  live_u_.resize(static_cast<std::size_t>(n_) * d_);
  live_x_.resize(static_cast<std::size_t>(n_) * d_);
  live_logl_.resize(n_);
  Rng rng(options_.seed, kNestedSamplerInitStream);
  for (double& u : live_u_) u = rng.UniformOpen();
  for (int i = 0; i < n_; ++i) {
    for (int k : gaussian_coords_) {
      double& v = live_u_[static_cast<std::size_t>(i) * d_ + k];
      v = NormalQuantile(v);
    }
  }
  std::vector<ProposalResult> results(n_);
  pool_.ParallelFor(n_, [&](int i, int w) {
    workers_[w]->EvaluatePoint(&live_u_[static_cast<std::size_t>(i) * d_],
                               &live_x_[static_cast<std::size_t>(i) * d_], &results[i]);
  });
  for (int i = 0; i < n_; ++i) {
    ncall_ += results[i].ncall;
    likelihood_seconds_ += results[i].likelihood_seconds;
  }
  for (int i = 0; i < n_; ++i) {
    const ProposalResult& r = results[i];
    if (r.outcome == ProposalOutcome::kException) {
      std::rethrow_exception(r.error);
    }
    if (r.outcome == ProposalOutcome::kNonFinite) {
      Fail("log_likelihood returned " + FormatLogL(r.bad_logl) + " at initial live point " +
           std::to_string(i) +
           ", u = " + FormatPoint(&live_u_[static_cast<std::size_t>(i) * d_], d_));
      return false;
    }
    live_logl_[i] = std::max(r.logl, kLogLFloor);
  }
  // Min-heap of (logl, index): the worst point is on top; ties die in index
  // order.
  heap_.resize(n_);
  lmax_ = kLogLFloor;
  for (int i = 0; i < n_; ++i) {
    heap_[i] = {live_logl_[i], i};
    lmax_ = std::max(lmax_, live_logl_[i]);
  }
  std::make_heap(heap_.begin(), heap_.end(), std::greater<>());
  sorted_logl_.assign(live_logl_.begin(), live_logl_.end());
  std::sort(sorted_logl_.begin(), sorted_logl_.end());
  return true;
}

bool Sampler::NextReplacement(double logl_star, int* slot) {
  int failed_batches = 0;
  while (true) {
    while (batch_next_ < batch_size_) {
      const int j = batch_next_++;
      if (batch_[j].outcome == ProposalOutcome::kOk && batch_[j].logl > logl_star) {
        *slot = j;
        return true;
      }
    }
    if (BudgetSpent()) return false;
    if (failed_batches >= kMaxFailedBatches) {
      Fail(std::string(options_.method == LrpsMethod::kRwalk   ? "random walk"
                       : options_.method == LrpsMethod::kSlice ? "slice sampler"
                                                               : "uniform sampler in the bound") +
           " is stuck: every proposal of " + std::to_string(failed_batches) +
           " consecutive batches gave up at log L* = " + FormatLogL(logl_star));
      return false;
    }
    MaybeUpdateBound();
    if (!GenerateBatch(logl_star)) return false;
    bool any_usable = false;
    for (int j = 0; j < batch_size_; ++j) {
      any_usable |= batch_[j].outcome == ProposalOutcome::kOk;
    }
    failed_batches = any_usable ? 0 : failed_batches + 1;
  }
}

void Sampler::MaybeUpdateBound() {
  if (!bound_active_) {
    const double efficiency = static_cast<double>(niter_) / static_cast<double>(ncall_);
    if (ncall_ > options_.first_update_calls * n_ &&
        efficiency < options_.first_update_efficiency) {
      bound_active_ = true;
      FitBound();
    }
  } else if (since_update_ >= update_interval_calls_) {
    FitBound();
  }
}

void Sampler::RecenterPeriodic() {
  std::vector<double> values(n_);
  for (std::size_t j = 0; j < periodic_.size(); ++j) {
    const int k = periodic_[j];
    for (int i = 0; i < n_; ++i) values[i] = live_u_[static_cast<std::size_t>(i) * d_ + k];
    std::sort(values.begin(), values.end());
    // The widest gap between circle neighbours; the wrap gap first, so that
    // points already in one piece are not moved.
    double widest = values.front() + 1.0 - values.back();
    double cut = 0.0;
    for (int i = 1; i < n_; ++i) {
      if (values[i] - values[i - 1] > widest) {
        widest = values[i] - values[i - 1];
        cut = 0.5 * (values[i] + values[i - 1]);
      }
    }
    if (cut == 0.0) continue;
    for (int i = 0; i < n_; ++i) {
      double& u = live_u_[static_cast<std::size_t>(i) * d_ + k];
      u = internal::Wrap01(u - cut);
    }
    periodic_shift_[j] = internal::Wrap01(periodic_shift_[j] - cut);
  }
}

void Sampler::FitBound() {
  RecenterPeriodic();
  internal::MultiEllipsoidOptions mo;
  mo.vol_dec = options_.vol_dec;
  mo.vol_check = options_.vol_check;
  // The shrinkage removes a bias of rwalk in the cube (see
  // shrink_bound_correlations); in the Gaussian space it only mis-whitens
  // the walks (30-D pose graph: slice 1 - rho 0.49 / dim with, 0.75 / dim
  // without it).
  // unif needs the bound to contain the constrained prior: no shrinkage.
  mo.shrink_correlations = options_.shrink_bound_correlations && gaussian_coords_.empty() &&
                           options_.method != LrpsMethod::kUnif;
  // dynesty's pointvol = X / nlive: the prior volume is the Lebesgue volume
  // only in the cube; in the Gaussian space the split rule runs without this
  // floor.
  mo.log_point_volume =
      gaussian_coords_.empty() ? log_volume_ - std::log(static_cast<double>(n_)) : kNegInf;
  const Eigen::Map<const Eigen::MatrixXd> points(live_u_.data(), d_, n_);
  ellipsoids_ = internal::BoundingEllipsoids(points, mo);
  const double log_enlarge = std::log(options_.enlarge);
  if (log_enlarge != 0.0) {
    for (Ellipsoid& e : ellipsoids_) e.ScaleLogVolume(log_enlarge);
  }
  // Spread of the live points inside each (enlarged) ellipsoid in its
  // whitened coordinates, and the leave-one-out factor of its walks (exact
  // only when the shape is the points' scaled covariance, i.e. without
  // correlation shrinkage).
  spread2_.assign(ellipsoids_.size(), 0.0);
  loo_factor_.assign(ellipsoids_.size(), 0.0);
  for (std::size_t k = 0; k < ellipsoids_.size(); ++k) {
    double loo = 0.0;
    internal::WhitenedSpread(ellipsoids_[k], points, &spread2_[k], &loo);
    if (leave_one_out_) loo_factor_[k] = loo;
  }
  since_update_ = 0;
  ++num_bound_updates_;
}

bool Sampler::GenerateBatch(double logl_star) {
  BatchContext context;
  context.uniform = !bound_active_;
  context.live_u = live_u_.data();
  context.live_x = live_x_.data();
  context.live_logl = live_logl_.data();
  context.logl_star = logl_star;
  context.scale = scale_;
  context.moves = moves_;
  if (!context.uniform) {
    eligible_.clear();
    for (int i = 0; i < n_; ++i) {
      if (live_logl_[i] > logl_star) eligible_.push_back(i);
    }
    if (eligible_.empty()) {
      if (logl_star <= kLogLFloor) {
        Fail("no point with a finite log-likelihood found after " + std::to_string(ncall_) +
             " calls");
      } else {
        Fail(
            "likelihood plateau: no live point has log L above the "
            "threshold " +
            FormatLogL(logl_star) + "; nested sampling needs L > L*");
      }
      return false;
    }
    context.eligible = eligible_.data();
    context.num_eligible = static_cast<int>(eligible_.size());
    context.ellipsoids = &ellipsoids_;
    context.spread2 = &spread2_;
    context.loo_factor = &loo_factor_;
    if (options_.method == LrpsMethod::kSlice) {
      context.sorted_logl = sorted_logl_.data();
      context.num_sorted = n_;
    }
  }
  // Slice with a batch basis: task 0 draws the next batch's basis while
  // tasks 1..q make the proposals.
  const bool batch_basis = !context.uniform && sweep_q_.data() != nullptr;
  if (batch_basis) {
    PrepareSweepBasis();
    context.sweep_basis = sweep_q_.data();
    context.sweep_basis_a = &sweep_qa_;
  }
  const int q = options_.queue_size;
  const std::uint64_t base = proposal_counter_;
  proposal_counter_ += static_cast<std::uint64_t>(q);
  const int extra = batch_basis ? 1 : 0;
  pool_.ParallelFor(q + extra, [&](int task, int w) {
    if (task < extra) {
      MakeNextSweepBasis();
      return;
    }
    const int j = task - extra;
    Rng rng(options_.seed, base + static_cast<std::uint64_t>(j));
    workers_[w]->Propose(context, &rng, &batch_u_[static_cast<std::size_t>(j) * d_],
                         &batch_x_[static_cast<std::size_t>(j) * d_], &batch_[j]);
  });
  if (batch_basis) next_sweep_ready_ = true;
  batch_size_ = q;
  batch_next_ = 0;
  for (int j = 0; j < q; ++j) {
    ncall_ += batch_[j].ncall;
    since_update_ += batch_[j].ncall;
    likelihood_seconds_ += batch_[j].likelihood_seconds;
  }
  for (int j = 0; j < q; ++j) {
    if (batch_[j].outcome == ProposalOutcome::kException) {
      std::rethrow_exception(batch_[j].error);
    }
    if (batch_[j].outcome == ProposalOutcome::kNonFinite) {
      Fail("log_likelihood returned " + FormatLogL(batch_[j].bad_logl) +
           " at u = " + FormatPoint(&batch_u_[static_cast<std::size_t>(j) * d_], d_) +
           " (iteration " + std::to_string(niter_ + 1) + ")");
      batch_size_ = 0;
      return false;
    }
  }
  if (!context.uniform && options_.method != LrpsMethod::kUnif) {
    AdaptWork();
    AdaptScale();
    if (!(scale_ >= kMinScale)) {
      Fail("proposal scale collapsed to " + FormatLogL(scale_) +
           " at log L* = " + FormatLogL(logl_star) + " (likelihood constraint cannot be sampled)");
      batch_size_ = 0;
      return false;
    }
  }
  return true;
}

void Sampler::PrepareSweepBasis() {
  // Both A Q arrays cover every ellipsoid (the extra task fills the next).
  const std::size_t dd = static_cast<std::size_t>(d_) * d_;
  while (next_sweep_qa_.size() < ellipsoids_.size()) next_sweep_qa_.emplace_back(dd);
  while (sweep_qa_.size() < ellipsoids_.size()) sweep_qa_.emplace_back(dd);
  if (!next_sweep_ready_) {
    DrawNextSweepQ();
    next_sweep_fit_ = -1;
  }
  std::swap(sweep_q_, next_sweep_q_);
  std::swap(sweep_qa_, next_sweep_qa_);
  ++sweep_bases_drawn_;
  next_sweep_ready_ = false;
  if (next_sweep_fit_ == num_bound_updates_) return;
  // The same fixed blocks as MakeNextSweepBasis, so A Q is the same number
  // whichever path computed it.
  const int blocks = internal::SweepColumnBlocks(d_);
  const int tasks = blocks * static_cast<int>(ellipsoids_.size());
  pool_.ParallelFor(tasks, [&](int task, int) {
    const int e = task / blocks;
    internal::LowerTimesColumnBlock(d_, ellipsoids_[e].axes().data(), sweep_q_.data(),
                                    task % blocks, sweep_qa_[e].data());
  });
}

void Sampler::AdaptScale() {
  const int q = batch_size_;
  if (options_.method == LrpsMethod::kRwalk) {
    // dynesty 1.1 update_rwalk, pooled over the batch.
    std::int64_t accept = 0, reject = 0;
    double scale = scale_;
    for (int j = 0; j < q; ++j) {
      accept += batch_[j].accept;
      reject += batch_[j].reject;
    }
    if (accept + reject > 0) {
      const double facc = static_cast<double>(accept) / (accept + reject);
      scale *= std::exp((facc - 0.5) / (0.5 * d_));
    }
    scale_ = std::min(scale, std::sqrt(static_cast<double>(d_)));
  } else if (!options_.slice_step_out) {
    // Shrink-only windows: a move costs 1 + (about w / 2 slice widths)
    // proposals for a window w up to a few slice widths, and the squared
    // jump per call is largest near 2 proposals per move (a uniform slice:
    // w ~ 1.5-2 widths; a Gaussian one: w ~ 6 sd). So scale the window by
    // (target - 1) / (measured - 1) proposals beyond the first.
    // Counted in likelihood calls: proposals outside the latent prior's
    // slice (the Gaussian space) cost none.
    constexpr double kTargetProposals = 2.0;
    std::int64_t moves = 0, ncall = 0;
    for (int j = 0; j < q; ++j) {
      moves += batch_[j].moves;
      ncall += batch_[j].ncall - batch_[j].jump_calls;
    }
    if (moves > 0) {
      const double extra = static_cast<double>(ncall - moves) / moves;
      const double factor = extra > 0.0 ? std::clamp((kTargetProposals - 1.0) / extra,
                                                     1.0 / kMaxSliceScaleStep, kMaxSliceScaleStep)
                                        : kMaxSliceScaleStep;
      scale_ = std::min(scale_ * factor, kMaxSliceScale);
    }
  } else {
    // dynesty 1.1 update_rslice: aim at n_expand = 2 n_contract.
    std::int64_t nexpand = 0, ncontract = 0;
    for (int j = 0; j < q; ++j) {
      nexpand += batch_[j].nexpand;
      ncontract += batch_[j].ncontract;
    }
    if (ncontract > 0) {
      const double factor =
          std::clamp(static_cast<double>(nexpand) / (2.0 * static_cast<double>(ncontract)),
                     1.0 / kMaxSliceScaleStep, kMaxSliceScaleStep);
      scale_ = std::min(scale_ * factor, kMaxSliceScale);
    } else if (nexpand > 0) {
      scale_ = std::min(scale_ * kMaxSliceScaleStep, kMaxSliceScale);
    }
  }
}

// Work per point (see "Work per point" in nested_sampler.h). The batch's
// statistics only set the moves of later batches.
constexpr double kMinRankPairs = 200.0;
void Sampler::AdaptWork() {
  constexpr double kForget = 0.9;  // per batch: ~10 batches of memory
  // The log-L rank correlation needs more pairs for a stable estimate (its
  // sd is ~1 / sqrt(pairs)): ~100 batches of memory, at least 200 pairs.
  constexpr double kRankForget = 0.99;
  rank_pairs_.Scale(kRankForget);
  double jump2 = 0.0, moves = 0.0;
  for (int j = 0; j < batch_size_; ++j) {
    bound_moves_ += batch_[j].moves;
    ++bound_proposals_;
    mode_jump_proposals_ += batch_[j].jump_proposals;
    mode_jump_accepts_ += batch_[j].jump_accepts;
    // A walk that gave up is discarded; its (zero) jumps say nothing about
    // the mixing of the walks that are used.
    if (batch_[j].outcome != ProposalOutcome::kOk) continue;
    jump2 += batch_[j].jump2;
    moves += static_cast<double>(batch_[j].moves);
    rank_pairs_.Merge(batch_[j].rank_pairs);
  }
  jump2_sum_ = kForget * jump2_sum_ + jump2;
  moves_sum_ = kForget * moves_sum_ + moves;
  if (!(moves_sum_ > 0.0)) return;
  // rho = 1 - E|dz|^2 / (2 tr Cov z): the lag-1 autocorrelation of an AR(1)
  // chain with the live points' spread.
  const double one_minus_rho = std::clamp(jump2_sum_ / moves_sum_, 1e-12, 1.0);
  lag1_correlation_ = 1.0 - one_minus_rho;
  if (!options_.adaptive_work) return;
  const double target = options_.target_correlation;
  double needed = 1.0;
  if (options_.method == LrpsMethod::kSlice && leave_one_out_) {
    // Slice moves come in sweeps of d orthonormal whitened directions, so a
    // sweep's squared whitened jump is the sum of its moves' and 1 - rho_sweep
    // = d (1 - rho). Smallest T = S d + k with rho_sweep^S (1 - k c / d) <=
    // target, c = d (1 - rho) (the decorrelation within a sweep is linear in
    // its moves), and at least two sweeps. Used only with the leave-one-out
    // metric (the Gaussian space): in the cube, with the bound's shrunk
    // metric, one sweep left a 20-D Gaussian's log Z 2.2 sigma high, so
    // there the per-move rule below stays (it asks for ~3 sweeps).
    const double c = std::min(1.0, d_ * one_minus_rho);
    const double rho_sweep = 1.0 - c;
    double sweeps = 0.0, residual = 1.0;
    if (rho_sweep > target) {
      sweeps = std::floor(std::log(target) / std::log(rho_sweep));
      residual = std::pow(rho_sweep, sweeps);
    }
    needed = sweeps * d_;
    if (residual > target) {
      needed += std::ceil(d_ * (1.0 - target / residual) / c);
    }
    needed = std::max(needed, 2.0 * d_);
  } else if (lag1_correlation_ > target) {
    // Smallest T with rho^T <= target_correlation.
    needed = std::ceil(std::log(target) / std::log1p(-one_minus_rho));
  }
  if (options_.method == LrpsMethod::kSlice) {
    // The coordinates' average decorrelation can be complete while log L,
    // the statistic whose rank nested sampling relies on, is not. So the
    // sweeps are at least those that bring the measured sweep-to-sweep
    // correlation r of log L's live-rank below the target: r^S <= target.
    const double measured = rank_pairs_.Correlation();
    if (rank_pairs_.n >= kMinRankPairs && std::isfinite(measured)) {
      const double r = std::clamp(measured, 0.0, 0.9999);
      sweep_logl_correlation_ = r;
      if (r > target) {
        needed = std::max(needed, std::ceil(d_ * std::log(target) / std::log(r)));
      }
    }
  }
  const double clamped =
      std::clamp(needed, static_cast<double>(floor_moves_), static_cast<double>(cap_moves_));
  moves_ = ScaledMoves(static_cast<int>(clamped));
  UpdateIntervalCalls();
}

void Sampler::RecordDeath(int worst) {
  const double logl = live_logl_[worst];
  const double l_eff = EffectiveLogL(logl);
  // Trapezoid: (L_(i-1) + L_i) (X_(i-1) - X_i) / 2, X_(i-1) = exp(log_volume_).
  const double log_wt = LogAddExp(logl_prev_, l_eff) + log_volume_ + log_half_dvol_;
  log_z_ = LogAddExp(log_z_, log_wt);
  logl_prev_ = l_eff;
  ++niter_;
  log_volume_ = -static_cast<double>(niter_) * dlv_;
  const std::size_t off = static_cast<std::size_t>(worst) * d_;
  const double* u = &live_u_[off];
  if (!periodic_.empty()) {
    unrotated_.assign(live_u_.begin() + off, live_u_.begin() + off + d_);
    internal::UnrotatePeriodic(periodic_, periodic_shift_, unrotated_.data());
    u = unrotated_.data();
  }
  dead_.Append(u, &live_x_[off], logl);
  dead_thread_.push_back(worst);
}

void Sampler::ReportProgress(double delta_logz) {
  NestedSamplerProgress p;
  p.iteration = niter_;
  p.num_calls = ncall_;
  p.log_evidence = log_z_;
  p.delta_log_evidence = delta_logz;
  p.log_likelihood_threshold = logl_prev_;
  p.log_volume = log_volume_;
  p.efficiency = ncall_ > 0 ? static_cast<double>(niter_) / ncall_ : 0.0;
  p.num_ellipsoids = bound_active_ ? static_cast<int>(ellipsoids_.size()) : 0;
  p.scale = scale_;
  p.elapsed_seconds = Elapsed();
  options_.progress(p);
}

void Sampler::Finalize(bool include_live) {
  NestedSamplerResult& res = result_;
  res.status = status_;
  res.message = message_;
  res.num_iterations = niter_;
  res.num_calls = ncall_;
  res.efficiency = ncall_ > 0 ? static_cast<double>(niter_) / ncall_ : 0.0;
  res.num_bound_updates = num_bound_updates_;
  res.num_ellipsoids = static_cast<int>(ellipsoids_.size());
  res.final_scale = scale_;
  res.final_moves = moves_;
  res.mean_moves =
      bound_proposals_ > 0 ? static_cast<double>(bound_moves_) / bound_proposals_ : 0.0;
  res.lag1_correlation = bound_proposals_ > 0 ? lag1_correlation_ : 0.0;
  res.sweep_logl_correlation = sweep_logl_correlation_;
  res.mode_jump_proposals = mode_jump_proposals_;
  res.mode_jump_accepts = mode_jump_accepts_;

  // Assemble the points: dead, then live by increasing logl.
  const int num_dead = static_cast<int>(niter_);
  std::vector<int> live_order;
  if (include_live) {
    live_order.resize(n_);
    std::iota(live_order.begin(), live_order.end(), 0);
    std::stable_sort(live_order.begin(), live_order.end(),
                     [&](int a, int b) { return live_logl_[a] < live_logl_[b]; });
  }
  const int num_live = static_cast<int>(live_order.size());
  const int total = num_dead + num_live;
  res.u.resize(total, d_);
  res.x.resize(total, d_);
  std::vector<double> logl(total);       // effective (-inf below the floor)
  std::vector<double> log_x(total + 1);  // log_x[0] = 0: X_0 = 1
  std::vector<int> divisor(total);       // shrinkage t ~ Beta(divisor, 1)
  log_x[0] = 0.0;
  dead_.CopyRows(&res.u, &res.x);
  for (int i = 0; i < num_dead; ++i) {
    logl[i] = EffectiveLogL(dead_.logl(i));
    log_x[i + 1] = -static_cast<double>(i + 1) * dlv_;
    divisor[i] = n_;
  }
  const double log_x_final = log_x[num_dead];
  for (int k = 0; k < num_live; ++k) {
    const int i = num_dead + k;
    const int src = live_order[k];
    unrotated_.assign(live_u_.begin() + static_cast<std::ptrdiff_t>(src) * d_,
                      live_u_.begin() + static_cast<std::ptrdiff_t>(src + 1) * d_);
    internal::UnrotatePeriodic(periodic_, periodic_shift_, unrotated_.data());
    for (int c = 0; c < d_; ++c) {
      res.u(i, c) = unrotated_[c];
      res.x(i, c) = live_x_[static_cast<std::size_t>(src) * d_ + c];
    }
    logl[i] = EffectiveLogL(live_logl_[src]);
    // Expected uniform order statistics: X_final (1 - (k+1)/(n+1)).
    log_x[i + 1] = log_x_final + std::log1p(-static_cast<double>(k + 1) / (n_ + 1));
    divisor[i] = n_ - k;
  }
  // The result is in the unit cube whatever the LRPS space.
  for (int k : gaussian_coords_) {
    for (int i = 0; i < total; ++i) res.u(i, k) = internal::NormalCdf(res.u(i, k));
  }
  res.thread = dead_thread_;
  res.thread.insert(res.thread.end(), live_order.begin(), live_order.end());
  res.insertion_index = std::move(insertion_index_);
  res.log_likelihood = logl;
  res.log_volume.assign(log_x.begin() + 1, log_x.end());

  // Trapezoid weights w_i = (L_(i-1) + L_i) (X_(i-1) - X_i) / 2.
  std::vector<double> log_dvol(total), log_wt(total);
  double prev = kNegInf;
  for (int i = 0; i < total; ++i) {
    log_dvol[i] = std::log(0.5) + log_x[i] + std::log1p(-std::exp(log_x[i + 1] - log_x[i]));
    log_wt[i] = LogAddExp(prev, logl[i]) + log_dvol[i];
    prev = logl[i];
  }
  const double log_z = LogSumExp(log_wt);
  res.log_evidence = log_z;
  res.log_weight.assign(total, kNegInf);
  double h = 0.0;
  if (std::isfinite(log_z)) {
    for (int i = 0; i < total; ++i) res.log_weight[i] = log_wt[i] - log_z;
    // H = int P log(L / Z) with the trapezoid rule used for Z (dynesty's
    // recursion, summed directly): sum_i dV_i (e^(L_(i-1)-lnZ) (L_(i-1) - lnZ)
    // + e^(L_i-lnZ) (L_i - lnZ)); the two halves of each trapezoid.
    prev = kNegInf;
    for (int i = 0; i < total; ++i) {
      if (prev != kNegInf) {
        h += std::exp(log_dvol[i] + prev - log_z) * (prev - log_z);
      }
      if (logl[i] != kNegInf) {
        h += std::exp(log_dvol[i] + logl[i] - log_z) * (logl[i] - log_z);
      }
      prev = logl[i];
    }
    NSFG_CHECK(std::isfinite(h)) << "non-finite information H = " << h;
    h = std::max(h, 0.0);
  }
  res.information = h;
  res.log_evidence_error = std::sqrt(h / n_);
  if (std::isfinite(log_z) && options_.num_shrinkage_draws >= 2) {
    SimulateShrinkage(logl, log_x, divisor, num_dead);
  }

  // Equal-weight samples and ESS.
  if (std::isfinite(log_z) && total > 0) {
    res.effective_sample_size = KishEffectiveSampleSize(res.log_weight);
    Rng rng(options_.seed, kNestedSamplerResampleStream);
    res.equal_weight_indices = SystematicResample(res.log_weight, total, &rng);
    for (int i = total - 1; i > 0; --i) {
      const int j = static_cast<int>(rng.UniformInt(static_cast<std::uint64_t>(i) + 1));
      std::swap(res.equal_weight_indices[i], res.equal_weight_indices[j]);
    }
    res.equal_weight_x.resize(total, d_);
    for (int i = 0; i < total; ++i) {
      res.equal_weight_x.row(i) = res.x.row(res.equal_weight_indices[i]);
    }
  } else {
    res.equal_weight_x.resize(0, d_);
  }
  res.likelihood_seconds = likelihood_seconds_;
  res.wall_seconds = Elapsed();
}

// dynesty jitter_run: resimulate the shrinkage t_i ~ Beta(divisor_i, 1),
// log t = -E / divisor with E ~ Exp(1), and recompute log Z with the same
// trapezoid rule. Summation by parts turns Z = sum_i a_i (X_(i-1) - X_i),
// a_i = (L_(i-1) + L_i) / 2, into a_1 X_0 + sum_(i<N) (a_(i+1) - a_i) X_i -
// a_N X_N with non-negative coefficients (L is non-decreasing), so each
// simulation needs one exponential variate and one (vectorised) exp per
// point. A leading block of dead points whose nominal terms are below
// exp(-35) of Z (relative contribution < 1e-15 each) is skipped with a single
// Gamma(block, 1) draw for its total shrinkage.
void Sampler::SimulateShrinkage(const std::vector<double>& logl, const std::vector<double>& log_x,
                                const std::vector<int>& divisor, int num_dead) {
  const int total = static_cast<int>(logl.size());
  if (total == 0) return;
  const double log_half = std::log(0.5);
  auto l_at = [&](int i) { return i == 0 ? kNegInf : logl[i - 1]; };  // L_i
  // log c_i for i = 1..N-1 (index i - 1): log((e^L_(i+1) - e^L_(i-1)) / 2).
  std::vector<double> log_c(std::max(total - 1, 0), kNegInf);
  for (int i = 1; i < total; ++i) {
    const double hi = l_at(i + 1), lo = l_at(i - 1);
    if (hi == kNegInf || !(hi > lo)) continue;
    log_c[i - 1] = log_half + hi + (lo == kNegInf ? 0.0 : std::log1p(-std::exp(lo - hi)));
  }
  const double log_a1 = log_half + l_at(1);
  const double log_an = log_half + LogAddExp(l_at(total - 1), l_at(total));
  const double shift = result_.log_evidence;  // nominal log Z

  // Skippable prefix: dead points 1..prefix with negligible nominal terms.
  constexpr double kNegligible = -35.0;
  int prefix = 0;
  while (prefix < num_dead && prefix < total - 1 &&
         !(log_c[prefix] + log_x[prefix + 1] - shift > kNegligible)) {
    ++prefix;
  }
  if (prefix < 64) prefix = 0;                         // not worth a Gamma draw
  const int window = std::max(total - 1 - prefix, 0);  // terms i = prefix+1..N-1

  std::vector<double> inv_divisor(total);
  for (int i = 0; i < total; ++i) inv_divisor[i] = 1.0 / divisor[i];
  const int draws = options_.num_shrinkage_draws;
  std::vector<double> sim(draws, 0.0);
  std::vector<Eigen::ArrayXd> buffers(workers_.size(), Eigen::ArrayXd(window));
  pool_.ParallelFor(draws, [&](int draw, int worker) {
    Rng rng(options_.seed, kNestedSamplerShrinkageStreamBase + static_cast<std::uint64_t>(draw));
    Eigen::ArrayXd& terms = buffers[worker];
    double lx = prefix > 0 ? -internal::GammaVariate(prefix, &rng) / n_ : 0.0;
    for (int i = prefix + 1; i <= total; ++i) {
      lx -= internal::ZigguratExponential(&rng) * inv_divisor[i - 1];
      if (i < total) terms[i - prefix - 1] = log_c[i - 1] + lx - shift;
    }
    double acc = std::exp(log_a1 - shift) + terms.exp().sum() - std::exp(log_an + lx - shift);
    // acc > 0 in exact arithmetic; guard against rounding.
    sim[draw] = shift + std::log(std::max(acc, std::numeric_limits<double>::min()));
  });
  double mean = 0.0;
  for (double v : sim) mean += v;
  mean /= draws;
  double var = 0.0;
  for (double v : sim) var += (v - mean) * (v - mean);
  var /= (draws - 1);
  result_.log_evidence_error_simulated = std::sqrt(var);
}

}  // namespace

const char* LrpsSpaceName(LrpsSpace space) {
  switch (space) {
    case LrpsSpace::kCube:
      return "cube";
    case LrpsSpace::kGaussian:
      return "gaussian";
    default:
      return "auto";
  }
}

LrpsSpace ParseLrpsSpace(const std::string& name) {
  if (name == "auto") return LrpsSpace::kAuto;
  if (name == "cube") return LrpsSpace::kCube;
  if (name == "gaussian") return LrpsSpace::kGaussian;
  throw std::invalid_argument("unknown LRPS space \"" + name +
                              "\" (expected auto, cube or gaussian)");
}

LrpsSpace ResolveLrpsSpace(LrpsSpace space, int dim) {
  if (space != LrpsSpace::kAuto) return space;
  return dim > 20 ? LrpsSpace::kGaussian : LrpsSpace::kCube;
}

void NestedSamplerOptions::Validate() const {
  if (nlive < 2) InvalidOption("nlive", "must be >= 2" + Got(nlive));
  if (!(dlogz > 0.0) || !std::isfinite(dlogz)) {
    InvalidOption("dlogz", "must be finite and > 0" + Got(dlogz));
  }
  if (max_iterations < 0) {
    InvalidOption("max_iterations", "must be >= 0 (0 = no limit)" + Got(max_iterations));
  }
  if (max_calls < 0) {
    InvalidOption("max_calls", "must be >= 0 (0 = no limit)" + Got(max_calls));
  }
  if (!(time_limit_seconds >= 0.0) || !std::isfinite(time_limit_seconds)) {
    InvalidOption("time_limit_seconds",
                  "must be finite and >= 0 (0 = no limit)" + Got(time_limit_seconds));
  }
  if (method != LrpsMethod::kRwalk && method != LrpsMethod::kSlice && method != LrpsMethod::kUnif) {
    InvalidOption("method", "is not a valid LrpsMethod");
  }
  if (method == LrpsMethod::kUnif && space == LrpsSpace::kGaussian) {
    InvalidOption("space",
                  "must be auto or cube with the unif sampler (it draws uniformly from the bound "
                  "in the cube, where the prior is uniform)");
  }
  if (space != LrpsSpace::kAuto && space != LrpsSpace::kCube && space != LrpsSpace::kGaussian) {
    InvalidOption("space", "is not a valid LrpsSpace");
  }
  if (walks < 1) InvalidOption("walks", "must be >= 1" + Got(walks));
  if (slices < 0) InvalidOption("slices", "must be >= 0 (0 = auto)" + Got(slices));
  if (!(target_correlation > 0.0 && target_correlation < 1.0)) {
    InvalidOption("target_correlation", "must be in (0, 1)" + Got(target_correlation));
  }
  if (max_moves < 0) {
    InvalidOption("max_moves", "must be >= 0 (0 = auto)" + Got(max_moves));
  }
  if (!(work_factor > 0.0 && work_factor <= 1000.0)) {
    InvalidOption("work_factor", "must be in (0, 1000]" + Got(work_factor));
  }
  if (!(enlarge >= 1.0) || !std::isfinite(enlarge)) {
    InvalidOption("enlarge", "must be finite and >= 1" + Got(enlarge));
  }
  if (!(update_interval >= 0.0) || !std::isfinite(update_interval)) {
    InvalidOption("update_interval", "must be finite and >= 0 (0 = auto)" + Got(update_interval));
  }
  if (!(first_update_calls >= 0.0) || !std::isfinite(first_update_calls)) {
    InvalidOption("first_update_calls", "must be finite and >= 0" + Got(first_update_calls));
  }
  if (!(first_update_efficiency >= 0.0 && first_update_efficiency <= 1.0)) {
    InvalidOption("first_update_efficiency", "must be in [0, 1]" + Got(first_update_efficiency));
  }
  if (!(vol_dec > 0.0 && vol_dec <= 1.0)) {
    InvalidOption("vol_dec", "must be in (0, 1]" + Got(vol_dec));
  }
  if (!(vol_check >= 1.0) || !std::isfinite(vol_check)) {
    InvalidOption("vol_check", "must be finite and >= 1" + Got(vol_check));
  }
  if (queue_size < 1) InvalidOption("queue_size", "must be >= 1" + Got(queue_size));
  if (mode_jumps < 0 || mode_jumps > 100) {
    InvalidOption("mode_jumps", "must be in [0, 100]" + Got(mode_jumps));
  }
  if (threads < 1 || threads > 1024) {
    InvalidOption("threads", "must be in [1, 1024]" + Got(threads));
  }
  if (num_shrinkage_draws < 0) {
    InvalidOption("num_shrinkage_draws", "must be >= 0" + Got(num_shrinkage_draws));
  }
  if (progress_interval < 0) {
    InvalidOption("progress_interval", "must be >= 0" + Got(progress_interval));
  }
}

void NestedSamplerProblem::Validate() const {
  if (dim < 1) {
    throw std::invalid_argument("NestedSamplerProblem.dim must be >= 1" + Got(dim));
  }
  if (!prior_transform) {
    throw std::invalid_argument("NestedSamplerProblem.prior_transform is empty");
  }
  if (!log_likelihood) {
    throw std::invalid_argument("NestedSamplerProblem.log_likelihood is empty");
  }
  std::vector<int> sorted = periodic;
  std::sort(sorted.begin(), sorted.end());
  for (std::size_t i = 0; i < sorted.size(); ++i) {
    if (sorted[i] < 0 || sorted[i] >= dim || (i > 0 && sorted[i] == sorted[i - 1])) {
      throw std::invalid_argument(
          "NestedSamplerProblem.periodic must hold distinct indices in [0, "
          "dim)" +
          Got(sorted[i]));
    }
  }
  for (std::size_t i = 0; i < normal_coords.size(); ++i) {
    const int k = normal_coords[i];
    if (k < 0 || k >= dim || (i > 0 && k <= normal_coords[i - 1]) ||
        std::binary_search(sorted.begin(), sorted.end(), k)) {
      throw std::invalid_argument(
          "NestedSamplerProblem.normal_coords must be sorted, distinct, in [0, dim) and not "
          "periodic" +
          Got(k));
    }
  }
  if (!normal_coords.empty() && !prior_transform_from_normals) {
    throw std::invalid_argument(
        "NestedSamplerProblem.prior_transform_from_normals is empty but normal_coords is not");
  }
}

const char* ToString(NestedSamplerStatus status) {
  switch (status) {
    case NestedSamplerStatus::kConverged:
      return "CONVERGED";
    case NestedSamplerStatus::kMaxIterations:
      return "MAX_ITERATIONS";
    case NestedSamplerStatus::kMaxCalls:
      return "MAX_CALLS";
    case NestedSamplerStatus::kTimeLimit:
      return "TIME_LIMIT";
    case NestedSamplerStatus::kFailed:
      return "FAILED";
  }
  return "UNKNOWN";
}

std::string NestedSamplerResult::BriefReport() const {
  char buf[512];
  std::snprintf(buf, sizeof(buf),
                "NestedSampler %s: log Z = %.4f +- %.4f (simulated %.4f), H = "
                "%.3f, niter = %lld, ncall = %lld, eff = %.2f %%, ESS = %.0f, "
                "%.3f s",
                ToString(status), log_evidence, log_evidence_error, log_evidence_error_simulated,
                information, static_cast<long long>(num_iterations),
                static_cast<long long>(num_calls), 100.0 * efficiency, effective_sample_size,
                wall_seconds);
  std::string s(buf);
  if (status == NestedSamplerStatus::kFailed) s += " (" + message + ")";
  return s;
}

NestedSamplerResult RunNestedSampler(const NestedSamplerProblem& problem,
                                     const NestedSamplerOptions& options) {
  options.Validate();
  problem.Validate();
  Sampler sampler(problem, options);
  return sampler.Run();
}

std::vector<int> SystematicResample(const std::vector<double>& log_weights, int num_samples,
                                    Rng* rng) {
  NSFG_CHECK(num_samples >= 0) << "num_samples = " << num_samples;
  NSFG_CHECK(rng != nullptr) << "null rng";
  const double log_total = LogSumExp(log_weights);
  NSFG_CHECK(std::isfinite(log_total))
      << "systematic resampling needs a finite total weight, log sum = " << log_total;
  const int n = static_cast<int>(log_weights.size());
  std::vector<double> cumulative(n);
  double sum = 0.0;
  for (int i = 0; i < n; ++i) {
    sum += std::exp(log_weights[i] - log_total);
    cumulative[i] = sum;
  }
  // Rounding: the last point with positive weight gets cumulative weight
  // exactly 1, so every position < 1 finds an index with positive weight.
  int last = n - 1;
  while (last > 0 && !(std::exp(log_weights[last] - log_total) > 0.0)) --last;
  for (int i = last; i < n; ++i) cumulative[i] = 1.0;
  std::vector<int> index(num_samples);
  const double offset = rng->Uniform();
  int j = 0;
  for (int i = 0; i < num_samples; ++i) {
    const double position = (offset + i) / num_samples;
    while (j < last && !(position < cumulative[j])) ++j;
    index[i] = j;
  }
  return index;
}

double KishEffectiveSampleSize(const std::vector<double>& log_weights) {
  double m = kNegInf;
  for (double w : log_weights) m = std::max(m, w);
  if (m == kNegInf) return 0.0;
  NSFG_CHECK(std::isfinite(m)) << "non-finite log-weight " << m;
  double s1 = 0.0, s2 = 0.0;
  for (double lw : log_weights) {
    const double w = std::exp(lw - m);
    s1 += w;
    s2 += w * w;
  }
  return s1 * s1 / s2;
}

}  // namespace nsfg
