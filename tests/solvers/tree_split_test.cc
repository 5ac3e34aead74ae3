// The spanning-tree split (docs/MODEL.md §4, §6.3) and the NSFG model's
// evidence against independent Monte Carlo (docs/MODEL.md §12.3).
#include "solvers/tree_split.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <sstream>

#include "problems/fg_io.h"
#include "problems/generators.h"
#include "problems/linear_gaussian.h"
#include "problems/random.h"
#include "problems/steps.h"
#include "solvers/solver.h"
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

std::vector<std::string> EdgeNames(const FactorGraph& g, const TreeSplit& s) {
  std::vector<std::string> edges;
  for (const TreeEdge& e : s.edges) {
    const Factor& f = *g.factors()[e.factor];
    edges.push_back(f.keys()[1 - e.child] + "->" + f.keys()[e.child]);
  }
  return edges;
}

int RingEdges(const FactorGraph& g, const TreeSplit& s) {
  int n = 0;
  for (const TreeEdge& e : s.edges) n += g.factors()[e.factor]->HasTreeCorrection() ? 1 : 0;
  return n;
}

// Every factor is a root, an edge or a likelihood factor, exactly once.
void ExpectPartition(const FactorGraph& g, const TreeSplit& s, const std::string& what) {
  std::vector<int> all(s.roots);
  for (const TreeEdge& e : s.edges) all.push_back(e.factor);
  all.insert(all.end(), s.likelihood.begin(), s.likelihood.end());
  std::sort(all.begin(), all.end());
  std::vector<int> expected(g.num_factors());
  for (int i = 0; i < g.num_factors(); ++i) expected[i] = i;
  EXPECT_EQ(all, expected) << what;
}

TEST(TreeSplit, InformativeTreeChainsEachRobotByItsOdometry) {
  // The authors' queue hangs B1 and C1 off A1 by ranges (above); the
  // informative rule takes a ring edge only when no Gaussian edge extends the
  // tree: B0 and C0 from A0, then their odometry.
  const Problem p = Read(testing::kMultiRobotFg);
  const StepPlan plan = PlanSteps(p.graph);
  const FactorGraph g = StepGraph(p.graph, plan, 1);
  const TreeSplit s = SplitSpanningTree(g, false, TreeRule::kInformative);
  EXPECT_EQ(EdgeNames(g, s),
            (std::vector<std::string>{"A0->A1", "A0->B0", "B0->B1", "A0->C0", "C0->C1"}));
  std::vector<std::string> likelihood;
  for (int i : s.likelihood)
    likelihood.push_back(g.factors()[i]->keys()[0] + g.factors()[i]->keys()[1]);
  EXPECT_EQ(likelihood, (std::vector<std::string>{"B0C0", "A1B1", "A1C1", "B1C1"}));
  ExpectPartition(g, s, "multi-robot step 1");
  // The 54-D generator: 2 ring edges instead of the authors' 12.
  const FactorGraph big = GenerateMultiRobotRange(MultiRobotRangeOptions{}, 1).graph;
  const TreeSplit authors = SplitSpanningTree(big);
  const TreeSplit informative = SplitSpanningTree(big, false, TreeRule::kInformative);
  EXPECT_EQ(RingEdges(big, authors), 12);
  EXPECT_EQ(RingEdges(big, informative), 2);
  EXPECT_EQ(informative.edges.size(), authors.edges.size());
  ExpectPartition(big, informative, "multi-robot generator");
}

TEST(TreeSplit, InformativeIsTheAuthorsSplitWhereTheirEdgesAgree) {
  // Same edges -> the authors' split as is, orders included (the same bits).
  struct Case {
    const char* name;
    FactorGraph graph;
    bool allow_unreached;
  };
  const std::vector<Case> cases = {
      {"pose graph", GeneratePoseGraph(PoseGraphOptions{}, 3).graph, false},
      {"range-only", GenerateRangeOnly(RangeOnlyOptions{}, 4).graph, false},
      {"ambiguous range", GenerateAmbiguousRange(AmbiguousRangeOptions{}, 5).graph, false},
      {"linear-Gaussian", GenerateLinearGaussian(LinearGaussianOptions{}, 6).graph, false},
      {"sensor network (hybrid)", GenerateSensorNetwork(SensorNetworkOptions{}, 0).graph, true},
      {"extra priors, deferred range",
       Read("Variable Pose SE2 X0 0 0 0\nVariable Pose SE2 X1 20 0 0\nVariable Landmark R2 L0 "
            "10 10\nFactor UnarySE2ApproximateGaussianPriorFactor X0 0 0 0 covariance 1 0 0 0 1 "
            "0 0 0 1\nFactor SE2R2RangeGaussianLikelihoodFactor X1 L0 14.1 1\nFactor "
            "SE2RelativeGaussianLikelihoodFactor X0 X1 20 0 0 covariance 1 0 0 0 1 0 0 0 1\n")
           .graph,
       false}};
  for (const Case& c : cases) {
    const TreeSplit a = SplitSpanningTree(c.graph, c.allow_unreached, TreeRule::kAuthors);
    const TreeSplit i = SplitSpanningTree(c.graph, c.allow_unreached, TreeRule::kInformative);
    EXPECT_EQ(i.roots, a.roots) << c.name;
    EXPECT_EQ(EdgeNames(c.graph, i), EdgeNames(c.graph, a)) << c.name;
    EXPECT_EQ(i.likelihood, a.likelihood) << c.name;
    EXPECT_EQ(i.unreached, a.unreached) << c.name;
  }
}

TEST(TreeSplit, TreeRuleOfTheOptions) {
  SolverOptions o;
  EXPECT_EQ(TreeRuleOf(o), TreeRule::kInformative);
  o.target = NsfgTarget::kAuthors;  // its posterior depends on the tree
  EXPECT_EQ(TreeRuleOf(o), TreeRule::kAuthors);
  o.tree = "informative";
  EXPECT_EQ(TreeRuleOf(o), TreeRule::kInformative);
  o.tree = "bfs";
  EXPECT_THROW(TreeRuleOf(o), std::invalid_argument);
}

// log of the mean of exp(logL) over n draws of the tree prior, and its
// standard error (relative MC error of the mean: std / mean / sqrt(n)).
double MonteCarloLogEvidence(const NsfgModel& model, std::uint64_t seed, int n, double* se) {
  Rng rng(seed);
  std::vector<double> u(model.dimension()), x(model.dimension()), logl(n);
  for (int i = 0; i < n; ++i) {
    for (double& v : u) v = rng.UniformOpen();
    model.PriorTransform(u.data(), x.data());
    logl[i] = model.LogLikelihood(x.data());
  }
  const double log_z = LogSumExp(logl) - std::log(n);
  double m = 0, m2 = 0;
  for (double l : logl) {
    const double w = std::exp(l - log_z);
    m += w / n;
    m2 += w * w / n;
  }
  *se = std::sqrt((m2 - m * m) / n) / m;
  return log_z;
}

// Independent Monte Carlo through the NSFG prior transform reproduces the
// evidences of docs/MODEL.md §12.3 for both targets.
TEST(NsfgModel, MonteCarloEvidenceOfSeed1Step1) {
  NSFG_REQUIRE_SHARED_DATA();
  const Problem p = ReadFgFile(testing::SharedData("SingleRobotRangeOnly/seed1/factor_graph.fg"));
  const FactorGraph g = StepGraph(p.graph, PlanSteps(p.graph), 1);
  for (const auto& [target, expected] :
       {std::pair{NsfgTarget::kAuthors, -3.876}, std::pair{NsfgTarget::kExact, 2.45}}) {
    double se = 0;
    const double log_z = MonteCarloLogEvidence(NsfgModel(g, target), 11, 400000, &se);
    EXPECT_NEAR(log_z, expected, 4 * se + 0.006) << NsfgTargetName(target);
  }
}

// The exact target's evidence is the graph's, whichever tree is the prior.
// Two robots, two poses: the authors' queue puts B1 on a ring around A1
// (uniform bearing and heading) and B0 -> B1's odometry in the likelihood,
// the informative rule the reverse; both Monte Carlo log Z agree
// (independent seeds), while the authors' target, uncorrected, is another
// number (by the ring densities, -log(2 pi 20) per ring edge).
TEST(NsfgModel, ExactEvidenceDoesNotDependOnTheTree) {
  const Problem p = Read(
      "Variable Pose SE2 A0 0 0 0\nVariable Pose SE2 A1 20 0 0\n"
      "Variable Pose SE2 B0 0 20 0\nVariable Pose SE2 B1 20 20 0\n"
      "Factor UnarySE2ApproximateGaussianPriorFactor A0 0 0 0 covariance 1 0 0 0 1 0 0 0 0.0025\n"
      "Factor SE2RelativeGaussianLikelihoodFactor A0 A1 20 0 0 covariance 4 0 0 0 4 0 0 0 0.25\n"
      "Factor SE2RelativeGaussianLikelihoodFactor B0 B1 20 0 0 covariance 4 0 0 0 4 0 0 0 0.25\n"
      "Factor SE2SE2RangeGaussianLikelihoodFactor A0 B0 20 2\n"
      "Factor SE2SE2RangeGaussianLikelihoodFactor A1 B1 20 2\n");
  const NsfgModel by_ring(p.graph, NsfgTarget::kExact, UnreachedPrior(), TreeRule::kAuthors);
  const NsfgModel by_odometry(p.graph, NsfgTarget::kExact, UnreachedPrior(),
                              TreeRule::kInformative);
  ASSERT_EQ(by_ring.split().likelihood, (std::vector<int>{2}));      // B0 -> B1 odometry
  ASSERT_EQ(by_odometry.split().likelihood, (std::vector<int>{4}));  // A1 - B1 range
  const int n = 400000;
  double se_r = 0, se_o = 0, se_u = 0;
  const double ring = MonteCarloLogEvidence(by_ring, 21, n, &se_r);
  const double odometry = MonteCarloLogEvidence(by_odometry, 22, n, &se_o);
  EXPECT_LT(se_r, 0.1);
  EXPECT_NEAR(ring, odometry, 4 * std::hypot(se_r, se_o));
  const NsfgModel uncorrected(p.graph, NsfgTarget::kAuthors, UnreachedPrior(),
                              TreeRule::kInformative);
  const double authors = MonteCarloLogEvidence(uncorrected, 23, n, &se_u);
  EXPECT_GT(std::abs(authors - odometry), 10 * std::hypot(se_u, se_o));
  std::cout << "log Z, exact target: authors' tree " << ring << " +- " << se_r
            << ", informative tree " << odometry << " +- " << se_o
            << "; authors' target, informative tree " << authors << " +- " << se_u << "\n";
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
