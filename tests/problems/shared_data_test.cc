// Every file of ../shared/data parses with the dimensions and factor counts
// of docs/MODEL.md §11.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <string>

#include "problems/fg_io.h"
#include "problems/steps.h"
#include "tests/common/test_data.h"

namespace nsfg {
namespace {

const char* kPr = "UnarySE2ApproximateGaussianPriorFactor";
const char* kOd = "SE2RelativeGaussianLikelihoodFactor";
const char* kRg = "SE2R2RangeGaussianLikelihoodFactor";
const char* kDa = "AmbiguousDataAssociationFactor";
const char* kUU = "UncertainUnaryR2RangeGaussianPriorFactor";
const char* kUR = "UncertainR2RangeGaussianLikelihoodFactor";

struct Expected {
  int dimension;
  std::map<std::string, int> counts;
  int steps;
};

void Check(const std::string& relative, const Expected& e) {
  const Problem p = ReadFgFile(testing::SharedData(relative));
  EXPECT_EQ(p.graph.dimension(), e.dimension) << relative;
  EXPECT_EQ(p.graph.FactorCounts(), e.counts) << relative;
  EXPECT_EQ(PlanSteps(p.graph).num_steps(), e.steps) << relative;
}

std::string PoseGraphFile(int i) {
  const std::string dir = testing::SharedData("PoseGraphs/test_" + std::to_string(i));
  for (const auto& f : std::filesystem::directory_iterator(dir))
    if (f.path().extension() == ".fg")
      return f.path().string().substr(std::string(NSFG_SHARED_DATA).size() + 1);
  return "";
}

TEST(SharedData, SingleRobotRangeOnly) {
  NSFG_REQUIRE_SHARED_DATA();
  for (int seed = 1; seed <= 5; ++seed)
    Check("SingleRobotRangeOnly/seed" + std::to_string(seed) + "/factor_graph.fg",
          {14, {{kPr, 1}, {kOd, 3}, {kRg, 4}}, 4});
}

TEST(SharedData, PoseGraphs) {
  NSFG_REQUIRE_SHARED_DATA();
  for (int i = 0; i <= 4; ++i) Check(PoseGraphFile(i), {30, {{kPr, 1}, {kOd, 17}}, 10});
}

TEST(SharedData, RangeOnlyMultimodalDataAssociation) {
  NSFG_REQUIRE_SHARED_DATA();
  Check("RangeOnlyMultimodalDataAssociation/factor_graph.fg",
        {28, {{kPr, 1}, {kOd, 7}, {kRg, 5}, {kDa, 4}}, 8});
}

TEST(SharedData, SensorNetworkIsReadAsOneBatch) {
  NSFG_REQUIRE_SHARED_DATA();
  Check("SensorNetworkLocalization/factor_graph.fg", {8, {{kUU, 8}, {kUR, 6}}, 1});
  const Problem p = ReadFgFile(testing::SharedData("SensorNetworkLocalization/factor_graph.fg"));
  EXPECT_FALSE(PlanSteps(p.graph).grouped);
}

TEST(SharedData, Plaza1Variants) {
  NSFG_REQUIRE_SHARED_DATA();
  Check("Plaza1/Plaza1EFG/factor_graph_trim.fg", {95, {{kPr, 1}, {kOd, 28}, {kRg, 33}}, 29});
  Check("Plaza1/Plaza1ADA0.2EFG/factor_graph_trim.fg",
        {95, {{kPr, 1}, {kOd, 28}, {kRg, 30}, {kDa, 3}}, 29});
  Check("Plaza1/Plaza1ADA0.4EFG/factor_graph_trim.fg",
        {95, {{kPr, 1}, {kOd, 28}, {kRg, 25}, {kDa, 8}}, 29});
  Check("Plaza1/Plaza1ADA0.6EFG/factor_graph_trim.fg",
        {95, {{kPr, 1}, {kOd, 28}, {kRg, 20}, {kDa, 13}}, 29});
}

}  // namespace
}  // namespace nsfg
