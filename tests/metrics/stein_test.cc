#include "metrics/stein.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

#include "problems/core.h"
#include "problems/math.h"
#include "problems/random.h"

namespace nsfg {
namespace {

Layout LinearLayout(int d) {
  std::vector<Variable> v;
  for (int i = 0; i < d; ++i)
    v.push_back(Variable{std::string("r").append(std::to_string(i)), VariableKind::kMeasurement,
                         Space::kR1});
  return Layout(v);
}

TEST(Stein, HandComputedPair) {
  // 1-D, l = c = 1, beta = -1/2, x = 0, y = 1: q = 2, k = 2^-1/2, g = -2,
  // h = -2: u = k sx sy + beta q^-3/2 (sy - sx) g - beta (beta-1) q^-5/2 g^2
  //           + beta q^-3/2 h.
  const Layout layout = LinearLayout(1);
  const Eigen::VectorXd x = Eigen::VectorXd::Constant(1, 0.0);
  const Eigen::VectorXd y = Eigen::VectorXd::Constant(1, 1.0);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(1);
  // With zero scores only the trace term is left: -3 2^-5/2 + 2^-3/2 = -2^-5/2.
  EXPECT_NEAR(SteinKernel(x, zero, y, zero, layout, 1.0), -std::pow(2.0, -2.5), 1e-15);
  // Scores 1 and 2: sqrt(2) + 2^-3/2 - 2^-5/2 = 1.590990257669732.
  EXPECT_NEAR(SteinKernel(x, Eigen::VectorXd::Constant(1, 1.0), y,
                          Eigen::VectorXd::Constant(1, 2.0), layout, 1.0),
              1.590990257669732, 1e-14);
  // The U-statistic of the two points is that pair's value.
  Eigen::MatrixXd samples(2, 1), scores(2, 1);
  samples << 0.0, 1.0;
  scores << 1.0, 2.0;
  const KsdResult r = KernelSteinDiscrepancy(samples, scores, layout);
  EXPECT_NEAR(r.ksd2_u, 1.590990257669732, 1e-14);
  // V adds the diagonal u(x, x) = c^(2 beta) s^2 - 2 beta d c^(2 beta - 2) / l^2
  // = s^2 + 1: V = (2 * 1.59099 + 2 + 5) / 4.
  EXPECT_NEAR(r.ksd2_v, (2.0 * 1.590990257669732 + 2.0 + 5.0) / 4.0, 1e-14);
}

// The IMQ kernel with the chord metric, written out independently.
double Imq(const Eigen::VectorXd& x, const Eigen::VectorXd& y, const Layout& layout, double l,
           double s) {
  double dist = 0.0;
  for (int i = 0; i < x.size(); ++i) {
    const double r = x[i] - y[i];
    dist += layout.IsCircularCoordinate(i) ? 2.0 * s * s * (1.0 - std::cos(r)) : r * r;
  }
  return std::pow(1.0 + dist / (l * l), -0.5);
}

TEST(Stein, KernelMatchesFiniteDifferencesOfTheImq) {
  // u = k sx.sy + sx.grad_y k + sy.grad_x k + sum_i d2k / dx_i dy_i, with the
  // derivatives by central differences, on an SE2 + R1 layout (one angle).
  const Layout layout({Variable{"X0", VariableKind::kPose, Space::kSE2},
                       Variable{"r", VariableKind::kMeasurement, Space::kR1}});
  SteinOptions o;
  o.circular_scale = 1.7;
  const double l = 1.3;
  Rng rng(5);
  for (int trial = 0; trial < 5; ++trial) {
    Eigen::VectorXd x(4), y(4), sx(4), sy(4);
    for (int i = 0; i < 4; ++i) {
      x[i] = rng.Normal();
      y[i] = rng.Normal();
      sx[i] = rng.Normal();
      sy[i] = rng.Normal();
    }
    x[2] = 3.0;  // angles across the cut: x - y near 2 pi
    y[2] = -3.0;
    const double e = 1e-4;
    double expected = Imq(x, y, layout, l, o.circular_scale) * sx.dot(sy);
    for (int i = 0; i < 4; ++i) {
      Eigen::VectorXd xp = x, xm = x, yp = y, ym = y;
      xp[i] += e;
      xm[i] -= e;
      yp[i] += e;
      ym[i] -= e;
      const double dkx =
          (Imq(xp, y, layout, l, o.circular_scale) - Imq(xm, y, layout, l, o.circular_scale)) /
          (2 * e);
      const double dky =
          (Imq(x, yp, layout, l, o.circular_scale) - Imq(x, ym, layout, l, o.circular_scale)) /
          (2 * e);
      const double dkxy =
          (Imq(xp, yp, layout, l, o.circular_scale) - Imq(xp, ym, layout, l, o.circular_scale) -
           Imq(xm, yp, layout, l, o.circular_scale) + Imq(xm, ym, layout, l, o.circular_scale)) /
          (4 * e * e);
      expected += sx[i] * dky + sy[i] * dkx + dkxy;
    }
    EXPECT_NEAR(SteinKernel(x, sx, y, sy, layout, l, o), expected, 1e-6) << trial;
  }
}

// n rows of N(mean, diag(sd^2)) and the score of N(0, diag(target_sd^2)).
struct Draws {
  Eigen::MatrixXd samples, scores;
};
Draws Gaussian(int n, const Eigen::VectorXd& mean, const Eigen::VectorXd& sd,
               const Eigen::VectorXd& target_sd, std::uint64_t seed) {
  Rng rng(seed);
  Draws d{Eigen::MatrixXd(n, mean.size()), Eigen::MatrixXd(n, mean.size())};
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < mean.size(); ++j) {
      d.samples(i, j) = mean[j] + sd[j] * rng.Normal();
      d.scores(i, j) = -d.samples(i, j) / (target_sd[j] * target_sd[j]);
    }
  return d;
}

TEST(Stein, ExactSamplesGiveZeroWithinTheNullSd) {
  const Layout layout = LinearLayout(3);
  const Eigen::Vector3d sd(1.0, 2.0, 0.5);
  for (std::uint64_t seed : {1, 2, 3}) {
    const Draws d = Gaussian(1000, Eigen::Vector3d::Zero(), sd, sd, seed);
    const KsdResult r = KernelSteinDiscrepancy(d.samples, d.scores, layout);
    EXPECT_GT(r.null_standard_error, 0.0);
    EXPECT_NEAR(r.ksd2_u, 0.0, 3.0 * r.null_standard_error) << seed;
    EXPECT_GT(r.ksd2_v, r.ksd2_u);
  }
}

TEST(Stein, GrowsWithTheShiftAndDetectsAWrongScale) {
  const Layout layout = LinearLayout(3);
  const Eigen::Vector3d sd(1.0, 2.0, 0.5);
  double previous = 0.0;
  for (double shift : {0.25, 0.5, 1.0, 2.0}) {
    const Draws d = Gaussian(1000, Eigen::Vector3d(shift, 0, 0), sd, sd, 4);
    const KsdResult r = KernelSteinDiscrepancy(d.samples, d.scores, layout);
    EXPECT_GT(r.ksd2_u, 5.0 * r.null_standard_error) << shift;
    EXPECT_GT(r.ksd2_u, previous) << shift;
    previous = r.ksd2_u;
  }
  const Draws wide = Gaussian(1000, Eigen::Vector3d::Zero(), 2.0 * sd, sd, 5);
  const KsdResult r = KernelSteinDiscrepancy(wide.samples, wide.scores, layout);
  EXPECT_GT(r.ksd2_u, 10.0 * r.null_standard_error);
}

TEST(Stein, MatchesTheIntegralOfTheSteinKernelIn1d) {
  // KSD^2(q, p) = E_{x, y ~ q} u_p(x, y) for p = N(0, 1) (score -x) and
  // q = N(1, 1), by a product midpoint rule on [1 - 8, 1 + 8]^2, against
  // the U-statistic of 1000 draws from q within 4 of its standard errors
  // sqrt(4 zeta_1 / n), zeta_1 = Var_i(mean_j u_ij) estimated from the draws.
  const Layout layout = LinearLayout(1);
  const double mu = 1.0, h = 0.02;
  double integral = 0.0;
  Eigen::VectorXd x(1), y(1), sx(1), sy(1);
  for (double a = mu - 8 + h / 2; a < mu + 8; a += h)
    for (double b = mu - 8 + h / 2; b < mu + 8; b += h) {
      x[0] = a;
      y[0] = b;
      sx[0] = -a;
      sy[0] = -b;
      const double qa = std::exp(-0.5 * (a - mu) * (a - mu)) / std::sqrt(kTwoPi);
      const double qb = std::exp(-0.5 * (b - mu) * (b - mu)) / std::sqrt(kTwoPi);
      integral += qa * qb * SteinKernel(x, sx, y, sy, layout, 1.0) * h * h;
    }
  const int n = 1000;
  const Draws d = Gaussian(n, Eigen::VectorXd::Constant(1, mu), Eigen::VectorXd::Ones(1),
                           Eigen::VectorXd::Ones(1), 6);
  const KsdResult r = KernelSteinDiscrepancy(d.samples, d.scores, layout);
  Eigen::VectorXd row_mean = Eigen::VectorXd::Zero(n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      if (i == j) continue;
      row_mean[i] +=
          SteinKernel(d.samples.row(i).transpose(), d.scores.row(i).transpose(),
                      d.samples.row(j).transpose(), d.scores.row(j).transpose(), layout, 1.0) /
          (n - 1);
    }
  const double zeta1 = (row_mean.array() - row_mean.mean()).square().sum() / (n - 1);
  const double se = std::sqrt(4.0 * zeta1 / n);
  EXPECT_GT(integral, 0.05);
  EXPECT_NEAR(r.ksd2_u, integral, 4.0 * se) << "integral " << integral << " se " << se;
}

TEST(Stein, HeadingsAroundTheCutAreOneMode) {
  // A wrapped normal heading centred on +-pi (sd 0.3; its score is
  // -wrap(theta - pi) / sd^2 up to terms below e^-50): the periodic kernel
  // sees one mode and a zero discrepancy.
  const Layout layout({Variable{"b", VariableKind::kMeasurement, Space::kBearing2D}});
  Rng rng(8);
  Eigen::MatrixXd samples(1000, 1), scores(1000, 1);
  for (int i = 0; i < 1000; ++i) {
    samples(i, 0) = WrapAngle(kPi + 0.3 * rng.Normal());
    scores(i, 0) = -WrapAngle(samples(i, 0) - kPi) / 0.09;
  }
  const KsdResult r = KernelSteinDiscrepancy(samples, scores, layout);
  EXPECT_NEAR(r.ksd2_u, 0.0, 3.0 * r.null_standard_error);
  // The same samples against a heading centred on 0 are far off.
  for (int i = 0; i < 1000; ++i) scores(i, 0) = -samples(i, 0) / 0.09;
  EXPECT_GT(KernelSteinDiscrepancy(samples, scores, layout).ksd2_u, 10.0 * r.null_standard_error);
}

TEST(Stein, MedianHeuristicAndSubsampling) {
  const Layout layout = LinearLayout(2);
  const Draws d =
      Gaussian(600, Eigen::Vector2d::Zero(), Eigen::Vector2d(10, 10), Eigen::Vector2d(10, 10), 9);
  SteinOptions o;
  o.length_scale = 0.0;
  o.max_points = 300;
  const KsdResult r = KernelSteinDiscrepancy(d.samples, d.scores, layout, o);
  EXPECT_EQ(r.num_points, 300);
  // Median distance of two N(0, 100 I_2) draws: 10 sqrt(2) sqrt(2 ln 2).
  EXPECT_NEAR(r.length_scale, 10.0 * std::sqrt(2.0) * std::sqrt(2.0 * std::log(2.0)), 1.5);
  EXPECT_NEAR(r.ksd2_u, 0.0, 3.0 * r.null_standard_error);
}

TEST(Stein, ScoreCallbackMatchesScoreMatrix) {
  const Layout layout = LinearLayout(3);
  const Eigen::Vector3d sd(1.0, 2.0, 0.5);
  const Draws d = Gaussian(500, Eigen::Vector3d(0.5, 0, 0), sd, sd, 10);
  SteinOptions o;
  o.max_points = 200;  // the same 200 rows in both calls
  int calls = 0;
  const KsdResult by_matrix = KernelSteinDiscrepancy(d.samples, d.scores, layout, o);
  const KsdResult by_callback = KernelSteinDiscrepancyOfScore(
      d.samples,
      [&](const double* x, double* g) {
        ++calls;
        for (int k = 0; k < 3; ++k) g[k] = -x[k] / (sd[k] * sd[k]);
      },
      layout, o);
  EXPECT_EQ(calls, 200);
  EXPECT_DOUBLE_EQ(by_callback.ksd2_u, by_matrix.ksd2_u);
  EXPECT_DOUBLE_EQ(by_callback.ksd2_v, by_matrix.ksd2_v);
  // A non-finite gradient is a bug report naming the row, not a silent NaN.
  EXPECT_THROW(
      KernelSteinDiscrepancyOfScore(
          d.samples, [](const double*, double* g) { g[0] = g[1] = g[2] = NAN; }, layout, o),
      std::exception);
}

TEST(Stein, RejectsBadInput) {
  const Layout layout = LinearLayout(2);
  EXPECT_THROW(
      KernelSteinDiscrepancy(Eigen::MatrixXd::Zero(5, 2), Eigen::MatrixXd::Zero(4, 2), layout),
      InputError);
  EXPECT_THROW(
      KernelSteinDiscrepancy(Eigen::MatrixXd::Zero(1, 2), Eigen::MatrixXd::Zero(1, 2), layout),
      InputError);
  SteinOptions o;
  o.beta = -1.0;
  EXPECT_THROW(
      KernelSteinDiscrepancy(Eigen::MatrixXd::Zero(5, 2), Eigen::MatrixXd::Zero(5, 2), layout, o),
      std::invalid_argument);
}

}  // namespace
}  // namespace nsfg
