// Tests of the nested sampler's work per point (NestedSamplerOptions::
// adaptive_work, solvers/nested_sampler.h "Work per point"): closed-form
// evidence of correlated Gaussians in 20 and 40 dimensions at the defaults,
// stability of log Z under doubling the work, and the power of the
// insertion-index test against a deliberately starved sampler.
//
// Fixed seeds; tolerances are the reported errors (the larger of the
// analytic and the simulated one), never tuned to a seed.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <vector>

#include "metrics/insertion_index.h"
#include "problems/math.h"
#include "problems/random.h"
#include "solvers/nested_sampler.h"

namespace nsfg {
namespace {

// A correlated Gaussian likelihood N(x; 0, Sigma) under a uniform prior on
// [-6, 6]^dim: Sigma = Q diag(s^2) Q^T with Q a seeded random rotation and
// standard deviations s from 0.1 to 1 (axis ratio 10, log-spaced). The box
// half-width is 6 largest standard deviations, so the mass outside it is
// below 1e-8 and log Z = -dim log 12 to that accuracy.
struct CorrelatedGaussian {
  NestedSamplerProblem problem;
  double exact_log_z = 0.0;
};

CorrelatedGaussian MakeCorrelatedGaussian(int d) {
  const double lo = -6.0, hi = 6.0;
  Rng rng(1000 + d);
  Eigen::MatrixXd g(d, d);
  for (int i = 0; i < d; ++i) {
    for (int j = 0; j < d; ++j) g(i, j) = rng.Normal();
  }
  const Eigen::MatrixXd q = Eigen::HouseholderQR<Eigen::MatrixXd>(g).householderQ();
  Eigen::VectorXd s(d);
  for (int k = 0; k < d; ++k) s[k] = 0.1 * std::pow(10.0, k / (d - 1.0));
  // Precision Q diag(1/s^2) Q^T, applied as |diag(1/s) Q^T x|^2.
  const Eigen::MatrixXd w = s.cwiseInverse().asDiagonal() * q.transpose();
  const double log_norm = -0.5 * d * kLogTwoPi - s.array().log().sum();
  CorrelatedGaussian c;
  c.problem.dim = d;
  c.problem.prior_transform = [=](const double* u, double* x) {
    for (int k = 0; k < d; ++k) x[k] = lo + (hi - lo) * u[k];
  };
  c.problem.log_likelihood = [=](const double* x) {
    const Eigen::Map<const Eigen::VectorXd> v(x, d);
    return log_norm - 0.5 * (w * v).squaredNorm();
  };
  c.exact_log_z = -d * std::log(hi - lo);
  return c;
}

double ErrorScale(const NestedSamplerResult& r) {
  return std::max(r.log_evidence_error, r.log_evidence_error_simulated);
}

NestedSamplerOptions Options(LrpsMethod method, int nlive, std::uint64_t seed) {
  NestedSamplerOptions o;
  o.method = method;
  o.nlive = nlive;
  o.seed = seed;
  o.dlogz = 0.1;
  o.num_shrinkage_draws = 50;
  o.threads = 2;
  return o;
}

// At the defaults: log Z within 3 reported errors of the exact value, the
// insertion-index test passes (whole run and windows), and a run with twice
// the work gives a log Z within 3 combined errors of the default run's
// (two independent runs: sd sqrt(e1^2 + e2^2)); the adaptive rule chose
// more than the fixed floor (the floor alone is what issue 16 found biased).
void CheckDefaultsConverge(int d, LrpsMethod method, int nlive, std::uint64_t seed) {
  const CorrelatedGaussian c = MakeCorrelatedGaussian(d);
  const NestedSamplerOptions o = Options(method, nlive, seed);
  const NestedSamplerResult r = RunNestedSampler(c.problem, o);
  ASSERT_EQ(r.status, NestedSamplerStatus::kConverged) << r.message;
  EXPECT_NEAR(r.log_evidence, c.exact_log_z, 3.0 * ErrorScale(r)) << r.BriefReport();
  const InsertionIndexTest t = TestInsertionIndices(r.insertion_index, nlive);
  EXPECT_GT(t.p_value, 0.01) << "mean relative index " << t.mean_relative_index;
  EXPECT_GT(t.window_p_value, 0.01);
  const int floor = method == LrpsMethod::kRwalk ? o.walks : std::max(5, d + 3);
  EXPECT_GT(r.final_moves, floor);
  EXPECT_GT(r.mean_moves, floor);

  NestedSamplerOptions o2 = o;
  o2.work_factor = 2.0;
  const NestedSamplerResult r2 = RunNestedSampler(c.problem, o2);
  ASSERT_EQ(r2.status, NestedSamplerStatus::kConverged) << r2.message;
  const double combined = std::hypot(ErrorScale(r), ErrorScale(r2));
  EXPECT_NEAR(r2.log_evidence, r.log_evidence, 3.0 * combined) << r.BriefReport() << "\n"
                                                               << r2.BriefReport();
  EXPECT_NEAR(r2.log_evidence, c.exact_log_z, 3.0 * ErrorScale(r2));
  // Twice the moves per point (up to rounding and the adaptation's noise).
  EXPECT_GT(r2.mean_moves, 1.6 * r.mean_moves);
  std::printf(
      "d=%d %s: exact %.3f | 1x %.3f +- %.3f (moves %.1f, rho %.4f, "
      "II p %.3g, %.2f s) | 2x %.3f +- %.3f (moves %.1f, %.2f s)\n",
      d, method == LrpsMethod::kRwalk ? "rwalk" : "slice", c.exact_log_z, r.log_evidence,
      ErrorScale(r), r.mean_moves, r.lag1_correlation, t.p_value, r.wall_seconds, r2.log_evidence,
      ErrorScale(r2), r2.mean_moves, r2.wall_seconds);
}

TEST(NsWorkPerPoint, CorrelatedGaussian20DRwalk) {
  CheckDefaultsConverge(20, LrpsMethod::kRwalk, 200, 11);
}
TEST(NsWorkPerPoint, CorrelatedGaussian20DSlice) {
  CheckDefaultsConverge(20, LrpsMethod::kSlice, 200, 12);
}
TEST(NsWorkPerPoint, CorrelatedGaussian40DSlice) {
  CheckDefaultsConverge(40, LrpsMethod::kSlice, 150, 13);
}

// The insertion-index test has power: rwalk with a fixed 2 steps per point
// (the old fixed rule, starved) does not decorrelate, and the test rejects
// uniformity at p < 0.01 on the same 20-D problem; the adaptive rule with
// the same floor of 2 passes it.
TEST(NsWorkPerPoint, StarvedFixedWalkFailsInsertionIndexTest) {
  const CorrelatedGaussian c = MakeCorrelatedGaussian(20);
  NestedSamplerOptions o = Options(LrpsMethod::kRwalk, 200, 14);
  o.walks = 2;
  o.adaptive_work = false;
  const NestedSamplerResult r = RunNestedSampler(c.problem, o);
  ASSERT_EQ(r.status, NestedSamplerStatus::kConverged) << r.message;
  EXPECT_EQ(r.final_moves, 2);
  const InsertionIndexTest t = TestInsertionIndices(r.insertion_index, 200);
  EXPECT_LT(t.p_value, 0.01) << "mean relative index " << t.mean_relative_index;

  o.adaptive_work = true;
  const NestedSamplerResult a = RunNestedSampler(c.problem, o);
  ASSERT_EQ(a.status, NestedSamplerStatus::kConverged) << a.message;
  const InsertionIndexTest ta = TestInsertionIndices(a.insertion_index, 200);
  EXPECT_GT(ta.p_value, 0.01);
  EXPECT_GT(a.final_moves, 2);
  std::printf(
      "starved: II p %.3g (log Z %.3f +- %.3f, exact %.3f); adaptive "
      "floor 2: II p %.3g, moves %.1f\n",
      t.p_value, r.log_evidence, ErrorScale(r), c.exact_log_z, ta.p_value, a.mean_moves);
}

// The fixed rule is kept exactly: final_moves equals walks / slices and the
// work factor multiplies it; the adaptive rule is bit-identical for any
// thread count (it adapts from whole batches only).
TEST(NsWorkPerPoint, FixedRuleAndThreadDeterminism) {
  const CorrelatedGaussian c = MakeCorrelatedGaussian(8);
  NestedSamplerOptions o = Options(LrpsMethod::kSlice, 100, 15);
  o.adaptive_work = false;
  o.slices = 7;
  EXPECT_EQ(RunNestedSampler(c.problem, o).final_moves, 7);
  o.work_factor = 2.0;
  EXPECT_EQ(RunNestedSampler(c.problem, o).final_moves, 14);

  NestedSamplerOptions a = Options(LrpsMethod::kRwalk, 100, 16);
  a.threads = 1;
  const NestedSamplerResult r1 = RunNestedSampler(c.problem, a);
  a.threads = 3;
  const NestedSamplerResult r3 = RunNestedSampler(c.problem, a);
  EXPECT_EQ(r1.log_evidence, r3.log_evidence);
  EXPECT_EQ(r1.num_calls, r3.num_calls);
  EXPECT_EQ(r1.final_moves, r3.final_moves);
  EXPECT_EQ(r1.mean_moves, r3.mean_moves);
  EXPECT_TRUE(r1.x == r3.x);
}

TEST(NsWorkPerPoint, OptionsValidate) {
  NestedSamplerOptions o;
  o.target_correlation = 1.0;
  EXPECT_THROW(o.Validate(), std::invalid_argument);
  o = {};
  o.max_moves = -1;
  EXPECT_THROW(o.Validate(), std::invalid_argument);
  o = {};
  o.work_factor = 0.0;
  EXPECT_THROW(o.Validate(), std::invalid_argument);
}

}  // namespace
}  // namespace nsfg
