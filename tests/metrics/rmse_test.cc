#include "metrics/rmse.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "problems/core.h"
#include "problems/math.h"

namespace nsfg {
namespace {

Layout PoseAndLandmark() {
  return Layout({Variable{"X0", VariableKind::kPose, Space::kSE2},
                 Variable{"L0", VariableKind::kLandmark, Space::kR2}});
}

Values Truth() {
  Values truth;
  truth.Set("X0", Eigen::Vector3d(2.0, 2.0, kPi - 0.05));
  truth.Set("L0", Eigen::Vector2d(1.0, 2.0));
  return truth;
}

TEST(Rmse, ByHandWithCircularMeanAcrossPi) {
  SampleSet set;
  set.layout = PoseAndLandmark();
  set.samples.resize(2, 5);
  // Headings on both sides of the +-pi cut: circular mean is pi, the
  // arithmetic mean (0) would be off by pi.
  set.samples << 1.0, 2.0, kPi - 0.1, 0.0, 0.0,  //
      3.0, 4.0, -kPi + 0.1, 2.0, 2.0;
  const RmseReport r = Rmse(set, Truth());
  // Means: X0 (2, 3), L0 (1, 1); errors (0, 1) and (0, -1).
  EXPECT_NEAR(r.rmse, std::sqrt(0.5), 1e-14);
  ASSERT_EQ(r.variables.size(), 2u);
  EXPECT_EQ(r.variables[0].key, "X0");
  EXPECT_NEAR(r.variables[0].translation_error, 1.0, 1e-14);
  EXPECT_NEAR(r.variables[0].heading_error_radians, 0.05, 1e-12);
  EXPECT_NEAR(r.variables[1].translation_error, 1.0, 1e-14);
  EXPECT_TRUE(std::isnan(r.variables[1].heading_error_radians));
  EXPECT_NEAR(r.heading_rmse_radians, 0.05, 1e-12);
  EXPECT_EQ(r.num_translation_variables, 2);
  EXPECT_EQ(r.num_heading_variables, 1);
}

TEST(Rmse, UsesNormalizedWeights) {
  SampleSet set;
  set.layout = Layout({Variable{"L0", VariableKind::kLandmark, Space::kR2}});
  set.samples.resize(2, 2);
  set.samples << 0.0, 0.0,  //
      4.0, 8.0;
  set.log_weights = Eigen::Vector2d(std::log(3.0) + 10.0, 10.0);  // weights 3/4, 1/4
  Values truth;
  truth.Set("L0", Eigen::Vector2d(0.0, 0.0));
  // Weighted mean (1, 2): RMSE = sqrt((1 + 4) / 2).
  EXPECT_NEAR(Rmse(set, truth).rmse, std::sqrt(2.5), 1e-13);
}

TEST(Rmse, PointEstimate) {
  Eigen::VectorXd map(5);
  map << 2.0, 3.0, -kPi + 0.05, 1.0, 1.0;
  const RmseReport r = RmseOfPoint(map, PoseAndLandmark(), Truth());
  EXPECT_NEAR(r.rmse, std::sqrt(0.5), 1e-14);
  EXPECT_NEAR(r.variables[0].heading_error_radians, 0.1, 1e-12);
}

TEST(Rmse, MissingTruthNamesTheKey) {
  SampleSet set;
  set.layout = PoseAndLandmark();
  set.samples = Eigen::MatrixXd::Zero(3, 5);
  Values truth;
  truth.Set("X0", Eigen::Vector3d(0.0, 0.0, 0.0));
  try {
    Rmse(set, truth);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("'L0'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(RmseOfPoint(Eigen::VectorXd::Zero(5), set.layout, truth), InputError);
  EXPECT_THROW(RmseOfPoint(Eigen::VectorXd::Zero(4), set.layout, Truth()), InputError);
}

}  // namespace
}  // namespace nsfg
