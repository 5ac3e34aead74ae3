// Hybrid NSFG (solvers/tree_split.h UnreachedPrior): variables the spanning
// tree cannot reach get a box or Gaussian prior, every non-tree factor is in
// the likelihood. Checked against a closed-form evidence (Gaussian prior on
// a component without a prior) and against NS(UnifPr) with the same box on
// sensor networks (the authors' file and generated seeds 0-9): log Z within
// 3 combined sigmas after adding the box's log volumes, and C2ST within the
// floor (two independent NS(UnifPr) runs) + 3 binomial sd.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "metrics/c2st.h"
#include "problems/factors.h"
#include "problems/fg_io.h"
#include "problems/generators.h"
#include "problems/linear_gaussian.h"
#include "problems/math.h"
#include "solvers/solver.h"
#include "tests/common/run_nsfg.h"
#include "tests/common/test_data.h"
#include "tests/common/test_files.h"

namespace nsfg {
namespace {

const UniformBox kSensorBox{-1.2, 1.8, -1.2, 1.8};  // the authors' (docs/MODEL.md §5)

FactorGraph SensorNetwork(int seed) {
  return GenerateSensorNetwork(SensorNetworkOptions{}, seed).graph;
}

TEST(HybridPrior, SplitListsTheVariablesTheTreeCannotReach) {
  // Seed 0 leaves a sensor with only "unobserved" (w = 0) relations.
  const FactorGraph g = SensorNetwork(0);
  EXPECT_THROW(SplitSpanningTree(g), InputError);
  const TreeSplit s = SplitSpanningTree(g, /*allow_unreached=*/true);
  ASSERT_FALSE(s.unreached.empty());
  EXPECT_LT(s.unreached.size(), static_cast<std::size_t>(g.num_variables()));
  // Every factor on an unreached variable is a likelihood factor, and every
  // factor is either in the tree or in the likelihood, once.
  std::vector<int> seen(g.num_factors(), 0);
  for (int i : s.roots) ++seen[i];
  for (const TreeEdge& e : s.edges) ++seen[e.factor];
  for (int i : s.likelihood) ++seen[i];
  for (int i = 0; i < g.num_factors(); ++i) EXPECT_EQ(seen[i], 1) << "factor " << i;
  for (int i : s.roots)
    for (const Key& k : g.factors()[i]->keys())
      EXPECT_EQ(std::count(s.unreached.begin(), s.unreached.end(), k), 0) << k;
  for (const TreeEdge& e : s.edges)
    for (const Key& k : g.factors()[e.factor]->keys())
      EXPECT_EQ(std::count(s.unreached.begin(), s.unreached.end(), k), 0) << k;
}

TEST(HybridPrior, NoPriorAtAllIsRefusedUnlessTheBoxIsGiven) {
  FactorGraph g;
  g.AddVariable({"P0", VariableKind::kPose, Space::kR2});
  g.AddVariable({"P1", VariableKind::kPose, Space::kR2});
  g.AddFactor(std::make_shared<R2BetweenFactor>("P0", "P1", Eigen::Vector2d(1, 0), "covariance",
                                                Eigen::Matrix2d::Identity()));
  SolverOptions o;  // default box, not given
  try {
    Solve(g, o);
    FAIL() << "a graph without a prior was solved";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no prior factor"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("--box"), std::string::npos) << e.what();
  }
  o.unreached_prior = "none";
  EXPECT_THROW(Solve(g, o), InputError);
  // With the box given, every variable is on the box: NS(UnifPr)'s model.
  o.unreached_prior = "box";
  o.box = {-5, 5, -5, 5};
  o.box_given = true;
  o.nested.nlive = 200;
  o.nested.dlogz = 0.1;
  o.seed = 11;
  const SolverResult r = Solve(g, o);
  ASSERT_EQ(r.status, SolverStatus::kConverged) << r.message;
  EXPECT_EQ(r.diagnostics["prior"]["unreached_variables"], (std::vector<std::string>{"P0", "P1"}));
  EXPECT_TRUE(r.diagnostics["prior"]["tree_variables"].empty());
  EXPECT_NEAR(r.diagnostics["prior"]["unreached_prior"]["log_volume"].get<double>(),
              4 * std::log(10.0), 1e-12);
}

TEST(HybridPrior, BadPriorOptionsAreRefusedBeforeWork) {
  const FactorGraph g = SensorNetwork(0);
  SolverOptions o;
  o.unreached_prior = "gaussian";
  o.unreached_sigma = 0.0;
  EXPECT_THROW(Solve(g, o), std::invalid_argument);
  o.unreached_sigma = -1.0;
  EXPECT_THROW(Solve(g, o), std::invalid_argument);
  o.unreached_sigma = std::nan("");
  EXPECT_THROW(Solve(g, o), std::invalid_argument);
  o = SolverOptions();
  o.box = {1, 0, 0, 1};  // empty in x
  EXPECT_THROW(Solve(g, o), std::invalid_argument);
  o.box = {0, 1, 2, 2};  // empty in y
  EXPECT_THROW(Solve(g, o), std::invalid_argument);
  o = SolverOptions();
  o.unreached_prior = "uniform";
  EXPECT_THROW(Solve(g, o), std::invalid_argument);
}

// A component without a prior (P1 - P2, one relative factor) beside one with
// a prior (P0). Under the Gaussian unreached prior N(m, s^2 I) on P1 and P2
// the evidence is that of the graph with those priors added as factors:
// closed form (problems/linear_gaussian.h). The tree prior on P0 keeps its
// factor, so P0 is reached and P1, P2 are not.
TEST(HybridPrior, GaussianPriorGivesTheClosedFormEvidence) {
  const Eigen::Vector2d mean(1.0, -2.0);
  const double sigma = 1.5;
  FactorGraph g;
  for (const char* k : {"P0", "P1", "P2"}) g.AddVariable({k, VariableKind::kPose, Space::kR2});
  g.AddFactor(std::make_shared<R2PriorFactor>("P0", Eigen::Vector2d(0, 0), "covariance",
                                              0.5 * Eigen::Matrix2d::Identity()));
  g.AddFactor(std::make_shared<R2BetweenFactor>("P1", "P2", Eigen::Vector2d(2, 1), "covariance",
                                                0.3 * Eigen::Matrix2d::Identity()));
  FactorGraph with_priors = g;
  for (const char* k : {"P1", "P2"})
    with_priors.AddFactor(std::make_shared<R2PriorFactor>(
        k, mean, "covariance", sigma * sigma * Eigen::Matrix2d::Identity()));
  const double exact = ExactLinearGaussianPosterior(with_priors).log_evidence;

  SolverOptions o;
  o.unreached_prior = "gaussian";
  o.unreached_mean_x = mean.x();
  o.unreached_mean_y = mean.y();
  o.unreached_sigma = sigma;
  o.nested.nlive = 400;
  o.nested.dlogz = 0.05;
  o.seed = 17;
  const SolverResult r = Solve(g, o);
  ASSERT_EQ(r.status, SolverStatus::kConverged) << r.message;
  EXPECT_EQ(r.diagnostics["prior"]["unreached_variables"], (std::vector<std::string>{"P1", "P2"}));
  EXPECT_EQ(r.diagnostics["prior"]["tree_variables"], (std::vector<std::string>{"P0"}));
  EXPECT_EQ(r.diagnostics["prior"]["unreached_prior"]["kind"], "gaussian");
  const double sd = std::max(r.log_evidence_error, r.log_evidence_error_simulated);
  EXPECT_NEAR(r.log_evidence, exact, 3 * sd + 0.01);
  // Posterior mean of P1: closed form too.
  const GaussianTruth truth = ExactLinearGaussianPosterior(with_priors);
  const Eigen::VectorXd w = r.weighted.NormalizedWeights();
  const Eigen::VectorXd m = r.weighted.samples.transpose() * w;
  const int p1 = r.weighted.layout.OffsetOf("P1");
  const int t1 = truth.layout.OffsetOf("P1");
  for (int j = 0; j < 2; ++j)
    EXPECT_NEAR(m[p1 + j], truth.mean[t1 + j],
                4 * std::sqrt(truth.covariance(t1 + j, t1 + j) / 200));
}

// Hybrid NSFG against NS(UnifPr) with the same box on one sensor network.
struct Agreement {
  std::size_t num_unreached = 0;
  double hybrid = 0, hybrid_error = 0, uniform = 0, uniform_error = 0;
  double sigmas = 0;  // |difference| / combined error
  double c2st = 0, c2st_floor = 0, c2st_threshold = 0;
};

double Sd(const SolverResult& r) {
  return std::max(r.log_evidence_error, r.log_evidence_error_simulated);
}

Agreement CompareWithNsUniform(const FactorGraph& g, std::uint64_t seed, const std::string& name) {
  SolverOptions base;
  base.box = kSensorBox;
  base.box_given = true;
  base.nested.nlive = 300;
  base.nested.dlogz = 0.1;
  SolverOptions hybrid = base, uniform = base;
  hybrid.solver = "nsfg";
  hybrid.seed = seed;
  uniform.solver = "ns-uniform";
  uniform.seed = seed + 1000;
  SolverOptions uniform2 = uniform;
  uniform2.seed = seed + 2000;
  const SolverResult h = Solve(g, hybrid), u = Solve(g, uniform), u2 = Solve(g, uniform2);
  EXPECT_EQ(h.status, SolverStatus::kConverged) << name << ": " << h.message;
  EXPECT_EQ(u.status, SolverStatus::kConverged) << name << ": " << u.message;
  EXPECT_EQ(u2.status, SolverStatus::kConverged) << name << ": " << u2.message;
  Agreement a;
  a.num_unreached = h.diagnostics["prior"]["unreached_variables"].size();
  const double hybrid_volume =
      a.num_unreached ? h.diagnostics["prior"]["unreached_prior"]["log_volume"].get<double>() : 0.0;
  // Both become log of the integral of prod_f f over x_U in the box.
  a.hybrid = h.log_evidence + hybrid_volume;
  a.uniform = u.log_evidence + u.diagnostics["box_log_volume"].get<double>();
  a.hybrid_error = Sd(h);
  a.uniform_error = Sd(u);
  a.sigmas = std::abs(a.hybrid - a.uniform) / std::hypot(a.hybrid_error, a.uniform_error);
  C2stOptions c;
  c.seed = seed + 3000;
  c.max_samples_per_class = 500;
  const C2stResult candidate = C2st(h.samples.samples, u.samples.samples, u.samples.layout, c);
  const C2stResult floor = C2st(u2.samples.samples, u.samples.samples, u.samples.layout, c);
  a.c2st = candidate.accuracy;
  a.c2st_floor = floor.accuracy;
  a.c2st_threshold = std::max(0.5, floor.accuracy) + 3 * candidate.binomial_sd;
  std::cout << "[hybrid vs ns-uniform] " << name << ": unreached " << a.num_unreached
            << ", log Z + log V: hybrid " << a.hybrid << " +- " << a.hybrid_error << ", ns-uniform "
            << a.uniform << " +- " << a.uniform_error << " (" << a.sigmas << " sigma); C2ST "
            << a.c2st << " (floor " << a.c2st_floor << ", threshold " << a.c2st_threshold << ", "
            << candidate.samples_per_class << " rows per class)\n";
  return a;
}

void ExpectAgreement(const Agreement& a, const std::string& name) {
  EXPECT_LE(a.sigmas, 3.0) << name << ": hybrid " << a.hybrid << " +- " << a.hybrid_error
                           << ", ns-uniform " << a.uniform << " +- " << a.uniform_error;
  EXPECT_LE(a.c2st, a.c2st_threshold) << name << ": floor " << a.c2st_floor;
}

TEST(HybridPrior, AgreesWithNsUniformOnTheAuthorsSensorNetwork) {
  NSFG_REQUIRE_SHARED_DATA();
  const Problem p = ReadFgFile(testing::SharedData("SensorNetworkLocalization/factor_graph.fg"));
  const Agreement a = CompareWithNsUniform(p.graph, 41, "authors' file");
  EXPECT_EQ(a.num_unreached, 0u);  // every sensor is reached there
  ExpectAgreement(a, "authors' file");
}

TEST(HybridPrior, AgreesWithNsUniformOnGeneratedSensorNetworks) {
  int hybrid_cases = 0;
  for (int s = 0; s <= 9; ++s) {
    const std::string name = "sensor-network seed " + std::to_string(s);
    const Agreement a = CompareWithNsUniform(SensorNetwork(s), 101 + 7 * s, name);
    if (a.num_unreached > 0) ++hybrid_cases;
    ExpectAgreement(a, name);
  }
  EXPECT_GE(hybrid_cases, 1);  // seed 0 at least
}

// `nsfg solve`: result.json names the priors; bad prior options exit 2.
TEST(HybridPriorCli, ResultSaysWhichVariablesGotWhichPrior) {
  const std::string dir = ::testing::TempDir() + "/nsfg_hybrid_cli";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  ASSERT_EQ(testing::Nsfg("generate sensor-network --seed 0 --out " + dir + "/sn.fg").status, 0);
  const testing::CliRun r =
      testing::Nsfg("solve " + dir + "/sn.fg --box -1.2,1.8,-1.2,1.8 --nlive 150 " +
                    "--dlogz 0.5 --seed 3 --out " + dir + "/run");
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("nsfg: hybrid prior: 1 variable(s)"), std::string::npos) << r.out;
  const nlohmann::json j = nlohmann::json::parse(testing::ReadFileText(dir + "/run/result.json"));
  const nlohmann::json& prior = j["diagnostics"]["prior"];
  EXPECT_TRUE(prior["hybrid"].get<bool>());
  EXPECT_EQ(prior["unreached_variables"].size(), 1u);
  EXPECT_EQ(prior["tree_variables"].size(), 3u);
  EXPECT_EQ(prior["unreached_prior"]["kind"], "box");
  EXPECT_NEAR(prior["unreached_prior"]["log_volume"].get<double>(), 2 * std::log(3.0), 1e-12);
  EXPECT_EQ(j["options"]["unreached_prior"], "box");
  EXPECT_EQ(j["options"]["box"]["x_min"], -1.2);

  for (const std::string args : {"--unreached-prior gaussian --unreached-sigma 0",
                                 "--unreached-prior gaussian --unreached-sigma -2",
                                 "--unreached-prior gaussian --unreached-mean 1",
                                 "--unreached-prior flat", "--box 1,0,0,1", "--box 0,1,3,3"}) {
    const testing::CliRun bad =
        testing::Nsfg("solve " + dir + "/sn.fg --quiet --out " + dir + "/bad " + args);
    EXPECT_EQ(bad.status, 2) << args << ": " << bad.out;
    EXPECT_EQ(bad.out.rfind("nsfg: ", 0), 0u) << args << ": " << bad.out;
  }
  EXPECT_FALSE(std::filesystem::exists(dir + "/bad/result.json"));
  // "none" restores the refusal of plain Algorithm 1.
  const testing::CliRun none = testing::Nsfg(
      "solve " + dir + "/sn.fg --quiet --unreached-prior none --out " + dir + "/none");
  EXPECT_EQ(none.status, 2) << none.out;
  EXPECT_NE(none.out.find("cannot be reached"), std::string::npos) << none.out;
}

}  // namespace
}  // namespace nsfg
