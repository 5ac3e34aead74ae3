// The closed-form gradients (FactorImpl's AnalyticLogLikelihoodAndGradient:
// the SE(2) prior and between factors, every range kind and the unary range
// prior) against the forward-AD (ceres::Jet) gradient of the same class
// (FactorImpl::AutoDiffLogLikelihoodAndGradient), at random inputs of fixed
// seeds: random means, measurements and covariances, headings anywhere
// (unwrapped, at the +-pi seam, relative headings near +-pi and near 0, in
// the small-angle branches of Log and log J), ranges from 1e-3 to 1e4. The
// value must be LogLikelihood's to the bit and the gradient the Jets' to
// 1e-9 relative; the log J(e_theta) term of docs/MODEL.md §1.3 is checked
// to matter at that tolerance, so dropping it or flipping a sign fails.
// The -inf and non-differentiable conventions are those of AD.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "problems/factors.h"
#include "problems/math.h"
#include "problems/pose2.h"
#include "problems/random.h"

namespace nsfg {
namespace {

using Point = std::vector<std::vector<double>>;

struct Result {
  double value;
  Point gradient;
};

// gradient[i] starts as NaN, so an unwritten partial derivative fails.
template <typename Fn>
Result Call(const Point& x, Fn call) {
  std::vector<const double*> p;
  Result r;
  for (const auto& v : x) {
    p.push_back(v.data());
    r.gradient.emplace_back(v.size(), std::nan(""));
  }
  std::vector<double*> g;
  for (auto& v : r.gradient) g.push_back(v.data());
  r.value = call(p.data(), g.data());
  return r;
}

// Checks f's analytic value and gradient against LogLikelihood and the Jets
// at x; returns the largest |analytic - AD| / (1 + |AD|) seen. `ad_error`
// is an absolute allowance for the Jets' own rounding error where they
// cancel (SE(2) errors with a small e_theta, AdRoundingSE2).
template <typename F>
double CheckAgainstJets(const F& f, const Point& x, const std::string& where,
                        double ad_error = 0.0) {
  const Result analytic = Call(x, [&](const double* const* p, double* const* g) {
    return f.LogLikelihoodAndGradient(p, g);
  });
  const Result ad = Call(x, [&](const double* const* p, double* const* g) {
    return f.AutoDiffLogLikelihoodAndGradient(p, g);
  });
  std::vector<const double*> p;
  for (const auto& v : x) p.push_back(v.data());
  const double value = f.LogLikelihood(p.data());
  EXPECT_EQ(analytic.value, value) << where;
  if (std::isfinite(ad.value))
    EXPECT_NEAR(analytic.value, ad.value, 1e-12 * std::max(1.0, std::abs(value))) << where;
  else
    EXPECT_EQ(analytic.value, ad.value) << where;
  double worst = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i)
    for (std::size_t j = 0; j < x[i].size(); ++j) {
      const double a = analytic.gradient[i][j], b = ad.gradient[i][j];
      EXPECT_NEAR(a, b, 1e-9 * (1.0 + std::abs(b)) + ad_error)
          << where << " key " << i << " coordinate " << j << " value " << value;
      worst = std::max(worst, std::abs(a - b) / (1.0 + std::abs(b)));
    }
  return worst;
}

// The rounding error of the Jet gradient of an SE(2) tangent Gaussian at a
// small e_theta: differentiating Log's h (k t + ...) term by term (k =
// cot(e_theta / 2) ~ 2 / e_theta) cancels two terms of size |t| / |e_theta|,
// and 2 / e_theta - k in log J's derivative two of size 2 / |e_theta|; each
// loses ~eps of them, times |dl/de| = |Sigma^-1 e| (the analytic form has
// no such cancellation: PoseLogJacobianIsAccurateAtSmallAngles). 0 in the
// 1e-10 branch, where both are the identity's derivative.
template <typename F>
double AdRoundingSE2(const F& f, const Point& x) {
  std::vector<const double*> p;
  for (const auto& v : x) p.push_back(v.data());
  const Eigen::Vector3d e = f.template Error<double>(p.data());
  if (!(std::abs(e[2]) >= 1e-10) || !e.allFinite()) return 0.0;
  const double g = (f.noise().covariance().inverse() * e).norm();
  constexpr double kEps = 2.220446049250313e-16;
  return 8 * kEps * ((1.0 + e.head<2>().norm()) * (1.0 + g) + 2.0) / std::abs(e[2]);
}

// A random SPD covariance with standard deviations in [1e-2, 3] (heading in
// [1e-2, 0.5]) and correlations.
Eigen::Matrix3d RandomCovariance3(Rng* rng) {
  Eigen::Matrix3d a;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) a(i, j) = 0.3 * rng->Normal();
  const Eigen::Vector3d s(std::exp(rng->Uniform(std::log(1e-2), std::log(3.0))),
                          std::exp(rng->Uniform(std::log(1e-2), std::log(3.0))),
                          std::exp(rng->Uniform(std::log(1e-2), std::log(0.5))));
  Eigen::Matrix3d c = (Eigen::Matrix3d::Identity() + a * a.transpose());
  // Correlation matrix scaled by s.
  const Eigen::Vector3d d = c.diagonal().cwiseSqrt().cwiseInverse();
  c = d.asDiagonal() * c * d.asDiagonal();
  return s.asDiagonal() * c * s.asDiagonal();
}

// A heading for one case of the sweep: uniform, beyond [-pi, pi) (the
// coordinate is an unconstrained real), or at the seam.
double Heading(Rng* rng, int trial) {
  switch (trial % 5) {
    case 0:
      return rng->Uniform(-kPi, kPi);
    case 1:
      return rng->Uniform(-4 * kPi, 4 * kPi);
    case 2:
      return kPi - std::pow(10.0, rng->Uniform(-12, -3));
    case 3:
      return -kPi + std::pow(10.0, rng->Uniform(-12, -3));
    default:
      return (rng->Uniform() < 0.5 ? 1 : -1) * kPi;
  }
}

// An offset of the relative heading (the theta of E, e_theta): near +-pi
// (both sides of the seam), near 0 (in and out of the 1e-5 and 1e-10
// branches of log J and Log), or spread.
double RelativeHeading(Rng* rng, int trial) {
  const double sign = rng->Uniform() < 0.5 ? 1.0 : -1.0;
  switch (trial % 6) {
    case 0:
      return sign * (kPi - std::pow(10.0, rng->Uniform(-9, -2)));
    case 1:
      return sign * std::pow(10.0, rng->Uniform(-13, -8));
    case 2:
      return sign * std::pow(10.0, rng->Uniform(-7, -4));
    case 3:
      return sign * std::pow(10.0, rng->Uniform(-4, 0));
    default:
      return rng->Normal(0.0, 1.5);
  }
}

TEST(AnalyticGradient, PoseLogJacobianMatchesJets) {
  using J = ceres::Jet<double, 3>;
  Rng rng(13, 4);
  for (int trial = 0; trial < 3000; ++trial) {
    const double theta = WrapAngle(RelativeHeading(&rng, trial));
    const Pose2 pose(30 * rng.Normal(), 30 * rng.Normal(), theta);
    Eigen::Matrix3d h;
    const Eigen::Vector3d e = pose.Log(&h);
    EXPECT_EQ(e, pose.Log()) << theta;
    const Pose2T<J> jet(J(pose.x(), 0), J(pose.y(), 1), J(pose.theta(), 2));
    const Eigen::Matrix<J, 3, 1> ej = jet.Log();
    // The Jets' rounding where they cancel (AdRoundingSE2).
    const double cancel =
        std::abs(theta) < 1e-10 ? 0.0 : 8e-16 * (1.0 + pose.translation().norm()) / std::abs(theta);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c)
        EXPECT_NEAR(h(r, c), ej[r].v[c], 1e-12 * (1.0 + std::abs(ej[r].v[c])) + cancel)
            << "theta " << theta << " H(" << r << "," << c << ")";
    // d log J / d theta against its Jet.
    const J lj = LogExpJacobianCorrection(J(theta, 0));
    EXPECT_NEAR(LogExpJacobianCorrectionDerivative(theta), lj.v[0],
                1e-12 * (1.0 + std::abs(lj.v[0])) + 8e-16 * 2.0 / std::abs(theta))
        << theta;
  }
}

// Where the Jets cancel (small angles) the analytic d Log / d theta and
// d log J / d theta are checked against central differences of Log and
// log J in long double (step 1e-5: truncation ~1e-11, rounding ~1e-13),
// to 1e-10 (1 + |t|): at theta = 2e-9 the Jets are off by ~1e-6.
TEST(AnalyticGradient, PoseLogJacobianIsAccurateAtSmallAngles) {
  using L = long double;
  Rng rng(13, 8);
  constexpr L kStep = 1e-5L;
  for (int trial = 0; trial < 3000; ++trial) {
    const double sign = rng.Uniform() < 0.5 ? 1.0 : -1.0;
    const double theta = sign * std::pow(10.0, rng.Uniform(-9.5, -1));
    const Pose2 pose(30 * rng.Normal(), 30 * rng.Normal(), theta);
    Eigen::Matrix3d h;
    pose.Log(&h);
    const L up_theta = L(theta) + kStep, down_theta = L(theta) - kStep;
    const Pose2T<L> up(L(pose.x()), L(pose.y()), up_theta);
    const Pose2T<L> down(L(pose.x()), L(pose.y()), down_theta);
    const Eigen::Matrix<L, 3, 1> diff = (up.Log() - down.Log()) / (2 * kStep);
    const double tol = 1e-10 * (1.0 + pose.translation().norm());
    EXPECT_NEAR(h(0, 2), static_cast<double>(diff[0]), tol) << theta;
    EXPECT_NEAR(h(1, 2), static_cast<double>(diff[1]), tol) << theta;
    if (std::abs(theta) >= 1e-5 + 1e-9 + double(kStep)) {
      const L lj_diff =
          (LogExpJacobianCorrection(up_theta) - LogExpJacobianCorrection(down_theta)) / (2 * kStep);
      EXPECT_NEAR(LogExpJacobianCorrectionDerivative(theta), static_cast<double>(lj_diff), 1e-10)
          << theta;
    }
  }
}

TEST(AnalyticGradient, SE2PriorMatchesJets) {
  Rng rng(13, 1);
  double worst = 0.0;
  for (int trial = 0; trial < 3000; ++trial) {
    const Eigen::Vector3d mean(50 * rng.Normal(), 50 * rng.Normal(), Heading(&rng, trial));
    const SE2PriorFactor f("X0", mean, trial % 2 ? "covariance" : "information",
                           RandomCovariance3(&rng));
    const double scale = trial % 3 == 0 ? 20.0 : 0.5;
    const Point x = {{mean[0] + scale * rng.Normal(), mean[1] + scale * rng.Normal(),
                      mean[2] + RelativeHeading(&rng, trial / 5) + (trial % 7 == 0 ? 2 * kPi : 0)}};
    worst = std::max(worst, CheckAgainstJets(f, x, "SE2 prior trial " + std::to_string(trial),
                                             AdRoundingSE2(f, x)));
  }
  RecordProperty("worst_relative_difference", std::to_string(worst));
}

TEST(AnalyticGradient, SE2BetweenMatchesJets) {
  Rng rng(13, 2);
  double worst = 0.0;
  for (int trial = 0; trial < 3000; ++trial) {
    const Eigen::Vector3d m(20 * rng.Normal(), 20 * rng.Normal(), Heading(&rng, trial / 3));
    const SE2BetweenFactor f("X0", "X1", m, RandomCovariance3(&rng));
    const Pose2 xi(100 * rng.Normal(), 100 * rng.Normal(), Heading(&rng, trial));
    // Xj = Xi M (perturbed), so that E = M^-1 Xi^-1 Xj is near the identity
    // in translation with the sweep's relative heading.
    const double scale = trial % 3 == 0 ? 10.0 : 0.3;
    const Pose2 step(m[0] + scale * rng.Normal(), m[1] + scale * rng.Normal(),
                     m[2] + RelativeHeading(&rng, trial / 5));
    const Pose2 xj = xi.Compose(step);
    // Unwrapped coordinates too: the factor wraps them itself.
    const double turns_i = trial % 4 == 1 ? 2 * kPi : 0.0,
                 turns_j = trial % 4 == 2 ? -4 * kPi : 0.0;
    const Point x = {{xi.x(), xi.y(), xi.theta() + turns_i},
                     {xj.x(), xj.y(), xj.theta() + turns_j}};
    worst = std::max(worst, CheckAgainstJets(f, x, "SE2 between trial " + std::to_string(trial),
                                             AdRoundingSE2(f, x)));
  }
  RecordProperty("worst_relative_difference", std::to_string(worst));
}

// The log J(e_theta) term and its derivative are not negligible at the
// tests' tolerance: dropping the term (or its sign) moves the heading
// partials by far more than 1e-9 relative at most inputs of the sweep.
TEST(AnalyticGradient, LogJacobianTermIsSeenByTheComparison) {
  Rng rng(13, 3);
  int large = 0, trials = 0;
  for (int trial = 0; trial < 600; ++trial, ++trials) {
    const Eigen::Vector3d m(5 * rng.Normal(), 5 * rng.Normal(), rng.Uniform(-kPi, kPi));
    const SE2BetweenFactor f("X0", "X1", m, RandomCovariance3(&rng));
    const Pose2 xi(10 * rng.Normal(), 10 * rng.Normal(), rng.Uniform(-kPi, kPi));
    const Pose2 xj = xi.Compose(Pose2(m[0], m[1], m[2] + rng.Normal(0.0, 1.0)));
    const Point x = {{xi.x(), xi.y(), xi.theta()}, {xj.x(), xj.y(), xj.theta()}};
    const double* p[2] = {x[0].data(), x[1].data()};
    const double e_theta = f.Error<double>(p)[2];
    const Result ad = Call(x, [&](const double* const* q, double* const* g) {
      return f.AutoDiffLogLikelihoodAndGradient(q, g);
    });
    const double term = std::abs(LogExpJacobianCorrectionDerivative(e_theta));
    if (term > 1e3 * 1e-9 * (1.0 + std::abs(ad.gradient[1][2]))) ++large;
  }
  EXPECT_GT(large, trials * 3 / 4);
}

TEST(AnalyticGradient, RangeKindsMatchJets) {
  Rng rng(13, 5);
  const RangeFactor::Kind kinds[] = {RangeFactor::Kind::kSE2R2, RangeFactor::Kind::kSE2SE2,
                                     RangeFactor::Kind::kR2R2};
  for (RangeFactor::Kind kind : kinds) {
    double worst = 0.0;
    for (int trial = 0; trial < 2000; ++trial) {
      // Distances and ranges from 1e-3 to 1e4, sigma from 1e-3 to 10 (a
      // tenth of the range at most, some much larger than it).
      const double range = std::pow(10.0, rng.Uniform(-3, 4));
      const double sigma = std::pow(10.0, rng.Uniform(-3, 1));
      const RangeFactor f(kind, "A", "B", range, sigma);
      const double d = range * std::exp(rng.Normal(0.0, trial % 2 ? 0.01 : 0.5));
      const double phi = rng.Uniform(-kPi, kPi);
      const double ax = 100 * rng.Normal(), ay = 100 * rng.Normal();
      std::vector<double> a = {ax, ay}, b = {ax + d * std::cos(phi), ay + d * std::sin(phi)};
      if (kind != RangeFactor::Kind::kR2R2) a.push_back(Heading(&rng, trial));
      if (kind == RangeFactor::Kind::kSE2SE2) b.push_back(Heading(&rng, trial + 1));
      worst = std::max(worst, CheckAgainstJets(f, {a, b},
                                               std::string(RangeFactor::ClassName(kind)) +
                                                   " trial " + std::to_string(trial)));
    }
    RecordProperty(std::string("worst_") + RangeFactor::ClassName(kind), std::to_string(worst));
  }
}

TEST(AnalyticGradient, RangePriorMatchesJets) {
  Rng rng(13, 6);
  for (int trial = 0; trial < 2000; ++trial) {
    const double range = std::pow(10.0, rng.Uniform(-3, 4));
    const double sigma = std::pow(10.0, rng.Uniform(-3, 1));
    const Eigen::Vector2d c(100 * rng.Normal(), 100 * rng.Normal());
    const R2RangePriorFactor f("L0", c, range, sigma);
    const double d = range * std::exp(rng.Normal(0.0, 0.5)), phi = rng.Uniform(-kPi, kPi);
    CheckAgainstJets(f, {{c[0] + d * std::cos(phi), c[1] + d * std::sin(phi)}},
                     "range prior trial " + std::to_string(trial));
  }
}

// A mixture's components are evaluated at Jets (Factor::TypedLogLikelihood);
// for the analytic classes that is the chain rule through the analytic
// gradient, which must equal the Jet pass through Evaluate: same value, same
// derivatives in every direction (here 6 random ones).
template <typename F>
void CheckTypedJets(const F& f, const Point& x, Rng* rng, const std::string& where,
                    double ad_error = 0.0) {
  using J = ceres::Jet<double, 6>;
  std::vector<std::vector<J>> jets;
  for (const auto& v : x) {
    jets.emplace_back();
    for (double c : v) {
      J j(c);
      for (int k = 0; k < 6; ++k) j.v[k] = rng->Normal();
      jets.back().push_back(j);
    }
  }
  std::vector<const J*> p;
  for (const auto& v : jets) p.push_back(v.data());
  const J chain = f.TypedLogLikelihood(p.data());
  const J reference = f.template Evaluate<J>(p.data());
  // The value is LogLikelihood's; the Jet pass's .a can differ from it in
  // the last bits (Eigen sums the whitening product in another order).
  EXPECT_NEAR(chain.a, reference.a, 1e-13 * (1.0 + std::abs(reference.a))) << where;
  double scale = 0.0;  // |dl/dx| |x.v|, the size of the directional derivatives
  for (const auto& v : jets)
    for (const J& j : v) scale += j.v.norm();
  for (int k = 0; k < 6; ++k)
    EXPECT_NEAR(chain.v[k], reference.v[k],
                1e-9 * (1.0 + std::abs(reference.v[k])) + ad_error * scale)
        << where << " direction " << k;
}

TEST(AnalyticGradient, TypedJetsMatchTheJetPass) {
  Rng rng(13, 7);
  for (int trial = 0; trial < 500; ++trial) {
    const Eigen::Vector3d m(20 * rng.Normal(), 20 * rng.Normal(), Heading(&rng, trial));
    const Eigen::Matrix3d cov = RandomCovariance3(&rng);
    const SE2BetweenFactor between("X0", "X1", m, cov);
    const SE2PriorFactor prior("X0", m, "covariance", cov);
    const Point x = {{10 * rng.Normal(), 10 * rng.Normal(), Heading(&rng, trial + 1)},
                     {10 * rng.Normal(), 10 * rng.Normal(), Heading(&rng, trial + 2)}};
    const std::string where = "trial " + std::to_string(trial);
    CheckTypedJets(between, x, &rng, "between " + where, AdRoundingSE2(between, x));
    CheckTypedJets(prior, {x[0]}, &rng, "prior " + where, AdRoundingSE2(prior, {x[0]}));
    const double range = std::pow(10.0, rng.Uniform(-2, 3));
    CheckTypedJets(RangeFactor(RangeFactor::Kind::kSE2SE2, "X0", "X1", range, 0.5), x, &rng,
                   "SE2SE2 range " + where);
    CheckTypedJets(RangeFactor(RangeFactor::Kind::kSE2R2, "X0", "L1", range, 0.5),
                   {x[0], {x[1][0], x[1][1]}}, &rng, "SE2R2 range " + where);
    CheckTypedJets(RangeFactor(RangeFactor::Kind::kR2R2, "L0", "L1", range, 0.5),
                   {{x[0][0], x[0][1]}, {x[1][0], x[1][1]}}, &rng, "R2R2 range " + where);
  }
}

// The conventions of Factor::LogLikelihoodAndGradient hold for the
// analytic path as for AD: coincident points (d = 0, no derivative) give a
// finite value and zero partials; overflow at finite inputs gives -inf and
// a zero gradient; NaN inputs give NaN.
TEST(AnalyticGradient, NonDifferentiableAndOverflowConventions) {
  const RangeFactor se2se2(RangeFactor::Kind::kSE2SE2, "X0", "X1", 4.0, 0.7);
  const Point same = {{2.0, 3.0, 0.5}, {2.0, 3.0, -1.0}};
  const Result r = Call(same, [&](const double* const* p, double* const* g) {
    return se2se2.LogLikelihoodAndGradient(p, g);
  });
  EXPECT_TRUE(std::isfinite(r.value));
  for (const auto& g : r.gradient)
    for (double v : g) EXPECT_EQ(v, 0.0);
  CheckAgainstJets(se2se2, same, "coincident");
  const RangeFactor zero(RangeFactor::Kind::kR2R2, "L0", "L1", 0.0, 0.7);
  CheckAgainstJets(zero, {{1.0, 1.0}, {1.0, 1.0}}, "coincident, range 0");

  const SE2BetweenFactor between("X0", "X1", Eigen::Vector3d(1, 0, 0.1),
                                 Eigen::Vector3d(0.1, 0.1, 0.01).asDiagonal().toDenseMatrix());
  const SE2PriorFactor prior("X0", Eigen::Vector3d(1, 2, 0.3), "covariance",
                             Eigen::Vector3d(0.1, 0.1, 0.01).asDiagonal().toDenseMatrix());
  const Point huge = {{1e300, -1e300, 0.2}, {-1e300, 1e300, 0.1}};
  for (const Point& x : {huge, Point{{0.0, 0.0, 0.0}, {1e300, 1e300, 0.0}}}) {
    const Result b = Call(x, [&](const double* const* p, double* const* g) {
      return between.LogLikelihoodAndGradient(p, g);
    });
    EXPECT_EQ(b.value, kNegInf);
    for (const auto& g : b.gradient)
      for (double v : g) EXPECT_EQ(v, 0.0);
    CheckAgainstJets(between, x, "overflow");
    CheckAgainstJets(prior, {x[1]}, "overflow");
    CheckAgainstJets(se2se2, x, "overflow");
  }
  const Point nan = {{std::nan(""), 0.0, 0.0}, {1.0, 1.0, 0.0}};
  const Result n = Call(nan, [&](const double* const* p, double* const* g) {
    return between.LogLikelihoodAndGradient(p, g);
  });
  EXPECT_TRUE(std::isnan(n.value));
}

}  // namespace
}  // namespace nsfg
