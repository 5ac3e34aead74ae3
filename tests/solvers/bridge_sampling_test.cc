// Bridge sampling (solvers/bridge_sampling.h) against evidences known in
// closed form (a 10-D linear-Gaussian graph, an SE(2) prior straddling the
// heading seam, a wrapped-normal heading), against the independent Monte
// Carlo value of seed1 step 3, and through `nsfg evidence`. Fixed seeds;
// tolerances come from the estimator's own reported error.
#include "solvers/bridge_sampling.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "problems/factors.h"
#include "problems/math.h"
#include "problems/random.h"
#include "problems/steps.h"
#include "solvers/solver.h"
#include "tests/common/linear_gaussian.h"
#include "tests/common/run_nsfg.h"
#include "tests/common/seed1.h"
#include "tests/common/test_data.h"
#include "tests/common/test_files.h"

namespace nsfg {
namespace {

using testing::CliRun;
using testing::LinearGaussian;
using testing::MakeChainWithLoops;
using testing::Nsfg;

// n exact draws of N(mean, covariance) over `layout`, shifted by `shift`
// (in units of each coordinate's sd).
SampleSet GaussianSamples(const Layout& layout, const Eigen::VectorXd& mean,
                          const Eigen::MatrixXd& covariance, int n, std::uint64_t seed,
                          double shift = 0.0) {
  const int d = static_cast<int>(mean.size());
  const Eigen::MatrixXd l = Eigen::LLT<Eigen::MatrixXd>(covariance).matrixL();
  Rng rng(seed, 99);
  SampleSet s;
  s.layout = layout;
  s.samples.resize(n, d);
  Eigen::VectorXd z(d);
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < d; ++k) z[k] = rng.Normal();
    s.samples.row(i) = (mean + l * z + shift * covariance.diagonal().cwiseSqrt()).transpose();
  }
  return s;
}

TEST(BridgeSampling, LinearGaussianWithinThreeReportedErrors) {
  const LinearGaussian lg = MakeChainWithLoops();
  const SampleSet s = GaussianSamples(lg.graph.MakeLayout(), lg.mean, lg.covariance, 4000, 1);
  for (BridgeProposal proposal : {BridgeProposal::kNormal, BridgeProposal::kStudentT}) {
    BridgeSamplingOptions o;
    o.proposal = proposal;
    o.seed = 7;
    const BridgeSamplingResult r = BridgeSamplingEvidence(lg.graph, s, o);
    ASSERT_EQ(r.status, BridgeStatus::kConverged) << r.message;
    EXPECT_NEAR(r.log_evidence, lg.log_evidence, 3 * r.log_evidence_error) << r.BriefReport();
    EXPECT_GT(r.log_evidence_error, 0.0);
    EXPECT_LT(r.log_evidence_error, 0.05) << r.BriefReport();
    EXPECT_EQ(r.n1, 2000);
    EXPECT_EQ(r.n2, 2000);
    EXPECT_EQ(r.num_fit, 2000);
    EXPECT_EQ(r.num_headings, 0);
    EXPECT_EQ(r.log_truncation_mass, 0.0);
    EXPECT_GT(r.iterations, 1);
    // Exact i.i.d. draws: every row unique, no autocorrelation.
    EXPECT_EQ(r.effective_n1_unique_rows, 2000.0);
    EXPECT_GT(r.effective_n1_error, 1500.0);
  }
}

// The reported error is an honest sd: (log Z - truth) / error over 25
// independent sample sets and proposal seeds has sd near 1.
TEST(BridgeSampling, LinearGaussianErrorIsCalibratedOverTwentyFiveSeeds) {
  const LinearGaussian lg = MakeChainWithLoops();
  const Layout layout = lg.graph.MakeLayout();
  for (BridgeProposal proposal : {BridgeProposal::kNormal, BridgeProposal::kStudentT}) {
    std::vector<double> z;
    for (std::uint64_t seed = 100; seed < 125; ++seed) {
      const SampleSet s = GaussianSamples(layout, lg.mean, lg.covariance, 1000, seed);
      BridgeSamplingOptions o;
      o.proposal = proposal;
      o.seed = seed;
      const BridgeSamplingResult r = BridgeSamplingEvidence(lg.graph, s, o);
      ASSERT_EQ(r.status, BridgeStatus::kConverged) << r.message;
      z.push_back((r.log_evidence - lg.log_evidence) / r.log_evidence_error);
    }
    const Eigen::Map<const Eigen::VectorXd> zv(z.data(), z.size());
    const double mean = zv.mean();
    const double sd = std::sqrt((zv.array() - mean).square().sum() / (z.size() - 1.0));
    std::printf(
        "%s proposal: (log Z - truth) / error over %zu seeds: mean %.2f, sd "
        "%.2f\n",
        ToString(proposal), z.size(), mean, sd);
    EXPECT_GE(sd, 0.6) << ToString(proposal);
    EXPECT_LE(sd, 1.5) << ToString(proposal);
    EXPECT_LT(std::abs(mean), 3.0 * sd / std::sqrt(z.size())) << ToString(proposal);
  }
}

TEST(BridgeSampling, SameSeedSameResultOtherSeedOtherDraws) {
  const LinearGaussian lg = MakeChainWithLoops();
  const SampleSet s = GaussianSamples(lg.graph.MakeLayout(), lg.mean, lg.covariance, 600, 3);
  BridgeSamplingOptions o;
  o.seed = 11;
  const BridgeSamplingResult a = BridgeSamplingEvidence(lg.graph, s, o);
  const BridgeSamplingResult b = BridgeSamplingEvidence(lg.graph, s, o);
  EXPECT_EQ(a.log_evidence, b.log_evidence);
  EXPECT_EQ(a.log_evidence_error, b.log_evidence_error);
  o.seed = 12;
  const BridgeSamplingResult c = BridgeSamplingEvidence(lg.graph, s, o);
  EXPECT_NE(a.log_evidence, c.log_evidence);
  // The Rng overload draws from the generator it is given.
  const FlatEvaluator eval(lg.graph, s.layout);
  auto density = [&](const double* x) { return eval.LogPosterior(x); };
  Rng r1(5), r2(5);
  EXPECT_EQ(BridgeSamplingEvidence(density, s, o, &r1).log_evidence,
            BridgeSamplingEvidence(density, s, o, &r2).log_evidence);
}

// A test that can fail: samples from a shifted distribution are not from the
// posterior, and the estimate lands many reported errors from the truth.
TEST(BridgeSampling, ShiftedSamplesGiveAWrongEvidence) {
  const LinearGaussian lg = MakeChainWithLoops();
  const SampleSet s =
      GaussianSamples(lg.graph.MakeLayout(), lg.mean, lg.covariance, 4000, 1, /*shift=*/1.0);
  const BridgeSamplingResult r = BridgeSamplingEvidence(lg.graph, s, BridgeSamplingOptions());
  ASSERT_NE(r.status, BridgeStatus::kFailed) << r.message;
  EXPECT_GT(std::abs(r.log_evidence - lg.log_evidence), 10 * r.log_evidence_error)
      << r.BriefReport();
}

// A single SE(2) pose with an SE(2) prior whose heading sits at pi - 0.1:
// the samples straddle the seam (raw headings near +pi and -pi), the
// normaliser is 1, log Z = 0.
TEST(BridgeSampling, SE2PriorAcrossTheHeadingSeamHasEvidenceZero) {
  FactorGraph graph;
  graph.AddVariable({"X0", VariableKind::kPose, Space::kSE2});
  Eigen::Matrix3d cov;
  cov << 0.3, 0.05, 0.02, 0.05, 0.2, -0.03, 0.02, -0.03,
      0.09;  // heading sd 0.3
  const Pose2 mean(1.0, -2.0, kPi - 0.1);
  graph.AddFactor(FactorPtr(SE2PriorFactor::Create("X0", mean, cov)));
  const Eigen::Matrix3d l = Eigen::LLT<Eigen::Matrix3d>(cov).matrixL();
  Rng rng(4, 1);
  SampleSet s;
  s.layout = graph.MakeLayout();
  const int n = 6000;
  s.samples.resize(n, 3);
  int above = 0, below = 0;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d z(rng.Normal(), rng.Normal(), rng.Normal());
    const Pose2 x = mean.Compose(Pose2::Exp(l * z));
    s.samples.row(i) << x.x(), x.y(), x.theta();
    above += x.theta() > 2.5;
    below += x.theta() < -2.5;
  }
  ASSERT_GT(above, n / 2);
  ASSERT_GT(below, n / 10);  // the seam is crossed
  for (BridgeProposal proposal : {BridgeProposal::kNormal, BridgeProposal::kStudentT}) {
    BridgeSamplingOptions o;
    o.proposal = proposal;
    o.dof = 4;
    o.seed = 2;
    const BridgeSamplingResult r = BridgeSamplingEvidence(graph, s, o);
    ASSERT_EQ(r.status, BridgeStatus::kConverged) << r.message;
    EXPECT_EQ(r.num_headings, 1);
    EXPECT_NEAR(r.log_evidence, 0.0, 3 * r.log_evidence_error) << r.BriefReport();
    EXPECT_LT(r.log_evidence_error, 0.03) << r.BriefReport();
  }
}

// A heading so diffuse (wrapped normal, sd 1.8 rad, centred at pi - 0.2)
// that the fitted proposal puts ~10 % of its mass outside [-pi, pi): log Z
// = 0 only because g is renormalised on the domain; the correction is many
// reported errors large, so leaving it out would fail this test.
TEST(BridgeSampling, DiffuseHeadingProposalIsRenormalisedOnTheCircle) {
  const double sd = 1.8, centre = kPi - 0.2;
  auto log_density = [&](const double* x) {
    // N(x; 0.5, 1) N(y; -1, 0.5^2) WrappedNormal(theta; centre, sd).
    double wrapped = 0.0;
    for (int k = -6; k <= 6; ++k) {
      const double e = x[2] - centre + kTwoPi * k;
      wrapped += std::exp(-0.5 * e * e / (sd * sd));
    }
    return LogNormal1(x[0] - 0.5, 1.0) + LogNormal1(x[1] + 1.0, 0.5) + std::log(wrapped) -
           0.5 * kLogTwoPi - std::log(sd);
  };
  Rng rng(8, 2);
  SampleSet s;
  s.layout = Layout({{"X0", VariableKind::kPose, Space::kSE2}});
  const int n = 8000;
  s.samples.resize(n, 3);
  for (int i = 0; i < n; ++i)
    s.samples.row(i) << rng.Normal(0.5, 1.0), rng.Normal(-1.0, 0.5),
        WrapAngle(rng.Normal(centre, sd));
  BridgeSamplingOptions o;
  o.seed = 5;
  const BridgeSamplingResult r = BridgeSamplingEvidence(log_density, s, o);
  ASSERT_EQ(r.status, BridgeStatus::kConverged) << r.message;
  EXPECT_NEAR(r.log_evidence, 0.0, 3 * r.log_evidence_error) << r.BriefReport();
  EXPECT_LT(r.log_truncation_mass, -0.03);
  EXPECT_GT(std::abs(r.log_truncation_mass), 3 * r.log_evidence_error) << r.BriefReport();
  EXPECT_GT(r.proposal_attempts, r.n2);  // rejection happened
}

// Equal-weight nested-sampling rows repeat: the duplicate-row ESS sees it.
TEST(BridgeSampling, RepeatedRowsReduceTheEffectiveSize) {
  const LinearGaussian lg = MakeChainWithLoops();
  const SampleSet base = GaussianSamples(lg.graph.MakeLayout(), lg.mean, lg.covariance, 1500, 6);
  SampleSet s = base;
  s.samples.resize(4500, base.samples.cols());
  // Each row three times, in a scrambled order (as resampling leaves them).
  for (int i = 0; i < 4500; ++i) s.samples.row(i) = base.samples.row((i * 7919) % 1500);
  const BridgeSamplingResult r = BridgeSamplingEvidence(lg.graph, s, BridgeSamplingOptions());
  ASSERT_EQ(r.status, BridgeStatus::kConverged) << r.message;
  EXPECT_LT(r.effective_n1_unique_rows, 0.5 * r.n1);
  EXPECT_LE(r.effective_n1_error, r.effective_n1_unique_rows);
  EXPECT_NEAR(r.log_evidence, lg.log_evidence, 3 * r.log_evidence_error) << r.BriefReport();
}

// Nested sampling's equal-weight output resamples its points with
// replacement. 3000 rows resampled from 1000 exact draws repeat each draw ~3
// times (duplicate-row ESS ~ N / 4 per half); with that ESS in the error,
// (log Z - truth) / error over 25 seeds still has sd near 1.
TEST(BridgeSampling, ResampledRowsErrorIsCalibratedOverTwentyFiveSeeds) {
  const LinearGaussian lg = MakeChainWithLoops();
  const Layout layout = lg.graph.MakeLayout();
  std::vector<double> z;
  double ess_fraction = 0.0;
  for (std::uint64_t seed = 200; seed < 225; ++seed) {
    const SampleSet base = GaussianSamples(layout, lg.mean, lg.covariance, 1000, seed);
    SampleSet s = base;
    s.samples.resize(3000, base.samples.cols());
    Rng pick(seed, 5);
    for (int i = 0; i < 3000; ++i) s.samples.row(i) = base.samples.row(pick.UniformInt(1000));
    BridgeSamplingOptions o;
    o.seed = seed;
    const BridgeSamplingResult r = BridgeSamplingEvidence(lg.graph, s, o);
    ASSERT_EQ(r.status, BridgeStatus::kConverged) << r.message;
    z.push_back((r.log_evidence - lg.log_evidence) / r.log_evidence_error);
    ess_fraction += r.effective_n1_error / r.n1 / 25.0;
  }
  const Eigen::Map<const Eigen::VectorXd> zv(z.data(), z.size());
  const double mean = zv.mean();
  const double sd = std::sqrt((zv.array() - mean).square().sum() / (z.size() - 1.0));
  std::printf(
      "resampled rows: effective N1 / N1 %.2f; (log Z - truth) / error: mean "
      "%.2f, sd %.2f\n",
      ess_fraction, mean, sd);
  EXPECT_LT(ess_fraction, 0.4);
  EXPECT_GE(sd, 0.6);
  EXPECT_LE(sd, 1.5);
  EXPECT_LT(std::abs(mean), 3.0 * sd / std::sqrt(z.size()));
}

TEST(BridgeSampling, HittingMaxIterationsIsReported) {
  const LinearGaussian lg = MakeChainWithLoops();
  const SampleSet s = GaussianSamples(lg.graph.MakeLayout(), lg.mean, lg.covariance, 600, 3);
  BridgeSamplingOptions o;
  o.max_iterations = 1;
  const BridgeSamplingResult r = BridgeSamplingEvidence(lg.graph, s, o);
  EXPECT_EQ(r.status, BridgeStatus::kMaxIterations);
  EXPECT_FALSE(r.IsUsable());
  EXPECT_NE(r.message.find("not converged"), std::string::npos) << r.message;
  EXPECT_EQ(r.iterations, 1);
}

TEST(BridgeSampling, OptionsAndInputsAreValidated) {
  BridgeSamplingOptions o;
  o.dof = 0;
  testing::ExpectInvalidField(o, "dof");
  o = {};
  o.tolerance = 0;
  testing::ExpectInvalidField(o, "tolerance");
  o = {};
  o.max_iterations = 0;
  testing::ExpectInvalidField(o, "max_iterations");
  o = {};
  o.num_proposal_draws = -1;
  testing::ExpectInvalidField(o, "num_proposal_draws");
  o = {};
  o.truncation_draws = 0;
  testing::ExpectInvalidField(o, "truncation_draws");
  o = {};
  o.min_truncation_mass = 0;
  testing::ExpectInvalidField(o, "min_truncation_mass");

  const LinearGaussian lg = MakeChainWithLoops();
  SampleSet s = GaussianSamples(lg.graph.MakeLayout(), lg.mean, lg.covariance, 20, 3);
  EXPECT_THROW(BridgeSamplingEvidence(lg.graph, s, BridgeSamplingOptions()),
               std::invalid_argument);  // fewer than 2 (D + 2) rows
  s = GaussianSamples(lg.graph.MakeLayout(), lg.mean, lg.covariance, 100, 3);
  s.log_weights = Eigen::VectorXd::Zero(100);
  EXPECT_THROW(BridgeSamplingEvidence(lg.graph, s, BridgeSamplingOptions()),
               std::invalid_argument);  // weighted
  FactorGraph other;
  other.AddVariable({"Q0", VariableKind::kPose, Space::kR2});
  s.log_weights.resize(0);
  EXPECT_THROW(BridgeSamplingEvidence(other, s, BridgeSamplingOptions()), std::invalid_argument);
}

// seed1 (range-only), exact target: log Z = 2.45, 0.03, -2.84 at steps 1-3
// by independent Monte Carlo (NsfgSeed1.EvidenceOfTheExactTarget, which
// allows 0.01 for its precision). Bridge sampling from NSFG's samples
// (default options, threads 2). Step 3 (14-D): NSFG's samples put the
// landmark in the true mode only, so the posterior is unimodal there, but
// X3's heading straddles +-pi (sd 3.1 rad in raw coordinates), which the
// tangent shift handles. Step 2 (11-D) is bimodal: the landmark has two
// mirror modes of equal weight (~160 apart). One normal (or t) fitted to
// both spreads over the gap; it still works here because each mode is
// wide (landmark sd ~5) and the proposal draws that land in the modes are
// enough, but the error is ten times that of step 3 (0.07 vs 0.006), and
// both proposals are checked.
TEST(BridgeSamplingSeed1, Steps2And3AgreeWithMonteCarloAndNsfg) {
  NSFG_REQUIRE_SHARED_DATA();
  const testing::Seed1& s1 = testing::LoadSeed1();
  const double expected[] = {0, 2.45, 0.03, -2.84};
  for (int step = 2; step <= 3; ++step) {
    const FactorGraph graph = StepGraph(s1.problem.graph, s1.plan, step);
    SolverOptions so;
    so.seed = 1;
    so.threads = 2;
    const SolverResult ns = Solve(graph, so);
    ASSERT_EQ(ns.status, SolverStatus::kConverged) << ns.message;
    for (BridgeProposal proposal : {BridgeProposal::kNormal, BridgeProposal::kStudentT}) {
      BridgeSamplingOptions o;
      o.proposal = proposal;
      o.seed = 1;
      const BridgeSamplingResult r = BridgeSamplingEvidence(graph, ns.samples, o);
      ASSERT_EQ(r.status, BridgeStatus::kConverged) << r.message;
      EXPECT_NEAR(r.log_evidence, expected[step], 3 * r.log_evidence_error + 0.01)
          << "step " << step << ": " << r.BriefReport();
      EXPECT_NEAR(r.log_evidence, ns.log_evidence,
                  3 * std::hypot(r.log_evidence_error, ns.log_evidence_error))
          << "step " << step << ": " << r.BriefReport() << " vs NSFG " << ns.log_evidence;
      EXPECT_LT(r.log_evidence_error, step == 3 ? 0.03 : 0.15) << r.BriefReport();
      EXPECT_EQ(r.num_headings, step + 1);
    }
  }
}

class BridgeSamplingCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = testing::FreshTestDir("nsfg_evidence");
    const CliRun gen = Nsfg("generate range-only --seed 2 --out " + dir_ + "/ro.fg");
    ASSERT_EQ(gen.status, 0) << gen.out;
  }
  std::string dir_;
};

TEST_F(BridgeSamplingCli, PrintsLogZBesideTheSolversForAResultDirectory) {
  const CliRun solve =
      Nsfg("solve " + dir_ + "/ro.fg --step 1 --nlive 300 --seed 3 --quiet --out " + dir_ + "/run");
  ASSERT_EQ(solve.status, 0) << solve.out;
  const CliRun r = Nsfg("evidence --problem " + dir_ + "/ro.fg --step 1 --samples " + dir_ +
                        "/run --seed 4 --out " + dir_ + "/ev.json");
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("bridge sampling"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("combined sigma"), std::string::npos) << r.out;
  const nlohmann::json j = nlohmann::json::parse(testing::ReadFileText(dir_ + "/ev.json"));
  const nlohmann::json& b = j["bridge_sampling"];
  EXPECT_EQ(b["status"], "converged");
  ASSERT_TRUE(b["log_evidence"].is_number());
  ASSERT_TRUE(j["solver_evidence"]["log_evidence"].is_number());
  const double sigma = j["difference"]["combined_sigma"].get<double>();
  EXPECT_NEAR(b["log_evidence"].get<double>(), j["solver_evidence"]["log_evidence"].get<double>(),
              4 * sigma);
  EXPECT_EQ(j["problem"]["step"], 1);

  // The same samples as CSV (no solver log Z) with a Student-t proposal.
  const CliRun t = Nsfg("evidence --problem " + dir_ + "/ro.fg --step 1 --samples " + dir_ +
                        "/run/samples.csv --proposal student-t --dof 4 --json");
  ASSERT_EQ(t.status, 0) << t.out;
  const nlohmann::json jt = nlohmann::json::parse(t.out);
  EXPECT_EQ(jt["bridge_sampling"]["proposal"], "student-t");
  EXPECT_TRUE(jt["solver_evidence"].is_null());
}

TEST_F(BridgeSamplingCli, BadInputExitsTwoNamingTheField) {
  const std::string base = "evidence --problem " + dir_ + "/ro.fg --step 1 ";
  CliRun r = Nsfg(base + "--samples " + dir_ + "/missing.csv");
  EXPECT_EQ(r.status, 2) << r.out;
  {
    std::ofstream csv(dir_ + "/bad.csv");
    csv << "X0.x,X0.y\n1,2\n";
  }
  r = Nsfg(base + "--samples " + dir_ + "/bad.csv");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("bad.csv"), std::string::npos) << r.out;
  r = Nsfg(base + "--samples " + dir_ + "/bad.csv --proposal cauchy");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("--proposal"), std::string::npos) << r.out;
  r = Nsfg(base + "--samples " + dir_ + "/bad.csv --proposal student-t --dof 0");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("dof"), std::string::npos) << r.out;
  r = Nsfg("evidence --problem " + dir_ + "/ro.fg --step 99 --samples " + dir_ + "/bad.csv");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("--step"), std::string::npos) << r.out;
  r = Nsfg("evidence --problem " + dir_ + "/ro.fg");
  EXPECT_EQ(r.status, 2) << r.out;  // --samples is required
}

}  // namespace
}  // namespace nsfg
