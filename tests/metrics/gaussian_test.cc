#include "metrics/gaussian.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "problems/core.h"
#include "problems/math.h"

namespace nsfg {
namespace {

TEST(GaussianMetrics, ChiSquaredQuantileKnownValues) {
  EXPECT_NEAR(ChiSquaredQuantile(0.975, 10), 20.483177, 1e-6);
  EXPECT_NEAR(ChiSquaredQuantile(0.025, 10), 3.246973, 1e-6);
  EXPECT_NEAR(ChiSquaredQuantile(0.95, 1), 3.841459, 1e-6);
  EXPECT_NEAR(ChiSquaredQuantile(0.5, 2), 2.0 * std::log(2.0), 1e-10);
  EXPECT_NEAR(ChiSquaredQuantile(0.025, 2), -2.0 * std::log(0.975), 1e-10);
  EXPECT_NEAR(ChiSquaredQuantile(0.975, 3), 9.348404, 1e-6);
  EXPECT_NEAR(ChiSquaredQuantile(0.025, 1), 0.000982069, 1e-9);
  EXPECT_NEAR(ChiSquaredQuantile(0.99, 100), 135.806723, 1e-6);
  EXPECT_THROW(ChiSquaredQuantile(1.0, 3), std::invalid_argument);
}

TEST(GaussianMetrics, ChiSquaredCdfRoundTrip) {
  for (int dof = 1; dof <= 60; dof += 3) {
    for (double p : {1e-6, 0.01, 0.3, 0.5, 0.9, 0.999999}) {
      EXPECT_NEAR(ChiSquaredCdf(ChiSquaredQuantile(p, dof), dof), p, 1e-12)
          << "dof " << dof << " p " << p;
    }
  }
  for (double x : {0.1, 1.0, 3.0, 30.0}) {
    EXPECT_NEAR(RegularizedGammaP(1.0, x), 1.0 - std::exp(-x), 1e-14);
  }
}

TEST(GaussianMetrics, NeesKnownCase) {
  const Layout layout({Variable{"L0", VariableKind::kLandmark, Space::kR2}});
  Values truth;
  truth.Set("L0", Eigen::Vector2d(1.0, 2.0));
  const NeesReport r =
      Nees(Eigen::Vector2d::Zero(), Eigen::Vector2d(1.0, 4.0).asDiagonal(), layout, truth);
  EXPECT_NEAR(r.nees, 2.0, 1e-14);
  EXPECT_EQ(r.dof, 2);
  EXPECT_NEAR(r.lower, -2.0 * std::log(0.975), 1e-10);
  EXPECT_NEAR(r.upper, -2.0 * std::log(0.025), 1e-10);
  EXPECT_TRUE(r.consistent);
}

TEST(GaussianMetrics, NeesWrapsHeadings) {
  const Layout layout({Variable{"X0", VariableKind::kPose, Space::kSE2}});
  Values truth;
  truth.Set("X0", Eigen::Vector3d(0.0, 0.0, -kPi + 0.1));
  const NeesReport r =
      Nees(Eigen::Vector3d(0.0, 0.0, kPi - 0.1), 0.01 * Eigen::Matrix3d::Identity(), layout, truth);
  EXPECT_NEAR(r.nees, 4.0, 1e-9);  // e = 0.2 rad, not 2 pi - 0.2
}

TEST(GaussianMetrics, NeesErrors) {
  const Layout layout({Variable{"L0", VariableKind::kLandmark, Space::kR2}});
  Values truth;
  EXPECT_THROW(Nees(Eigen::Vector2d::Zero(), Eigen::Matrix2d::Identity(), layout, truth),
               InputError);
  truth.Set("L0", Eigen::Vector2d(1.0, 2.0));
  Eigen::Matrix2d not_pd;
  not_pd << 1.0, 2.0, 2.0, 1.0;
  EXPECT_THROW(Nees(Eigen::Vector2d::Zero(), not_pd, layout, truth), InputError);
}

TEST(GaussianMetrics, MeanLogDensityByHand) {
  SampleSet set;
  set.layout = Layout({Variable{"r", VariableKind::kMeasurement, Space::kR1}});
  set.samples.resize(2, 1);
  set.samples << 0.0, 2.0;
  const double v = MeanLogDensity(set, Eigen::VectorXd::Zero(1), Eigen::MatrixXd::Identity(1, 1));
  EXPECT_NEAR(v, -0.5 * kLogTwoPi - 1.0, 1e-14);
}

TEST(GaussianMetrics, ClosedFormKl) {
  const Layout layout({Variable{"r", VariableKind::kMeasurement, Space::kR1}});
  Eigen::VectorXd m0 = Eigen::VectorXd::Zero(1), m1 = Eigen::VectorXd::Ones(1);
  Eigen::MatrixXd s0 = Eigen::MatrixXd::Identity(1, 1), s1 = 4.0 * s0;
  // KL(N(0,1) || N(1,4)) = (1/4 + 1/4 - 1 + log 4) / 2.
  EXPECT_NEAR(GaussianKl(m0, s0, m1, s1, layout), 0.5 * (-0.5 + std::log(4.0)), 1e-14);
  EXPECT_NEAR(GaussianKl(m0, s0, m0, s0, layout), 0.0, 1e-15);
}

TEST(GaussianMetrics, MomentMatchedKlWithCircularMean) {
  SampleSet set;
  set.layout = Layout({Variable{"b", VariableKind::kMeasurement, Space::kBearing2D}});
  set.samples.resize(2, 1);
  set.samples << kPi - 0.1, -kPi + 0.1;
  const GaussianMoments m = MomentMatch(set);
  EXPECT_NEAR(std::abs(WrapAngle(m.mean[0] - kPi)), 0.0, 1e-12);
  EXPECT_NEAR(m.covariance(0, 0), 0.01, 1e-12);
  // The estimate N(-pi, 0.01) equals the moments (mean wrapped): KL = 0.
  EXPECT_NEAR(MomentMatchedKl(set, Eigen::VectorXd::Constant(1, -kPi),
                              Eigen::MatrixXd::Constant(1, 1, 0.01)),
              0.0, 1e-9);
}

}  // namespace
}  // namespace nsfg
