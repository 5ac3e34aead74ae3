// Time steps as the authors' grouping (docs/MODEL.md §6).
#include "problems/steps.h"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "problems/fg_io.h"
#include "tests/common/graphs.h"
#include "tests/common/test_data.h"

namespace nsfg {
namespace {

std::vector<Key> VariableKeys(const FactorGraph& g) {
  std::vector<Key> keys;
  for (const Variable& v : g.variables()) keys.push_back(v.key);
  return keys;
}

// "Type(k1,k2)" for each factor: a compact picture of the factor order.
std::vector<std::string> FactorNames(const FactorGraph& g) {
  std::vector<std::string> names;
  for (const FactorPtr& f : g.factors()) {
    std::string s = std::string(f->TypeName()).substr(0, 6) + "(";
    for (int i = 0; i < f->num_keys(); ++i) s += (i ? "," : "") + f->keys()[i];
    names.push_back(s + ")");
  }
  return names;
}

const char* kMultiRobot = testing::kMultiRobotFg;

TEST(Steps, MultiRobotWithinStepOrderFollowsTheAuthorsFiling) {
  std::istringstream in(kMultiRobot);
  const Problem p = ReadFg(in, "multi");
  const StepPlan plan = PlanSteps(p.graph);
  ASSERT_EQ(plan.num_steps(), 2);
  EXPECT_EQ(plan.new_variables[0], (std::vector<Key>{"A0", "B0", "C0"}));
  EXPECT_EQ(plan.new_variables[1], (std::vector<Key>{"A1", "B1", "C1"}));
  // docs/MODEL.md §6.4: step 1 receives odom A0A1, range A1B1, range A1C1,
  // odom B0B1, range B1C1, odom C0C1 in this order.
  const FactorGraph step1 = p.graph.Subgraph(plan.new_variables[0], {});  // unused
  (void)step1;
  std::vector<std::string> added;
  for (int i : plan.new_factors[1]) {
    const FactorPtr& f = p.graph.factors()[i];
    added.push_back(std::string(f->TypeName()).substr(0, 6) + "(" + f->keys()[0] + "," +
                    f->keys()[1] + ")");
  }
  EXPECT_EQ(added, (std::vector<std::string>{"SE2Rel(A0,A1)", "SE2SE2(A1,B1)", "SE2SE2(A1,C1)",
                                             "SE2Rel(B0,B1)", "SE2SE2(B1,C1)", "SE2Rel(C0,C1)"}));
  const FactorGraph g1 = StepGraph(p.graph, plan, 1);
  EXPECT_EQ(VariableKeys(g1), (std::vector<Key>{"A0", "B0", "C0", "A1", "B1", "C1"}));
  EXPECT_EQ(g1.dimension(), 18);  // 9 + 9k
}

TEST(Steps, NamesWithoutTheConventionGiveOneBatchStep) {
  std::istringstream in(
      "Variable Pose R2 0 0.5 0.5\nVariable Pose R2 1 0.2 0.3\n"
      "Factor UnaryR2GaussianPriorFactor 0 0.5 0.5 covariance 1 0 0 1\n"
      "Factor R2RangeGaussianLikelihoodFactor 0 1 0.36 0.02\n");
  const Problem p = ReadFg(in, "snl");
  const StepPlan plan = PlanSteps(p.graph);
  EXPECT_FALSE(plan.grouped);
  ASSERT_EQ(plan.num_steps(), 1);
  EXPECT_EQ(StepGraph(p.graph, plan, 0).num_factors(), 2);
  EXPECT_NE(plan.note.find("\"0\""), std::string::npos);
}

TEST(Steps, OutOfRangeStepIsAnError) {
  std::istringstream in(kMultiRobot);
  const Problem p = ReadFg(in, "multi");
  const StepPlan plan = PlanSteps(p.graph);
  EXPECT_THROW(StepGraph(p.graph, plan, 2), std::out_of_range);
  EXPECT_THROW(StepGraph(p.graph, plan, -1), std::out_of_range);
}

TEST(Steps, IncrementalStepOfTwoBatchesTimes) {
  std::istringstream in(kMultiRobot);
  const Problem p = ReadFg(in, "multi");
  const StepPlan plan = PlanSteps(p.graph, 2);
  ASSERT_EQ(plan.num_steps(), 1);
  EXPECT_EQ(plan.new_factors[0].size(), 10u);
}

TEST(Steps, SingleRobotRangeOnlyMatchesTheReference) {
  NSFG_REQUIRE_SHARED_DATA();
  const Problem p = ReadFgFile(testing::SharedData("SingleRobotRangeOnly/seed1/factor_graph.fg"));
  const StepPlan plan = PlanSteps(p.graph);
  ASSERT_EQ(plan.num_steps(), 4);
  for (int k = 0; k < 4; ++k) EXPECT_EQ(StepGraph(p.graph, plan, k).dimension(), 5 + 3 * k);
  EXPECT_EQ(VariableKeys(StepGraph(p.graph, plan, 3)),
            (std::vector<Key>{"X0", "L0", "X1", "X2", "X3"}));
  EXPECT_EQ(
      FactorNames(StepGraph(p.graph, plan, 1)),
      (std::vector<std::string>{"UnaryS(X0)", "SE2R2R(X0,L0)", "SE2Rel(X0,X1)", "SE2R2R(X1,L0)"}));
  // The step-k variable ordering matches the authors' shipped ordering files.
  for (int k = 0; k < 4; ++k) {
    std::ifstream f(testing::SharedData("SingleRobotRangeOnly/seed1/reference_runs/dyn1/step" +
                                        std::to_string(k) + "_ordering"));
    std::vector<Key> ordering;
    std::string name;
    while (f >> name) ordering.push_back(name);
    EXPECT_EQ(VariableKeys(StepGraph(p.graph, plan, k)), ordering) << "step " << k;
  }
}

TEST(Steps, Plaza1MatchesTheReference) {
  NSFG_REQUIRE_SHARED_DATA();
  for (const char* variant : {"Plaza1EFG", "Plaza1ADA0.6EFG"}) {
    const Problem p =
        ReadFgFile(testing::SharedData(std::string("Plaza1/") + variant + "/factor_graph_trim.fg"));
    const StepPlan plan = PlanSteps(p.graph);
    ASSERT_EQ(plan.num_steps(), 29);
    EXPECT_EQ(plan.new_variables[0], (std::vector<Key>{"X0", "L0", "L1", "L2", "L3"}));
    EXPECT_EQ(plan.new_factors[0].size(), 5u);  // prior + 4 ranges
    for (int k = 0; k < 29; ++k)
      EXPECT_EQ(StepGraph(p.graph, plan, k).dimension(), 11 + 3 * k) << variant << " " << k;
    // X9 has two ranges: odometry + 2 ranges.
    EXPECT_EQ(plan.new_factors[9].size(), 3u);
  }
}

TEST(Steps, PoseGraphsAndDataAssociationMatchTheReference) {
  NSFG_REQUIRE_SHARED_DATA();
  const Problem da =
      ReadFgFile(testing::SharedData("RangeOnlyMultimodalDataAssociation/factor_graph.fg"));
  const StepPlan plan = PlanSteps(da.graph);
  ASSERT_EQ(plan.num_steps(), 8);
  EXPECT_EQ(VariableKeys(StepGraph(da.graph, plan, 2)),
            (std::vector<Key>{"X0", "L1", "L2", "X1", "X2"}));
  for (int k = 0; k < 8; ++k) EXPECT_EQ(StepGraph(da.graph, plan, k).dimension(), 7 + 3 * k);
}

}  // namespace
}  // namespace nsfg
