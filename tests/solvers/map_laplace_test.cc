// map-laplace: exact on linear-Gaussian graphs (MAP, covariance, evidence),
// dead reckoning as good as a ground-truth start on a pose graph, the
// bimodal range-only posterior (MAP lands in either mirror mode), the
// rank-deficient fallback and option validation.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <iostream>
#include <string>

#include "problems/factors.h"
#include "problems/fg_io.h"
#include "problems/random.h"
#include "problems/steps.h"
#include "solvers/solver.h"
#include "tests/common/linear_gaussian.h"
#include "tests/common/test_data.h"
#include "tests/common/test_files.h"

namespace nsfg {
namespace {

using testing::ExpectInvalidField;

using testing::LinearGaussian;
using testing::MakeChainWithLoops;

SolverOptions MapOptions(std::uint64_t seed = 0) {
  SolverOptions o;
  o.solver = "map-laplace";
  o.seed = seed;
  return o;
}

Eigen::VectorXd Map(const SolverResult& r) {
  const std::vector<double> v = r.diagnostics.at("map").get<std::vector<double>>();
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<long>(v.size()));
}

TEST(MapLaplace, LinearGaussianIsExact) {
  const LinearGaussian lg = MakeChainWithLoops();
  SolverOptions o = MapOptions(1);
  o.map_laplace.num_samples = 20000;
  const SolverResult r = Solve(lg.graph, o);
  ASSERT_EQ(r.status, SolverStatus::kConverged) << r.message;
  EXPECT_EQ(r.solver, "map-laplace");
  EXPECT_EQ(r.diagnostics.at("covariance_method"), "ceres");
  const Eigen::VectorXd map = Map(r);
  const int d = static_cast<int>(lg.mean.size());
  ASSERT_EQ(map.size(), d);
  for (int i = 0; i < d; ++i) EXPECT_NEAR(map[i], lg.mean[i], 1e-8) << i;
  const std::vector<double> cov = r.diagnostics.at("covariance").get<std::vector<double>>();
  ASSERT_EQ(static_cast<int>(cov.size()), d * d);
  for (int i = 0; i < d; ++i)
    for (int j = 0; j < d; ++j)
      EXPECT_NEAR(cov[i * d + j], lg.covariance(i, j), 1e-8) << i << "," << j;
  ASSERT_TRUE(r.has_evidence);
  EXPECT_NEAR(r.log_evidence, lg.log_evidence, 1e-6);
  // The samples carry the Gaussian (Monte-Carlo tolerance, 5 standard errors).
  ASSERT_EQ(r.samples.size(), 20000);
  const Eigen::VectorXd mean = r.samples.samples.colwise().mean();
  for (int i = 0; i < d; ++i)
    EXPECT_NEAR(mean[i], lg.mean[i], 5 * std::sqrt(lg.covariance(i, i) / 20000)) << i;
}

TEST(MapLaplace, Se2PriorCovarianceIsInTheRightPlusTangentSpace) {
  // X = P Exp(d), d ~ N(0, Sigma): the MAP is P, the tangent covariance is
  // Sigma exactly, and log Z = 0 (a normalised prior; log J(0) = 0). The
  // heading near pi exercises wrapping.
  FactorGraph g;
  g.AddVariable({"X0", VariableKind::kPose, Space::kSE2});
  Eigen::Matrix3d c;
  c << 0.5, 0.1, 0.02, 0.1, 0.3, -0.01, 0.02, -0.01, 0.04;
  const Pose2 mean(3.0, -1.0, 3.1);
  g.AddFactor(std::shared_ptr<const Factor>(SE2PriorFactor::Create("X0", mean, c)));
  SolverOptions o = MapOptions(6);
  o.map_laplace.num_samples = 20000;
  const SolverResult r = Solve(g, o);
  ASSERT_EQ(r.status, SolverStatus::kConverged) << r.message;
  const Eigen::VectorXd map = Map(r);
  EXPECT_NEAR(map[0], 3.0, 1e-8);
  EXPECT_NEAR(map[1], -1.0, 1e-8);
  EXPECT_NEAR(WrapAngle(map[2] - 3.1), 0.0, 1e-8);
  const std::vector<double> cov = r.diagnostics.at("covariance").get<std::vector<double>>();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) EXPECT_NEAR(cov[3 * i + j], c(i, j), 1e-8) << i << "," << j;
  ASSERT_TRUE(r.has_evidence);
  EXPECT_NEAR(r.log_evidence, 0.0, 1e-8);
  // Samples: Log(P^-1 X) has mean ~0 and covariance ~Sigma.
  Eigen::MatrixXd d(r.samples.size(), 3);
  for (int n = 0; n < r.samples.size(); ++n)
    d.row(n) = Pose2(r.samples.samples(n, 0), r.samples.samples(n, 1), r.samples.samples(n, 2))
                   .Minus(mean)
                   .transpose();
  const Eigen::RowVector3d m = d.colwise().mean();
  const Eigen::MatrixXd centered = d.rowwise() - m;
  const Eigen::Matrix3d sample_cov = centered.transpose() * centered / (d.rows() - 1);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(m[i], 0.0, 5 * std::sqrt(c(i, i) / d.rows())) << i;
    EXPECT_NEAR(sample_cov(i, i), c(i, i), 5 * c(i, i) * std::sqrt(2.0 / d.rows())) << i;
  }
}

TEST(MapLaplace, PoseGraphDeadReckoningMatchesGroundTruthStart) {
  NSFG_REQUIRE_SHARED_DATA();
  const std::string path = testing::SharedData(
      "PoseGraphs/test_0/"
      "simEnvironment_grid2x2_rowCorner1_colCorner1_cellScale200_rangeProb05_"
      "rangeRadius40_"
      "falseRangeProb00_outlierProb00_loopClosureProb10_loopClosureRadius9999_"
      "falseLoopClosureProb00_timestep9.fg");
  const Problem p = ReadFgFile(path);
  SolverOptions dr = MapOptions(2);
  dr.map_laplace.num_samples = 100;
  const SolverResult a = Solve(p.graph, dr);
  ASSERT_EQ(a.status, SolverStatus::kConverged) << a.message;
  SolverOptions gt = dr;
  gt.map_laplace.init = "values";
  gt.map_laplace.initial_values = p.ground_truth;
  const SolverResult b = Solve(p.graph, gt);
  ASSERT_EQ(b.status, SolverStatus::kConverged) << b.message;
  EXPECT_TRUE(b.diagnostics.at("init_from_values").get<bool>());
  const double cost_dr = a.diagnostics.at("final_cost").get<double>();
  const double cost_gt = b.diagnostics.at("final_cost").get<double>();
  std::cout << "[ costs ] dead reckoning " << cost_dr << ", ground-truth start " << cost_gt << "\n";
  EXPECT_LE(cost_dr, cost_gt * (1 + 1e-6) + 1e-12)
      << a.diagnostics.at("ceres_report") << " vs " << b.diagnostics.at("ceres_report");
  EXPECT_TRUE(a.has_evidence);
  EXPECT_TRUE(std::isfinite(a.log_evidence));
  EXPECT_TRUE(a.samples.samples.allFinite());

  // The file's measurements are noise-free (both costs ~0), so repeat with
  // seeded noise on every relative measurement: a non-trivial optimum.
  FactorGraph noisy;
  for (const Variable& v : p.graph.variables()) noisy.AddVariable(v);
  Rng rng(11);
  for (const FactorPtr& f : p.graph.factors()) {
    if (const auto* b = dynamic_cast<const SE2BetweenFactor*>(f.get())) {
      const Pose2& m = b->measured();
      const Eigen::Vector3d z(m.x() + rng.Normal(0, 1.0), m.y() + rng.Normal(0, 1.0),
                              m.theta() + rng.Normal(0, 0.05));
      noisy.AddFactor(std::make_shared<SE2BetweenFactor>(f->keys()[0], f->keys()[1], z,
                                                         b->noise().covariance()));
    } else {
      noisy.AddFactor(f);
    }
  }
  const SolverResult c = Solve(noisy, dr);
  const SolverResult d = Solve(noisy, gt);
  ASSERT_EQ(c.status, SolverStatus::kConverged) << c.message;
  ASSERT_EQ(d.status, SolverStatus::kConverged) << d.message;
  const double noisy_dr = c.diagnostics.at("final_cost").get<double>();
  const double noisy_gt = d.diagnostics.at("final_cost").get<double>();
  std::cout << "[ costs ] noisy: dead reckoning " << noisy_dr << ", ground-truth start " << noisy_gt
            << "\n";
  EXPECT_GT(noisy_gt, 1.0);
  EXPECT_LE(noisy_dr, noisy_gt * (1 + 1e-6));
  EXPECT_TRUE(c.has_evidence);
  EXPECT_EQ(c.diagnostics.at("covariance_method"), "ceres");
}

TEST(MapLaplace, RangeOnlyStepTwoIsBimodal) {
  NSFG_REQUIRE_SHARED_DATA();
  const Problem p = ReadFgFile(testing::SharedData("SingleRobotRangeOnly/seed1/factor_graph.fg"));
  const StepPlan plan = PlanSteps(p.graph);
  const FactorGraph g = StepGraph(p.graph, plan, 2);
  const Layout layout = g.MakeLayout();
  const int l0 = layout.OffsetOf("L0");
  int truth = 0, mirror = 0, other = 0;
  for (int seed = 0; seed < 20; ++seed) {
    SolverOptions o = MapOptions(1000 + seed);
    o.map_laplace.init = "tree-prior";
    o.map_laplace.num_samples = 10;
    const SolverResult r = Solve(g, o);
    if (r.status != SolverStatus::kConverged) {
      ++other;
      continue;
    }
    const Eigen::VectorXd map = Map(r);
    const Eigen::Vector2d l(map[l0], map[l0 + 1]);
    if ((l - Eigen::Vector2d(0, 0)).norm() < 20) {
      ++truth;
    } else if ((l - Eigen::Vector2d(160, 0)).norm() < 20) {
      ++mirror;
    } else {
      ++other;
    }
  }
  std::cout << "[ MAP modes ] L0 near (0,0): " << truth << ", near (160,0): " << mirror
            << ", elsewhere/failed: " << other << " of 20 tree-prior starts\n";
  EXPECT_GE(truth, 1);
  EXPECT_GE(mirror, 1);
}

TEST(MapLaplace, MultiStartRecordsEveryStart) {
  NSFG_REQUIRE_SHARED_DATA();
  const Problem p = ReadFgFile(testing::SharedData("SingleRobotRangeOnly/seed1/factor_graph.fg"));
  const StepPlan plan = PlanSteps(p.graph);
  const FactorGraph g = StepGraph(p.graph, plan, 2);
  SolverOptions o = MapOptions(7);
  o.map_laplace.num_starts = 6;
  o.map_laplace.num_samples = 10;
  const SolverResult r = Solve(g, o);
  ASSERT_EQ(r.status, SolverStatus::kConverged) << r.message;
  const auto& starts = r.diagnostics.at("starts");
  ASSERT_EQ(starts.size(), 6u);
  EXPECT_EQ(starts[0].at("init"), "dead-reckoning");
  EXPECT_EQ(starts[1].at("init"), "tree-prior");
  double lowest = 1e300;
  for (const auto& s : starts) lowest = std::min(lowest, s.at("final_cost").get<double>());
  EXPECT_DOUBLE_EQ(r.diagnostics.at("final_cost").get<double>(), lowest);
}

TEST(MapLaplace, RankDeficientFallsBackToPseudoInverse) {
  // A pose with a prior and one range to a landmark: the landmark's position
  // along the circle is unconstrained.
  FactorGraph g;
  g.AddVariable({"X0", VariableKind::kPose, Space::kSE2});
  g.AddVariable({"L0", VariableKind::kLandmark, Space::kR2});
  g.AddFactor(std::shared_ptr<const Factor>(
      SE2PriorFactor::Create("X0", Pose2(1.0, 2.0, 0.3), 0.01 * Eigen::Matrix3d::Identity())));
  g.AddFactor(std::make_shared<RangeFactor>(RangeFactor::Kind::kSE2R2, "X0", "L0", 10.0, 0.5));
  SolverOptions o = MapOptions(3);
  o.map_laplace.num_samples = 200;
  const SolverResult r = Solve(g, o);
  ASSERT_EQ(r.status, SolverStatus::kConverged) << r.message;
  EXPECT_EQ(r.diagnostics.at("covariance_method"), "svd-pseudo-inverse");
  EXPECT_EQ(r.diagnostics.at("hessian_rank").get<int>(), 4);
  EXPECT_FALSE(r.has_evidence);
  EXPECT_TRUE(r.samples.samples.allFinite());
  const std::vector<double> cov = r.diagnostics.at("covariance").get<std::vector<double>>();
  for (double c : cov) EXPECT_TRUE(std::isfinite(c));
  // The MAP puts L0 on the range circle.
  const Eigen::VectorXd map = Map(r);
  EXPECT_NEAR(std::hypot(map[3] - map[0], map[4] - map[1]), 10.0, 1e-6);
}

TEST(MapLaplace, MaxMixtureDataAssociationPicksTheBetterHypothesis) {
  // X0 fixed by a prior; L0, L1 with priors; an ambiguous range from X0 that
  // fits L1: the max-mixture residual must pull nothing towards L0.
  FactorGraph g;
  g.AddVariable({"X0", VariableKind::kPose, Space::kSE2});
  g.AddVariable({"L0", VariableKind::kLandmark, Space::kR2});
  g.AddVariable({"L1", VariableKind::kLandmark, Space::kR2});
  g.AddFactor(std::shared_ptr<const Factor>(
      SE2PriorFactor::Create("X0", Pose2(0.0, 0.0, 0.0), 0.01 * Eigen::Matrix3d::Identity())));
  g.AddFactor(std::make_shared<R2PriorFactor>("L0", Eigen::Vector2d(5, 0), "covariance",
                                              Eigen::Matrix2d::Identity()));
  g.AddFactor(std::make_shared<R2PriorFactor>("L1", Eigen::Vector2d(0, 20), "covariance",
                                              Eigen::Matrix2d::Identity()));
  g.AddFactor(std::make_shared<DataAssociationFactor>(
      "X0", std::vector<Key>{"L0", "L1"}, std::vector<double>{0.5, 0.5},
      "SE2R2RangeGaussianLikelihoodFactor", std::vector<double>{19.0}, std::vector<double>{0.1}));
  SolverOptions o = MapOptions(4);
  o.map_laplace.num_samples = 50;
  const SolverResult r = Solve(g, o);
  ASSERT_EQ(r.status, SolverStatus::kConverged) << r.message;
  const Eigen::VectorXd map = Map(r);
  EXPECT_NEAR(map[3], 5.0, 1e-3);  // L0 stays at its prior
  EXPECT_NEAR(map[4], 0.0, 1e-3);
  EXPECT_NEAR(std::hypot(map[5], map[6]), 19.0, 0.05);  // L1 moved to the range
  EXPECT_TRUE(r.samples.samples.allFinite());
}

TEST(MapLaplace, NullHypothesisOutlierIsDownWeighted) {
  // Two well-known points and an outlying relative measurement between them:
  // the null component (covariance x 1e4) wins, so the points barely move.
  FactorGraph g;
  g.AddVariable({"P0", VariableKind::kPose, Space::kR2});
  g.AddVariable({"P1", VariableKind::kPose, Space::kR2});
  g.AddFactor(std::make_shared<R2PriorFactor>("P0", Eigen::Vector2d(0, 0), "covariance",
                                              0.01 * Eigen::Matrix2d::Identity()));
  g.AddFactor(std::make_shared<R2PriorFactor>("P1", Eigen::Vector2d(10, 0), "covariance",
                                              0.01 * Eigen::Matrix2d::Identity()));
  g.AddFactor(std::make_shared<NullHypothesisFactor>(
      "P0", "P1", 0.9, 0.1, "R2RelativeGaussianLikelihoodFactor", std::vector<double>{0.0, 0.0},
      std::vector<double>{1.0, 0.0, 0.0, 1.0}, 1e4));
  SolverOptions o = MapOptions(8);
  o.map_laplace.num_samples = 10;
  const SolverResult r = Solve(g, o);
  ASSERT_EQ(r.status, SolverStatus::kConverged) << r.message;
  const Eigen::VectorXd map = Map(r);
  EXPECT_NEAR(map[2] - map[0], 10.0, 1e-3);
  EXPECT_TRUE(r.has_evidence);
  EXPECT_TRUE(std::isfinite(r.log_evidence));
}

TEST(MapLaplace, UnobservedSensorTermIsExactInValue) {
  // One sensor with an anchor prior-free setup: an observed unary range and
  // an unobserved one; the MAP cost equals -sum l up to the Gaussian's
  // constant-free form (sensor factors drop constants).
  FactorGraph g;
  g.AddVariable({"S0", VariableKind::kLandmark, Space::kR2});
  g.AddFactor(std::make_shared<R2PriorFactor>("S0", Eigen::Vector2d(0.3, 0.2), "covariance",
                                              Eigen::Matrix2d::Identity()));
  g.AddFactor(std::make_shared<SensorRangeFactor>("S0", Eigen::Vector2d(0, 0), 0.5, 0.1, 0, 0.3));
  SolverOptions o = MapOptions(5);
  o.map_laplace.num_samples = 10;
  const SolverResult r = Solve(g, o);
  ASSERT_EQ(r.status, SolverStatus::kConverged) << r.message;
  // cost = 0.5 |P - mu|^2 - l_unobserved = -(log p~) + prior normaliser.
  const double log_p = r.diagnostics.at("log_posterior_at_map").get<double>();
  const double prior_normalizer = -std::log(2 * kPi);
  EXPECT_NEAR(r.diagnostics.at("final_cost").get<double>(), -(log_p - prior_normalizer), 1e-9);
}

TEST(MapLaplace, ValidateRejectsBadOptions) {
  SolverOptions o = MapOptions();
  EXPECT_NO_THROW(o.Validate());
  SolverOptions bad = o;
  bad.map_laplace.init = "ground-truth";
  ExpectInvalidField(bad, "map_laplace.init");
  bad = o;
  bad.map_laplace.num_starts = 0;
  ExpectInvalidField(bad, "map_laplace.num_starts");
  bad = o;
  bad.map_laplace.num_samples = -1;
  ExpectInvalidField(bad, "map_laplace.num_samples");
  bad = o;
  bad.map_laplace.max_iterations = 0;
  ExpectInvalidField(bad, "map_laplace.max_iterations");
  bad = o;
  bad.map_laplace.init = "values";  // without values
  ExpectInvalidField(bad, "map_laplace.initial_values");
  bad = o;
  bad.solver = "map";
  ExpectInvalidField(bad, "solver");
  EXPECT_EQ(o.ToJson().at("map_laplace").at("init"), "dead-reckoning");
}

}  // namespace
}  // namespace nsfg
