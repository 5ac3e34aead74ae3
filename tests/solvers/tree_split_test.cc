// The spanning-tree split (docs/MODEL.md §4, §6.3) and the NSFG model's
// evidence against independent Monte Carlo (docs/MODEL.md §12.3).
#include "solvers/tree_split.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <sstream>

#include "problems/fg_io.h"
#include "problems/generators.h"
#include "problems/linear_gaussian.h"
#include "problems/random.h"
#include "problems/steps.h"
#include "tests/common/graphs.h"
#include "tests/common/test_data.h"

namespace nsfg {
namespace {

Problem Read(const std::string& text) {
  std::istringstream in(text);
  return ReadFg(in, "<memory>");
}

FactorGraph FinalStep(const std::string& relative) {
  const Problem p = ReadFgFile(testing::SharedData(relative));
  const StepPlan plan = PlanSteps(p.graph);
  return StepGraph(p.graph, plan, plan.num_steps() - 1);
}

int FirstStepWithLikelihood(const std::string& relative) {
  const Problem p = ReadFgFile(testing::SharedData(relative));
  const StepPlan plan = PlanSteps(p.graph);
  for (int k = 0; k < plan.num_steps(); ++k)
    if (!SplitSpanningTree(StepGraph(p.graph, plan, k)).likelihood.empty()) return k;
  return -1;
}

const char* kPoseGraph0 =
    "PoseGraphs/test_0/simEnvironment_grid2x2_rowCorner1_colCorner1_cellScale200_rangeProb05_"
    "rangeRadius40_falseRangeProb00_outlierProb00_loopClosureProb10_loopClosureRadius9999_"
    "falseLoopClosureProb00_timestep9.fg";

TEST(TreeSplit, SetSizesOfTheSharedDataMatchTheReference) {
  NSFG_REQUIRE_SHARED_DATA();
  struct Case {
    std::string file;
    std::size_t roots, edges, likelihood;
    int first_ns_step;
  };
  const std::vector<Case> cases = {
      {"SingleRobotRangeOnly/seed1/factor_graph.fg", 1, 4, 3, 1},
      {"Plaza1/Plaza1EFG/factor_graph_trim.fg", 1, 32, 29, 1},
      {"Plaza1/Plaza1ADA0.6EFG/factor_graph_trim.fg", 1, 32, 29, 1},
      {kPoseGraph0, 1, 9, 8, 2},
      {"RangeOnlyMultimodalDataAssociation/factor_graph.fg", 1, 9, 7, 1},
  };
  for (const Case& c : cases) {
    const TreeSplit s = SplitSpanningTree(FinalStep(c.file));
    EXPECT_EQ(s.roots.size(), c.roots) << c.file;
    EXPECT_EQ(s.edges.size(), c.edges) << c.file;
    EXPECT_EQ(s.likelihood.size(), c.likelihood) << c.file;
    EXPECT_EQ(FirstStepWithLikelihood(c.file), c.first_ns_step) << c.file;
  }
}

TEST(TreeSplit, MultiRobotEdgesFollowTheQueueOrder) {
  // docs/MODEL.md §6.4: tree edges A0->B0, A0->C0, A0->A1, A1->B1, A1->C1.
  const Problem p = Read(testing::kMultiRobotFg);

  const StepPlan plan = PlanSteps(p.graph);
  const FactorGraph g = StepGraph(p.graph, plan, 1);
  const TreeSplit s = SplitSpanningTree(g);
  std::vector<std::string> edges, likelihood;
  for (const TreeEdge& e : s.edges) {
    const Factor& f = *g.factors()[e.factor];
    edges.push_back(f.keys()[1 - e.child] + "->" + f.keys()[e.child]);
  }
  for (int i : s.likelihood)
    likelihood.push_back(g.factors()[i]->keys()[0] + g.factors()[i]->keys()[1]);
  EXPECT_EQ(edges, (std::vector<std::string>{"A0->B0", "A0->C0", "A0->A1", "A1->B1", "A1->C1"}));
  EXPECT_EQ(likelihood, (std::vector<std::string>{"B0C0", "B0B1", "B1C1", "C0C1"}));
}

TEST(TreeSplit, RefusesGraphsWithoutARootOrWithUnreachableParts) {
  const Problem no_prior = Read(
      "Variable Pose SE2 X0 0 0 0\nVariable Pose SE2 X1 20 0 0\n"
      "Factor SE2RelativeGaussianLikelihoodFactor X0 X1 20 0 0 covariance 1 0 0 0 1 0 0 0 1\n");
  try {
    SplitSpanningTree(no_prior.graph);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(
        std::string(e.what()),
        "cannot build the NSFG spanning tree: the graph has no prior factor that can root it");
  }
  const Problem disconnected = Read(
      "Variable Pose SE2 X0 0 0 0\nVariable Pose SE2 X1 20 0 0\nVariable Landmark R2 L0 1 1\n"
      "Factor UnarySE2ApproximateGaussianPriorFactor X0 0 0 0 covariance 1 0 0 0 1 0 0 0 1\n"
      "Factor SE2RelativeGaussianLikelihoodFactor X0 X1 20 0 0 covariance 1 0 0 0 1 0 0 0 1\n");
  try {
    SplitSpanningTree(disconnected.graph);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              "cannot build the NSFG spanning tree: 1 variable(s) cannot be reached from a prior "
              "through factors that can generate them (L0); the graph is disconnected (2 "
              "components)");
  }
  // A pose reachable only from a landmark (no pose from a landmark, §14.18).
  const Problem landmark_first = Read(
      "Variable Landmark R2 L0 0 0\nVariable Pose SE2 X0 5 0 0\n"
      "Factor UnaryR2GaussianPriorFactor L0 0 0 covariance 1 0 0 1\n"
      "Factor SE2R2RangeGaussianLikelihoodFactor X0 L0 5 1\n");
  EXPECT_THROW(SplitSpanningTree(landmark_first.graph), InputError);
}

TEST(TreeSplit, ExtraPriorsAndDeferredEdgesGoToTheLikelihood) {
  // X1 is reachable from X0 only; the range X1-L0 arrives before L0 is
  // sampled from X0, so it is deferred and later becomes an edge.
  const Problem p = Read(
      "Variable Pose SE2 X0 0 0 0\nVariable Pose SE2 X1 20 0 0\nVariable Landmark R2 L0 10 10\n"
      "Factor UnarySE2ApproximateGaussianPriorFactor X0 0 0 0 covariance 1 0 0 0 1 0 0 0 1\n"
      "Factor UnarySE2ApproximateGaussianPriorFactor X0 0 0 0 covariance 2 0 0 0 2 0 0 0 2\n"
      "Factor SE2R2RangeGaussianLikelihoodFactor X1 L0 14.1 1\n"
      "Factor SE2RelativeGaussianLikelihoodFactor X0 X1 20 0 0 covariance 1 0 0 0 1 0 0 0 1\n");
  const TreeSplit s = SplitSpanningTree(p.graph);
  EXPECT_EQ(s.roots, (std::vector<int>{0}));
  ASSERT_EQ(s.edges.size(), 2u);
  EXPECT_EQ(s.edges[0].factor, 3);  // X0 -> X1 first
  EXPECT_EQ(s.edges[1].factor, 2);  // then the deferred X1 -> L0
  EXPECT_EQ(s.likelihood, (std::vector<int>{1}));
}

// Independent Monte Carlo through the NSFG prior transform reproduces the
// evidences of docs/MODEL.md §12.3 for both targets.
TEST(NsfgModel, MonteCarloEvidenceOfSeed1Step1) {
  NSFG_REQUIRE_SHARED_DATA();
  const Problem p = ReadFgFile(testing::SharedData("SingleRobotRangeOnly/seed1/factor_graph.fg"));
  const FactorGraph g = StepGraph(p.graph, PlanSteps(p.graph), 1);
  for (const auto& [target, expected] :
       {std::pair{NsfgTarget::kAuthors, -3.876}, std::pair{NsfgTarget::kExact, 2.45}}) {
    const NsfgModel model(g, target);
    Rng rng(11);
    const int n = 400000;
    std::vector<double> u(model.dimension()), x(model.dimension()), logl(n);
    for (int i = 0; i < n; ++i) {
      for (double& v : u) v = rng.UniformOpen();
      model.PriorTransform(u.data(), x.data());
      logl[i] = model.LogLikelihood(x.data());
    }
    const double log_z = LogSumExp(logl) - std::log(n);
    // Relative MC error of the mean of exp(logl): std/mean/sqrt(n).
    double m = 0, m2 = 0;
    for (double l : logl) {
      const double w = std::exp(l - log_z);
      m += w / n;
      m2 += w * w / n;
    }
    const double se = std::sqrt((m2 - m * m) / n) / m;
    EXPECT_NEAR(log_z, expected, 4 * se + 0.006) << NsfgTargetName(target);
  }
}

// The Gaussian LRPS space hands the model its latent normals at
// NormalCoordinates() (NestedSamplerProblem::normal_coords): the transform
// from normals must be the cube transform at u = Phi(z) there, on every
// factor family that has the rule (SE(2) and R2 priors and betweens), next
// to ones that do not (range, mixtures) and the Gaussian unreached prior.
TEST(NsfgModel, TransformFromNormalsIsTheCubeTransformAtPhiOfZ) {
  UnreachedPrior gaussian;
  gaussian.kind = UnreachedPrior::Kind::kGaussian;
  gaussian.mean_x = 0.3;
  gaussian.sigma = 2.0;
  struct Case {
    const char* name;
    FactorGraph graph;
    UnreachedPrior unreached;
    int min_normal;  // coordinates at least
  };
  const std::vector<Case> cases = {
      {"pose graph", GeneratePoseGraph(PoseGraphOptions{}, 3).graph, UnreachedPrior(), 30},
      {"range-only", GenerateRangeOnly(RangeOnlyOptions{}, 4).graph, UnreachedPrior(), 12},
      {"ambiguous range", GenerateAmbiguousRange(AmbiguousRangeOptions{}, 5).graph,
       UnreachedPrior(), 3},
      {"linear-Gaussian", GenerateLinearGaussian(LinearGaussianOptions{}, 6).graph,
       UnreachedPrior(), 4},
      {"sensor network, Gaussian unreached prior",
       GenerateSensorNetwork(SensorNetworkOptions{}, 0).graph, gaussian, 2}};
  for (const Case& c : cases) {
    const NsfgModel model(c.graph, NsfgTarget::kExact, c.unreached);
    const std::vector<int> normal = model.NormalCoordinates();
    EXPECT_GE(static_cast<int>(normal.size()), c.min_normal) << c.name;
    EXPECT_TRUE(std::is_sorted(normal.begin(), normal.end())) << c.name;
    const std::vector<int> periodic = model.PeriodicCoordinates();
    for (int k : normal) EXPECT_EQ(std::count(periodic.begin(), periodic.end(), k), 0) << c.name;
    const int d = model.dimension();
    Rng rng(17);
    std::vector<double> u(d), v(d), a(d), b(d);
    for (int trial = 0; trial < 200; ++trial) {
      for (int k = 0; k < d; ++k) u[k] = v[k] = rng.UniformOpen();
      for (int k : normal) {
        v[k] = 3.0 * (2.0 * rng.UniformOpen() - 1.0);  // z in (-3, 3)
        u[k] = 0.5 * std::erfc(-v[k] / std::sqrt(2.0));
      }
      model.PriorTransform(u.data(), a.data());
      model.PriorTransformFromNormals(v.data(), b.data());
      for (int k = 0; k < d; ++k) {
        ASSERT_NEAR(a[k], b[k], 1e-9 * (1.0 + std::abs(a[k])))
            << c.name << ", coordinate " << k << ", trial " << trial;
      }
    }
  }
}

TEST(UniformPriorModel, BoxVolumeAndTransform) {
  const Problem p = Read(
      "Variable Pose SE2 X0 0 0 0\nVariable Landmark R2 L0 1 1\n"
      "Factor UnarySE2ApproximateGaussianPriorFactor X0 0 0 0 covariance 1 0 0 0 1 0 0 0 1\n"
      "Factor SE2R2RangeGaussianLikelihoodFactor X0 L0 1.4 1\n");
  const UniformBox box;
  const UniformPriorModel m(p.graph, box);
  EXPECT_NEAR(box.LogVolume(m.layout()), 4 * std::log(350.0) + std::log(kTwoPi), 1e-12);
  const double u[5] = {0, 1, 0.5, 0.25, 0.75};
  double x[5];
  m.PriorTransform(u, x);
  EXPECT_DOUBLE_EQ(x[0], -100);
  EXPECT_DOUBLE_EQ(x[1], 250);
  EXPECT_DOUBLE_EQ(x[2], 0);
  EXPECT_DOUBLE_EQ(x[3], -12.5);
  EXPECT_DOUBLE_EQ(x[4], 162.5);
  EXPECT_THROW(UniformPriorModel(p.graph, UniformBox{1, 0, 0, 1}), std::invalid_argument);
}

}  // namespace
}  // namespace nsfg
