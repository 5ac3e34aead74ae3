// nuts: a correlated 10-D linear-Gaussian graph (closed-form moments), a
// banana through the generic RunNuts entry (closed-form moments), thread
// invariance, option checks and the result record; SingleRobotRangeOnly
// seed1 step 2 (docs/MODEL.md §12.2: NUTS does not mix between the two L0
// modes); and map-laplace from the paper's initialisation over 20 seeds.
#include "solvers/nuts.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <iostream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

#include "problems/fg_io.h"
#include "problems/generators.h"
#include "problems/math.h"
#include "problems/steps.h"
#include "solvers/mcmc_diagnostics.h"
#include "solvers/solver.h"
#include "tests/common/linear_gaussian.h"
#include "tests/common/seed1.h"
#include "tests/common/test_data.h"
#include "tests/common/test_files.h"

namespace nsfg {
namespace {

using testing::LoadSeed1;
using testing::Seed1;
using testing::TrueModeFraction;

using testing::ExpectInvalidField;

using testing::LinearGaussian;
using testing::MakeChainWithLoops;

double Seconds(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

SolverOptions NutsSolverOptions(std::uint64_t seed) {
  SolverOptions o;
  o.solver = "nuts";
  o.seed = seed;
  o.threads = 2;
  o.nuts.chains = 4;
  o.nuts.tune = 1000;
  o.nuts.draws = 1000;
  return o;
}

TEST(Nuts, CorrelatedGaussianMomentsWithinMonteCarloError) {
  const auto start = std::chrono::steady_clock::now();
  const LinearGaussian lg = MakeChainWithLoops();
  const Eigen::MatrixXd& c = lg.covariance;
  const int d = 10;
  // The posterior is correlated (the loops and the prior's off-diagonal).
  double max_corr = 0.0;
  for (int i = 0; i < d; ++i)
    for (int j = 0; j < i; ++j)
      max_corr = std::max(max_corr, std::abs(c(i, j)) / std::sqrt(c(i, i) * c(j, j)));
  ASSERT_GT(max_corr, 0.5);

  const SolverOptions o = NutsSolverOptions(3);
  const SolverResult r = Solve(lg.graph, o);
  ASSERT_EQ(r.status, SolverStatus::kConverged) << r.message;
  EXPECT_EQ(r.solver, "nuts");
  EXPECT_FALSE(r.has_evidence);
  const int n = o.nuts.chains * o.nuts.draws;
  ASSERT_EQ(r.samples.size(), n);
  const auto& nd = r.diagnostics.at("nuts");
  EXPECT_EQ(nd.at("divergences").get<int>(), 0);
  const auto& conv = nd.at("convergence");
  EXPECT_LT(conv.at("max_split_rhat").get<double>(), 1.01);
  const double min_ess = conv.at("min_bulk_ess").get<double>();
  EXPECT_GT(min_ess, 400.0);
  EXPECT_EQ(r.num_calls, nd.at("num_gradients").get<std::int64_t>());
  EXPECT_GT(r.num_calls, static_cast<std::int64_t>(o.nuts.chains) * (o.nuts.tune + o.nuts.draws));
  EXPECT_EQ(nd.at("per_chain").size(), 4u);
  EXPECT_GT(nd.at("mean_accept_stat").get<double>(), 0.8);

  const Eigen::MatrixXd& s = r.samples.samples;
  const Eigen::RowVectorXd mean = s.colwise().mean();
  const Eigen::MatrixXd centered = s.rowwise() - mean;
  const Eigen::MatrixXd cov = centered.transpose() * centered / (n - 1.0);
  const std::vector<std::string> names = r.samples.layout.ColumnNames();
  for (int i = 0; i < d; ++i) {
    const double ess = conv.at("per_coordinate").at(names[i]).at("bulk_ess").get<double>();
    EXPECT_NEAR(mean[i], lg.mean[i], 4.0 * std::sqrt(c(i, i) / ess)) << names[i];
  }
  for (int i = 0; i < d; ++i)
    for (int j = 0; j < d; ++j)
      EXPECT_NEAR(cov(i, j), c(i, j),
                  4.0 * std::sqrt((c(i, i) * c(j, j) + c(i, j) * c(i, j)) / min_ess))
          << names[i] << "," << names[j];
  std::cout << "[nuts 10-D] " << r.BriefReport() << ", min bulk ESS " << min_ess << ", max R-hat "
            << conv.at("max_split_rhat") << ", mean depth " << nd.at("mean_tree_depth") << ", "
            << Seconds(start) << " s\n";
}

TEST(Nuts, BananaMomentsWithinMonteCarloError) {
  // x1 ~ N(0.5, 1), x2 | x1 ~ N(x1^2 - 1, 1): E x2 = 0.25,
  // Var x1 = 1, Var x2 = Var(x1^2) + 1 = (4 mu^2 + 2) + 1 = 4,
  // Cov(x1, x2) = 2 mu = 1. target_accept 0.95: at the paper's 0.9 the
  // curved tails (|x1| > 2) are slightly undersampled (Var x2 about 5 % low
  // in 80000 draws; 0.95 and 0.99 are unbiased there), the known NUTS
  // behaviour on strongly curved targets, not a bug.
  NutsProblem p;
  p.dim = 2;
  p.log_density = [](const double* x, double* g) {
    const double a = x[0] - 0.5, b = x[1] - (x[0] * x[0] - 1.0);
    g[0] = -a + b * 2.0 * x[0];
    g[1] = -b;
    return -0.5 * a * a - 0.5 * b * b;
  };
  p.initial_point = [](int, Rng* rng, double* x) {
    x[0] = 2.0 * rng->Normal();
    x[1] = 2.0 * rng->Normal();
  };
  NutsOptions o;
  o.chains = 4;
  o.tune = 1000;
  o.draws = 2000;
  o.target_accept = 0.95;
  const NutsResult r = RunNuts(p, o, 17, 2);
  ASSERT_TRUE(r.ok) << r.message;
  std::vector<Eigen::MatrixXd> draws;
  Eigen::MatrixXd all(o.chains * o.draws, 2);
  int divergences = 0;
  for (int c = 0; c < o.chains; ++c) {
    draws.push_back(r.chains[c].draws);
    all.middleRows(c * o.draws, o.draws) = r.chains[c].draws;
    divergences += r.chains[c].divergences;
  }
  const ChainDiagnostics diag = DiagnoseChains(draws);
  EXPECT_LT(diag.max_split_rhat, 1.01);
  EXPECT_LE(divergences, 0.005 * o.chains * o.draws);
  const Eigen::RowVectorXd mean = all.colwise().mean();
  const Eigen::MatrixXd centered = all.rowwise() - mean;
  const Eigen::MatrixXd cov = centered.transpose() * centered / (all.rows() - 1.0);
  EXPECT_NEAR(mean[0], 0.5, 4.0 * std::sqrt(1.0 / diag.bulk_ess[0]));
  EXPECT_NEAR(mean[1], 0.25, 4.0 * std::sqrt(4.0 / diag.bulk_ess[1]));
  // Variance errors: sd of a sample variance ~ sqrt(Var((x - mu)^2) / ESS);
  // (x1 - mu)^2 has variance 2, (x2 - mu2)^2 about 60 here (heavy tail),
  // (x1 - mu1)(x2 - mu2) about 10.
  const double ess = std::min(diag.min_bulk_ess, diag.min_tail_ess);
  EXPECT_NEAR(cov(0, 0), 1.0, 4.0 * std::sqrt(2.0 / ess));
  EXPECT_NEAR(cov(1, 1), 4.0, 4.0 * std::sqrt(60.0 / ess));
  EXPECT_NEAR(cov(0, 1), 1.0, 4.0 * std::sqrt(10.0 / ess));
  std::cout << "[nuts banana] mean " << mean << ", cov " << cov(0, 0) << " " << cov(1, 1) << " "
            << cov(0, 1) << ", min ESS " << ess << ", R-hat " << diag.max_split_rhat << "\n";
}

TEST(Nuts, ThreadCountDoesNotChangeResults) {
  const LinearGaussian lg = MakeChainWithLoops();
  SolverOptions o = NutsSolverOptions(5);
  o.nuts.tune = 200;
  o.nuts.draws = 100;
  o.nuts.chains = 3;
  o.threads = 1;
  const SolverResult a = Solve(lg.graph, o);
  o.threads = 2;
  const SolverResult b = Solve(lg.graph, o);
  o.threads = 8;
  const SolverResult c = Solve(lg.graph, o);
  ASSERT_EQ(a.status, SolverStatus::kConverged);
  EXPECT_TRUE(a.samples.samples == b.samples.samples);
  EXPECT_TRUE(a.samples.samples == c.samples.samples);
  EXPECT_EQ(a.num_calls, b.num_calls);
  EXPECT_EQ(a.diagnostics.at("nuts"), b.diagnostics.at("nuts"));
  o.seed = 6;
  EXPECT_FALSE(Solve(lg.graph, o).samples.samples == a.samples.samples);
}

TEST(Nuts, OptionsAreValidatedAndRecorded) {
  SolverOptions ok;
  ok.solver = "nuts";
  EXPECT_NO_THROW(ok.Validate());
  SolverOptions o = ok;
  o.nuts.chains = 0;
  ExpectInvalidField(o, "nuts.chains");
  o = ok;
  o.nuts.tune = -1;
  ExpectInvalidField(o, "nuts.tune");
  o = ok;
  o.nuts.draws = 3;
  ExpectInvalidField(o, "nuts.draws");
  o = ok;
  o.nuts.target_accept = 1.0;
  ExpectInvalidField(o, "nuts.target_accept");
  o = ok;
  o.nuts.max_tree_depth = 0;
  ExpectInvalidField(o, "nuts.max_tree_depth");
  o = ok;
  o.nuts.init = "zeros";
  ExpectInvalidField(o, "nuts.init");
  o = ok;
  o.nuts.init = "values";
  ExpectInvalidField(o, "nuts.initial_values");
  // Defaults as documented (paper: tune 2000, draws 500, 0.9, depth 10).
  const nlohmann::json j = ok.ToJson();
  EXPECT_EQ(j.at("nuts").at("tune"), 2000);
  EXPECT_EQ(j.at("nuts").at("draws"), 500);
  EXPECT_EQ(j.at("nuts").at("target_accept"), 0.9);
  EXPECT_EQ(j.at("nuts").at("max_tree_depth"), 10);
  EXPECT_EQ(j.at("nuts").at("chains"), 4);
  // Only the fields the solver uses.
  EXPECT_FALSE(j.contains("nlive"));
  EXPECT_FALSE(j.contains("smc"));
  SolverOptions ml;
  ml.solver = "map-laplace";
  EXPECT_FALSE(ml.ToJson().contains("nlive"));
  EXPECT_TRUE(ml.ToJson().contains("map_laplace"));
  SolverOptions smc;
  smc.solver = "smc";
  EXPECT_FALSE(smc.ToJson().contains("walks"));
  SolverOptions ns;
  EXPECT_TRUE(ns.ToJson().contains("nlive"));
  EXPECT_FALSE(ns.ToJson().contains("nuts"));
  // The nuts fields are only checked for solver nuts.
  SolverOptions other;
  other.nuts.chains = 0;
  EXPECT_NO_THROW(other.Validate());
}

TEST(Nuts, InitialValuesAreUsedAndRecorded) {
  const LinearGaussian lg = MakeChainWithLoops();
  SolverOptions o = NutsSolverOptions(1);
  o.nuts.tune = 100;
  o.nuts.draws = 50;
  o.nuts.chains = 2;
  o.nuts.init = "values";
  o.nuts.initial_values = lg.graph.MakeLayout().Unflatten(lg.mean);
  const SolverResult r = Solve(lg.graph, o);
  ASSERT_EQ(r.status, SolverStatus::kConverged);
  EXPECT_EQ(r.diagnostics.at("init"), "values");
  EXPECT_TRUE(r.diagnostics.at("init_from_values").get<bool>());
}

// ---------------------------------------------------------------------------
// SingleRobotRangeOnly seed1.

// docs/MODEL.md §12.2: at step 2 the posterior of L0 is bimodal, ~50/50
// between the truth (0, 0) and its mirror (160, 0) (NSFG), and the paper's
// NUTS put all its samples in one mode. With overdispersed starts (a draw of
// the tree prior per chain, the default) our chains land in both modes, but
// no chain ever crosses between them: NUTS does not mix, and split-R-hat on
// L0.x flags it (R-hat >> 1.1). With all chains started in one basin (as
// PyMC's jittered common start) R-hat cannot see the missing mode:
// CommonStartStaysInOneModeAndRhatCannotSeeIt.
TEST(NutsSeed1, StepTwoDoesNotMixBetweenTheMirrorModesAndRhatFlagsIt) {
  NSFG_REQUIRE_SHARED_DATA();
  const auto start = std::chrono::steady_clock::now();
  const Seed1& s = LoadSeed1();
  const FactorGraph g = StepGraph(s.problem.graph, s.plan, 2);
  SolverOptions o;
  o.solver = "nuts";
  o.seed = 1;
  o.threads = 2;
  o.nuts.chains = 8;
  o.nuts.tune = 1000;
  const SolverResult r = Solve(g, o);
  ASSERT_EQ(r.status, SolverStatus::kConverged) << r.message;
  const int l0 = r.samples.layout.OffsetOf("L0");
  const int n = o.nuts.draws;
  int in_true = 0, in_mirror = 0;
  std::ostringstream fractions;
  for (int c = 0; c < o.nuts.chains; ++c) {
    const Eigen::MatrixXd ch = r.samples.samples.middleRows(c * n, n);
    // Draws within 40 of the truth (0, 0) and of the mirror point (160, 0).
    int near_true = 0, near_mirror = 0;
    for (int i = 0; i < n; ++i) {
      near_true += std::hypot(ch(i, l0), ch(i, l0 + 1)) < 40.0;
      near_mirror += std::hypot(ch(i, l0) - 160.0, ch(i, l0 + 1)) < 40.0;
    }
    fractions << static_cast<double>(near_true) / n << "/" << static_cast<double>(near_mirror) / n
              << " ";
    // No chain visits both modes.
    EXPECT_TRUE(near_true == 0 || near_mirror == 0)
        << "chain " << c << " mixes: " << near_true << " true, " << near_mirror << " mirror";
    // Each chain is (almost) entirely in its one mode.
    EXPECT_GT(std::max(near_true, near_mirror), 0.95 * n) << "chain " << c;
    in_true += near_true > near_mirror;
    in_mirror += near_mirror > near_true;
  }
  const auto& conv = r.diagnostics.at("nuts").at("convergence");
  const double rhat_l0x = conv.at("per_coordinate").at("L0.x").at("split_rhat").get<double>();
  std::cout << "[nuts seed1 step 2] per-chain fractions true/mirror " << fractions.str()
            << "; R-hat(L0.x) " << rhat_l0x << ", max R-hat " << conv.at("max_split_rhat") << ", "
            << r.BriefReport() << ", " << Seconds(start) << " s\n";
  // With 8 tree-prior starts both modes are reached (this seed: see the
  // printed fractions), so R-hat flags the non-mixing.
  ASSERT_GT(in_true, 0);
  ASSERT_GT(in_mirror, 0);
  EXPECT_GT(rhat_l0x, 1.1);
  EXPECT_GT(conv.at("max_split_rhat").get<double>(), 1.1);
}

// The paper's situation: every chain starts in one basin (PyMC's jittered
// common start; here the ground truth as a study start). Then no chain finds
// the mirror mode, R-hat cannot see the missing mode (it compares chains
// that agree), and the pooled mode weight is ~1 instead of NSFG's ~0.5.
TEST(NutsSeed1, CommonStartStaysInOneModeAndRhatCannotSeeIt) {
  NSFG_REQUIRE_SHARED_DATA();
  const Seed1& s = LoadSeed1();
  const FactorGraph g = StepGraph(s.problem.graph, s.plan, 2);
  SolverOptions o;
  o.solver = "nuts";
  o.seed = 2;
  o.threads = 2;
  o.nuts.chains = 4;
  o.nuts.tune = 1000;
  o.nuts.init = "values";
  o.nuts.initial_values = s.problem.ground_truth;
  const SolverResult r = Solve(g, o);
  ASSERT_EQ(r.status, SolverStatus::kConverged) << r.message;
  const int l0 = r.samples.layout.OffsetOf("L0");
  const double pooled = TrueModeFraction(r.samples.samples, l0);
  const auto& conv = r.diagnostics.at("nuts").at("convergence");
  const double rhat_l0x = conv.at("per_coordinate").at("L0.x").at("split_rhat").get<double>();
  std::cout << "[nuts seed1 step 2, common start] pooled true-mode fraction " << pooled
            << " (NSFG ~0.5), R-hat(L0.x) " << rhat_l0x << "\n";
  // No draw near the mirror point (160, 0), and (almost) all within 40 of
  // the truth: with the Jet gradient every draw was, with the closed-form
  // gradient (the same up to rounding, which the warm-up amplifies into
  // other trajectories) one of the 2000 falls outside the 40 radius.
  int near_mirror = 0;
  for (int i = 0; i < r.samples.samples.rows(); ++i)
    near_mirror +=
        std::hypot(r.samples.samples(i, l0) - 160.0, r.samples.samples(i, l0 + 1)) < 40.0;
  EXPECT_EQ(near_mirror, 0);
  EXPECT_GT(pooled, 0.99);
  EXPECT_LT(rhat_l0x, 1.05);
}

// map-laplace from the paper's initialisation (dead reckoning from the root
// prior, the landmark on a seeded random point of its first range circle)
// lands in the mirrored mode for some seeds (docs/MODEL.md §12.2: the shipped
// GTSAM MAP is in the spurious mode).
TEST(MapLaplaceSeed1, DeadReckoningInitFallsIntoTheMirrorForSomeSeeds) {
  NSFG_REQUIRE_SHARED_DATA();
  const Seed1& s = LoadSeed1();
  for (int step : {2, 3}) {
    const FactorGraph g = StepGraph(s.problem.graph, s.plan, step);
    int mirrored = 0;
    std::ostringstream where;
    for (int seed = 1; seed <= 20; ++seed) {
      SolverOptions o;
      o.solver = "map-laplace";
      o.seed = seed;
      o.map_laplace.num_samples = 0;
      const SolverResult r = Solve(g, o);
      ASSERT_NE(r.status, SolverStatus::kFailed) << r.message;
      const std::vector<double> map = r.diagnostics.at("map").get<std::vector<double>>();
      const int l0 = g.MakeLayout().OffsetOf("L0");
      const bool truth = std::hypot(map[l0], map[l0 + 1]) < 40.0;
      mirrored += !truth;
      where << "(" << std::round(map[l0]) << "," << std::round(map[l0 + 1]) << ") ";
    }
    std::cout << "[map-laplace seed1 step " << step << "] " << mirrored
              << "/20 seeds away from the true L0: " << where.str() << "\n";
    EXPECT_GT(mirrored, 0) << step;
    EXPECT_LT(mirrored, 20) << step;
  }
}

// The sensor network has no prior that roots a spanning tree (its anchors
// are not variables), so map-laplace and nuts start from uniform draws in
// the box. The best MAP must be at least as probable as every sample of the
// NS(UnifPr) reference, and NUTS must run with its diagnostics.
TEST(SensorNetwork, BoxInitialisationLetsMapLaplaceAndNutsRun) {
  const Problem problem = GenerateSensorNetwork(SensorNetworkOptions{}, 0);
  const FactorGraph& graph = problem.graph;
  SolverOptions base;
  base.seed = 5;
  base.threads = 2;
  base.box = {-1.2, 1.8, -1.2, 1.8};

  SolverOptions tree = base;
  tree.solver = "nuts";
  bool refused = false;  // tree-prior init: there is no tree
  try {
    refused = Solve(graph, tree).status == SolverStatus::kFailed;
  } catch (const std::exception&) {
    refused = true;
  }
  EXPECT_TRUE(refused);

  SolverOptions ns = base;
  ns.solver = "ns-uniform";
  ns.nested.nlive = 500;
  ns.nested.dlogz = 0.1;
  const SolverResult ref = Solve(graph, ns);
  ASSERT_NE(ref.status, SolverStatus::kFailed) << ref.message;
  const FlatEvaluator evaluator(graph, ref.samples.layout);
  double best_sample = -std::numeric_limits<double>::infinity();
  for (int i = 0; i < ref.samples.size(); ++i) {
    const Eigen::VectorXd row = ref.samples.samples.row(i);
    best_sample = std::max(best_sample, evaluator.LogPosterior(row.data()));
  }

  SolverOptions map = base;
  map.solver = "map-laplace";
  map.map_laplace.init = "box";
  map.map_laplace.num_starts = 10;
  const SolverResult m = Solve(graph, map);
  ASSERT_EQ(m.status, SolverStatus::kConverged) << m.message;
  EXPECT_EQ(m.diagnostics["init"], "box");
  EXPECT_GE(m.diagnostics["log_posterior_at_map"].get<double>(), best_sample - 1e-6);

  SolverOptions nuts = base;
  nuts.solver = "nuts";
  nuts.nuts.init = "box";
  nuts.nuts.tune = 500;
  nuts.nuts.draws = 300;
  const SolverResult n = Solve(graph, nuts);
  ASSERT_EQ(n.status, SolverStatus::kConverged) << n.message;
  EXPECT_EQ(n.samples.size(), 4 * 300);
  EXPECT_EQ(n.diagnostics["init"], "box");
  EXPECT_TRUE(n.diagnostics["nuts"]["convergence"]["max_split_rhat"].is_number());
}

}  // namespace
}  // namespace nsfg
