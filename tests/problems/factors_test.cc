// Log-likelihoods of every factor of docs/MODEL.md §3 (plus the nsfg point
// observation): the §12.4 values, hand computations (written out in the
// comments; computed independently in plain double arithmetic), agreement
// of residuals with log-likelihoods, robustness at extreme inputs and the
// validation of constructor arguments.
#include "problems/factors.h"

#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "problems/factors/point_observation.h"
#include "problems/math.h"
#include "problems/pose2.h"
#include "problems/random.h"

namespace nsfg {
namespace {

using Coordinates = std::vector<std::vector<double>>;

double Eval(const Factor& f, const Coordinates& x) {
  std::vector<const double*> p;
  for (const auto& v : x) p.push_back(v.data());
  return f.LogLikelihood(p.data());
}

std::vector<double> ResidualOf(const Factor& f, const Coordinates& x) {
  std::vector<const double*> p;
  for (const auto& v : x) p.push_back(v.data());
  std::vector<double> r(f.ResidualDimension());
  f.Residual(p.data(), r.data());
  return r;
}

// |a - b| <= rel * max(1, |b|).
void ExpectRel(double a, double b, double rel = 1e-12) {
  EXPECT_NEAR(a, b, rel * std::max(1.0, std::abs(b))) << "got " << a << ", expected " << b;
}

void ExpectInputError(const std::function<void()>& make, const std::string& needle) {
  try {
    make();
    ADD_FAILURE() << "expected InputError containing \"" << needle << "\"";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos)
        << "message \"" << e.what() << "\" does not contain \"" << needle << "\"";
  }
}

Eigen::Matrix3d Diag3(double a, double b, double c) {
  return Eigen::Vector3d(a, b, c).asDiagonal();
}

const double kHalfPi = kPi / 2;

// --- docs/MODEL.md §12.4 -------------------------------------------------------

TEST(Factors, SE2PriorValuesFromReference) {
  const SE2PriorFactor f("X0", Eigen::Vector3d(80, 40, kHalfPi), "covariance",
                         Diag3(0.01, 0.01, 0.0004));
  ExpectRel(Eval(f, {{80, 40, kHalfPi}}), 5.760377591802218);
  const double x[3] = {80.1, 39.9, kHalfPi + 0.01};
  const double* px[1] = {x};
  const Eigen::Vector3d xi = f.Error(px);
  ExpectRel(xi[0], -0.100499166665246, 1e-11);
  ExpectRel(xi[1], -0.099499166665237, 1e-11);
  ExpectRel(xi[2], 0.01, 1e-11);
  ExpectRel(Eval(f, {{80.1, 39.9, kHalfPi + 0.01}}), 4.635377591768231);
  // The same prior given by its information matrix.
  const SE2PriorFactor g("X0", Eigen::Vector3d(80, 40, kHalfPi), "information",
                         Diag3(100, 100, 2500));
  ExpectRel(Eval(g, {{80.1, 39.9, kHalfPi + 0.01}}), 4.635377591768231);
}

TEST(Factors, SE2OdometryValuesFromReference) {
  const Eigen::Vector3d m(20, 1.2246467991473533e-15, 0);
  const SE2BetweenFactor f("X0", "X1", m, Diag3(0.04, 0.0016, 0.0004));
  const Pose2 xi(80, 40, kHalfPi);
  const Pose2 xj = xi * Pose2(m[0], m[1], m[2]);
  ExpectRel(Eval(f, {{80, 40, kHalfPi}, {xj.x(), xj.y(), xj.theta()}}), 5.983521143116429);
  const double a[3] = {80, 40, kHalfPi}, b[3] = {80.3, 60.2, kHalfPi - 0.03};
  const double* p[2] = {a, b};
  const Eigen::Vector3d e = f.Error(p);
  ExpectRel(e[0], 0.204484999775013, 1e-11);
  ExpectRel(e[1], -0.296977499662510, 1e-11);
  ExpectRel(e[2], -0.03, 1e-11);
  ExpectRel(Eval(f, {{80, 40, kHalfPi}, {80.3, 60.2, kHalfPi - 0.03}}), -23.225216328544757);
}

TEST(Factors, RangeValueFromReference) {
  // d = |(80, 60) - (3, 4)| = 95.210293561148, l = N1(d - 100; 2).
  const RangeFactor se2r2(RangeFactor::Kind::kSE2R2, "X0", "L0", 100, 2);
  ExpectRel(Eval(se2r2, {{80, 60, 0.7}, {3, 4}}), -4.479746685062030);
  const RangeFactor se2se2(RangeFactor::Kind::kSE2SE2, "X0", "X1", 100, 2);
  ExpectRel(Eval(se2se2, {{80, 60, 0.7}, {3, 4, -2.0}}), -4.479746685062030);
  const RangeFactor r2r2(RangeFactor::Kind::kR2R2, "P0", "P1", 100, 2);
  ExpectRel(Eval(r2r2, {{80, 60}, {3, 4}}), -4.479746685062030);
  ExpectRel(Eval(r2r2, {{3, 4}, {80, 60}}), -4.479746685062030);
}

TEST(Factors, DataAssociationValuesFromReference) {
  // RangeOnlyMultimodalDataAssociation: X1 = (20, 0), L1 = (0, 14.14213562),
  // L2 = (0, 34.14213562), z = 24.494897460297107, sigma = 2, weights 0.5/0.5.
  const DataAssociationFactor f("X1", {"L1", "L2"}, {0.5, 0.5},
                                "SE2R2RangeGaussianLikelihoodFactor", {24.494897460297107}, {2});
  ASSERT_EQ(f.keys(), (std::vector<Key>{"X1", "L1", "L2"}));
  const double x1[3] = {20, 0, kPi / 4}, l1[2] = {0, 14.14213562}, l2[2] = {0, 34.14213562};
  const double* p[3] = {x1, l1, l2};
  double a[2];
  f.ComponentLogLikelihoods(p, a);
  ExpectRel(a[0], -2.305232894324564);
  ExpectRel(a[1], -30.707835413411880);
  // Exact log-sum-exp, not the reference's max-only value -2.305232894324564.
  ExpectRel(f.LogLikelihood(p), -2.305232894324101, 1e-14);
  EXPECT_GT(f.LogLikelihood(p) - a[0], 4e-13);
}

TEST(Factors, HypercubeTransformsFromReference) {
  const double u[3] = {0.7, 0.2, 0.9};
  ExpectRel(NormalQuantile(0.7), 0.524400512708041, 1e-14);
  ExpectRel(NormalQuantile(0.2), -0.841621233572914, 1e-14);
  ExpectRel(NormalQuantile(0.9), 1.281551565544601, 1e-14);

  const SE2PriorFactor prior("X0", Eigen::Vector3d(80, 40, kHalfPi), "covariance",
                             Diag3(0.01, 0.01, 0.0004));
  double x[3];
  prior.Generate(0, u, nullptr, x);
  ExpectRel(x[0], 80.083480899104980);
  ExpectRel(x[1], 40.053512831675810);
  ExpectRel(x[2], 1.596427358105789);

  const SE2BetweenFactor odo("X0", "X1", Eigen::Vector3d(20, 1.2246467991473533e-15, 0),
                             Diag3(0.04, 0.0016, 0.0004));
  const double xi[3] = {80, 40, kHalfPi};
  const double* parents[2] = {xi, nullptr};
  odo.Generate(1, u, parents, x);
  ExpectRel(x[0], 80.032317144430600);
  ExpectRel(x[1], 60.105300028210860);
  ExpectRel(x[2], 1.596427358105789);

  const RangeFactor range(RangeFactor::Kind::kSE2R2, "X0", "L0", 89.44271909999159, 2);
  const double pose[3] = {80, 40, 0.3};
  const double* rp[2] = {pose, nullptr};
  double l[2];
  range.Generate(1, u, rp, l);
  ExpectRel(l[0], 52.036582434426464);
  ExpectRel(l[1], -46.062549884723010);
}

// --- hand computations ---------------------------------------------------------

TEST(Factors, SE2PriorWithFullInformationAndWrap) {
  // P = (1, -2, 3), X = (1.2, -2.1, -3.1): P^-1 X has heading
  // wrap(-6.1) = 0.18318530717958660, xi = Log(P^-1 X) =
  // (-0.20503452854195037, 0.09000498459113576, 0.1831853071795866);
  // l = -0.5 xi^T I xi + 0.5 log det(I) - 1.5 log(2 pi) + log J(xi_theta).
  Eigen::Matrix3d info;
  info << 50, 5, 1, 5, 80, -2, 1, -2, 400;
  const SE2PriorFactor f("X0", Eigen::Vector3d(1, -2, 3), "information", info);
  const double x[3] = {1.2, -2.1, -3.1};
  const double* p[1] = {x};
  const Eigen::Vector3d xi = f.Error(p);
  ExpectRel(xi[0], -0.20503452854195037);
  ExpectRel(xi[1], 0.09000498459113576);
  ExpectRel(xi[2], 0.1831853071795866);
  ExpectRel(f.LogLikelihood(p), -3.538071522106921);
}

TEST(Factors, SE2BetweenWithFullCovariance) {
  // Xi = (2, 1, 0.4), Xj = (4, 3, 1), M = (2.5, 0.8, 0.55):
  // xi = Log(M^-1 Xi^-1 Xj) = (0.24471678536987534, 0.1551816297847198, 0.05),
  // l = log N(xi; 0, C) + log J(0.05) with C below: 1.4982142796008824.
  Eigen::Matrix3d c;
  c << 0.04, 0.01, 0.002, 0.01, 0.09, -0.003, 0.002, -0.003, 0.01;
  const SE2BetweenFactor f("X0", "X1", Eigen::Vector3d(2.5, 0.8, 0.55), c);
  const double a[3] = {2, 1, 0.4}, b[3] = {4, 3, 1.0};
  const double* p[2] = {a, b};
  const Eigen::Vector3d e = f.Error(p);
  ExpectRel(e[0], 0.24471678536987534);
  ExpectRel(e[1], 0.1551816297847198);
  ExpectRel(e[2], 0.05, 1e-12);
  ExpectRel(f.LogLikelihood(p), 1.4982142796008824);
}

TEST(Factors, R2PriorHandValues) {
  // mu = (1, 2), P = (1.3, 1.6), Sigma = [[0.5, 0.1], [0.1, 0.3]]:
  // e = (0.3, -0.4), l = -0.5 e^T Sigma^-1 e - 0.5 log det(2 pi Sigma).
  Eigen::Matrix2d s;
  s << 0.5, 0.1, 0.1, 0.3;
  const R2PriorFactor f("P", Eigen::Vector2d(1, 2), "covariance", s);
  ExpectRel(Eval(f, {{1.3, 1.6}}), -1.3226777810800716);
  // "precision": the matrix is Sigma^-1.
  Eigen::Matrix2d info;
  info << 4, 1, 1, 2;
  const R2PriorFactor g("P", Eigen::Vector2d(1, 2), "precision", info);
  ExpectRel(Eval(g, {{1.3, 1.6}}), -1.0849219918816886);
}

TEST(Factors, R2RelativeHandValues) {
  // delta = P2 - P1 - m = (3, 1) - (0.5, -1) - (2.2, 2.5) = (0.3, -0.5).
  Eigen::Matrix2d s;
  s << 0.2, -0.05, -0.05, 0.1;
  const R2BetweenFactor f("P1", "P2", Eigen::Vector2d(2.2, 2.5), "covariance", s);
  ExpectRel(Eval(f, {{0.5, -1}, {3, 1}}), -1.0722427245258683);
  const R2BetweenFactor g("P1", "P2", Eigen::Vector2d(2.2, 2.5), "precision", s.inverse());
  ExpectRel(Eval(g, {{0.5, -1}, {3, 1}}), -1.0722427245258683, 1e-11);
}

TEST(Factors, SE2SE2AndR2RangeHandValues) {
  // |(1, 2) - (4, 6)| = 5, l = N1(0.5; 0.25) = -2 - 0.5 log(2 pi) - log 0.25.
  const RangeFactor f(RangeFactor::Kind::kSE2SE2, "A0", "B0", 4.5, 0.25);
  ExpectRel(Eval(f, {{1, 2, 0.3}, {4, 6, -1}}), -1.532644172084782);
  ExpectRel(Eval(f, {{1, 2, 0.3}, {4, 6, -1}}), -2.0 - 0.5 * kLogTwoPi - std::log(0.25));
  // |(-1, 1) - (2.5, -3)| = sqrt(28.25), l = N1(d - 5; 0.3).
  const RangeFactor g(RangeFactor::Kind::kR2R2, "P0", "P1", 5.0, 0.3);
  ExpectRel(Eval(g, {{-1, 1}, {2.5, -3}}), -0.2664709306940318);
}

TEST(Factors, SensorNetworkHandValues) {
  // s^2 = sigma^2 R^2/(sigma^2 + R^2), m = R^2 y/(sigma^2 + R^2);
  // w = 1: l = -(d - m)^2/(2 s^2); w = 0: l = log(1 - exp(-d^2/(2 R^2))).
  // Unary: anchor (0.1, 0.2), P = (0.6, 0.8), y = 0.75, sigma = 0.05, R = 0.3.
  const SensorRangeFactor u1("S", Eigen::Vector2d(0.1, 0.2), 0.75, 0.05, 1, 0.3);
  ExpectRel(Eval(u1, {{0.6, 0.8}}), -0.5408580711487164);
  const SensorRangeFactor u0("S", Eigen::Vector2d(0.1, 0.2), 0.75, 0.05, 0, 0.3);
  ExpectRel(Eval(u0, {{0.6, 0.8}}), -0.03432869647581009);
  // Binary: P1 = (0.6, 0.8), P2 = (0.2, -0.1), y = 1, sigma = 0.02, R = 0.5.
  const SensorRangeFactor b1("S1", "S2", 1.0, 0.02, 1, 0.5);
  ExpectRel(Eval(b1, {{0.6, 0.8}, {0.2, -0.1}}), -0.2287444391527304);
  const SensorRangeFactor b0("S1", "S2", 1.0, 0.02, 0, 0.5);
  ExpectRel(Eval(b0, {{0.6, 0.8}, {0.2, -0.1}}), -0.1551391095703485);
  EXPECT_FALSE(u1.IsNormalized());
  // w = 0 is -inf where the sensors coincide.
  EXPECT_EQ(Eval(b0, {{0.3, 0.3}, {0.3, 0.3}}), kNegInf);
}

TEST(Factors, NullHypothesisHandValues) {
  // Components N1(d - 10; 0.5) (w 0.9) and N1(d - 10; 5) (w 0.1), pose (0, 0, 0).
  const NullHypothesisFactor f("X0", "L0", 0.9, 0.1, "SE2R2RangeGaussianLikelihoodFactor", {10},
                               {0.5}, 10);
  // d = |(6, 8.5)| = sqrt(108.25).
  ExpectRel(Eval(f, {{0, 0, 0}, {6, 8.5}}), -0.6428696965188351);
  // d = 30: the null component dominates.
  ExpectRel(Eval(f, {{0, 0, 0}, {30, 0}}), -12.830961538632817);
  // Weight 0 on the null hypothesis: exactly the first component.
  const NullHypothesisFactor g("X0", "L0", 1.0, 0.0, "SE2R2RangeGaussianLikelihoodFactor", {10},
                               {0.5}, 10);
  const RangeFactor c(RangeFactor::Kind::kSE2R2, "X0", "L0", 10, 0.5);
  EXPECT_EQ(Eval(g, {{0, 0, 0}, {6, 8.5}}), Eval(c, {{0, 0, 0}, {6, 8.5}}));
}

TEST(Factors, SE2BearingHandValue) {
  // l = N1(theta2 - theta1 - b; sigma) = N1(0.9 - 0.2 - 0.6; 0.1), unwrapped.
  const SE2BearingFactor f("X0", "X1", 0.6, 0.1, 0.1, 1.0, 0);
  ExpectRel(Eval(f, {{0, 0, 0.2}, {1, 1, 0.9}}), 0.8836465597893732);
}

TEST(Factors, PointObservationHandValue) {
  // X = (1, 2, 0.5), L = (3, 5), z = (3.2, 1.5):
  // e = R(0.5)^T (2, 3) - z = (-0.006558260406645644, 0.17389660846271227),
  // Sigma = [[0.04, 0.01], [0.01, 0.09]], l = log N(e; 0, Sigma).
  Eigen::Matrix2d s;
  s << 0.04, 0.01, 0.01, 0.09;
  const SE2PointObservationFactor f("X0", "L0", Eigen::Vector2d(3.2, 1.5), s);
  const double x[3] = {1, 2, 0.5}, l[2] = {3, 5};
  const double* p[2] = {x, l};
  const Eigen::Vector2d e = f.Error(p);
  ExpectRel(e[0], -0.006558260406645644, 1e-12);
  ExpectRel(e[1], 0.17389660846271227);
  ExpectRel(f.LogLikelihood(p), 0.813007464205968);
  EXPECT_STREQ(f.TypeName(), "SE2R2RelativeGaussianLikelihoodFactor");
  EXPECT_EQ(f.FgFields(), "X0 L0 3.2 1.5 covariance 0.04 0.01 0.01 0.09");
  EXPECT_EQ(f.Role(), FactorRole::kBinary);
  EXPECT_EQ(f.KeySpaces(), (std::vector<Space>{Space::kSE2, Space::kR2}));
  EXPECT_FALSE(f.CanGenerate(0));
  EXPECT_TRUE(f.CanGenerate(1));
  // An unwrapped heading gives the same value.
  const double x2[3] = {1, 2, 0.5 + kTwoPi};
  const double* p2[2] = {x2, l};
  ExpectRel(f.LogLikelihood(p2), 0.813007464205968, 1e-12);
}

// --- residuals against log-likelihoods ---------------------------------------------

struct Case {
  std::string name;
  FactorPtr factor;
  bool se2_jacobian;  // l carries log J(xi_theta) of an SE(2) Gaussian
};

std::vector<Case> AllFactors() {
  Eigen::Matrix3d c3;
  c3 << 0.04, 0.01, 0.002, 0.01, 0.09, -0.003, 0.002, -0.003, 0.01;
  Eigen::Matrix2d c2;
  c2 << 0.2, -0.05, -0.05, 0.1;
  std::vector<Case> cases;
  cases.push_back(
      {"SE2Prior",
       std::make_shared<SE2PriorFactor>("A", Eigen::Vector3d(1, 2, 3), "covariance", c3), true});
  cases.push_back({"SE2Between",
                   std::make_shared<SE2BetweenFactor>("A", "B", Eigen::Vector3d(2, -1, 0.7), c3),
                   true});
  cases.push_back({"SE2R2Range",
                   std::make_shared<RangeFactor>(RangeFactor::Kind::kSE2R2, "A", "B", 3.0, 0.4),
                   false});
  cases.push_back({"SE2SE2Range",
                   std::make_shared<RangeFactor>(RangeFactor::Kind::kSE2SE2, "A", "B", 3.0, 0.4),
                   false});
  cases.push_back({"R2Range",
                   std::make_shared<RangeFactor>(RangeFactor::Kind::kR2R2, "A", "B", 3.0, 0.4),
                   false});
  cases.push_back(
      {"R2Relative",
       std::make_shared<R2BetweenFactor>("A", "B", Eigen::Vector2d(1, 2), "covariance", c2),
       false});
  cases.push_back({"R2RelativePrecision",
                   std::make_shared<R2BetweenFactor>("A", "B", Eigen::Vector2d(1, 2), "precision",
                                                     c2.inverse()),
                   false});
  cases.push_back({"R2Prior",
                   std::make_shared<R2PriorFactor>("A", Eigen::Vector2d(1, 2), "covariance", c2),
                   false});
  cases.push_back({"R2RangePrior",
                   std::make_shared<R2RangePriorFactor>("A", Eigen::Vector2d(1, 2), 3.0, 0.5),
                   false});
  cases.push_back(
      {"SensorUnaryW1",
       std::make_shared<SensorRangeFactor>("A", Eigen::Vector2d(0.5, 0.5), 2.0, 0.3, 1, 1.5),
       false});
  cases.push_back(
      {"SensorBinaryW1", std::make_shared<SensorRangeFactor>("A", "B", 2.0, 0.3, 1, 1.5), false});
  cases.push_back(
      {"SensorUnaryW0",
       std::make_shared<SensorRangeFactor>("A", Eigen::Vector2d(0.5, 0.5), 2.0, 0.3, 0, 1.5),
       false});
  cases.push_back(
      {"SensorBinaryW0", std::make_shared<SensorRangeFactor>("A", "B", 2.0, 0.3, 0, 1.5), false});
  cases.push_back(
      {"SE2Bearing", std::make_shared<SE2BearingFactor>("A", "B", 0.3, 0.2, 0.1, 1.0, 0), false});
  cases.push_back({"PointObservation",
                   std::make_shared<SE2PointObservationFactor>("A", "B", Eigen::Vector2d(1, -2),
                                                               Eigen::Matrix2d(c2 * 0.1)),
                   false});
  cases.push_back({"DataAssociation",
                   std::make_shared<DataAssociationFactor>(
                       "A", std::vector<Key>{"B", "C"}, std::vector<double>{0.3, 0.7},
                       "SE2R2RangeGaussianLikelihoodFactor", std::vector<double>{3.0},
                       std::vector<double>{0.5}),
                   false});
  cases.push_back({"NullHypoRange",
                   std::make_shared<NullHypothesisFactor>(
                       "A", "B", 0.8, 0.2, "SE2R2RangeGaussianLikelihoodFactor",
                       std::vector<double>{3.0}, std::vector<double>{0.5}, 5.0),
                   false});
  cases.push_back({"NullHypoSE2",
                   std::make_shared<NullHypothesisFactor>(
                       "A", "B", 0.8, 0.2, "SE2RelativeGaussianLikelihoodFactor",
                       std::vector<double>{1, 0, 0.2}, std::vector<double>{0.1}, 5.0),
                   false});
  return cases;
}

Coordinates RandomCoordinates(const Factor& f, Rng& rng, double extent) {
  Coordinates x;
  for (Space s : f.KeySpaces()) {
    std::vector<double> v;
    v.push_back(rng.Uniform(-extent, extent));
    v.push_back(rng.Uniform(-extent, extent));
    if (s == Space::kSE2) v.push_back(rng.Uniform(-kPi, kPi));
    x.push_back(v);
  }
  return x;
}

TEST(Factors, ResidualsAgreeWithLogLikelihoods) {
  Rng rng(2024);
  int checked = 0;
  for (const Case& c : AllFactors()) {
    const Factor& f = *c.factor;
    if (f.ResidualDimension() == 0) continue;
    for (int trial = 0; trial < 200; ++trial) {
      const Coordinates x = RandomCoordinates(f, rng, 3.0);
      const std::vector<double> r = ResidualOf(f, x);
      double expected = f.LogNormalizer();
      for (double v : r) expected -= 0.5 * v * v;
      if (c.se2_jacobian) {
        std::vector<const double*> p;
        for (const auto& v : x) p.push_back(v.data());
        double theta = 0.0;
        if (const auto* prior = dynamic_cast<const SE2PriorFactor*>(&f))
          theta = prior->Error(p.data())[2];
        if (const auto* between = dynamic_cast<const SE2BetweenFactor*>(&f))
          theta = between->Error(p.data())[2];
        expected += LogExpJacobianCorrection(theta);
      }
      ExpectRel(Eval(f, x), expected, 1e-11);
      ++checked;
    }
  }
  EXPECT_EQ(checked, 200 * 13);
}

TEST(Factors, LogNormalizersAreTheGaussianNormalizers) {
  const RangeFactor r(RangeFactor::Kind::kR2R2, "A", "B", 3.0, 0.4);
  ExpectRel(r.LogNormalizer(), -0.5 * kLogTwoPi - std::log(0.4), 1e-15);
  const SE2BetweenFactor b("A", "B", Eigen::Vector3d(1, 0, 0), Diag3(0.04, 0.0016, 0.0004));
  ExpectRel(b.LogNormalizer(), -0.5 * (3 * kLogTwoPi + std::log(0.04 * 0.0016 * 0.0004)), 1e-14);
  // Factors without a least-squares form.
  const SensorRangeFactor w0("A", "B", 2.0, 0.3, 0, 1.5);
  EXPECT_EQ(w0.ResidualDimension(), 0);
  const DataAssociationFactor da("A", {"B", "C"}, {0.5, 0.5}, "R2RangeGaussianLikelihoodFactor",
                                 {1.0}, {0.1});
  EXPECT_EQ(da.ResidualDimension(), 0);
}

// --- extreme inputs ------------------------------------------------------------------

TEST(Factors, LogLikelihoodIsNeverNaNAtCoincidentPoints) {
  for (const Case& c : AllFactors()) {
    const Factor& f = *c.factor;
    for (double v : {0.0, 1.0, -3.5}) {
      Coordinates x;
      for (Space s : f.KeySpaces())
        x.push_back(s == Space::kSE2 ? std::vector<double>{v, v, 0.0} : std::vector<double>{v, v});
      const double l = Eval(f, x);
      EXPECT_FALSE(std::isnan(l)) << c.name << " at all variables = " << v;
      EXPECT_NE(l, std::numeric_limits<double>::infinity()) << c.name;
    }
  }
}

// Translations up to 1e300 and huge headings: finite or -inf, never NaN or +inf.
TEST(Factors, LogLikelihoodIsNeverNaNAtHugeInputs) {
  Rng rng(99);
  for (const Case& c : AllFactors()) {
    const Factor& f = *c.factor;
    for (double scale : {1e6, 1e150, 1e300}) {
      for (int trial = 0; trial < 20; ++trial) {
        Coordinates x;
        for (Space s : f.KeySpaces()) {
          std::vector<double> v{scale * rng.Uniform(-1, 1), scale * rng.Uniform(-1, 1)};
          if (s == Space::kSE2) v.push_back(trial % 2 ? rng.Uniform(-kPi, kPi) : 1e-12);
          x.push_back(v);
        }
        const double l = Eval(f, x);
        EXPECT_FALSE(std::isnan(l)) << c.name << " at translations ~" << scale;
        EXPECT_NE(l, std::numeric_limits<double>::infinity()) << c.name;
      }
    }
    // Huge headings on every SE2 variable (3e299 is one that WrapAngle
    // fails to bring into range).
    for (double heading : {1e300, 3e299, -8.54182e15}) {
      Coordinates x;
      for (Space s : f.KeySpaces())
        x.push_back(s == Space::kSE2 ? std::vector<double>{1, 2, heading}
                                     : std::vector<double>{1, 2});
      const double l = Eval(f, x);
      EXPECT_FALSE(std::isnan(l)) << c.name << " at heading " << heading;
      EXPECT_NE(l, std::numeric_limits<double>::infinity()) << c.name;
    }
  }
}

// BUG (problems/gaussian_noise.h GaussianNoise::LogDensity, reached from
// every Gaussian factor): when finite inputs near the overflow threshold make
// the error vector overflow (R2: x2 - x1 - m = inf; SE(2): the rotation or
// the log map gives inf or inf - inf), Whiten computes U e with U's zeros or
// opposite-signed terms, 0 * inf or inf - inf = NaN, and LogLikelihood
// returns NaN instead of -inf. Range factors return -inf here. Fix: in
// LogDensity (double path) return -inf when e is not finite but the inputs
// are, e.g. in FactorImpl::LogLikelihood map a NaN result with finite inputs
// to -inf.
TEST(Factors, LogLikelihoodIsNeverNaNWhenTheErrorOverflows) {
  Rng rng(98);
  for (const Case& c : AllFactors()) {
    const Factor& f = *c.factor;
    int nan = 0, plus_inf = 0;
    for (double scale : {1e308, std::numeric_limits<double>::max()}) {
      for (int trial = 0; trial < 20; ++trial) {
        Coordinates x;
        for (Space s : f.KeySpaces()) {
          std::vector<double> v{scale * rng.Uniform(-1, 1), scale * rng.Uniform(-1, 1)};
          if (s == Space::kSE2) v.push_back(trial % 2 ? rng.Uniform(-kPi, kPi) : 1e-12);
          x.push_back(v);
        }
        const double l = Eval(f, x);
        nan += std::isnan(l);
        plus_inf += l == std::numeric_limits<double>::infinity();
      }
    }
    EXPECT_EQ(nan, 0) << c.name << ": NaN in " << nan
                      << " of 40 evaluations at translations ~1e308";
    EXPECT_EQ(plus_inf, 0) << c.name;
  }
}

// --- constructor validation ----------------------------------------------------------

TEST(Factors, BadSigmaThrowsNamingTheField) {
  for (double bad : {0.0, -1.0, std::nan(""), std::numeric_limits<double>::infinity()}) {
    ExpectInputError([&] { RangeFactor(RangeFactor::Kind::kR2R2, "A", "B", 1.0, bad); }, "sigma");
    ExpectInputError([&] { R2RangePriorFactor("A", Eigen::Vector2d(0, 0), 1.0, bad); }, "sigma");
    ExpectInputError([&] { SensorRangeFactor("A", "B", 1.0, bad, 1, 1.0); }, "sigma");
    ExpectInputError([&] { SensorRangeFactor("A", "B", 1.0, 0.1, 1, bad); }, "unobserved_sigma");
    ExpectInputError([&] { SE2BearingFactor("A", "B", 0.1, bad, 0.1, 1.0, 0); }, "sigma");
    ExpectInputError(
        [&] {
          NullHypothesisFactor("A", "B", 0.5, 0.5, "R2RangeGaussianLikelihoodFactor", {1.0}, {0.1},
                               bad);
        },
        "NullSigmaScale");
  }
  ExpectInputError([] { RangeFactor(RangeFactor::Kind::kR2R2, "A", "B", -1.0, 0.1); }, "range");
  ExpectInputError([] { SensorRangeFactor("A", "B", 1.0, 0.1, 2, 1.0); }, "observed_flag");
}

TEST(Factors, BadCovarianceThrowsNamingTheField) {
  const Eigen::Matrix3d indefinite = Diag3(1.0, -0.1, 1.0);
  Eigen::Matrix3d asymmetric = Diag3(1.0, 1.0, 1.0);
  asymmetric(0, 1) = 0.5;
  const Eigen::Matrix3d singular = Diag3(1.0, 0.0, 1.0);
  ExpectInputError([&] { SE2BetweenFactor("A", "B", Eigen::Vector3d::Zero(), indefinite); },
                   "covariance is not positive definite");
  ExpectInputError([&] { SE2BetweenFactor("A", "B", Eigen::Vector3d::Zero(), singular); },
                   "covariance is not positive definite");
  ExpectInputError([&] { SE2BetweenFactor("A", "B", Eigen::Vector3d::Zero(), asymmetric); },
                   "covariance is not symmetric");
  ExpectInputError([&] { SE2PriorFactor("A", Eigen::Vector3d::Zero(), "information", indefinite); },
                   "information is not positive definite");
  ExpectInputError([&] { SE2PriorFactor("A", Eigen::Vector3d::Zero(), "covariance", asymmetric); },
                   "covariance is not symmetric");
  ExpectInputError(
      [&] { SE2PriorFactor("A", Eigen::Vector3d::Zero(), "precision", Diag3(1, 1, 1)); },
      "covariance\" or \"information");
  Eigen::Matrix2d a2;
  a2 << 1, 0.3, 0.2, 1;
  ExpectInputError([&] { R2PriorFactor("A", Eigen::Vector2d::Zero(), "precision", a2); },
                   "precision is not symmetric");
  ExpectInputError(
      [&] {
        R2BetweenFactor("A", "B", Eigen::Vector2d::Zero(), "covariance",
                        -Eigen::Matrix2d::Identity());
      },
      "covariance is not positive definite");
  ExpectInputError([&] { SE2PointObservationFactor("A", "B", Eigen::Vector2d::Zero(), a2); },
                   "covariance is not symmetric");
  ExpectInputError(
      [&] {
        SE2PointObservationFactor("A", "B", Eigen::Vector2d::Zero(), Eigen::Matrix2d::Zero());
      },
      "covariance is not positive definite");
  ExpectInputError(
      [&] {
        SE2PointObservationFactor("A", "B", Eigen::Vector2d(std::nan(""), 0),
                                  Eigen::Matrix2d::Identity());
      },
      "dx");
  Eigen::Matrix2d nan2 = Eigen::Matrix2d::Identity();
  nan2(1, 1) = std::nan("");
  ExpectInputError([&] { R2PriorFactor("A", Eigen::Vector2d::Zero(), "covariance", nan2); },
                   "covariance has a non-finite entry");
}

TEST(Factors, BadMixtureWeightsThrow) {
  const std::string range = "R2RangeGaussianLikelihoodFactor";
  ExpectInputError(
      [&] {
        DataAssociationFactor("A", {"B", "C"}, {-0.5, 1.5}, range, {1.0}, {0.1});
      },
      "Weights must be non-negative");
  ExpectInputError(
      [&] {
        DataAssociationFactor("A", {"B", "C"}, {0.5, 1.0}, range, {1.0}, {0.1});
      },
      "Weights must sum to 1");
  ExpectInputError(
      [&] {
        DataAssociationFactor("A", {"B", "C"}, {1.0}, range, {1.0}, {0.1});
      },
      "Weights needs 2 numbers");
  ExpectInputError(
      [&] {
        DataAssociationFactor("A", {"B", "A"}, {0.5, 0.5}, range, {1.0}, {0.1});
      },
      "is the observer");
  ExpectInputError([&] { NullHypothesisFactor("A", "B", 0.6, 0.6, range, {1.0}, {0.1}, 5.0); },
                   "Weights must sum to 1");
  ExpectInputError([&] { NullHypothesisFactor("A", "B", -0.1, 1.1, range, {1.0}, {0.1}, 5.0); },
                   "Weights must be non-negative");
  ExpectInputError([&] { DataAssociationFactor("A", {"B"}, {1.0}, "NoSuchFactor", {1.0}, {0.1}); },
                   "unknown Binary factor class");
  ExpectInputError(
      [&] {
        DataAssociationFactor("A", {"B"}, {1.0}, range, {1.0, 2.0}, {0.1});
      },
      "Observation");
}

}  // namespace
}  // namespace nsfg
