// Threaded nested-sampling runs (solvers/ns_runs.h): weights of a single
// run reproduce the engine's exactly, merged runs are runs, the bootstrap
// error matches the spread of independent runs, and the insertion indices
// the engine records pass the order-statistics test for a good sampler and
// fail it for a broken one (metrics/insertion_index.h).
#include "solvers/ns_runs.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "metrics/insertion_index.h"
#include "problems/math.h"
#include "solvers/nested_sampler.h"

namespace nsfg {
namespace {

// Uniform prior on [-5, 5]^d, likelihood N(mu, sigma^2 I) normalised:
// log Z = sum_k log(mass of N(mu_k, sigma) in [-5, 5] / 10).
NestedSamplerProblem Gaussian(int dim, double sigma) {
  NestedSamplerProblem p;
  p.dim = dim;
  p.prior_transform = [dim](const double* u, double* x) {
    for (int k = 0; k < dim; ++k) x[k] = -5.0 + 10.0 * u[k];
  };
  p.log_likelihood = [dim, sigma](const double* x) {
    double s = 0.0;
    for (int k = 0; k < dim; ++k) s += (x[k] - 0.3 * k / dim) * (x[k] - 0.3 * k / dim);
    return -0.5 * s / (sigma * sigma) - dim * (0.5 * kLogTwoPi + std::log(sigma));
  };
  return p;
}

double ExactLogZ(int dim, double sigma) {
  double z = 0.0;
  for (int k = 0; k < dim; ++k) {
    const double mu = 0.3 * k / dim;
    z += std::log(NormalCdf((5.0 - mu) / sigma) - NormalCdf((-5.0 - mu) / sigma)) - std::log(10.0);
  }
  return z;
}

NsThreadedRun Threaded(const NestedSamplerResult& r) {
  NsThreadedRun run;
  run.Append(r.log_likelihood, r.thread, r.nlive);
  return run;
}

TEST(NsRuns, SingleRunWeightsReproduceTheEngine) {
  NestedSamplerOptions o;
  o.nlive = 200;
  o.seed = 11;
  const NestedSamplerResult r = RunNestedSampler(Gaussian(3, 0.5), o);
  ASSERT_EQ(r.status, NestedSamplerStatus::kConverged) << r.message;
  ASSERT_EQ(r.thread.size(), r.log_likelihood.size());
  const NsRunWeights w = ComputeRunWeights(Threaded(r));
  EXPECT_NEAR(w.log_evidence, r.log_evidence, 1e-10);
  EXPECT_NEAR(w.information, r.information, 1e-9);
  EXPECT_NEAR(w.log_evidence_error, r.log_evidence_error, 1e-10);
  for (std::size_t i = 0; i < r.log_weight.size(); ++i) {
    if (std::isinf(r.log_weight[i])) {
      EXPECT_TRUE(std::isinf(w.log_weight[i])) << i;
    } else {
      ASSERT_NEAR(w.log_weight[i], r.log_weight[i], 1e-9) << i;
      ASSERT_NEAR(w.log_volume[i], r.log_volume[i], 1e-9) << i;
    }
  }
}

TEST(NsRuns, MergedRunsAreOneRunWithTheSumOfLivePoints) {
  const int dim = 4;
  const double sigma = 0.4, exact = ExactLogZ(dim, sigma);
  NsThreadedRun merged;
  double mean_single = 0.0;
  std::vector<double> singles;
  for (int r = 0; r < 4; ++r) {
    NestedSamplerOptions o;
    o.nlive = 150;
    o.seed = 200 + r;
    const NestedSamplerResult res = RunNestedSampler(Gaussian(dim, sigma), o);
    ASSERT_EQ(res.status, NestedSamplerStatus::kConverged);
    merged.Append(res.log_likelihood, res.thread, res.nlive);
    singles.push_back(res.log_evidence);
    mean_single += res.log_evidence / 4;
  }
  EXPECT_EQ(merged.num_threads, 600);
  const NsRunWeights w = ComputeRunWeights(merged);
  // The merged run's error is that of nlive 600: half that of one run.
  EXPECT_NEAR(w.log_evidence, exact, 3 * w.log_evidence_error);
  // Merging is close to averaging the runs' log Z (to second order).
  EXPECT_NEAR(w.log_evidence, mean_single, 0.5 * w.log_evidence_error);
  EXPECT_NEAR(LogSumExp(w.log_weight), 0.0, 1e-10);
}

// Over 30 independent runs (one seed each), the spread of log Z equals the
// thread-bootstrap error each run reports, and the shrinkage simulation
// alone gives the same (within the sampling error of a standard deviation
// from 30 values, ~13 %; bounds at ~3 of those); doing both counts the
// error twice (~sqrt 2 too large).
TEST(NsRuns, BootstrapErrorMatchesTheSpreadOfIndependentRuns) {
  const int dim = 3;
  const double sigma = 0.3, exact = ExactLogZ(dim, sigma);
  std::vector<double> dev, boot, jitter_only, both;
  for (int s = 0; s < 30; ++s) {
    NestedSamplerOptions o;
    o.nlive = 100;
    o.seed = 1000 + 17 * s;
    o.method = LrpsMethod::kSlice;
    const NestedSamplerResult r = RunNestedSampler(Gaussian(dim, sigma), o);
    ASSERT_EQ(r.status, NestedSamplerStatus::kConverged);
    const NsThreadedRun run = Threaded(r);
    boot.push_back(BootstrapEvidence(run, 100, 5 + s).sd);
    jitter_only.push_back(BootstrapEvidence(run, 100, 5 + s, false, true).sd);
    both.push_back(BootstrapEvidence(run, 100, 5 + s, true, true).sd);
    dev.push_back(r.log_evidence - exact);
  }
  double spread = 0.0, mean_boot = 0.0, mean_jitter = 0.0, mean_both = 0.0;
  for (int s = 0; s < 30; ++s) {
    spread += dev[s] * dev[s] / 30;
    mean_boot += boot[s] / 30;
    mean_jitter += jitter_only[s] / 30;
    mean_both += both[s] / 30;
  }
  spread = std::sqrt(spread);
  EXPECT_GT(spread / mean_boot, 0.6) << spread << " vs " << mean_boot;
  EXPECT_LT(spread / mean_boot, 1.4) << spread << " vs " << mean_boot;
  EXPECT_NEAR(mean_jitter, mean_boot, 0.25 * mean_boot);
  EXPECT_NEAR(mean_both / mean_boot, std::sqrt(2.0), 0.25);
}

TEST(NsRuns, BootstrapIsDeterministicAndThreadIndependent) {
  NestedSamplerOptions o;
  o.nlive = 100;
  o.seed = 3;
  const NestedSamplerResult r = RunNestedSampler(Gaussian(2, 0.5), o);
  const NsThreadedRun run = Threaded(r);
  const NsBootstrap a = BootstrapEvidence(run, 50, 9, true, true, 1);
  const NsBootstrap b = BootstrapEvidence(run, 50, 9, true, true, 3);
  EXPECT_EQ(a.log_evidence, b.log_evidence);
  const NsBootstrap c = BootstrapEvidence(run, 50, 10, true, true, 1);
  EXPECT_NE(a.log_evidence, c.log_evidence);
}

// Without resampling or jitter a replicate is the run itself, so its log Z
// is the nominal one, whether the bootstrap sums its terms in linear space
// (an ordinary run) or falls back to log space (a run whose prior volume
// goes below exp(-600) and whose likelihood exceeds the evidence by more
// than exp(600)); the streamed weights of every replicate sum to 1.
TEST(NsRuns, BootstrapWithoutResamplingIsTheNominalRunAtAnyScale) {
  NestedSamplerOptions o;
  o.nlive = 100;
  o.seed = 4;
  const NsThreadedRun ordinary = Threaded(RunNestedSampler(Gaussian(2, 0.5), o));
  NsThreadedRun extreme;  // 3 threads, 4500 points, log L from -5000 to 3000
  for (int k = 0; k < 4500; ++k) {
    extreme.log_likelihood.push_back(-5000.0 + 8000.0 * k / 4499);
    extreme.thread.push_back(k % 3);
  }
  extreme.num_threads = 3;
  for (const NsThreadedRun* run : std::vector<const NsThreadedRun*>{&ordinary, &extreme}) {
    const double nominal = ComputeRunWeights(*run).log_evidence;
    const NsBootstrap b = BootstrapEvidence(*run, 3, 5, false, false, 1);
    for (double v : b.log_evidence)
      EXPECT_NEAR(v, nominal, 1e-9 * std::max(1.0, std::abs(nominal)));
    int replicates = 0;
    ForEachBootstrapWeights(*run, 4, 6, [&](int r, const std::vector<double>& w) {
      EXPECT_EQ(r, replicates++);
      double sum = 0.0;
      for (double x : w) {
        EXPECT_TRUE(std::isfinite(x) && x >= 0.0);
        sum += x;
      }
      EXPECT_NEAR(sum, 1.0, 1e-12);
    });
    EXPECT_EQ(replicates, 4);
  }
  EXPECT_GT(ComputeRunWeights(extreme).log_evidence, 1000.0);  // the fallback was needed
}

TEST(NsRuns, InvalidRunsAreRefused) {
  NsThreadedRun run;
  run.log_likelihood = {0.0, 1.0};
  run.thread = {0, 2};
  run.num_threads = 2;
  EXPECT_THROW(ComputeRunWeights(run), std::invalid_argument);
  run.thread = {0, 1};
  run.log_likelihood[1] = std::nan("");
  EXPECT_THROW(ComputeRunWeights(run), std::invalid_argument);
  EXPECT_THROW(BootstrapEvidence(run, 1, 0), std::invalid_argument);
}

// The engine's insertion indices: uniform for a well-mixing sampler, far
// from uniform when the random walk takes a single step per new point
// (each new point is then its start point's neighbour).
TEST(InsertionIndex, GoodSamplerPassesAndOneStepWalkFails) {
  for (LrpsMethod method : {LrpsMethod::kRwalk, LrpsMethod::kSlice}) {
    NestedSamplerOptions o;
    o.nlive = 200;
    o.seed = method == LrpsMethod::kRwalk ? 21 : 22;
    o.method = method;
    const NestedSamplerResult r = RunNestedSampler(Gaussian(5, 0.3), o);
    ASSERT_EQ(r.status, NestedSamplerStatus::kConverged);
    ASSERT_GT(r.insertion_index.size(), 0.9 * r.num_iterations);
    const InsertionIndexTest t = TestInsertionIndices(r.insertion_index, o.nlive);
    EXPECT_GT(t.p_value, 0.01) << "method " << static_cast<int>(method);
    EXPECT_GT(t.window_p_value, 0.01);
    EXPECT_NEAR(t.mean_relative_index, 0.5, 0.03);
  }
  // In both LRPS spaces the one-step walk fails the whole-run KS test far
  // below any certificate level (0.01 / tests); in the cube it also fails
  // the windowed one (in the Gaussian space the windowed p was 0.03 at this
  // seed: the windows are the weaker test). Measured whole-run p: cube
  // < 1e-6; Gaussian space 3.3e-5 with the leave-one-out metric (the
  // bound's own metric gave < 1e-6: a start-dependent kernel is one more
  // source of correlation).
  for (LrpsSpace space : {LrpsSpace::kCube, LrpsSpace::kGaussian}) {
    NestedSamplerOptions bad;
    bad.nlive = 200;
    bad.seed = 23;
    bad.walks = 1;
    bad.adaptive_work = false;  // the fixed rule: exactly 1 step
    bad.method = LrpsMethod::kRwalk;
    bad.space = space;
    const NestedSamplerResult r = RunNestedSampler(Gaussian(5, 0.3), bad);
    const InsertionIndexTest t = TestInsertionIndices(r.insertion_index, bad.nlive);
    EXPECT_LT(t.p_value, space == LrpsSpace::kCube ? 1e-6 : 1e-4) << LrpsSpaceName(space);
    if (space == LrpsSpace::kCube) {
      EXPECT_LT(t.window_p_value, 0.01);
    }
  }
}

TEST(InsertionIndex, ExactUniformIndicesAndAShiftedSet) {
  Rng rng(5);
  std::vector<int> uniform(20000), low(20000);
  for (int& i : uniform) i = static_cast<int>(rng.UniformInt(100));
  for (int& i : low) i = static_cast<int>(rng.UniformInt(100) * rng.Uniform());
  const InsertionIndexTest a = TestInsertionIndices(uniform, 100, 1000);
  EXPECT_GT(a.p_value, 0.01);
  EXPECT_EQ(a.num_windows, 20);
  EXPECT_GT(a.window_p_value, 0.01);
  const InsertionIndexTest b = TestInsertionIndices(low, 100, 1000);
  EXPECT_LT(b.p_value, 1e-10);
  EXPECT_LT(b.mean_relative_index, 0.3);
  // Hand-computed: indices {0, 0} of n = 2 give D = |1 - 1/2| = 0.5.
  double d = 0, p = 0;
  const int two[] = {0, 0};
  DiscreteUniformKs(two, 2, 2, &d, &p);
  EXPECT_DOUBLE_EQ(d, 0.5);
  EXPECT_THROW(TestInsertionIndices({0, 5}, 5), std::invalid_argument);
  EXPECT_THROW(TestInsertionIndices({0}, 1), std::invalid_argument);
}

}  // namespace
}  // namespace nsfg
