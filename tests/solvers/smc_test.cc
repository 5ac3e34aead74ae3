// smc: a correlated 10-D linear-Gaussian graph under a wide uniform box
// (posterior moments and log Z), a 2-D banana (mean and log Z by
// quadrature), bit-identical results for 1 and 2 threads, option checks.
#include "solvers/smc.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <chrono>
#include <cmath>
#include <iostream>
#include <stdexcept>
#include <string>
#include <vector>

#include "problems/factors.h"
#include "problems/math.h"
#include "solvers/mcmc_diagnostics.h"
#include "solvers/solver.h"
#include "tests/common/linear_gaussian.h"
#include "tests/common/test_files.h"

namespace nsfg {
namespace {

using testing::ExpectInvalidField;

using testing::LinearGaussian;
using testing::MakeChainWithLoops;

SolverOptions SmcSolverOptions(std::uint64_t seed) {
  SolverOptions o;
  o.solver = "smc";
  o.seed = seed;
  // Wide enough: the posterior (means within [-5, 10], sd < 1) is far from
  // the edges, so the truncation of the Gaussian is negligible.
  o.box = UniformBox{-20.0, 30.0, -20.0, 30.0};
  return o;
}

// Monte-Carlo tolerance: 4 standard errors, doubled for the correlation
// that resampling and finite MCMC leave between particles.
constexpr double kTolerance = 4.0 * 2.0;

TEST(Smc, CorrelatedGaussianMomentsAndEvidence) {
  const auto start = std::chrono::steady_clock::now();
  const LinearGaussian lg = MakeChainWithLoops();
  const SolverOptions o = SmcSolverOptions(3);
  const SolverResult r = Solve(lg.graph, o);
  ASSERT_EQ(r.status, SolverStatus::kConverged) << r.message;
  EXPECT_EQ(r.solver, "smc");
  const int d = 10, n = o.smc.num_particles;
  ASSERT_EQ(r.samples.size(), n);
  ASSERT_EQ(r.samples.samples.cols(), d);
  const Eigen::MatrixXd& s = r.samples.samples;
  const Eigen::RowVectorXd mean = s.colwise().mean();
  const Eigen::MatrixXd centered = s.rowwise() - mean;
  const Eigen::MatrixXd cov = centered.transpose() * centered / (n - 1.0);
  const Eigen::MatrixXd& c = lg.covariance;
  for (int i = 0; i < d; ++i)
    EXPECT_NEAR(mean[i], lg.mean[i], kTolerance * std::sqrt(c(i, i) / n)) << i;
  for (int i = 0; i < d; ++i)
    for (int j = 0; j < d; ++j)
      EXPECT_NEAR(cov(i, j), c(i, j),
                  kTolerance * std::sqrt((c(i, i) * c(j, j) + c(i, j) * c(i, j)) / n))
          << i << "," << j;
  ASSERT_TRUE(r.has_evidence);
  const double exact = lg.log_evidence - d * std::log(50.0);
  EXPECT_NEAR(r.log_evidence, exact, 4.0 * r.log_evidence_error + 0.1)
      << "error estimate " << r.log_evidence_error;
  EXPECT_GT(r.log_evidence_error, 0.0);
  EXPECT_DOUBLE_EQ(r.diagnostics.at("box_log_volume").get<double>(), d * std::log(50.0));
  const auto& diag = r.diagnostics.at("smc");
  const int stages = diag.at("num_stages").get<int>();
  EXPECT_GT(stages, 1);
  EXPECT_EQ(r.num_iterations, stages);
  EXPECT_EQ(diag.at("acceptance_rates").size(), static_cast<std::size_t>(stages));
  EXPECT_DOUBLE_EQ(diag.at("betas").back().get<double>(), 1.0);
  EXPECT_GT(r.num_calls, n);
  EXPECT_EQ(o.ToJson().at("smc").at("num_particles"), 2000);
  std::cout << "[smc 10-D] " << r.BriefReport() << "; exact log Z = " << exact << ", "
            << std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()
            << " s\n";
}

TEST(Smc, BananaMeanAndEvidenceMatchQuadrature) {
  // x1 ~ N(0.5, 1), x2 | x1 ~ N(x1^2 - 1, 0.5^2), under the box
  // [-5, 6] x [-4, 25].
  const double lo1 = -5.0, w1 = 11.0, lo2 = -4.0, w2 = 29.0;
  auto log_l = [](double x1, double x2) {
    const double a = x1 - 0.5, b = (x2 - (x1 * x1 - 1.0)) / 0.5;
    return -0.5 * a * a - 0.5 * b * b;
  };
  SmcProblem p;
  p.dim = 2;
  p.prior_transform = [&](const double* u, double* x) {
    x[0] = lo1 + w1 * u[0];
    x[1] = lo2 + w2 * u[1];
  };
  p.log_likelihood = [&](const double* x) { return log_l(x[0], x[1]); };
  // Quadrature (midpoint rule).
  const int g1 = 1100, g2 = 2900;
  double z = 0.0, m1 = 0.0, m2 = 0.0, s11 = 0.0, s22 = 0.0;
  for (int i = 0; i < g1; ++i) {
    const double x1 = lo1 + w1 * (i + 0.5) / g1;
    for (int j = 0; j < g2; ++j) {
      const double x2 = lo2 + w2 * (j + 0.5) / g2;
      const double f = std::exp(log_l(x1, x2));
      z += f;
      m1 += f * x1;
      m2 += f * x2;
      s11 += f * x1 * x1;
      s22 += f * x2 * x2;
    }
  }
  m1 /= z;
  m2 /= z;
  const double sd1 = std::sqrt(s11 / z - m1 * m1), sd2 = std::sqrt(s22 / z - m2 * m2);
  const double log_z = std::log(z / (static_cast<double>(g1) * g2));  // mean of L over the box

  SmcOptions o;
  const SmcResult r = RunSmc(p, o, 11, 2);
  ASSERT_TRUE(r.converged) << r.message;
  const int n = o.num_particles;
  ASSERT_EQ(r.x.rows(), n);
  const Eigen::RowVectorXd mean = r.x.colwise().mean();
  EXPECT_NEAR(mean[0], m1, kTolerance * sd1 / std::sqrt(n));
  EXPECT_NEAR(mean[1], m2, kTolerance * sd2 / std::sqrt(n));
  const Eigen::MatrixXd centered = r.x.rowwise() - mean;
  const Eigen::RowVectorXd var = centered.array().square().colwise().sum() / (n - 1.0);
  EXPECT_NEAR(std::sqrt(var[0]), sd1, 0.15 * sd1);
  EXPECT_NEAR(std::sqrt(var[1]), sd2, 0.15 * sd2);
  EXPECT_NEAR(r.log_evidence, log_z, 4.0 * r.log_evidence_error + 0.1);
  for (const SmcStage& s : r.stages) {
    EXPECT_GE(s.steps, o.min_steps);
    EXPECT_LE(s.steps, o.max_steps);
  }
}

TEST(Smc, PeriodicCoordinateStraddlingTheSeam) {
  // u0 periodic, a wrapped Gaussian (sd 0.01) centred on the seam u = 0 = 1;
  // u1 a Gaussian (sd 0.01) at 0.5. Z = (0.01 sqrt(2 pi))^2 over the cube.
  const double sd = 0.01;
  SmcProblem p;
  p.dim = 2;
  p.periodic = {0};
  p.prior_transform = [](const double* u, double* x) {
    x[0] = u[0];
    x[1] = u[1];
  };
  p.log_likelihood = [&](const double* x) {
    double a = x[0] - std::floor(x[0] + 0.5);  // distance to the seam
    const double b = x[1] - 0.5;
    return -0.5 * (a * a + b * b) / (sd * sd);
  };
  SmcOptions o;
  o.num_particles = 1000;
  const SmcResult r = RunSmc(p, o, 21, 1);
  ASSERT_TRUE(r.converged) << r.message;
  const double exact = 2.0 * std::log(sd * std::sqrt(2.0 * kPi));
  EXPECT_NEAR(r.log_evidence, exact, 4.0 * r.log_evidence_error + 0.1);
  double sum = 0.0, sum2 = 0.0;
  for (int i = 0; i < r.x.rows(); ++i) {
    const double a = r.x(i, 0) - std::floor(r.x(i, 0) + 0.5);
    sum += a;
    sum2 += a * a;
  }
  const double n = static_cast<double>(r.x.rows());
  EXPECT_NEAR(sum / n, 0.0, kTolerance * sd / std::sqrt(n));
  EXPECT_NEAR(std::sqrt(sum2 / n), sd, 0.15 * sd);
  // The proposal sees one narrow cloud, not two halves at 0 and 1.
  EXPECT_GT(r.stages.back().acceptance, 0.1);
}

// Independent SMC runs treated as chains (each run's particles in random
// order): the rank-normalised split-R-hat sees any run-to-run disagreement
// in location or scale. Also the 4 log Z agree within their errors.
TEST(Smc, FourIndependentRunsAgreeAsChains) {
  const LinearGaussian lg = MakeChainWithLoops();
  std::vector<Eigen::MatrixXd> runs;
  std::vector<double> log_z, log_z_error;
  for (std::uint64_t seed = 31; seed < 35; ++seed) {
    const SolverResult r = Solve(lg.graph, SmcSolverOptions(seed));
    ASSERT_EQ(r.status, SolverStatus::kConverged) << r.message;
    runs.push_back(r.samples.samples);
    log_z.push_back(r.log_evidence);
    log_z_error.push_back(r.log_evidence_error);
  }
  const ChainDiagnostics diag = DiagnoseChains(runs);
  EXPECT_LT(diag.max_split_rhat, 1.01);
  const double exact = lg.log_evidence - 10 * std::log(50.0);
  for (std::size_t k = 0; k < log_z.size(); ++k)
    EXPECT_NEAR(log_z[k], exact, 4.0 * log_z_error[k] + 0.1) << k;
  std::cout << "[smc 4 runs 10-D] max split R-hat " << diag.max_split_rhat << ", min bulk ESS "
            << diag.min_bulk_ess << "\n";

  // The banana of BananaMeanAndEvidenceMatchQuadrature.
  SmcProblem p;
  p.dim = 2;
  p.prior_transform = [](const double* u, double* x) {
    x[0] = -5.0 + 11.0 * u[0];
    x[1] = -4.0 + 29.0 * u[1];
  };
  p.log_likelihood = [](const double* x) {
    const double a = x[0] - 0.5, b = (x[1] - (x[0] * x[0] - 1.0)) / 0.5;
    return -0.5 * a * a - 0.5 * b * b;
  };
  std::vector<Eigen::MatrixXd> banana;
  for (std::uint64_t seed = 41; seed < 45; ++seed) {
    const SmcResult r = RunSmc(p, SmcOptions(), seed, 2);
    ASSERT_TRUE(r.converged);
    banana.push_back(r.x);
  }
  const ChainDiagnostics bd = DiagnoseChains(banana);
  EXPECT_LT(bd.max_split_rhat, 1.01);
  std::cout << "[smc 4 runs banana] max split R-hat " << bd.max_split_rhat << "\n";
}

TEST(Smc, ThreadCountDoesNotChangeResults) {
  const LinearGaussian lg = MakeChainWithLoops();
  SolverOptions o = SmcSolverOptions(5);
  o.smc.num_particles = 300;
  o.threads = 1;
  const SolverResult a = Solve(lg.graph, o);
  o.threads = 2;
  const SolverResult b = Solve(lg.graph, o);
  ASSERT_EQ(a.status, SolverStatus::kConverged);
  ASSERT_EQ(b.status, SolverStatus::kConverged);
  EXPECT_TRUE(a.samples.samples == b.samples.samples);
  EXPECT_EQ(a.log_evidence, b.log_evidence);
  EXPECT_EQ(a.log_evidence_error, b.log_evidence_error);
  EXPECT_EQ(a.num_calls, b.num_calls);
  EXPECT_EQ(a.diagnostics.at("smc"), b.diagnostics.at("smc"));
  // A different seed gives different samples.
  o.seed = 6;
  const SolverResult c = Solve(lg.graph, o);
  EXPECT_FALSE(a.samples.samples == c.samples.samples);
}

TEST(Smc, ValidateRejectsBadOptions) {
  SolverOptions ok = SmcSolverOptions(0);
  EXPECT_NO_THROW(ok.Validate());
  SolverOptions o = ok;
  o.smc.num_particles = 1;
  ExpectInvalidField(o, "smc.num_particles");
  o = ok;
  o.smc.ess_fraction = 0.0;
  ExpectInvalidField(o, "smc.ess_fraction");
  o.smc.ess_fraction = 1.0;
  ExpectInvalidField(o, "smc.ess_fraction");
  o = ok;
  o.smc.min_steps = 0;
  ExpectInvalidField(o, "smc.min_steps");
  o = ok;
  o.smc.max_steps = 1;
  ExpectInvalidField(o, "smc.max_steps");
  o = ok;
  o.smc.correlation_threshold = 1.5;
  ExpectInvalidField(o, "smc.correlation_threshold");
  o = ok;
  o.smc.target_acceptance = 0.0;
  ExpectInvalidField(o, "smc.target_acceptance");
  o = ok;
  o.smc.max_stages = 0;
  ExpectInvalidField(o, "smc.max_stages");
  o = ok;
  o.box.x_max = o.box.x_min;
  ExpectInvalidField(o, "box");
  o = ok;
  o.threads = 0;
  ExpectInvalidField(o, "threads");
  // The smc fields are only checked for solver smc.
  SolverOptions other;
  other.smc.num_particles = 0;
  EXPECT_NO_THROW(other.Validate());
}

}  // namespace
}  // namespace nsfg
