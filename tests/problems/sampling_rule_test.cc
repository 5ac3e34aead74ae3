// The ancestral-sampling rules (Factor::Generate, docs/MODEL.md §3) reproduce
// the factor's conditional density, and LogTreeCorrection = log f - log q is
// right.
//
// Method: 1e5 uniform draws (fixed seeds, so every test is deterministic)
// pushed through Generate from a fixed parent, then one-sample
// Kolmogorov-Smirnov tests of 1-D statistics with known CDFs, rejecting when
// the KS statistic exceeds 1.95/sqrt(n) (alpha ~ 0.001):
//  * Gaussian rules: every whitened error component (the factor's own
//    Residual, U Log(...) for SE(2)) and every normalised pairwise sum and
//    difference is N(0, 1);
//  * rings: the distance to the centre is N(r, sigma) (r >> sigma, so the
//    fold at 0 is negligible) and the direction is U(-pi, pi); SE2-SE2 also
//    a uniform relative heading;
//  * mixtures: the mixture CDF.
// Tree corrections: 0 for Gaussian rules; for rings, pointwise against the
// folded ring density written out here, and by importance weighting:
// E_q[exp(c) g] = integral of f g over the child's space, computed in closed
// form or by quadrature, within 4 Monte-Carlo standard errors.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "problems/factors.h"
#include "problems/factors/point_observation.h"
#include "problems/math.h"
#include "problems/pose2.h"
#include "problems/random.h"

namespace nsfg {
namespace {

constexpr int kDraws = 100000;

using Coordinates = std::vector<std::vector<double>>;

double NormalPdf(double x) { return std::exp(-0.5 * x * x) / std::sqrt(kTwoPi); }
double StdNormalCdf(double x) { return NormalCdf(x); }
double UniformAngleCdf(double a) { return std::clamp((a + kPi) / kTwoPi, 0.0, 1.0); }

// One-sample KS statistic sup |F_n - F|.
double KsStatistic(std::vector<double> x, const std::function<double(double)>& cdf) {
  std::sort(x.begin(), x.end());
  const double n = static_cast<double>(x.size());
  double d = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double f = cdf(x[i]);
    d = std::max({d, (i + 1) / n - f, f - i / n});
  }
  return d;
}

void ExpectKs(const std::vector<double>& x, const std::function<double(double)>& cdf,
              const std::string& what) {
  ASSERT_FALSE(x.empty());
  const double d = KsStatistic(x, cdf);
  EXPECT_LE(d, 1.95 / std::sqrt(static_cast<double>(x.size())))
      << what << ": KS statistic " << d << " with n = " << x.size();
}

std::vector<const double*> Pointers(const Coordinates& x) {
  std::vector<const double*> p;
  for (const auto& v : x) p.push_back(v.data());
  return p;
}

// `n` full coordinate sets: the parents fixed, slot `child` generated.
std::vector<Coordinates> Draw(const Factor& f, int child, const Coordinates& parents, int n,
                              std::uint64_t seed) {
  EXPECT_TRUE(f.CanGenerate(child)) << f.TypeName() << " slot " << child;
  const int dim = SpaceDimension(f.KeySpaces()[child]);
  Rng rng(seed);
  std::vector<Coordinates> out;
  out.reserve(n);
  Coordinates x = parents;
  x[child].assign(dim, 0.0);
  const std::vector<const double*> p = Pointers(x);
  for (int i = 0; i < n; ++i) {
    double u[3];
    for (int k = 0; k < dim; ++k) u[k] = rng.UniformOpen();
    Coordinates y = x;
    f.Generate(child, u, p.data(), y[child].data());
    out.push_back(std::move(y));
  }
  return out;
}

std::vector<double> Residual(const Factor& f, const Coordinates& x) {
  std::vector<double> r(f.ResidualDimension());
  f.Residual(Pointers(x).data(), r.data());
  return r;
}

// Gaussian rule: the whitened errors of the generated children are iid N(0, 1)
// and the rule is exact (LogTreeCorrection 0).
void ExpectWhitenedStandardNormal(const Factor& f, int child, const Coordinates& parents,
                                  std::uint64_t seed, const std::string& name) {
  const std::vector<Coordinates> draws = Draw(f, child, parents, kDraws, seed);
  const int k = f.ResidualDimension();
  ASSERT_GT(k, 0);
  std::vector<std::vector<double>> r(k);
  for (const Coordinates& x : draws) {
    const std::vector<double> v = Residual(f, x);
    for (int i = 0; i < k; ++i) r[i].push_back(v[i]);
  }
  for (int i = 0; i < k; ++i) ExpectKs(r[i], StdNormalCdf, name + " r" + std::to_string(i));
  for (int i = 0; i < k; ++i) {
    for (int j = i + 1; j < k; ++j) {
      std::vector<double> sum, diff;
      for (int n = 0; n < kDraws; ++n) {
        sum.push_back((r[i][n] + r[j][n]) / std::sqrt(2.0));
        diff.push_back((r[i][n] - r[j][n]) / std::sqrt(2.0));
      }
      ExpectKs(sum, StdNormalCdf,
               name + " (r" + std::to_string(i) + "+r" + std::to_string(j) + ")");
      ExpectKs(diff, StdNormalCdf,
               name + " (r" + std::to_string(i) + "-r" + std::to_string(j) + ")");
    }
  }
  EXPECT_FALSE(f.HasTreeCorrection()) << name;
  for (int n = 0; n < 100; ++n)
    EXPECT_EQ(f.LogTreeCorrection(child, Pointers(draws[n]).data()), 0.0) << name;
}

// Ring rule around `centre`: distance ~ N(mean, sd), direction ~ U(-pi, pi).
// For range-type factors the residual is (d - mean)/sd as well.
void ExpectRing(const Factor& f, int child, const Coordinates& parents, const double* centre,
                double mean, double sd, std::uint64_t seed, const std::string& name,
                bool check_residual = true) {
  ASSERT_GT(mean, 8 * sd) << "the test assumes a negligible fold at 0";
  EXPECT_TRUE(f.HasTreeCorrection()) << name;
  const std::vector<Coordinates> draws = Draw(f, child, parents, kDraws, seed);
  std::vector<double> d, angle, residual;
  for (const Coordinates& x : draws) {
    const double dx = x[child][0] - centre[0], dy = x[child][1] - centre[1];
    d.push_back(std::hypot(dx, dy));
    angle.push_back(std::atan2(dy, dx));
    if (check_residual) residual.push_back(Residual(f, x)[0]);
  }
  ExpectKs(
      d, [&](double v) { return NormalCdf((v - mean) / sd); }, name + " distance");
  ExpectKs(angle, UniformAngleCdf, name + " direction");
  if (check_residual) ExpectKs(residual, StdNormalCdf, name + " residual");
}

Eigen::Matrix3d FullCovariance3() {
  Eigen::Matrix3d c;
  c << 0.04, 0.012, 0.002, 0.012, 0.09, -0.004, 0.002, -0.004, 0.01;
  return c;
}

Eigen::Matrix2d FullCovariance2() {
  Eigen::Matrix2d c;
  c << 0.2, -0.07, -0.07, 0.1;
  return c;
}

// --- Gaussian rules -----------------------------------------------------------------

TEST(SamplingRule, SE2PriorReproducesItsDensity) {
  const SE2PriorFactor f("X", Eigen::Vector3d(3, -1, 2.9), "covariance", FullCovariance3());
  ASSERT_TRUE(f.CanGenerate(0));
  ExpectWhitenedStandardNormal(f, 0, {{0, 0, 0}}, 101, "SE2 prior");
  // Also through an information matrix (the rule uses Sigma = I^-1).
  const SE2PriorFactor g("X", Eigen::Vector3d(3, -1, 2.9), "information",
                         Eigen::Matrix3d(FullCovariance3().inverse()));
  ExpectWhitenedStandardNormal(g, 0, {{0, 0, 0}}, 102, "SE2 prior (information)");
}

TEST(SamplingRule, SE2BetweenReproducesItsDensityInBothDirections) {
  const SE2BetweenFactor f("A", "B", Eigen::Vector3d(2.0, -0.5, 2.8), FullCovariance3());
  ExpectWhitenedStandardNormal(f, 1, {{1, 2, -2.5}, {}}, 111, "SE2 between child 1");
  ExpectWhitenedStandardNormal(f, 0, {{}, {1, 2, -2.5}}, 112, "SE2 between child 0");
}

TEST(SamplingRule, R2PriorReproducesItsDensity) {
  const R2PriorFactor f("P", Eigen::Vector2d(1, -2), "covariance", FullCovariance2());
  ExpectWhitenedStandardNormal(f, 0, {{}}, 121, "R2 prior");
  const R2PriorFactor g("P", Eigen::Vector2d(1, -2), "precision",
                        Eigen::Matrix2d(FullCovariance2().inverse()));
  ExpectWhitenedStandardNormal(g, 0, {{}}, 122, "R2 prior (precision)");
}

TEST(SamplingRule, R2BetweenReproducesItsDensityInBothDirections) {
  const R2BetweenFactor f("A", "B", Eigen::Vector2d(1.5, 0.5), "covariance", FullCovariance2());
  ExpectWhitenedStandardNormal(f, 1, {{-1, 3}, {}}, 131, "R2 between child 1");
  ExpectWhitenedStandardNormal(f, 0, {{}, {-1, 3}}, 132, "R2 between child 0");
}

TEST(SamplingRule, PointObservationReproducesItsDensity) {
  const SE2PointObservationFactor f("X", "L", Eigen::Vector2d(4, -1), FullCovariance2());
  EXPECT_FALSE(f.CanGenerate(0));
  ExpectWhitenedStandardNormal(f, 1, {{2, 1, 2.2}, {}}, 141, "point observation");
  // The mean of the generated landmark is t + R(theta) z.
  const std::vector<Coordinates> draws = Draw(f, 1, {{2, 1, 2.2}, {}}, kDraws, 142);
  double mx = 0, my = 0;
  for (const Coordinates& x : draws) {
    mx += x[1][0] / kDraws;
    my += x[1][1] / kDraws;
  }
  const Eigen::Vector2d expected = Pose2(2, 1, 2.2).Transform(Eigen::Vector2d(4, -1));
  EXPECT_NEAR(mx, expected[0], 4 * std::sqrt(0.2 / kDraws));
  EXPECT_NEAR(my, expected[1], 4 * std::sqrt(0.2 / kDraws));
}

// --- ring rules -----------------------------------------------------------------------

TEST(SamplingRule, SE2R2RangeGeneratesTheLandmarkOnARing) {
  const RangeFactor f(RangeFactor::Kind::kSE2R2, "X", "L", 20.0, 0.7);
  EXPECT_FALSE(f.CanGenerate(0));  // no pose from a landmark
  const double t[2] = {3, -4};
  ExpectRing(f, 1, {{3, -4, 1.0}, {}}, t, 20.0, 0.7, 151, "SE2R2 range");
}

TEST(SamplingRule, SE2SE2RangeInBothDirections) {
  const RangeFactor f(RangeFactor::Kind::kSE2SE2, "A", "B", 15.0, 0.5);
  for (int child : {0, 1}) {
    Coordinates parents(2);
    parents[1 - child] = {1, 2, 2.5};
    const std::string name = "SE2SE2 range child " + std::to_string(child);
    ExpectRing(f, child, parents, parents[1 - child].data(), 15.0, 0.5, 160 + child, name);
    // The child heading: wrapped, and uniform relative to the parent's.
    const std::vector<Coordinates> draws = Draw(f, child, parents, kDraws, 162 + child);
    std::vector<double> relative;
    for (const Coordinates& x : draws) {
      ASSERT_GE(x[child][2], -kPi);
      ASSERT_LT(x[child][2], kPi);
      relative.push_back(WrapAngle(x[child][2] - 2.5));
    }
    ExpectKs(relative, UniformAngleCdf, name + " relative heading");
  }
}

TEST(SamplingRule, R2RangeInBothDirections) {
  const RangeFactor f(RangeFactor::Kind::kR2R2, "A", "B", 10.0, 0.3);
  const double c[2] = {-2, 5};
  ExpectRing(f, 1, {{-2, 5}, {}}, c, 10.0, 0.3, 171, "R2 range child 1");
  ExpectRing(f, 0, {{}, {-2, 5}}, c, 10.0, 0.3, 172, "R2 range child 0");
}

TEST(SamplingRule, R2RangePriorIsARingAroundItsCentre) {
  const R2RangePriorFactor f("P", Eigen::Vector2d(4, 4), 6.0, 0.25);
  const double c[2] = {4, 4};
  ExpectRing(f, 0, {{}}, c, 6.0, 0.25, 181, "R2 range prior");
}

TEST(SamplingRule, SensorNetworkRulesWithDetection) {
  // rho = m + s z with s^2 = sigma^2 R^2/(sigma^2 + R^2), m = R^2 y/(sigma^2 + R^2).
  const double y = 1.2, sigma = 0.05, big_r = 0.8;
  const double s = std::sqrt(sigma * sigma * big_r * big_r / (sigma * sigma + big_r * big_r));
  const double m = big_r * big_r * y / (sigma * sigma + big_r * big_r);
  const SensorRangeFactor unary("S", Eigen::Vector2d(0.3, -0.2), y, sigma, 1, big_r);
  const double a[2] = {0.3, -0.2};
  ExpectRing(unary, 0, {{}}, a, m, s, 191, "sensor unary");
  const SensorRangeFactor binary("S1", "S2", y, sigma, 1, big_r);
  const double c[2] = {-0.5, 0.7};
  ExpectRing(binary, 1, {{-0.5, 0.7}, {}}, c, m, s, 192, "sensor binary child 1");
  ExpectRing(binary, 0, {{}, {-0.5, 0.7}}, c, m, s, 193, "sensor binary child 0");
  // Without detection there is no rule.
  const SensorRangeFactor w0("S1", "S2", y, sigma, 0, big_r);
  EXPECT_FALSE(w0.CanGenerate(0));
  EXPECT_FALSE(w0.CanGenerate(1));
}

// --- mixtures ------------------------------------------------------------------------

TEST(SamplingRule, NullHypothesisRangeMixture) {
  const double w1 = 0.7, r = 50.0, sigma = 0.5, k = 10.0;
  const NullHypothesisFactor f("X", "L", w1, 1 - w1, "SE2R2RangeGaussianLikelihoodFactor", {r},
                               {sigma}, k);
  ASSERT_TRUE(f.CanGenerate(1));
  EXPECT_FALSE(f.CanGenerate(0));
  const Coordinates parents = {{1, 1, 0.5}, {}};
  const std::vector<Coordinates> draws = Draw(f, 1, parents, kDraws, 201);
  std::vector<double> d, angle;
  for (const Coordinates& x : draws) {
    d.push_back(std::hypot(x[1][0] - 1, x[1][1] - 1));
    angle.push_back(std::atan2(x[1][1] - 1, x[1][0] - 1));
  }
  ExpectKs(
      d,
      [&](double v) {
        return w1 * NormalCdf((v - r) / sigma) + (1 - w1) * NormalCdf((v - r) / (k * sigma));
      },
      "null-hypothesis range distance");
  ExpectKs(angle, UniformAngleCdf, "null-hypothesis range direction");
  EXPECT_TRUE(f.HasTreeCorrection());
}

TEST(SamplingRule, NullHypothesisSE2MixtureInBothDirections) {
  const double w1 = 0.6, sigma = 0.08, k = 4.0;
  const NullHypothesisFactor f("A", "B", w1, 1 - w1, "SE2RelativeGaussianLikelihoodFactor",
                               {1.0, 0.5, 0.3}, {sigma}, k);
  for (int child : {0, 1}) {
    Coordinates parents(2);
    parents[1 - child] = {2, -1, 1.0};
    const std::vector<Coordinates> draws = Draw(f, child, parents, kDraws, 210 + child);
    // Whitened with component 0 (isotropic sigma): each coordinate of the
    // Lie-algebra error is w1 N(0, 1) + (1 - w1) N(0, k^2).
    std::vector<std::vector<double>> r(3);
    for (const Coordinates& x : draws) {
      const std::vector<double> v = Residual(f.component(0), x);
      for (int i = 0; i < 3; ++i) r[i].push_back(v[i]);
    }
    for (int i = 0; i < 3; ++i)
      ExpectKs(
          r[i], [&](double v) { return w1 * NormalCdf(v) + (1 - w1) * NormalCdf(v / k); },
          "null-hypothesis SE2 child " + std::to_string(child) + " r" + std::to_string(i));
    EXPECT_FALSE(f.HasTreeCorrection());
    for (int n = 0; n < 100; ++n)
      EXPECT_NEAR(f.LogTreeCorrection(child, Pointers(draws[n]).data()), 0.0, 1e-12);
  }
}

// --- tree corrections -----------------------------------------------------------------

// Folded ring density at distance d (per unit area): q = [N(d; r, s) + N(-d; r, s)] / (2 pi d).
double LogRingDensity(double d, double r, double s) {
  return std::log((NormalPdf((d - r) / s) + NormalPdf((d + r) / s)) / s / (kTwoPi * d));
}

TEST(SamplingRule, RingTreeCorrectionIsLogFMinusLogQPointwise) {
  const double r = 1.5, sigma = 1.0;
  const RangeFactor se2r2(RangeFactor::Kind::kSE2R2, "X", "L", r, sigma);
  const RangeFactor se2se2(RangeFactor::Kind::kSE2SE2, "A", "B", r, sigma);
  const R2RangePriorFactor prior("P", Eigen::Vector2d(0.5, 0.5), r, sigma);
  for (double d : {0.05, 0.3, 1.0, 1.5, 2.7, 6.0}) {
    const Coordinates x = {{0.5, 0.5, 0.2}, {0.5 + d * 0.6, 0.5 + d * 0.8}};
    const double logf = LogNormal1(d - r, sigma);
    EXPECT_NEAR(se2r2.LogTreeCorrection(1, Pointers(x).data()), logf - LogRingDensity(d, r, sigma),
                1e-12);
    const Coordinates y = {{0.5, 0.5, 0.2}, {0.5 + d * 0.6, 0.5 + d * 0.8, -1.0}};
    // The uniform child heading adds density 1/(2 pi).
    for (int child : {0, 1})
      EXPECT_NEAR(se2se2.LogTreeCorrection(child, Pointers(y).data()),
                  logf - LogRingDensity(d, r, sigma) + kLogTwoPi, 1e-12);
    const Coordinates z = {{0.5 + d * 0.6, 0.5 + d * 0.8}};
    EXPECT_NEAR(prior.LogTreeCorrection(0, Pointers(z).data()), logf - LogRingDensity(d, r, sigma),
                1e-12);
  }
  // The sensor factor's f is an unnormalised Gaussian in d.
  const double y = 0.5, s0 = 0.3, big_r = 1.0;
  const double s = std::sqrt(s0 * s0 * big_r * big_r / (s0 * s0 + big_r * big_r));
  const double m = big_r * big_r * y / (s0 * s0 + big_r * big_r);
  const SensorRangeFactor sensor("S1", "S2", y, s0, 1, big_r);
  for (double d : {0.05, 0.4, 1.0}) {
    const Coordinates x = {{0, 0}, {d, 0}};
    const double logf = -0.5 * (d - m) * (d - m) / (s * s);
    EXPECT_NEAR(sensor.LogTreeCorrection(1, Pointers(x).data()), logf - LogRingDensity(d, m, s),
                1e-12);
  }
}

// 2 pi * integral_0^inf h(d) N(d; r, s) d dd by Simpson's rule.
double RadialIntegral(const std::function<double(double)>& h, double r, double s) {
  const double hi = std::max(r, 0.0) + 14 * s;
  const int n = 200000;
  const double step = hi / n;
  double sum = 0.0;
  for (int i = 0; i <= n; ++i) {
    const double d = i * step;
    const double w = (i == 0 || i == n) ? 1 : (i % 2 ? 4 : 2);
    sum += w * h(d) * NormalPdf((d - r) / s) / s * d;
  }
  return kTwoPi * sum * step / 3;
}

// E_q[exp(c) g] over draws of slot `child`, compared with `exact` within 4
// standard errors.
void ExpectImportanceIntegral(const Factor& f, int child, const Coordinates& parents,
                              const std::function<double(const Coordinates&)>& g, double exact,
                              std::uint64_t seed, const std::string& name) {
  const std::vector<Coordinates> draws = Draw(f, child, parents, kDraws, seed);
  double sum = 0.0, sum2 = 0.0;
  for (const Coordinates& x : draws) {
    const double v = std::exp(f.LogTreeCorrection(child, Pointers(x).data())) * g(x);
    ASSERT_TRUE(std::isfinite(v)) << name;
    sum += v;
    sum2 += v * v;
  }
  const double mean = sum / kDraws;
  const double se = std::sqrt(std::max(sum2 / kDraws - mean * mean, 0.0) / kDraws);
  EXPECT_NEAR(mean, exact, 4 * se + 1e-12) << name << " (standard error " << se << ")";
}

double FoldedRingMass(double r, double s) {
  // integral over the plane of N1(|l| - r; s): 2 pi (r Phi(r/s) + s phi(r/s)).
  return kTwoPi * (r * NormalCdf(r / s) + s * NormalPdf(r / s));
}

TEST(SamplingRule, RangeTreeCorrectionIntegratesTheFactor) {
  // r comparable to sigma, so that negative radii (the fold) matter.
  const double r = 1.5, sigma = 1.0;
  const auto one = [](const Coordinates&) { return 1.0; };
  {
    const RangeFactor f(RangeFactor::Kind::kSE2R2, "X", "L", r, sigma);
    const Coordinates parents = {{2, -1, 0.7}, {}};
    ExpectImportanceIntegral(f, 1, parents, one, FoldedRingMass(r, sigma), 301, "SE2R2 mass");
    EXPECT_NEAR(FoldedRingMass(r, sigma), RadialIntegral([](double) { return 1.0; }, r, sigma),
                1e-9);
    // g = (l_x - t_x)^2: integral = pi * int d^3 N(d; r, s) dd.
    ExpectImportanceIntegral(
        f, 1, parents, [](const Coordinates& x) { return std::pow(x[1][0] - 2, 2); },
        RadialIntegral([](double d) { return 0.5 * d * d; }, r, sigma), 302, "SE2R2 second moment");
    // g = l_x - t_x: integral 0 by symmetry.
    ExpectImportanceIntegral(
        f, 1, parents, [](const Coordinates& x) { return x[1][0] - 2; }, 0.0, 303,
        "SE2R2 first moment");
  }
  {
    const RangeFactor f(RangeFactor::Kind::kR2R2, "A", "B", r, sigma);
    ExpectImportanceIntegral(f, 1, {{0, 0}, {}}, one, FoldedRingMass(r, sigma), 311,
                             "R2 mass child 1");
    ExpectImportanceIntegral(f, 0, {{}, {0, 0}}, one, FoldedRingMass(r, sigma), 312,
                             "R2 mass child 0");
  }
  {
    // The child heading adds a factor 2 pi (the factor is flat in it).
    const RangeFactor f(RangeFactor::Kind::kSE2SE2, "A", "B", r, sigma);
    ExpectImportanceIntegral(f, 1, {{0, 0, 1.0}, {}}, one, kTwoPi * FoldedRingMass(r, sigma), 321,
                             "SE2SE2 mass child 1");
    ExpectImportanceIntegral(f, 0, {{}, {0, 0, 1.0}}, one, kTwoPi * FoldedRingMass(r, sigma), 322,
                             "SE2SE2 mass child 0");
    ExpectImportanceIntegral(
        f, 1, {{0, 0, 1.0}, {}}, [](const Coordinates& x) { return std::cos(x[1][2] - 1.0); }, 0.0,
        323, "SE2SE2 heading moment");
  }
  {
    const R2RangePriorFactor f("P", Eigen::Vector2d(1, 1), 0.8, 0.5);
    ExpectImportanceIntegral(f, 0, {{}}, one, FoldedRingMass(0.8, 0.5), 331, "R2 range prior mass");
  }
}

TEST(SamplingRule, SensorTreeCorrectionIntegratesTheFactor) {
  // f = exp(-(d - m)^2/(2 s^2)) is unnormalised: integral = sqrt(2 pi) s * ring mass.
  const double y = 0.5, sigma = 0.3, big_r = 1.0;
  const double s = std::sqrt(sigma * sigma * big_r * big_r / (sigma * sigma + big_r * big_r));
  const double m = big_r * big_r * y / (sigma * sigma + big_r * big_r);
  const double mass = std::sqrt(kTwoPi) * s * FoldedRingMass(m, s);
  const auto one = [](const Coordinates&) { return 1.0; };
  const SensorRangeFactor unary("S", Eigen::Vector2d(0.2, 0.1), y, sigma, 1, big_r);
  ExpectImportanceIntegral(unary, 0, {{}}, one, mass, 341, "sensor unary mass");
  const SensorRangeFactor binary("S1", "S2", y, sigma, 1, big_r);
  ExpectImportanceIntegral(binary, 1, {{0.2, 0.1}, {}}, one, mass, 342,
                           "sensor binary mass child 1");
  ExpectImportanceIntegral(binary, 0, {{}, {0.2, 0.1}}, one, mass, 343,
                           "sensor binary mass child 0");
}

TEST(SamplingRule, NullHypothesisTreeCorrectionIntegratesTheMixture) {
  const double w1 = 0.7, r = 1.5, sigma = 0.6, k = 3.0;
  const NullHypothesisFactor f("X", "L", w1, 1 - w1, "SE2R2RangeGaussianLikelihoodFactor", {r},
                               {sigma}, k);
  const double mass = w1 * FoldedRingMass(r, sigma) + (1 - w1) * FoldedRingMass(r, k * sigma);
  ExpectImportanceIntegral(
      f, 1, {{0, 0, 0.3}, {}}, [](const Coordinates&) { return 1.0; }, mass, 351,
      "null-hypothesis range mass");
}

}  // namespace
}  // namespace nsfg
