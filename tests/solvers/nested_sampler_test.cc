// Tests of the static nested sampler (solvers/nested_sampler.h) and its
// internals (bounding ellipsoids, ziggurat variates, resampling helpers).
//
// Statistical tests use fixed seeds and tolerances derived from the errors
// the sampler reports (or from the Monte Carlo error of the posterior
// moments); none of them is tuned to a particular seed.
#include "solvers/nested_sampler.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Dense>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "problems/core.h"
#include "problems/math.h"
#include "problems/random.h"
#include "solvers/internal/ellipsoid.h"
#include "solvers/internal/lrps.h"
#include "solvers/internal/ziggurat.h"

namespace nsfg {
namespace {

using ::testing::HasSubstr;

// ---------------------------------------------------------------------------
// Test problems.

// Uniform prior on [lo, hi]^dim, x = lo + (hi - lo) u.
std::function<void(const double*, double*)> BoxPrior(int dim, double lo, double hi) {
  return [=](const double* u, double* x) {
    for (int k = 0; k < dim; ++k) x[k] = lo + (hi - lo) * u[k];
  };
}

// log N(x; mu, sigma^2 I), normalised.
double LogGaussian(const double* x, const std::vector<double>& mu, double sigma) {
  double s = 0.0;
  for (std::size_t k = 0; k < mu.size(); ++k) {
    const double e = (x[k] - mu[k]) / sigma;
    s += e * e;
  }
  const double d = static_cast<double>(mu.size());
  return -0.5 * s - d * (0.5 * kLogTwoPi + std::log(sigma));
}

// log of the N(mu, sigma^2) mass inside [lo, hi].
double LogMass1(double mu, double sigma, double lo, double hi) {
  return std::log(NormalCdf((hi - mu) / sigma) - NormalCdf((lo - mu) / sigma));
}

// Exact log Z of a Gaussian likelihood under a uniform prior on [lo, hi]^d.
double ExactLogZGaussianBox(const std::vector<double>& mu, double sigma, double lo, double hi) {
  double log_z = 0.0;
  for (double m : mu) log_z += LogMass1(m, sigma, lo, hi) - std::log(hi - lo);
  return log_z;
}

NestedSamplerProblem GaussianBoxProblem(const std::vector<double>& mu, double sigma, double lo,
                                        double hi) {
  NestedSamplerProblem p;
  p.dim = static_cast<int>(mu.size());
  p.prior_transform = BoxPrior(p.dim, lo, hi);
  p.log_likelihood = [mu, sigma](const double* x) { return LogGaussian(x, mu, sigma); };
  return p;
}

// Posterior moments from the weighted points.
struct Moments {
  Eigen::VectorXd mean;
  Eigen::MatrixXd cov;
};

Moments WeightedMoments(const NestedSamplerResult& r) {
  const int n = static_cast<int>(r.log_weight.size());
  Eigen::VectorXd w(n);
  for (int i = 0; i < n; ++i) w[i] = std::exp(r.log_weight[i]);
  w /= w.sum();
  Moments m;
  m.mean = r.x.transpose() * w;
  const Eigen::MatrixXd centered = r.x.rowwise() - m.mean.transpose();
  m.cov = centered.transpose() * w.asDiagonal() * centered;
  return m;
}

double ErrorScale(const NestedSamplerResult& r) {
  return std::max(r.log_evidence_error, r.log_evidence_error_simulated);
}

// Sum of weights of the points with x0 > 0.
double WeightRightOfZero(const NestedSamplerResult& r) {
  double s = 0.0;
  for (int i = 0; i < r.x.rows(); ++i) {
    if (r.x(i, 0) > 0.0) s += std::exp(r.log_weight[i]);
  }
  return s;
}

void ExpectBitIdentical(const NestedSamplerResult& a, const NestedSamplerResult& b) {
  EXPECT_EQ(a.status, b.status);
  EXPECT_EQ(a.num_iterations, b.num_iterations);
  EXPECT_EQ(a.num_calls, b.num_calls);
  EXPECT_EQ(a.log_evidence, b.log_evidence);
  EXPECT_EQ(a.log_evidence_error, b.log_evidence_error);
  EXPECT_EQ(a.log_evidence_error_simulated, b.log_evidence_error_simulated);
  EXPECT_EQ(a.information, b.information);
  EXPECT_EQ(a.final_scale, b.final_scale);
  ASSERT_EQ(a.log_weight.size(), b.log_weight.size());
  EXPECT_TRUE(a.log_weight == b.log_weight);
  EXPECT_TRUE(a.log_likelihood == b.log_likelihood);
  EXPECT_TRUE(a.u == b.u);
  EXPECT_TRUE(a.x == b.x);
  EXPECT_TRUE(a.equal_weight_indices == b.equal_weight_indices);
}

// ---------------------------------------------------------------------------
// Options and problem validation.

void ExpectInvalid(const NestedSamplerOptions& o, const std::string& field) {
  try {
    o.Validate();
    ADD_FAILURE() << "expected std::invalid_argument naming " << field;
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr(field));
  }
}

TEST(NestedSampler, OptionsValidateRejectsBadFields) {
  NestedSamplerOptions good;
  EXPECT_NO_THROW(good.Validate());
  auto bad = [&](auto mutate, const std::string& field) {
    NestedSamplerOptions o;
    mutate(o);
    ExpectInvalid(o, field);
  };
  bad([](auto& o) { o.nlive = 1; }, "nlive");
  bad([](auto& o) { o.dlogz = 0.0; }, "dlogz");
  bad([](auto& o) { o.dlogz = std::nan(""); }, "dlogz");
  bad([](auto& o) { o.max_iterations = -1; }, "max_iterations");
  bad([](auto& o) { o.max_calls = -5; }, "max_calls");
  bad([](auto& o) { o.method = static_cast<LrpsMethod>(7); }, "method");
  bad([](auto& o) { o.walks = 0; }, "walks");
  bad([](auto& o) { o.slices = -1; }, "slices");
  bad([](auto& o) { o.enlarge = 0.9; }, "enlarge");
  bad([](auto& o) { o.update_interval = -1.0; }, "update_interval");
  bad([](auto& o) { o.first_update_calls = -1.0; }, "first_update_calls");
  bad([](auto& o) { o.first_update_efficiency = 1.5; }, "first_update_efficiency");
  bad([](auto& o) { o.vol_dec = 0.0; }, "vol_dec");
  bad([](auto& o) { o.vol_check = 0.5; }, "vol_check");
  bad([](auto& o) { o.queue_size = 0; }, "queue_size");
  bad([](auto& o) { o.mode_jumps = -1; }, "mode_jumps");
  bad([](auto& o) { o.threads = 0; }, "threads");
  bad([](auto& o) { o.num_shrinkage_draws = -1; }, "num_shrinkage_draws");
  bad([](auto& o) { o.progress_interval = -1; }, "progress_interval");
}

TEST(NestedSampler, RunValidatesOptionsAndProblemBeforeWork) {
  int calls = 0;
  NestedSamplerProblem p;
  p.dim = 2;
  p.prior_transform = BoxPrior(2, 0.0, 1.0);
  p.log_likelihood = [&](const double*) {
    ++calls;
    return 0.0;
  };
  NestedSamplerOptions bad_options;
  bad_options.threads = 0;
  EXPECT_THROW(RunNestedSampler(p, bad_options), std::invalid_argument);

  NestedSamplerProblem no_dim = p;
  no_dim.dim = 0;
  try {
    RunNestedSampler(no_dim, NestedSamplerOptions{});
    ADD_FAILURE() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("dim"));
  }
  NestedSamplerProblem no_like = p;
  no_like.log_likelihood = nullptr;
  try {
    RunNestedSampler(no_like, NestedSamplerOptions{});
    ADD_FAILURE() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("log_likelihood"));
  }
  NestedSamplerProblem no_prior = p;
  no_prior.prior_transform = nullptr;
  EXPECT_THROW(RunNestedSampler(no_prior, NestedSamplerOptions{}), std::invalid_argument);
  EXPECT_EQ(calls, 0);
}

// ---------------------------------------------------------------------------
// Gaussian likelihoods with closed-form evidence.

// Runs the Gaussian-in-a-box problem and checks log Z and the posterior
// moments (per coordinate, 4 Monte Carlo standard errors from the ESS).
void CheckGaussianBox(int dim, LrpsMethod method, int nlive, std::uint64_t seed) {
  const double lo = -5.0, hi = 5.0, sigma = 0.7;
  std::vector<double> mu(dim);
  for (int k = 0; k < dim; ++k) mu[k] = 0.3 * std::sin(1.0 + k);
  NestedSamplerOptions o;
  o.nlive = nlive;
  o.method = method;
  o.seed = seed;
  const NestedSamplerResult r = RunNestedSampler(GaussianBoxProblem(mu, sigma, lo, hi), o);
  ASSERT_EQ(r.status, NestedSamplerStatus::kConverged) << r.message;
  const double exact = ExactLogZGaussianBox(mu, sigma, lo, hi);
  EXPECT_NEAR(r.log_evidence, exact, 3.0 * ErrorScale(r)) << r.BriefReport();
  // The two error estimates agree to first order.
  EXPECT_NEAR(r.log_evidence_error_simulated, r.log_evidence_error, 0.3 * r.log_evidence_error);
  // H = KL(posterior || prior) ~ sum_k log((hi - lo) / (sqrt(2 pi e) sigma)).
  const double h_exact =
      dim * (std::log(hi - lo) - 0.5 * std::log(kTwoPi * std::exp(1.0)) - std::log(sigma));
  EXPECT_NEAR(r.information, h_exact, 0.1 * h_exact + 0.2);

  const Moments m = WeightedMoments(r);
  const double ess = r.effective_sample_size;
  EXPECT_GT(ess, 0.5 * nlive);
  const double var = sigma * sigma;
  for (int k = 0; k < dim; ++k) {
    EXPECT_NEAR(m.mean[k], mu[k], 4.0 * sigma / std::sqrt(ess)) << "k=" << k;
    EXPECT_NEAR(m.cov(k, k), var, 4.0 * var * std::sqrt(2.0 / ess)) << "k=" << k;
  }
  // Equal-weight samples: as many as points, shuffled (no likelihood order).
  ASSERT_EQ(r.equal_weight_x.rows(), r.x.rows());
  const int n = static_cast<int>(r.equal_weight_x.rows());
  const Eigen::VectorXd eq_mean = r.equal_weight_x.colwise().mean();
  for (int k = 0; k < dim; ++k) {
    EXPECT_NEAR(eq_mean[k], mu[k], 5.0 * sigma / std::sqrt(ess));
  }
  // Shuffled: the first and second halves have similar likelihoods.
  auto mean_logl = [&](int begin, int end) {
    double s = 0.0;
    for (int i = begin; i < end; ++i) {
      s += r.log_likelihood[r.equal_weight_indices[i]];
    }
    return s / (end - begin);
  };
  EXPECT_NEAR(mean_logl(0, n / 2), mean_logl(n / 2, n), 0.5 + 0.1 * dim);
}

TEST(NestedSampler, Gaussian2DRwalk) { CheckGaussianBox(2, LrpsMethod::kRwalk, 400, 11); }

TEST(NestedSampler, Gaussian2DSlice) { CheckGaussianBox(2, LrpsMethod::kSlice, 400, 12); }

TEST(NestedSampler, Gaussian10DRwalk) { CheckGaussianBox(10, LrpsMethod::kRwalk, 400, 13); }

TEST(NestedSampler, Gaussian10DSlice) { CheckGaussianBox(10, LrpsMethod::kSlice, 300, 14); }

TEST(NestedSampler, Gaussian2DUnif) { CheckGaussianBox(2, LrpsMethod::kUnif, 400, 15); }

TEST(NestedSampler, Gaussian6DUnif) { CheckGaussianBox(6, LrpsMethod::kUnif, 400, 16); }

// The reported error is honest: over 20 seeds, at least 18 runs (90 %) are
// within 2 sigma of the exact log Z, sigma = the larger of the two error
// estimates (they agree to first order; neither includes LRPS correlation).
TEST(NestedSampler, ErrorCoverage3D) {
  const std::vector<double> mu = {0.5, -1.0, 0.2};
  const double sigma = 0.5, lo = -4.0, hi = 4.0;
  const double exact = ExactLogZGaussianBox(mu, sigma, lo, hi);
  const NestedSamplerProblem p = GaussianBoxProblem(mu, sigma, lo, hi);
  int inside = 0;
  double sum_z = 0.0;
  for (int seed = 1; seed <= 20; ++seed) {
    NestedSamplerOptions o;
    o.nlive = 200;
    o.seed = seed;
    o.num_shrinkage_draws = 100;
    const NestedSamplerResult r = RunNestedSampler(p, o);
    ASSERT_EQ(r.status, NestedSamplerStatus::kConverged) << r.message;
    const double z = (r.log_evidence - exact) / ErrorScale(r);
    inside += std::abs(z) < 2.0;
    sum_z += z;
  }
  EXPECT_GE(inside, 18);
  // No systematic bias: the mean of 20 standardised errors has std ~0.22.
  EXPECT_LT(std::abs(sum_z / 20.0), 0.7);
}

// No systematic bias in 14 dimensions (the authors' smallest NSFG problem):
// over 16 seeds the mean standardised error of log Z is below 3 standard
// errors (0.75) and at least 14 runs are within 2 sigma, for both LRPS.
// (Without the correlation shrinkage of the bound, rwalk's mean error here
// is about +1.5 sigma; see NestedSamplerOptions::shrink_bound_correlations.)
void CheckNoBias14D(LrpsMethod method, bool sweep_basis_per_batch = true) {
  const int d = 14;
  const std::vector<double> mu(d, 0.0);
  const double sigma = 0.5, lo = -5.0, hi = 5.0;
  const double exact = ExactLogZGaussianBox(mu, sigma, lo, hi);
  const NestedSamplerProblem p = GaussianBoxProblem(mu, sigma, lo, hi);
  const int seeds = 16;
  double sum_z = 0.0;
  int inside = 0;
  for (int seed = 1; seed <= seeds; ++seed) {
    NestedSamplerOptions o;
    o.nlive = 300;
    o.method = method;
    o.seed = 1000 + seed;
    o.num_shrinkage_draws = 50;
    o.sweep_basis_per_batch = sweep_basis_per_batch;
    const NestedSamplerResult r = RunNestedSampler(p, o);
    ASSERT_EQ(r.status, NestedSamplerStatus::kConverged) << r.message;
    const double z = (r.log_evidence - exact) / ErrorScale(r);
    sum_z += z;
    inside += std::abs(z) < 2.0;
  }
  EXPECT_LT(std::abs(sum_z / seeds), 3.0 / std::sqrt(seeds));
  EXPECT_GE(inside, 14);
}

TEST(NestedSampler, NoBias14DRwalk) { CheckNoBias14D(LrpsMethod::kRwalk); }
TEST(NestedSampler, NoBias14DSlice) { CheckNoBias14D(LrpsMethod::kSlice); }
// The rule before the batch basis: every walk orthonormalises its own.
TEST(NestedSampler, NoBias14DSliceBasisPerWalk) { CheckNoBias14D(LrpsMethod::kSlice, false); }

// A rotated, elongated Gaussian (axis ratio 10) in 10-D with slice sampling.
TEST(NestedSampler, CorrelatedGaussian10DSlice) {
  const int d = 10;
  const double lo = -6.0, hi = 6.0;
  // Sigma = Q diag(s^2) Q^T, Q a fixed rotation (QR of a seeded matrix).
  Rng rng(99);
  Eigen::MatrixXd g(d, d);
  for (int i = 0; i < d; ++i) {
    for (int j = 0; j < d; ++j) g(i, j) = rng.Normal();
  }
  const Eigen::MatrixXd q = Eigen::HouseholderQR<Eigen::MatrixXd>(g).householderQ();
  Eigen::VectorXd s(d);
  for (int k = 0; k < d; ++k) s[k] = 0.1 * std::pow(10.0, k / (d - 1.0));
  const Eigen::MatrixXd cov = q * s.cwiseAbs2().asDiagonal() * q.transpose();
  const Eigen::MatrixXd prec = cov.inverse();
  const double log_norm = -0.5 * d * kLogTwoPi - s.array().log().sum();
  NestedSamplerProblem p;
  p.dim = d;
  p.prior_transform = BoxPrior(d, lo, hi);
  p.log_likelihood = [=](const double* x) {
    const Eigen::Map<const Eigen::VectorXd> v(x, d);
    return log_norm - 0.5 * v.dot(prec * v);
  };
  NestedSamplerOptions o;
  o.nlive = 300;
  o.method = LrpsMethod::kSlice;
  o.seed = 5;
  const NestedSamplerResult r = RunNestedSampler(p, o);
  ASSERT_EQ(r.status, NestedSamplerStatus::kConverged) << r.message;
  // The box holds the mass (largest std 1, box half-width 6).
  const double exact = -d * std::log(hi - lo);
  EXPECT_NEAR(r.log_evidence, exact, 3.0 * ErrorScale(r)) << r.BriefReport();
  const Moments m = WeightedMoments(r);
  const double ess = r.effective_sample_size;
  for (int i = 0; i < d; ++i) {
    EXPECT_NEAR(m.mean[i], 0.0, 4.0 * std::sqrt(cov(i, i) / ess));
    for (int j = 0; j <= i; ++j) {
      const double se = std::sqrt((cov(i, i) * cov(j, j) + cov(i, j) * cov(i, j)) / ess);
      EXPECT_NEAR(m.cov(i, j), cov(i, j), 4.0 * se) << i << "," << j;
    }
  }
}

// ---------------------------------------------------------------------------
// Multi-modal posteriors.

// Mixture w N(x; m, s^2 I) + (1 - w) N(x; -m, s^2 I) in 2-D with modes at
// x0 = +-3 (12 standard deviations apart) under a uniform prior on
// [-6, 6]^2. Checks the evidence and the weight of the right-hand mode.
void CheckMixture(double w_right, LrpsMethod method, std::uint64_t seed) {
  const int d = 2, nlive = 400;
  const double lo = -6.0, hi = 6.0, s = 0.25;
  const std::vector<double> right = {3.0, 0.5}, left = {-3.0, -0.5};
  NestedSamplerProblem p;
  p.dim = d;
  p.prior_transform = BoxPrior(d, lo, hi);
  p.log_likelihood = [=](const double* x) {
    return LogAddExp(std::log(w_right) + LogGaussian(x, right, s),
                     std::log(1.0 - w_right) + LogGaussian(x, left, s));
  };
  NestedSamplerOptions o;
  o.nlive = nlive;
  o.method = method;
  o.seed = seed;
  int max_ellipsoids = 0;
  o.progress_interval = 50;
  o.progress = [&](const NestedSamplerProgress& progress) {
    max_ellipsoids = std::max(max_ellipsoids, progress.num_ellipsoids);
  };
  const NestedSamplerResult r = RunNestedSampler(p, o);
  ASSERT_EQ(r.status, NestedSamplerStatus::kConverged) << r.message;
  // Both modes lie well inside the box: Z = 1 / (hi - lo)^2.
  const double exact = -d * std::log(hi - lo);
  EXPECT_NEAR(r.log_evidence, exact, 3.0 * ErrorScale(r)) << r.BriefReport();
  // Mode weight: binomial error from the ESS, plus the live-point split
  // between the modes (its fluctuation ~ binomial with nlive draws).
  const double frac = WeightRightOfZero(r);
  const double se =
      std::sqrt(w_right * (1.0 - w_right) * (1.0 / r.effective_sample_size + 1.0 / nlive));
  EXPECT_NEAR(frac, w_right, 4.0 * se);
  // Equal-weight samples split the same way.
  int n_right = 0;
  for (int i = 0; i < r.equal_weight_x.rows(); ++i) {
    n_right += r.equal_weight_x(i, 0) > 0.0;
  }
  const double n_eq = static_cast<double>(r.equal_weight_x.rows());
  EXPECT_NEAR(n_right / n_eq, frac, 4.0 * std::sqrt(w_right * (1.0 - w_right) / n_eq));
  // The bound separated the modes while both held live points (with
  // unequal weights the lighter mode's peak is lower, so its live points
  // die out before the end).
  EXPECT_GE(max_ellipsoids, 2);
}

TEST(NestedSampler, SymmetricMixtureRwalk) { CheckMixture(0.5, LrpsMethod::kRwalk, 21); }
TEST(NestedSampler, SymmetricMixtureSlice) { CheckMixture(0.5, LrpsMethod::kSlice, 22); }
TEST(NestedSampler, AsymmetricMixtureRwalk) { CheckMixture(0.3, LrpsMethod::kRwalk, 23); }
TEST(NestedSampler, AsymmetricMixtureSlice) { CheckMixture(0.3, LrpsMethod::kSlice, 24); }
TEST(NestedSampler, SymmetricMixtureUnif) { CheckMixture(0.5, LrpsMethod::kUnif, 25); }
TEST(NestedSampler, AsymmetricMixtureUnif) { CheckMixture(0.3, LrpsMethod::kUnif, 26); }

// Mode weights that come out right run after run. Two narrow modes (sd
// 0.02, weights 0.3 / 0.7) in [-1, 1]^6: the modes separate early and each
// is then compressed by ~19 nats. A walk's new point starts at a live point
// of the same mode, so each mode's share of the live points drifts like an
// urn and its posterior weight scatters between runs with sd ~ sqrt(w (1 -
// w) H / nlive) ~ 0.1 here; unif draws from the whole bound, so the weight's
// scatter is that of a binomial with ~nlive draws (sd ~ 0.03 at nlive 200).
// Eight runs with `options` (nlive 200, a seed each from seed0): each one
// converged with log Z within 4 errors of the exact value.
struct ModeWeightRuns {
  std::vector<double> weights;
  std::vector<double> binomial_sd;  // per run, from its ESS and nlive
  double jump_acceptance = 0.0;     // over all runs (0 without jumps)
  double Sd() const {
    double mean = 0.0, var = 0.0;
    for (double v : weights) mean += v / weights.size();
    for (double v : weights) var += (v - mean) * (v - mean) / (weights.size() - 1);
    return std::sqrt(var);
  }
  // Every weight within 4 binomial sd of the truth, their sample sd below
  // 0.07 (the urn's is ~0.1).
  void ExpectBinomialScatter(double truth) const {
    for (std::size_t r = 0; r < weights.size(); ++r)
      EXPECT_NEAR(weights[r], truth, 4.0 * binomial_sd[r]) << "run " << r;
    EXPECT_LT(Sd(), 0.07);
  }
};
constexpr double kModeWeight = 0.3;
ModeWeightRuns RunTwoNarrowModes(NestedSamplerOptions options, std::uint64_t seed0) {
  const int d = 6, runs = 8;
  const double w = kModeWeight, s = 0.02;
  std::vector<double> right(d, 0.4), left(d, -0.4);
  right[1] = -0.2;
  NestedSamplerProblem p;
  p.dim = d;
  p.prior_transform = BoxPrior(d, -1.0, 1.0);
  p.log_likelihood = [=](const double* x) {
    return LogAddExp(std::log(w) + LogGaussian(x, right, s),
                     std::log(1.0 - w) + LogGaussian(x, left, s));
  };
  const double exact = -d * std::log(2.0);
  options.nlive = 200;
  options.dlogz = 0.1;
  ModeWeightRuns out;
  double proposed = 0.0, accepted = 0.0;
  for (int r = 0; r < runs; ++r) {
    options.seed = seed0 + r;
    const NestedSamplerResult res = RunNestedSampler(p, options);
    EXPECT_EQ(res.status, NestedSamplerStatus::kConverged) << res.message;
    EXPECT_NEAR(res.log_evidence, exact, 4.0 * ErrorScale(res)) << res.BriefReport();
    out.weights.push_back(WeightRightOfZero(res));
    out.binomial_sd.push_back(
        std::sqrt(w * (1.0 - w) * (1.0 / res.effective_sample_size + 1.0 / options.nlive)));
    proposed += static_cast<double>(res.mode_jump_proposals);
    accepted += static_cast<double>(res.mode_jump_accepts);
  }
  out.jump_acceptance = proposed > 0.0 ? accepted / proposed : 0.0;
  return out;
}

// unif: every weight within 4 binomial sd of 0.3, their sample sd below 0.07.
TEST(NestedSampler, UnifModeWeightsScatterOnlyBinomially) {
  NestedSamplerOptions o;
  o.method = LrpsMethod::kUnif;
  RunTwoNarrowModes(o, 610).ExpectBinomialScatter(kModeWeight);
}

// Slice walks in the Gaussian space, with and without mode jumps
// (NestedSamplerOptions::mode_jumps). The jumps carry points between the
// two ellipsoids of the bound by constrained prior mass: with them every
// weight within 4 binomial sd of 0.3 and their sample sd below 0.07.
TEST(NestedSampler, ModeJumpsKeepSliceModeWeightsBinomial) {
  NestedSamplerOptions o;
  o.method = LrpsMethod::kSlice;
  o.space = LrpsSpace::kGaussian;
  const ModeWeightRuns without = RunTwoNarrowModes(o, 640);
  o.mode_jumps = 4;
  const ModeWeightRuns with = RunTwoNarrowModes(o, 660);
  std::printf("slice mode weight sd: %.3f without mode jumps, %.3f with (acceptance %.3f)\n",
              without.Sd(), with.Sd(), with.jump_acceptance);
  EXPECT_EQ(without.jump_acceptance, 0.0);
  EXPECT_GT(with.jump_acceptance, 0.05);
  with.ExpectBinomialScatter(kModeWeight);
}

TEST(NestedSampler, UnifRefusesTheGaussianSpace) {
  NestedSamplerOptions o;
  o.method = LrpsMethod::kUnif;
  o.space = LrpsSpace::kGaussian;
  EXPECT_THAT([&] { o.Validate(); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("unif")));
}

// Likelihood -inf on half of the prior (x0 < 0): the evidence counts only
// the supported half; the -inf initial points die first with zero weight.
TEST(NestedSampler, NegativeInfinityOutsideSupport) {
  const std::vector<double> mu = {0.0, 0.5};
  const double sigma = 0.6, lo = -3.0, hi = 3.0;
  NestedSamplerProblem p;
  p.dim = 2;
  p.prior_transform = BoxPrior(2, lo, hi);
  p.log_likelihood = [=](const double* x) {
    return x[0] < 0.0 ? kNegInf : LogGaussian(x, mu, sigma);
  };
  NestedSamplerOptions o;
  o.nlive = 300;
  o.seed = 3;
  const NestedSamplerResult r = RunNestedSampler(p, o);
  ASSERT_EQ(r.status, NestedSamplerStatus::kConverged) << r.message;
  const double exact = ExactLogZGaussianBox(mu, sigma, lo, hi) + std::log(0.5);
  EXPECT_NEAR(r.log_evidence, exact, 3.0 * ErrorScale(r)) << r.BriefReport();
  int num_neg_inf = 0;
  for (std::size_t i = 0; i < r.log_likelihood.size(); ++i) {
    if (r.log_likelihood[i] == kNegInf) {
      ++num_neg_inf;
      EXPECT_EQ(r.log_weight[i], kNegInf);
    }
    EXPECT_FALSE(std::isnan(r.log_weight[i]));
  }
  EXPECT_GT(num_neg_inf, 100);  // about half of the 300 initial points
  for (int i = 0; i < r.equal_weight_x.rows(); ++i) {
    EXPECT_GE(r.equal_weight_x(i, 0), 0.0);
  }
}

// A periodic coordinate (a heading with a uniform prior) whose posterior
// mode straddles the wrap-around point: with `periodic` the moves wrap, the
// mode stays connected and the evidence is right for both LRPS, in the cube
// and in the Gaussian space. The sampler stores each periodic circle
// rotated so that the live points do not straddle its cut
// (RecenterPeriodic); every point it returns is back on the problem's
// circle: x = T(u) for each row of u and x.
TEST(NestedSampler, PeriodicCoordinateWrapsAround) {
  const double sigma = 0.3;
  NestedSamplerProblem p;
  p.dim = 3;
  // x0, x1 in [-3, 3], heading x2 in [-pi, pi) with its mode at pi == -pi.
  p.prior_transform = [](const double* u, double* x) {
    x[0] = -3.0 + 6.0 * u[0];
    x[1] = -3.0 + 6.0 * u[1];
    x[2] = -kPi + kTwoPi * u[2];
  };
  p.log_likelihood = [sigma](const double* x) {
    const double e2 = WrapAngle(x[2] - kPi);
    const double s = (x[0] * x[0] + x[1] * x[1] + e2 * e2) / (sigma * sigma);
    return -0.5 * s - 3.0 * (0.5 * kLogTwoPi + std::log(sigma));
  };
  p.periodic = {2};
  const double exact = -2.0 * std::log(6.0) - std::log(kTwoPi);
  for (const auto& [m, space] : {std::pair{LrpsMethod::kRwalk, LrpsSpace::kCube},
                                 std::pair{LrpsMethod::kSlice, LrpsSpace::kCube},
                                 std::pair{LrpsMethod::kRwalk, LrpsSpace::kGaussian},
                                 std::pair{LrpsMethod::kSlice, LrpsSpace::kGaussian}}) {
    NestedSamplerOptions o;
    o.nlive = 300;
    o.method = m;
    o.space = space;
    o.seed = 31 + 2 * static_cast<int>(m) + static_cast<int>(space);
    const NestedSamplerResult r = RunNestedSampler(p, o);
    ASSERT_EQ(r.status, NestedSamplerStatus::kConverged) << r.message;
    EXPECT_NEAR(r.log_evidence, exact, 3.0 * ErrorScale(r)) << r.BriefReport();
    // Both sides of the wrap hold posterior mass, about half each.
    const int n = static_cast<int>(r.equal_weight_x.rows());
    int upper = 0;
    for (int i = 0; i < n; ++i) {
      upper += r.equal_weight_x(i, 2) > 0.0;
      ASSERT_GE(r.equal_weight_indices[i], 0);
    }
    EXPECT_NEAR(static_cast<double>(upper) / n, 0.5,
                4.0 * std::sqrt(0.25 * (1.0 / r.effective_sample_size + 1.0 / o.nlive)));
    double x[3];
    for (int i = 0; i < r.u.rows(); ++i) {
      EXPECT_GE(r.u(i, 2), 0.0);
      EXPECT_LT(r.u(i, 2), 1.0);
      const Eigen::Vector3d u = r.u.row(i).transpose();
      p.prior_transform(u.data(), x);
      ASSERT_NEAR(WrapAngle(x[2] - r.x(i, 2)), 0.0, 1e-12) << "row " << i;
    }
  }
  NestedSamplerProblem bad = p;
  bad.periodic = {3};
  EXPECT_THROW(RunNestedSampler(bad, NestedSamplerOptions{}), std::invalid_argument);
  bad.periodic = {1, 1};
  EXPECT_THROW(RunNestedSampler(bad, NestedSamplerOptions{}), std::invalid_argument);
}

// ---------------------------------------------------------------------------
// Determinism and parallelism.

NestedSamplerResult RunSmall(LrpsMethod method, int threads, std::uint64_t seed) {
  NestedSamplerOptions o;
  o.nlive = 200;
  o.method = method;
  o.threads = threads;
  o.seed = seed;
  o.queue_size = 8;
  return RunNestedSampler(GaussianBoxProblem({0.1, -0.2, 0.3, 0.0}, 0.4, -3.0, 3.0), o);
}

TEST(NestedSampler, SameSeedGivesIdenticalResults) {
  const NestedSamplerResult a = RunSmall(LrpsMethod::kRwalk, 1, 7);
  const NestedSamplerResult b = RunSmall(LrpsMethod::kRwalk, 1, 7);
  ExpectBitIdentical(a, b);
}

TEST(NestedSampler, ThreadCountDoesNotChangeResults) {
  for (LrpsMethod method : {LrpsMethod::kRwalk, LrpsMethod::kSlice}) {
    const NestedSamplerResult a = RunSmall(method, 1, 8);
    const NestedSamplerResult b = RunSmall(method, 2, 8);
    const NestedSamplerResult c = RunSmall(method, 3, 8);
    ExpectBitIdentical(a, b);
    ExpectBitIdentical(a, c);
  }
}

TEST(NestedSampler, DifferentSeedsDiffer) {
  const NestedSamplerResult a = RunSmall(LrpsMethod::kRwalk, 1, 1);
  const NestedSamplerResult b = RunSmall(LrpsMethod::kRwalk, 1, 2);
  EXPECT_NE(a.log_evidence, b.log_evidence);
  EXPECT_FALSE(a.u.rows() == b.u.rows() && a.u == b.u);
  EXPECT_EQ(a.seed, 1u);
  EXPECT_EQ(b.seed, 2u);
}

// With threads = 2 two likelihood calls are in flight at once: the first
// call waits (up to 5 s) until a second one starts.
TEST(NestedSampler, WorkersEvaluateConcurrently) {
  std::atomic<int> in_flight{0};
  std::atomic<bool> first{true}, overlap{false};
  NestedSamplerProblem p = GaussianBoxProblem({0.0, 0.0}, 0.5, -2.0, 2.0);
  const auto inner = p.log_likelihood;
  p.log_likelihood = [&](const double* x) {
    if (++in_flight >= 2) overlap = true;
    if (first.exchange(false)) {
      const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
      while (!overlap.load() && std::chrono::steady_clock::now() < deadline) {
        std::this_thread::yield();
      }
    }
    const double v = inner(x);
    --in_flight;
    return v;
  };
  NestedSamplerOptions o;
  o.nlive = 20;
  o.threads = 2;
  o.max_iterations = 50;
  const NestedSamplerResult r = RunNestedSampler(p, o);
  EXPECT_EQ(r.status, NestedSamplerStatus::kMaxIterations);
  EXPECT_TRUE(overlap.load());
}

// ---------------------------------------------------------------------------
// Stopping rules and failures.

TEST(NestedSampler, MaxIterationsStopsWithStatus) {
  NestedSamplerOptions o;
  o.nlive = 50;
  o.max_iterations = 123;
  const NestedSamplerResult r =
      RunNestedSampler(GaussianBoxProblem({0.0, 0.0, 0.0}, 0.1, -5.0, 5.0), o);
  EXPECT_EQ(r.status, NestedSamplerStatus::kMaxIterations);
  EXPECT_EQ(r.num_iterations, 123);
  EXPECT_EQ(r.x.rows(), 123 + 50);  // + final live points
  EXPECT_TRUE(std::isfinite(r.log_evidence));
  o.add_live = false;
  const NestedSamplerResult r2 =
      RunNestedSampler(GaussianBoxProblem({0.0, 0.0, 0.0}, 0.1, -5.0, 5.0), o);
  EXPECT_EQ(r2.x.rows(), 123);
  EXPECT_EQ(r2.log_volume.size(), 123u);
}

TEST(NestedSampler, MaxCallsStopsWithStatus) {
  NestedSamplerOptions o;
  o.nlive = 50;
  o.max_calls = 2000;
  const NestedSamplerResult r =
      RunNestedSampler(GaussianBoxProblem({0.0, 0.0, 0.0}, 0.05, -5.0, 5.0), o);
  EXPECT_EQ(r.status, NestedSamplerStatus::kMaxCalls) << r.message;
  EXPECT_GE(r.num_calls, 2000);
  // Overshoot by at most one batch.
  EXPECT_LE(r.num_calls, 2000 + o.queue_size * 50 * o.walks);
  EXPECT_THAT(r.message, HasSubstr("max_calls"));
}

// A likelihood that is -inf everywhere stops (plateau at -inf) instead of
// sampling forever; the evidence is exactly zero and nothing is NaN.
TEST(NestedSampler, EverywhereNegativeInfinityStops) {
  std::atomic<long> calls{0};
  NestedSamplerProblem p;
  p.dim = 1;
  p.prior_transform = BoxPrior(1, 0.0, 1.0);
  p.log_likelihood = [&](const double*) {
    ++calls;
    return kNegInf;
  };
  NestedSamplerOptions o;
  o.nlive = 10;
  const NestedSamplerResult r = RunNestedSampler(p, o);
  EXPECT_EQ(r.status, NestedSamplerStatus::kFailed);
  EXPECT_THAT(r.message, HasSubstr("finite"));
  EXPECT_EQ(r.log_evidence, kNegInf);
  EXPECT_EQ(r.information, 0.0);
  EXPECT_EQ(r.effective_sample_size, 0.0);
  EXPECT_EQ(r.equal_weight_x.rows(), 0);
  EXPECT_EQ(r.num_calls, calls.load());
  for (double w : r.log_weight) EXPECT_EQ(w, kNegInf);
}

TEST(NestedSampler, NaNLikelihoodFails) {
  std::atomic<int> calls{0};
  NestedSamplerProblem p = GaussianBoxProblem({0.0, 0.0}, 0.3, -1.0, 1.0);
  const auto inner = p.log_likelihood;
  p.log_likelihood = [&](const double* x) { return ++calls == 500 ? std::nan("") : inner(x); };
  NestedSamplerOptions o;
  o.nlive = 100;
  const NestedSamplerResult r = RunNestedSampler(p, o);
  EXPECT_EQ(r.status, NestedSamplerStatus::kFailed);
  EXPECT_THAT(r.message, HasSubstr("NaN"));
  EXPECT_THAT(r.message, HasSubstr("log_likelihood"));
  for (double w : r.log_weight) EXPECT_FALSE(std::isnan(w));
  EXPECT_FALSE(std::isnan(r.log_evidence));
}

TEST(NestedSampler, NaNInInitialPointsFails) {
  NestedSamplerProblem p;
  p.dim = 2;
  p.prior_transform = BoxPrior(2, 0.0, 1.0);
  p.log_likelihood = [](const double* x) { return x[0] < 0.5 ? std::nan("") : 0.0; };
  NestedSamplerOptions o;
  o.nlive = 20;
  const NestedSamplerResult r = RunNestedSampler(p, o);
  EXPECT_EQ(r.status, NestedSamplerStatus::kFailed);
  EXPECT_THAT(r.message, HasSubstr("NaN"));
  EXPECT_THAT(r.message, HasSubstr("initial"));
  EXPECT_EQ(r.num_iterations, 0);
  EXPECT_EQ(r.x.rows(), 0);
}

TEST(NestedSampler, PositiveInfinityLikelihoodFails) {
  NestedSamplerProblem p;
  p.dim = 1;
  p.prior_transform = BoxPrior(1, 0.0, 1.0);
  p.log_likelihood = [](const double* x) {
    return x[0] > 0.5 ? std::numeric_limits<double>::infinity() : -x[0] * x[0];
  };
  NestedSamplerOptions o;
  o.nlive = 50;
  const NestedSamplerResult r = RunNestedSampler(p, o);
  EXPECT_EQ(r.status, NestedSamplerStatus::kFailed);
  EXPECT_THAT(r.message, HasSubstr("+inf"));
}

TEST(NestedSampler, UserExceptionsPropagate) {
  NestedSamplerProblem p = GaussianBoxProblem({0.0, 0.0}, 0.01, -1.0, 1.0);
  const auto inner = p.log_likelihood;
  std::atomic<int> calls{0};
  p.log_likelihood = [&](const double* x) -> double {
    if (++calls == 120) throw std::runtime_error("boom");
    return inner(x);
  };
  NestedSamplerOptions o;
  o.nlive = 50;
  o.threads = 2;
  EXPECT_THROW(RunNestedSampler(p, o), std::runtime_error);
}

TEST(NestedSampler, PlateauFailsInsteadOfHanging) {
  // Constant likelihood: once the bound is active no live point is above
  // the threshold (nested sampling needs L > L*).
  NestedSamplerProblem p;
  p.dim = 2;
  p.prior_transform = BoxPrior(2, 0.0, 1.0);
  p.log_likelihood = [](const double*) { return 0.0; };
  NestedSamplerOptions o;
  o.nlive = 50;
  const NestedSamplerResult r = RunNestedSampler(p, o);
  EXPECT_EQ(r.status, NestedSamplerStatus::kFailed) << r.message;
  EXPECT_THAT(r.message, HasSubstr("plateau"));
}

// A constraint the LRPS can never satisfy (the likelihood turns -inf for
// every new point after the first calls) ends with kFailed (scale collapse
// or 100 failed batches) or at max_calls = 10000 nlive (the authors' cap;
// the default is no cap), never in a hang, and the partial result is
// finite.
TEST(NestedSampler, StuckSamplerFailsGracefully) {
  for (LrpsMethod method : {LrpsMethod::kRwalk, LrpsMethod::kSlice}) {
    std::atomic<long> calls{0};
    NestedSamplerProblem p = GaussianBoxProblem({0.0, 0.0, 0.0}, 0.5, -2.0, 2.0);
    const auto inner = p.log_likelihood;
    p.log_likelihood = [&](const double* x) { return ++calls > 2000 ? kNegInf : inner(x); };
    NestedSamplerOptions o;
    o.nlive = 50;
    o.method = method;
    o.max_calls = 10000 * o.nlive;
    const NestedSamplerResult r = RunNestedSampler(p, o);
    if (r.status == NestedSamplerStatus::kFailed) {
      EXPECT_THAT(r.message, ::testing::AnyOf(HasSubstr("stuck"), HasSubstr("collapsed")));
    } else {
      EXPECT_EQ(r.status, NestedSamplerStatus::kMaxCalls) << r.message;
    }
    // At most one batch (queue_size walks of 50 * walks steps) past the
    // limit.
    EXPECT_LE(r.num_calls, 10000 * o.nlive + o.queue_size * 50 * o.walks);
    EXPECT_EQ(r.num_calls, calls.load());
    EXPECT_TRUE(std::isfinite(r.log_evidence));
    EXPECT_EQ(r.x.rows(), r.num_iterations + o.nlive);
  }
}

TEST(NestedSampler, ProgressIsReported) {
  std::vector<NestedSamplerProgress> seen;
  NestedSamplerOptions o;
  o.nlive = 100;
  o.progress_interval = 100;
  o.progress = [&](const NestedSamplerProgress& p) { seen.push_back(p); };
  const NestedSamplerResult r = RunNestedSampler(GaussianBoxProblem({0.0, 0.0}, 0.3, -2.0, 2.0), o);
  ASSERT_EQ(r.status, NestedSamplerStatus::kConverged);
  ASSERT_GE(seen.size(), 2u);
  EXPECT_EQ(seen.back().iteration, r.num_iterations);
  for (std::size_t i = 1; i < seen.size(); ++i) {
    EXPECT_GE(seen[i].iteration, seen[i - 1].iteration);
    EXPECT_GE(seen[i].num_calls, seen[i - 1].num_calls);
  }
  EXPECT_LT(seen.back().delta_log_evidence, o.dlogz);
}

TEST(NestedSampler, ResultBookkeeping) {
  NestedSamplerOptions o;
  o.nlive = 100;
  o.measure_likelihood_time = true;
  const NestedSamplerResult r = RunNestedSampler(GaussianBoxProblem({0.2, 0.1}, 0.3, -2.0, 2.0), o);
  ASSERT_EQ(r.status, NestedSamplerStatus::kConverged);
  const int total = static_cast<int>(r.num_iterations) + o.nlive;
  EXPECT_EQ(r.u.rows(), total);
  EXPECT_EQ(r.x.rows(), total);
  EXPECT_EQ(static_cast<int>(r.log_weight.size()), total);
  EXPECT_NEAR(LogSumExp(r.log_weight), 0.0, 1e-12);
  // Dead-point likelihoods and volumes are monotone; x = T(u).
  for (int i = 1; i < total; ++i) {
    EXPECT_GE(r.log_likelihood[i], r.log_likelihood[i - 1]);
    EXPECT_LT(r.log_volume[i], r.log_volume[i - 1]);
  }
  EXPECT_NEAR(r.log_volume[0], -std::log1p(1.0 / o.nlive), 1e-15);
  for (int i = 0; i < total; ++i) {
    for (int k = 0; k < 2; ++k) {
      EXPECT_GT(r.u(i, k), 0.0);
      EXPECT_LT(r.u(i, k), 1.0);
      EXPECT_DOUBLE_EQ(r.x(i, k), -2.0 + 4.0 * r.u(i, k));
    }
  }
  EXPECT_DOUBLE_EQ(r.efficiency, static_cast<double>(r.num_iterations) / r.num_calls);
  EXPECT_GT(r.num_bound_updates, 0);
  EXPECT_GT(r.likelihood_seconds, 0.0);
  EXPECT_GE(r.wall_seconds, 0.0);
  EXPECT_THAT(r.BriefReport(), HasSubstr("CONVERGED"));
  // add_live: the live points add the remaining mass, a fraction at most
  // exp(dlogz) - 1 of the total.
  o.add_live = false;
  const NestedSamplerResult dead_only =
      RunNestedSampler(GaussianBoxProblem({0.2, 0.1}, 0.3, -2.0, 2.0), o);
  EXPECT_EQ(dead_only.x.rows(), dead_only.num_iterations);
  EXPECT_LT(dead_only.log_evidence, r.log_evidence + 3 * r.log_evidence_error);
}

// ---------------------------------------------------------------------------
// Helpers: resampling and ESS.

TEST(NestedSampler, SystematicResampleCountsAreFloorOrCeil) {
  const std::vector<double> w = {0.1, 0.25, 0.0, 0.4, 0.05, 0.2};
  std::vector<double> log_w;
  for (double v : w) log_w.push_back(std::log(v));  // log 0 = -inf
  Rng rng(4);
  for (int trial = 0; trial < 50; ++trial) {
    const int n = 37;
    const std::vector<int> idx = SystematicResample(log_w, n, &rng);
    ASSERT_EQ(static_cast<int>(idx.size()), n);
    EXPECT_TRUE(std::is_sorted(idx.begin(), idx.end()));
    for (std::size_t j = 0; j < w.size(); ++j) {
      const int count = static_cast<int>(std::count(idx.begin(), idx.end(), j));
      EXPECT_GE(count, std::floor(n * w[j])) << j;
      EXPECT_LE(count, std::ceil(n * w[j])) << j;
    }
  }
  EXPECT_THROW(SystematicResample({kNegInf, kNegInf}, 3, &rng), CheckError);
}

TEST(NestedSampler, KishEffectiveSampleSize) {
  EXPECT_DOUBLE_EQ(KishEffectiveSampleSize({0.0, 0.0, 0.0, 0.0}), 4.0);
  EXPECT_DOUBLE_EQ(KishEffectiveSampleSize({-1000.0, kNegInf}), 1.0);
  // w = (1, 2): (3^2) / 5.
  EXPECT_NEAR(KishEffectiveSampleSize({std::log(1.0), std::log(2.0)}), 1.8, 1e-14);
  EXPECT_EQ(KishEffectiveSampleSize({kNegInf}), 0.0);
}

// ---------------------------------------------------------------------------
// Internals: ziggurat variates.

TEST(NestedSampler, ZigguratMoments) {
  Rng rng(17);
  const int n = 400000;
  double s1 = 0, s2 = 0, s4 = 0, e1 = 0, e2 = 0;
  int tail = 0;
  for (int i = 0; i < n; ++i) {
    const double z = internal::ZigguratNormal(&rng);
    ASSERT_TRUE(std::isfinite(z));
    s1 += z;
    s2 += z * z;
    s4 += z * z * z * z;
    tail += std::abs(z) > 3.6541528853610088;  // the ziggurat's base tail
    const double e = internal::ZigguratExponential(&rng);
    ASSERT_GE(e, 0.0);
    e1 += e;
    e2 += e * e;
  }
  EXPECT_NEAR(s1 / n, 0.0, 5.0 / std::sqrt(n));
  EXPECT_NEAR(s2 / n, 1.0, 5.0 * std::sqrt(2.0 / n));
  EXPECT_NEAR(s4 / n, 3.0, 5.0 * std::sqrt(96.0 / n));
  // P(|z| > R) = 2.58e-4.
  EXPECT_NEAR(tail, n * 2.58e-4, 5.0 * std::sqrt(n * 2.58e-4));
  EXPECT_NEAR(e1 / n, 1.0, 5.0 / std::sqrt(n));
  EXPECT_NEAR(e2 / n, 2.0, 5.0 * std::sqrt(20.0 / n));
  // Gamma(k, 1): mean k, variance k.
  for (double k : {1.0, 3.5, 1000.0}) {
    const int m = 100000;
    double g1 = 0, g2 = 0;
    for (int i = 0; i < m; ++i) {
      const double g = internal::GammaVariate(k, &rng);
      ASSERT_GT(g, 0.0);
      g1 += g;
      g2 += g * g;
    }
    const double mean = g1 / m, var = g2 / m - mean * mean;
    EXPECT_NEAR(mean, k, 5.0 * std::sqrt(k / m)) << k;
    EXPECT_NEAR(var, k, 5.0 * k * std::sqrt((2.0 + 6.0 / k) / m)) << k;
  }
}

// ---------------------------------------------------------------------------
// Internals: ellipsoids.

Eigen::MatrixXd RandomPoints(int d, int n, std::uint64_t seed, const Eigen::VectorXd& center,
                             double radius) {
  Rng rng(seed);
  Eigen::MatrixXd p(d, n);
  for (int j = 0; j < n; ++j) {
    for (int k = 0; k < d; ++k) p(k, j) = center[k] + radius * rng.Normal();
  }
  return p;
}

TEST(NestedSampler, EllipsoidUnitBallVolumes) {
  EXPECT_DOUBLE_EQ(internal::LogUnitBallVolume(0), 0.0);
  EXPECT_NEAR(internal::LogUnitBallVolume(1), std::log(2.0), 1e-15);
  EXPECT_NEAR(internal::LogUnitBallVolume(2), std::log(kPi), 1e-15);
  EXPECT_NEAR(internal::LogUnitBallVolume(3), std::log(4.0 / 3.0 * kPi), 1e-15);
  // V_d = pi^(d/2) / Gamma(d/2 + 1).
  for (int d : {4, 7, 14, 30}) {
    EXPECT_NEAR(internal::LogUnitBallVolume(d),
                0.5 * d * std::log(kPi) - std::lgamma(0.5 * d + 1.0), 1e-12);
  }
}

TEST(NestedSampler, EllipsoidVolumeAndDistance) {
  // Semi-axes 2 and 3, rotated by 30 degrees: volume 6 pi.
  const double c = std::cos(kPi / 6), s = std::sin(kPi / 6);
  Eigen::Matrix2d rot;
  rot << c, -s, s, c;
  const Eigen::Matrix2d shape = rot * Eigen::Vector2d(4.0, 9.0).asDiagonal() * rot.transpose();
  internal::Ellipsoid e(Eigen::Vector2d(1.0, -1.0), shape);
  EXPECT_NEAR(e.log_volume(), std::log(6.0 * kPi), 1e-12);
  EXPECT_TRUE(e.Shape().isApprox(shape, 1e-12));
  // A maps the unit ball onto the ellipsoid: A A^T = C.
  EXPECT_TRUE((e.axes() * e.axes().transpose()).isApprox(shape, 1e-12));
  // Points on the axes' ends are on the boundary.
  const Eigen::Vector2d end1 = Eigen::Vector2d(1.0, -1.0) + 2.0 * rot.col(0);
  const Eigen::Vector2d end2 = Eigen::Vector2d(1.0, -1.0) + 3.0 * rot.col(1);
  EXPECT_NEAR(e.Distance2(end1.data()), 1.0, 1e-12);
  EXPECT_NEAR(e.Distance2(end2.data()), 1.0, 1e-12);
  EXPECT_TRUE(e.Contains(e.center().data()));
  Eigen::VectorXd lo, hi;
  e.MajorAxisEndpoints(&lo, &hi);
  EXPECT_NEAR((hi - lo).norm(), 6.0, 1e-12);
  EXPECT_NEAR(std::abs((hi - lo).normalized().dot(rot.col(1))), 1.0, 1e-12);
  // Scaling the volume scales every axis by exp(delta / d).
  e.ScaleLogVolume(std::log(4.0));
  EXPECT_NEAR(e.log_volume(), std::log(24.0 * kPi), 1e-12);
  EXPECT_NEAR(e.Distance2(end1.data()), 0.25, 1e-12);
  // Vectorised distances agree.
  Eigen::MatrixXd pts(2, 2);
  pts << end1, end2;
  const Eigen::VectorXd d2 = e.Distances2(pts);
  EXPECT_NEAR(d2[0], e.Distance2(end1.data()), 1e-14);
  EXPECT_NEAR(d2[1], e.Distance2(end2.data()), 1e-14);
}

TEST(NestedSampler, BoundingEllipsoidContainsAllPoints) {
  for (int d : {1, 2, 5, 14}) {
    const Eigen::MatrixXd p =
        RandomPoints(d, 20 * d + 3, 100 + d, Eigen::VectorXd::Constant(d, 0.5), 0.1);
    const internal::Ellipsoid e = internal::BoundingEllipsoid(p);
    const Eigen::VectorXd d2 = e.Distances2(p);
    EXPECT_LE(d2.maxCoeff(), 1.0) << "d=" << d;
    EXPECT_TRUE(std::isfinite(e.log_volume()));
    // Minimum volume is honoured.
    const internal::Ellipsoid big = internal::BoundingEllipsoid(p, 0.0);
    EXPECT_NEAR(big.log_volume(), 0.0, 1e-9);
    EXPECT_LE(big.Distances2(p).maxCoeff(), 1.0);
  }
}

TEST(NestedSampler, BoundingEllipsoidsSplitSeparatedClusters) {
  const int d = 3, n = 200;
  Eigen::MatrixXd p(d, 2 * n);
  p.leftCols(n) = RandomPoints(d, n, 1, Eigen::Vector3d(0.2, 0.2, 0.5), 0.03);
  p.rightCols(n) = RandomPoints(d, n, 2, Eigen::Vector3d(0.8, 0.7, 0.5), 0.03);
  const std::vector<internal::Ellipsoid> ells = internal::BoundingEllipsoids(p);
  ASSERT_EQ(ells.size(), 2u);
  // Every point is inside at least one ellipsoid.
  for (int j = 0; j < 2 * n; ++j) {
    bool inside = false;
    for (const auto& e : ells) inside |= e.Contains(p.col(j).data());
    EXPECT_TRUE(inside) << j;
  }
  // A single cluster is not split.
  const std::vector<internal::Ellipsoid> one = internal::BoundingEllipsoids(p.leftCols(n));
  EXPECT_EQ(one.size(), 1u);
  // Too few points per cluster (min_points = 2 d by default): no split.
  internal::MultiEllipsoidOptions mo;
  mo.min_points = n + 1;
  EXPECT_EQ(internal::BoundingEllipsoids(p, mo).size(), 1u);
}

// The leave-one-out correction of a walk's metric: A (I - g e e^T) is a
// square root of alpha S', S' the scatter matrix of the points without the
// start, for every start point (here correlated, anisotropic points, where
// A A^T = alpha S since the bound is the points' scaled covariance).
TEST(NestedSampler, LeaveOneOutMetricIsTheOtherPointsShape) {
  const int d = 6, n = 40;
  Eigen::MatrixXd p = RandomPoints(d, n, 7, Eigen::VectorXd::Zero(d), 1.0);
  Eigen::MatrixXd mix = Eigen::MatrixXd::Identity(d, d);
  for (int k = 1; k < d; ++k) mix(k, k - 1) = 0.9;
  mix.diagonal() << 1, 2, 0.5, 3, 1, 0.1;
  p = mix * p;
  const internal::Ellipsoid ell = internal::BoundingEllipsoid(p);
  double spread2 = 0.0, factor = 0.0;
  internal::WhitenedSpread(ell, p, &spread2, &factor);
  ASSERT_GT(factor, 0.0);
  const Eigen::MatrixXd c = ell.Shape();
  auto scatter = [&](int skip) {
    Eigen::VectorXd mean = Eigen::VectorXd::Zero(d);
    for (int i = 0; i < n; ++i)
      if (i != skip) mean += p.col(i);
    mean /= skip >= 0 ? n - 1 : n;
    Eigen::MatrixXd s = Eigen::MatrixXd::Zero(d, d);
    for (int i = 0; i < n; ++i)
      if (i != skip) s += (p.col(i) - mean) * (p.col(i) - mean).transpose();
    return s;
  };
  const Eigen::MatrixXd s_all = scatter(-1);
  // alpha from A A^T = alpha S.
  const double alpha = (c * s_all.inverse()).trace() / d;
  EXPECT_NEAR((c - alpha * s_all).norm() / c.norm(), 0.0, 1e-10);
  EXPECT_NEAR(factor, alpha * n / (n - 1.0), 1e-10 * factor);
  for (int j : {0, 11, 39}) {
    std::vector<double> e(d);
    const internal::LeaveOneOut loo =
        internal::LeaveOneOut::Make(ell, p.col(j).data(), factor, e.data());
    ASSERT_GT(loo.g, 0.0);
    EXPECT_LT(loo.w2, 0.99);
    Eigen::MatrixXd m = ell.axes();
    for (int col = 0; col < d; ++col) {
      Eigen::VectorXd v = Eigen::VectorXd::Unit(d, col);
      loo.Apply(e.data(), d, v.data());
      m.col(col) = ell.axes() * v;
    }
    const Eigen::MatrixXd expected = alpha * scatter(j);
    EXPECT_NEAR((m * m.transpose() - expected).norm() / expected.norm(), 0.0, 1e-10)
        << "start " << j;
    // Apply's length ratio: |v'|^2 / |v|^2.
    Eigen::VectorXd v = Eigen::VectorXd::LinSpaced(d, -1.0, 2.0);
    const double v2 = v.squaredNorm();
    const double ratio = loo.Apply(e.data(), d, v.data(), v2);
    EXPECT_NEAR(ratio, v.squaredNorm() / v2, 1e-12);
  }
  // No correction without a factor or for a point outside the ellipsoid.
  std::vector<double> e(d);
  EXPECT_EQ(internal::LeaveOneOut::Make(ell, p.col(0).data(), 0.0, e.data()).g, 0.0);
  const Eigen::VectorXd far = Eigen::VectorXd::Constant(d, 1e3);
  EXPECT_EQ(internal::LeaveOneOut::Make(ell, far.data(), factor, e.data()).g, 0.0);
}

// A slice sweep's directions are orthonormal, and a new sweep starts afresh.
TEST(NestedSampler, SweepDirectionsAreOrthonormal) {
  for (int d : {1, 3, 17, 90}) {
    Rng rng(100 + d);
    std::vector<double> basis(static_cast<std::size_t>(d) * d);
    std::vector<double> scratch(d);
    for (int sweep = 0; sweep < 2; ++sweep) {
      for (int j = 0; j < d; ++j) {
        internal::NextSweepDirection(d, j, &rng, basis.data(), scratch.data());
      }
      const Eigen::Map<const Eigen::MatrixXd> b(basis.data(), d, d);
      EXPECT_NEAR((b.transpose() * b - Eigen::MatrixXd::Identity(d, d)).norm(), 0.0, 1e-12)
          << "d=" << d;
    }
  }
}

// The batch basis (BatchContext::sweep_basis): Q is orthonormal, the
// fixed column blocks give A Q, and a walk's reflections keep B orthonormal
// and AB equal to A times it.
TEST(NestedSampler, BatchSweepBasisIsOrthonormalAndMultipliedByA) {
  for (int d : {1, 15, 16, 17, 95}) {
    Rng rng(200 + d);
    const std::size_t dd = static_cast<std::size_t>(d) * d;
    internal::AlignedArray q(dd), qa(dd), b(dd), ba(dd), y(d), h(d);
    internal::RandomOrthonormalBasis(d, &rng, q.data(), y.data());
    const Eigen::Map<const Eigen::MatrixXd> qm(q.data(), d, d);
    const Eigen::MatrixXd identity = Eigen::MatrixXd::Identity(d, d);
    EXPECT_NEAR((qm.transpose() * qm - identity).norm(), 0.0, 1e-12) << "d=" << d;
    Eigen::MatrixXd a = Eigen::MatrixXd::Random(d, d);
    a.triangularView<Eigen::StrictlyUpper>().setZero();
    for (int block = 0; block < internal::SweepColumnBlocks(d); ++block) {
      internal::LowerTimesColumnBlock(d, a.data(), q.data(), block, qa.data());
    }
    const Eigen::Map<const Eigen::MatrixXd> qam(qa.data(), d, d);
    EXPECT_NEAR((qam - a * qm).norm(), 0.0, 1e-12 * d) << "d=" << d;
    for (int k = 0; k < 3; ++k) {
      internal::RandomOnSphere(d, &rng, h.data());
      internal::ReflectBasis(d, h.data(), k == 0 ? q.data() : b.data(),
                             k == 0 ? qa.data() : ba.data(), b.data(), ba.data(), y.data());
    }
    const Eigen::Map<const Eigen::MatrixXd> bm(b.data(), d, d), bam(ba.data(), d, d);
    EXPECT_NEAR((bm.transpose() * bm - identity).norm(), 0.0, 1e-12) << "d=" << d;
    EXPECT_NEAR((bam - a * bm).norm(), 0.0, 1e-11 * d) << "d=" << d;
    if (d > 1) {
      EXPECT_GT((bm - qm).norm(), 0.1) << "the reflections change the basis";
    }
  }
}

TEST(NestedSampler, DegenerateEllipsoidsAreFinite) {
  // Points on a line in 3-D.
  Eigen::MatrixXd line(3, 50);
  for (int j = 0; j < 50; ++j) {
    const double t = j / 49.0;
    line.col(j) << 0.1 + 0.5 * t, 0.2 + 0.3 * t, 0.7 - 0.2 * t;
  }
  // Identical points, and fewer points than dimensions.
  const Eigen::MatrixXd same = Eigen::MatrixXd::Constant(4, 30, 0.3);
  const Eigen::MatrixXd few = RandomPoints(10, 3, 5, Eigen::VectorXd::Constant(10, 0.5), 0.1);
  const Eigen::MatrixXd single = Eigen::MatrixXd::Constant(2, 1, 0.5);
  const std::vector<const Eigen::MatrixXd*> inputs = {&line, &same, &few, &single};
  for (const Eigen::MatrixXd* p : inputs) {
    for (double log_min_volume : {kNegInf, -20.0}) {
      const internal::Ellipsoid e = internal::BoundingEllipsoid(*p, log_min_volume);
      EXPECT_TRUE(std::isfinite(e.log_volume()));
      EXPECT_TRUE(e.axes().allFinite());
      const Eigen::VectorXd d2 = e.Distances2(*p);
      EXPECT_TRUE(d2.allFinite());
      EXPECT_LE(d2.maxCoeff(), 1.0 + 1e-9);
      if (std::isfinite(log_min_volume)) {
        EXPECT_GE(e.log_volume(), log_min_volume - 1e-9);
      }
      const auto ells = internal::BoundingEllipsoids(*p);
      ASSERT_GE(ells.size(), 1u);
      for (const auto& el : ells) EXPECT_TRUE(std::isfinite(el.log_volume()));
    }
  }
  // A singular shape matrix is regularised.
  const internal::Ellipsoid flat(Eigen::Vector2d(0.5, 0.5), Eigen::Matrix2d::Zero());
  EXPECT_TRUE(std::isfinite(flat.log_volume()));
  EXPECT_TRUE(std::isfinite(flat.Distance2(Eigen::Vector2d(0.6, 0.5).data())));
}

// The sampler works on degenerate-looking problems: a likelihood that
// depends on one coordinate only (the live points stay uniform in the
// others) and a 1-D problem.
TEST(NestedSampler, OneDimensionalAndUninformativeCoordinates) {
  NestedSamplerOptions o;
  o.nlive = 200;
  o.seed = 9;
  const NestedSamplerResult r1 = RunNestedSampler(GaussianBoxProblem({0.3}, 0.2, -2.0, 2.0), o);
  ASSERT_EQ(r1.status, NestedSamplerStatus::kConverged) << r1.message;
  EXPECT_NEAR(r1.log_evidence, ExactLogZGaussianBox({0.3}, 0.2, -2.0, 2.0), 3.0 * ErrorScale(r1));
  NestedSamplerProblem p;
  p.dim = 4;
  p.prior_transform = BoxPrior(4, -1.0, 1.0);
  p.log_likelihood = [](const double* x) { return LogGaussian(x, {0.1}, 0.05); };
  for (LrpsMethod m : {LrpsMethod::kRwalk, LrpsMethod::kSlice}) {
    o.method = m;
    const NestedSamplerResult r = RunNestedSampler(p, o);
    ASSERT_EQ(r.status, NestedSamplerStatus::kConverged) << r.message;
    EXPECT_NEAR(r.log_evidence, ExactLogZGaussianBox({0.1}, 0.05, -1.0, 1.0), 3.0 * ErrorScale(r));
  }
}

}  // namespace
}  // namespace nsfg
