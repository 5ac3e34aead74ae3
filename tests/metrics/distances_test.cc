#include "metrics/distances.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "problems/core.h"
#include "problems/math.h"
#include "problems/random.h"

namespace nsfg {
namespace {

Layout R2Layout() { return Layout({Variable{"L0", VariableKind::kLandmark, Space::kR2}}); }
Layout R1Layout() { return Layout({Variable{"r", VariableKind::kMeasurement, Space::kR1}}); }

// n rows of N(mean, stddev^2 I).
Eigen::MatrixXd Normals(int n, const Eigen::VectorXd& mean, double stddev, std::uint64_t seed) {
  Rng rng(seed);
  Eigen::MatrixXd m(n, mean.size());
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < mean.size(); ++j) m(i, j) = rng.Normal(mean[j], stddev);
  }
  return m;
}

// E|N(m, s^2)| = s sqrt(2/pi) exp(-m^2 / (2 s^2)) + m (1 - 2 Phi(-m/s)).
double MeanAbsNormal(double m, double s) {
  return s * std::sqrt(2.0 / kPi) * std::exp(-m * m / (2.0 * s * s)) +
         m * (1.0 - 2.0 * NormalCdf(-m / s));
}

TEST(Distances, IdenticalSetsAreNearZero) {
  const Eigen::MatrixXd a = Normals(500, Eigen::Vector2d::Zero(), 1.0, 1);
  const MmdResult mmd = Mmd(a, a, R2Layout());
  EXPECT_GT(mmd.bandwidth, 0.0);
  EXPECT_NEAR(mmd.mmd2, 0.0, 5e-3);  // unbiased: -O(1/n) for identical inputs
  DistanceOptions v;
  v.energy_u_statistic = false;
  EXPECT_NEAR(EnergyDistance(a, a, R2Layout(), v), 0.0, 1e-12);
  // U-statistic with identical inputs: exactly -(2/n) * mean_{i!=j}|a_i - a_j|
  // (the cross term keeps its zero diagonal), here about -0.007.
  EXPECT_NEAR(EnergyDistance(a, a, R2Layout()), 0.0, 1e-2);
  EXPECT_NEAR(SlicedWasserstein2Squared(a, a, R2Layout()), 0.0, 1e-24);
  EXPECT_DOUBLE_EQ(AuthorsMmd(a, a, R2Layout(), 1.0), 0.0);
}

TEST(Distances, MmdMatchesClosedFormForShiftedGaussians) {
  // X ~ N(mu1, s^2 I_D), Y ~ N(mu2, s^2 I_D), k = exp(-|x-y|^2 / (2 h^2)):
  // E k(X, Y) = (h^2 / (h^2 + 2 s^2))^(D/2) exp(-|d|^2 / (2 (h^2 + 2 s^2))),
  // so MMD^2 = 2 (h^2/(h^2+2s^2))^(D/2) (1 - exp(-|d|^2 / (2 (h^2 + 2 s^2)))).
  const double h = 1.0, s = 1.0, delta = 1.0;
  const double c = h * h + 2.0 * s * s;
  const double expected = 2.0 * (h * h / c) * (1.0 - std::exp(-delta * delta / (2.0 * c)));
  const Eigen::MatrixXd a = Normals(2000, Eigen::Vector2d::Zero(), s, 2);
  const Eigen::MatrixXd b = Normals(2000, Eigen::Vector2d(delta, 0.0), s, 3);
  DistanceOptions options;
  options.bandwidth = h;
  const MmdResult mmd = Mmd(a, b, R2Layout(), options);
  EXPECT_DOUBLE_EQ(mmd.bandwidth, h);
  // Standard error of MMD^2_u at n = m = 2000 is ~0.0054 (20 replications
  // with other seeds); tolerance ~3.3 standard errors.
  EXPECT_NEAR(mmd.mmd2, expected, 0.018) << "closed form " << expected;
  EXPECT_DOUBLE_EQ(AuthorsMmd(a, b, R2Layout(), h), std::sqrt(std::max(0.0, mmd.mmd2)));
  // Median heuristic: separated sets score far above the noise floor.
  const MmdResult median = Mmd(a, b, R2Layout());
  const double floor = NoiseFloor(
      a,
      [](const Eigen::MatrixXd& x, const Eigen::MatrixXd& y) { return Mmd(x, y, R2Layout()).mmd2; },
      4);
  EXPECT_GT(median.mmd2, 10.0 * std::abs(floor));
}

TEST(Distances, SubsamplingIsReproducibleFromTheSeed) {
  const Eigen::MatrixXd a = Normals(600, Eigen::Vector2d::Zero(), 1.0, 5);
  const Eigen::MatrixXd b = Normals(600, Eigen::Vector2d(0.5, 0.0), 1.0, 6);
  DistanceOptions o;
  o.max_points = 200;
  o.seed = 11;
  const double first = Mmd(a, b, R2Layout(), o).mmd2;
  EXPECT_EQ(first, Mmd(a, b, R2Layout(), o).mmd2);
  o.seed = 12;
  EXPECT_NE(first, Mmd(a, b, R2Layout(), o).mmd2);
  EXPECT_EQ(EnergyDistance(a, b, R2Layout(), o), EnergyDistance(a, b, R2Layout(), o));
}

TEST(Distances, EnergyDistanceOfTwoNormals) {
  const double m1 = 0.0, s1 = 1.0, m2 = 1.0, s2 = 2.0;
  const double expected = 2.0 * MeanAbsNormal(m2 - m1, std::hypot(s1, s2)) -
                          MeanAbsNormal(0.0, std::sqrt(2.0) * s1) -
                          MeanAbsNormal(0.0, std::sqrt(2.0) * s2);
  const Eigen::MatrixXd a = Normals(8000, Eigen::VectorXd::Constant(1, m1), s1, 7);
  const Eigen::MatrixXd b = Normals(8000, Eigen::VectorXd::Constant(1, m2), s2, 8);
  DistanceOptions o;
  o.max_points = 8000;
  // Standard error ~0.059 at n = 1000 (20 replications), so ~0.021 here;
  // tolerance ~3.3 standard errors.
  EXPECT_NEAR(EnergyDistance(a, b, R1Layout(), o), expected, 0.07) << "closed form " << expected;
}

TEST(Distances, OneDimensionalW2ByHand) {
  EXPECT_NEAR(Wasserstein2Squared1d({0.0, 1.0}, {2.0, 3.0}), 4.0, 1e-15);
  // Quantile matching for unequal sizes: quantile functions differ by 0.5
  // on u in [1/3, 2/3): 0.25 * 1/3.
  EXPECT_NEAR(Wasserstein2Squared1d({1.0, 0.0}, {0.0, 0.5, 1.0}), 1.0 / 12.0, 1e-15);
}

TEST(Distances, SlicedW2OfShiftedAndScaledGaussians) {
  // Shift d in D = 2: W2^2 along u is (d.u)^2, averaging to |d|^2 / D.
  const Eigen::MatrixXd a = Normals(2000, Eigen::Vector2d::Zero(), 1.0, 9);
  const Eigen::MatrixXd b = Normals(2000, Eigen::Vector2d(3.0, 0.0), 1.0, 10);
  DistanceOptions o;
  o.num_projections = 2000;
  // Standard deviation over 20 replications (other seeds) ~0.11.
  EXPECT_NEAR(SlicedWasserstein2Squared(a, b, R2Layout(), o), 9.0 / 2.0, 0.35);
  // 1-D normals: W2^2 = (m1 - m2)^2 + (s1 - s2)^2 = 1 + 1, unequal sizes.
  const Eigen::MatrixXd c = Normals(3000, Eigen::VectorXd::Zero(1), 1.0, 11);
  const Eigen::MatrixXd d = Normals(2000, Eigen::VectorXd::Ones(1), 2.0, 12);
  o.num_projections = 1;
  // Standard deviation over 20 replications ~0.10.
  EXPECT_NEAR(SlicedWasserstein2Squared(c, d, R1Layout(), o), 2.0, 0.33);
}

TEST(Distances, CircularCoordinatesAreEmbedded) {
  const Layout layout({Variable{"X0", VariableKind::kPose, Space::kSE2}});
  Eigen::MatrixXd a(3, 3), b(3, 3);
  a.setZero();
  b.setZero();
  a.col(2).setConstant(kPi - 0.01);
  b.col(2).setConstant(-kPi + 0.01);
  DistanceOptions v;
  v.energy_u_statistic = false;
  // Chord between the two headings: 2 sin(0.01); energy = 2 * chord.
  EXPECT_NEAR(EnergyDistance(a, b, layout, v), 4.0 * std::sin(0.01), 1e-12);
  const Eigen::MatrixXd e = EmbedCircular(a, layout, 2.0);
  ASSERT_EQ(e.cols(), 4);
  EXPECT_NEAR(e(0, 2), 2.0 * std::cos(kPi - 0.01), 1e-15);
  EXPECT_NEAR(e(0, 3), 2.0 * std::sin(kPi - 0.01), 1e-15);
}

TEST(Distances, KolmogorovSmirnov) {
  Eigen::MatrixXd x(3, 1), y(3, 1);
  x << 1.0, 2.0, 3.0;
  y << 4.0, 5.0, 6.0;
  const auto disjoint = MarginalKs(x, y, R1Layout());
  ASSERT_EQ(disjoint.size(), 1u);
  EXPECT_EQ(disjoint[0].column, "r.x");
  EXPECT_DOUBLE_EQ(disjoint[0].statistic, 1.0);
  // Kolmogorov distribution: Q(1) = 0.26999967; both series agree at the
  // switch.
  EXPECT_NEAR(KolmogorovSurvival(1.0), 0.2699996716, 1e-9);
  EXPECT_NEAR(KolmogorovSurvival(1.18 - 1e-12), KolmogorovSurvival(1.18), 1e-10);
  EXPECT_EQ(KolmogorovSurvival(0.0), 1.0);

  const Eigen::MatrixXd a = Normals(1000, Eigen::Vector2d::Zero(), 1.0, 13);
  const Eigen::MatrixXd same = Normals(1000, Eigen::Vector2d::Zero(), 1.0, 14);
  const Eigen::MatrixXd shifted = Normals(1000, Eigen::Vector2d(0.5, 0.0), 1.0, 15);
  for (const KsResult& r : MarginalKs(a, same, R2Layout())) EXPECT_GT(r.p_value, 0.01) << r.column;
  const auto ks = MarginalKs(a, shifted, R2Layout());
  EXPECT_LT(ks[0].p_value, 1e-10);
  EXPECT_GT(ks[1].p_value, 0.01);
}

TEST(Distances, NoiseFloorIsReproducible) {
  const Eigen::MatrixXd ref = Normals(800, Eigen::Vector2d::Zero(), 1.0, 16);
  const SampleMetric energy = [](const Eigen::MatrixXd& x, const Eigen::MatrixXd& y) {
    return EnergyDistance(x, y, R2Layout());
  };
  const double f = NoiseFloor(ref, energy, 3);
  EXPECT_EQ(f, NoiseFloor(ref, energy, 3));
  EXPECT_LT(std::abs(f), 0.02);
  EXPECT_THROW(NoiseFloor(ref.topRows(3), energy, 3), InputError);
}

TEST(Distances, SystematicResamplingFollowsWeights) {
  SampleSet set;
  set.layout = R1Layout();
  set.samples.resize(2, 1);
  set.samples << 1.0, 2.0;
  set.log_weights = Eigen::Vector2d(std::log(0.75), std::log(0.25));
  for (std::uint64_t seed : {0u, 1u, 2u}) {
    const Eigen::MatrixXd r = ResampleEqualWeights(set, 4, seed);
    ASSERT_EQ(r.rows(), 4);
    EXPECT_EQ((r.array() == 1.0).count(), 3) << "seed " << seed;
    EXPECT_EQ((r.array() == 2.0).count(), 1) << "seed " << seed;
  }
}

TEST(Distances, OptionsAndShapesAreValidated) {
  const Eigen::MatrixXd a = Normals(10, Eigen::Vector2d::Zero(), 1.0, 17);
  DistanceOptions o;
  o.num_projections = 0;
  EXPECT_THROW(SlicedWasserstein2Squared(a, a, R2Layout(), o), std::invalid_argument);
  EXPECT_THROW(Mmd(a, a, R1Layout()), InputError);
}

}  // namespace
}  // namespace nsfg
