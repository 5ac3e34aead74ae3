// Likelihood-restricted prior samplers (LRPS) of the nested sampler:
// uniform draws from the unit cube, dynesty-style random walks (rwalk) and
// random-direction slice sampling (rslice). See solvers/nested_sampler.h for
// the algorithms; this file is the per-thread machinery.
//
// Determinism: a proposal's output depends only on its BatchContext and its
// Rng. All buffers handed to the user's functions are 64-byte aligned
// per-worker scratch, so code whose rounding depends on alignment (SIMD
// peeling) behaves identically on every worker.
#pragma once

#include <cmath>
#include <cstdint>
#include <exception>
#include <functional>
#include <memory>
#include <new>
#include <vector>

#include "problems/random.h"
#include "solvers/internal/ellipsoid.h"
#include "solvers/nested_sampler.h"

namespace nsfg::internal {

// A fixed-size array of doubles aligned to 64 bytes.
class AlignedArray {
 public:
  AlignedArray() = default;
  explicit AlignedArray(std::size_t n);
  double* data() { return data_.get(); }
  const double* data() const { return data_.get(); }
  double& operator[](std::size_t i) { return data_[i]; }
  double operator[](std::size_t i) const { return data_[i]; }

 private:
  struct Deleter {
    void operator()(double* p) const { ::operator delete[](p, std::align_val_t{64}); }
  };
  std::unique_ptr<double[], Deleter> data_;
};

// Fixed configuration of a run's proposals.
struct LrpsConfig {
  int dim = 0;
  LrpsMethod method = LrpsMethod::kRwalk;
  bool measure_time = false;
  const NestedSamplerProblem* problem = nullptr;
  // Sorted, unique periodic coordinates (wrapped into [0, 1)).
  std::vector<int> periodic;
  // Per periodic coordinate (same order), the rotation s of the circle the
  // sampler stores it in: stored = wrap(u + s), and the transform gets
  // u = wrap(stored - s) (Sampler::RecenterPeriodic). Owned by the sampler,
  // changed only between batches; null means no rotation.
  const std::vector<double>* periodic_shift = nullptr;
  // LrpsSpace::kGaussian: every non-periodic coordinate is a standard-normal
  // latent z with u = Phi(z) (see NestedSamplerOptions::space); the periodic
  // ones stay in [0, 1). Sorted.
  bool gaussian = false;
  std::vector<int> gaussian_coords;
  // kGaussian: the latent coordinates mapped by Phi before the transform;
  // with from_normals, the others of gaussian_coords are the problem's
  // normal_coords, passed as they are to prior_transform_from_normals.
  bool from_normals = false;
  std::vector<int> cdf_coords;
  // Slice: step the window's ends out (NestedSamplerOptions::slice_step_out)
  // or shrink the window only.
  bool slice_step_out = true;
  // NestedSamplerOptions::mode_jumps.
  int mode_jumps = 0;
};

// The Gaussian space's support: every latent has |z| < 8, inside the range
// where 0 < Phi(z) < 1 in double precision (Phi rounds to 1 above z ~ 8.2).
inline constexpr double kLatentSupport = 8.0;

// u - floor(u) in [0, 1) (1 - epsilon rounds to 0, not 1).
inline double Wrap01(double u) {
  const double w = u - std::floor(u);
  return w < 1.0 ? w : 0.0;
}
// The periodic coordinates of a stored point back on the problem's circle:
// u[periodic[j]] = Wrap01(u[periodic[j]] - shift[j]) (LrpsConfig::periodic_shift).
inline void UnrotatePeriodic(const std::vector<int>& periodic, const std::vector<double>& shift,
                             double* u) {
  for (std::size_t j = 0; j < periodic.size(); ++j) {
    if (shift[j] != 0.0) u[periodic[j]] = Wrap01(u[periodic[j]] - shift[j]);
  }
}

// The read-only snapshot a batch of proposals is generated from.
struct BatchContext {
  bool uniform = true;             // propose uniformly from the cube
  const double* live_u = nullptr;  // nlive x dim, row-major
  const double* live_x = nullptr;  // nlive x dim, row-major
  const double* live_logl = nullptr;
  const int* eligible = nullptr;  // live points with logl > logl_star
  int num_eligible = 0;
  const std::vector<Ellipsoid>* ellipsoids = nullptr;
  double logl_star = kNegInf;
  double scale = 1.0;
  // Moves per new point for this batch: rwalk steps or slice moves (>= 1).
  // Chosen by the sampler before the batch, never from the batch itself.
  int moves = 1;
  // Per ellipsoid: the mean squared distance between two independent live
  // points in that ellipsoid's whitened (unit-ball) coordinates, 2 tr(Cov(z))
  // with z = A^-1 (u - c); normalises the measured jumps (see
  // ProposalResult::jump2).
  const std::vector<double>* spread2 = nullptr;
  // Per ellipsoid (slice, or empty): k with |w|^2 = k Distance2(x0) for a
  // start point x0 inside it, where A A^T = alpha S (S the scatter matrix
  // of the points inside, k = alpha m / (m - 1)); 0 disables the
  // leave-one-out whitening (see ProposalWorker::Slice).
  const std::vector<double>* loo_factor = nullptr;
  // The live points' log-likelihoods sorted increasingly (num_sorted of
  // them): a slice walk records the rank F = (#live below log L) / n of its
  // state at every full sweep, for the sweep-to-sweep correlation of log L
  // (ProposalResult::rank_*).
  const double* sorted_logl = nullptr;
  int num_sorted = 0;
  // Slice (or null): the batch's Haar-random orthonormal directions Q (dim x
  // dim, column-major: direction j at sweep_basis + j * dim) and, per
  // ellipsoid, A Q (A the ellipsoid's axes). A walk turns them into its own
  // basis B = Q H_1 ... H_k with k random reflections (kSweepReflections),
  // which is again exactly Haar-distributed, at O(k dim^2) instead of the
  // O(dim^3) of drawing and orthonormalising dim directions and
  // multiplying each by A.
  const double* sweep_basis = nullptr;
  const std::vector<AlignedArray>* sweep_basis_a = nullptr;
};

// The random reflections a slice walk applies to its batch's basis
// (BatchContext::sweep_basis): with Q Haar-distributed and independent of
// them, every walk's basis is exactly Haar; the reflections only make the
// walks of one batch use different directions.
inline constexpr int kSweepReflections = 2;

// Sums over pairs (a, b) for their Pearson correlation, with a forgetting
// factor for pooling over batches.
struct RankPairSums {
  double n = 0.0, a = 0.0, b = 0.0, aa = 0.0, bb = 0.0, ab = 0.0;
  void Add(double x, double y) {
    n += 1.0;
    a += x;
    b += y;
    aa += x * x;
    bb += y * y;
    ab += x * y;
  }
  void Merge(const RankPairSums& o) {
    n += o.n;
    a += o.a;
    b += o.b;
    aa += o.aa;
    bb += o.bb;
    ab += o.ab;
  }
  void Scale(double f) {
    n *= f;
    a *= f;
    b *= f;
    aa *= f;
    bb *= f;
    ab *= f;
  }
  // The correlation, or NaN without variance in both.
  double Correlation() const;
};

enum class ProposalOutcome {
  kOk,         // u, x, logl hold a point with logl > logl_star (or, for a
               // uniform draw, simply the evaluated point)
  kStuck,      // the walk/slice gave up (see the caps in lrps.cc)
  kNonFinite,  // log_likelihood returned NaN or +inf (bad_logl)
  kException,  // a user function threw (error)
};

struct ProposalResult {
  ProposalOutcome outcome = ProposalOutcome::kOk;
  double logl = kNegInf;
  std::int64_t ncall = 0;
  // rwalk: accepted / rejected steps (a step outside the cube is a
  // rejection without a call). slice: window expansions (including the two
  // initial ends) and contractions, inside the cube or not.
  std::int64_t accept = 0;
  std::int64_t reject = 0;
  std::int64_t nexpand = 0;
  std::int64_t ncontract = 0;
  // Moves made (rwalk steps, including rejected ones and those outside the
  // cube; slice moves) and the sum over them of the squared whitened jump
  // |z_(t+1) - z_t|^2 divided by the ellipsoid's spread2 (0 for a rejected
  // step). jump2 / moves estimates 1 - rho, rho the lag-1 autocorrelation of
  // the walk in whitened coordinates (see nested_sampler.h, work per point).
  std::int64_t moves = 0;
  double jump2 = 0.0;
  // Slice: the live-ranks of log L at the start and the end of every full
  // sweep.
  RankPairSums rank_pairs;
  // Mode jumps proposed, evaluated (inside the support and not rejected by
  // the prior and volume ratio; included in ncall) and accepted.
  std::int64_t jump_proposals = 0;
  std::int64_t jump_calls = 0;
  std::int64_t jump_accepts = 0;
  double likelihood_seconds = 0.0;
  double bad_logl = 0.0;
  std::exception_ptr error;
};

// Leave-one-out whitening of a walk that starts at a live point x0. The
// ellipsoid's shape A A^T = alpha S comes from the live points, x0 among
// them, so steps drawn in its metric prefer x0's own deviation v = x0 - c:
// the kernel depends on its start and does not preserve the constrained
// prior exactly (at 90-D with 200 live points the term v v^T carries ~45 %
// of the variance along v; measured: log Z 0.8 nats high after one slice
// sweep on a 90-D linear-Gaussian graph). Removing x0 from S, S' = S - m /
// (m - 1) v v^T, gives A' A'^T = alpha S' with A' = A (I - w w^T)^(1/2),
// w = sqrt(factor) A^-1 v, factor = alpha m / (m - 1); so a whitened step n
// becomes n - g (e . n) e with e = w / |w| and g = 1 - sqrt(1 - |w|^2): the
// shape of the other live points only.
struct LeaveOneOut {
  double g = 0.0;   // 0: no correction
  double w2 = 0.0;  // |w|^2 (at most 0.99)

  // For the start x0 in `ell` (no correction if factor <= 0 or x0 is
  // outside `ell`); writes e (dim doubles).
  static LeaveOneOut Make(const Ellipsoid& ell, const double* x0, double factor, double* e);
  // v -= g (e . v) e; returns |v'|^2 / |v|^2 for |v|^2 = v2 (1 - w2 (e .
  // v)^2 / v2; 1 without correction).
  double Apply(const double* e, int d, double* v, double v2 = 1.0) const {
    if (g == 0.0) return 1.0;
    double ev = 0.0;
    for (int i = 0; i < d; ++i) ev += e[i] * v[i];
    for (int i = 0; i < d; ++i) v[i] -= g * ev * e[i];
    return v2 > 0.0 ? 1.0 - w2 * ev * ev / v2 : 1.0;
  }
};

// For the points (columns of `points`) inside `ell`: spread2 = 2 tr Cov(z)
// of their whitened coordinates z = A^-1 (u - c) (the mean squared
// distance of two of them; BatchContext::spread2) and the LeaveOneOut
// factor alpha m / (m - 1), where A A^T = alpha S (S their scatter matrix,
// m their number) so that sum_i |A^-1 (u_i - mean)|^2 = d / alpha. Both are
// 0 for fewer than 2 points; the factor is 0 unless m > dim.
void WhitenedSpread(const Ellipsoid& ell, const Eigen::Ref<const Eigen::MatrixXd>& points,
                    double* spread2, double* loo_factor);

// The j-th direction of a sweep: a normal draw made orthogonal to rows
// 0..j-1 of `basis` (dim x dim, row-major, orthonormal) and normalised,
// written to row j of `basis`. Rows 0..dim-1 of a sweep are a random
// orthonormal basis. `scratch` holds dim doubles.
void NextSweepDirection(int dim, int j, Rng* rng, double* basis, double* scratch);

// A Haar-random orthonormal basis: NextSweepDirection for j = 0..dim-1
// (BatchContext::sweep_basis). `scratch` holds dim doubles.
void RandomOrthonormalBasis(int dim, Rng* rng, double* basis, double* scratch);

// Columns [kSweepColumnBlock * block, min(dim, kSweepColumnBlock * (block
// + 1))) of A Q into the same columns of `out` (all dim x dim column-major,
// A lower-triangular). The blocks are fixed, so the rounding does not
// depend on how many threads share them.
inline constexpr int kSweepColumnBlock = 16;
inline int SweepColumnBlocks(int dim) { return (dim + kSweepColumnBlock - 1) / kSweepColumnBlock; }
void LowerTimesColumnBlock(int dim, const double* a, const double* q, int block, double* out);

// B <- B (I - 2 h h^T) and AB <- AB (I - 2 h h^T) for a unit h (B, AB dim x
// dim column-major): a random reflection of a walk's sweep basis, from
// (src, src_a) into (dst, dst_a), which may be the same arrays. `y` holds
// dim doubles.
void ReflectBasis(int dim, const double* h, const double* src, const double* src_a, double* dst,
                  double* dst_a, double* y);

// Per-thread proposal generator with preallocated scratch.
class ProposalWorker {
 public:
  explicit ProposalWorker(const LrpsConfig& config);

  // Generates one proposal from `context` with `rng`; writes the point to
  // u_out/x_out (dim doubles each) when the outcome is kOk (or kNonFinite:
  // the offending point). Catches exceptions of the user's functions.
  void Propose(const BatchContext& context, Rng* rng, double* u_out, double* x_out,
               ProposalResult* result);

  // Evaluates x = T(u), logl = L(x) for the given u (initial live points).
  void EvaluatePoint(const double* u, double* x_out, ProposalResult* result);

 private:
  // Evaluates at u_eval_ into x_eval_; false if the value is NaN or +inf.
  bool Evaluate(double* logl, ProposalResult* result);
  // Whether the state v (u_eval_ layout) lies in the prior's support after
  // wrapping its periodic coordinates in place: the open cube for
  // LrpsSpace::kCube; for kGaussian, the periodic coordinates in [0, 1) and
  // every latent with 0 < Phi(z) < 1 in double precision (|z| < 8).
  bool InSupport(double* v) const;
  // InSupport without wrapping: periodic coordinates must lie in [0, 1)
  // (the open cube for kCube); for mode jumps, which do not wrap.
  bool InSupportUnwrapped(const double* v) const;
  // Sum of z^2 over the Gaussian latents of v (0 for kCube).
  double LatentNorm2(const double* v) const;
  // kGaussian, for the line u_cur_ + t step_: the coefficients of its
  // latent norm |z|^2 = a + 2 b t + c t^2 and the largest |u| and |step|
  // over the latents.
  struct LatentLineCoefficients {
    double a = 0.0, b = 0.0, c = 0.0, u_max = 0.0, v_max = 0.0;
  };
  void LatentLine(LatentLineCoefficients* line) const;
  void Uniform(const BatchContext& context, Rng* rng, double* u_out, double* x_out,
               ProposalResult* result);
  void Rwalk(const BatchContext& context, Rng* rng, double* u_out, double* x_out,
             ProposalResult* result);
  void UniformInBound(const BatchContext& context, Rng* rng, double* u_out, double* x_out,
                      ProposalResult* result);
  void Slice(const BatchContext& context, Rng* rng, double* u_out, double* x_out,
             ProposalResult* result);
  // Mode jumps at a walk's start (u_cur_, *logl): config_.mode_jumps
  // proposals that carry the point from an ellipsoid of the bound to the
  // same whitened position in another (see lrps.cc). False on a non-finite
  // log-likelihood (u_eval_/x_eval_ hold the point).
  bool ModeJumps(const BatchContext& context, Rng* rng, double* logl, ProposalResult* result);
  // Starts a chain: copies a random eligible live point into u_cur_/x_cur_
  // and returns the ellipsoid to use.
  const Ellipsoid& Start(const BatchContext& context, Rng* rng, double* logl);
  void CopyOut(double* u_out, double* x_out) const;
  // Copies u_eval_/x_eval_ (a point that failed to evaluate) out.
  void CopyEval(double* u_out, double* x_out) const;

  LrpsConfig config_;
  AlignedArray u_cur_, x_cur_;    // current chain state
  AlignedArray u_eval_, x_eval_;  // point being evaluated
  AlignedArray dir_;              // random direction / ball point
  AlignedArray step_;             // u-space step vector
  AlignedArray cube_;             // Phi(z) (kGaussian), unrotated periodic u: the prior's input
  AlignedArray basis_;            // slice: the sweep's orthonormal directions
  AlignedArray loo_;              // slice: unit A^-1 (x0 - c) of the start
  AlignedArray dots_;             // slice: NextSweepDirection's scratch
  AlignedArray basis_a_;          // slice: A times each basis direction
  AlignedArray loo_a_;            // slice: A e of the leave-one-out correction
  std::vector<int> sweep_order_;  // slice: the order of a later sweep
  AlignedArray latent_mask_;      // kGaussian: 1 for a latent coordinate, 0 for a periodic one
  std::vector<int> jump_which_;   // mode jumps: the ellipsoids containing u_cur_
  std::vector<int> jump_other_;   // mode jumps: those containing a proposal
};

// Fills out[0..dim) with a point uniform in the unit ball: dir / |dir| with
// dir ~ N(0, I) (ziggurat normals) times the radius U^(1/dim).
void RandomInBall(int dim, Rng* rng, double* out);
// Fills out[0..dim) with a point uniform on the unit sphere.
void RandomOnSphere(int dim, Rng* rng, double* out);
// The standard normal CDF Phi(z) = erfc(-z / sqrt 2) / 2.
double NormalCdf(double z);

}  // namespace nsfg::internal
