// Pose2, WrapAngle and the log-map Jacobian: the exact values of
// docs/MODEL.md §12.4 and the group identities on random poses.
#include "problems/pose2.h"

#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>
#include <iomanip>

#include "problems/math.h"
#include "problems/random.h"

namespace nsfg {
namespace {

// |a - b| <= tol * max(1, |b|).
void ExpectClose(double a, double b, double tol = 1e-12) {
  EXPECT_NEAR(a, b, tol * std::max(1.0, std::abs(b))) << "a = " << a << ", b = " << b;
}

// Angles equal modulo 2 pi.
void ExpectSameAngle(double a, double b, double tol = 1e-12) {
  EXPECT_NEAR(std::remainder(a - b, kTwoPi), 0.0, tol) << "a = " << a << ", b = " << b;
}

void ExpectSamePose(const Pose2& a, const Pose2& b, double tol = 1e-12) {
  ExpectClose(a.x(), b.x(), tol);
  ExpectClose(a.y(), b.y(), tol);
  ExpectSameAngle(a.theta(), b.theta(), tol);
}

Pose2 RandomPose(Rng& rng, double extent = 10.0) {
  return Pose2(rng.Uniform(-extent, extent), rng.Uniform(-extent, extent), rng.Uniform(-kPi, kPi));
}

TEST(Pose2, ExpValuesFromReference) {
  const Pose2 a = Pose2::Exp(Eigen::Vector3d(1, 2, 0.5));
  ExpectClose(a.x(), 0.469181324769897);
  ExpectClose(a.y(), 2.162537030636067);
  ExpectClose(a.theta(), 0.5);
  const Pose2 b = Pose2::Exp(Eigen::Vector3d(3, -1, 3.0));
  ExpectClose(b.x(), 0.804450840260016);
  ExpectClose(b.y(), 1.942952493913823);
  ExpectClose(b.theta(), 3.0);
  const Pose2 c = Pose2::Exp(Eigen::Vector3d(0, 0, 4.0));
  ExpectClose(c.theta(), -2.283185307179586);
  EXPECT_EQ(c.x(), 0.0);
  EXPECT_EQ(c.y(), 0.0);
}

TEST(Pose2, LogValuesFromReference) {
  const Eigen::Vector3d a = Pose2(0.469181324769897, 2.162537030636067, 0.5).Log();
  ExpectClose(a[0], 1.0, 1e-12);
  ExpectClose(a[1], 2.0, 1e-12);
  ExpectClose(a[2], 0.5);
  const Eigen::Vector3d b = Pose2(0.804450840260016, 1.942952493913823, 3.0).Log();
  ExpectClose(b[0], 3.0, 1e-12);
  ExpectClose(b[1], -1.0, 1e-12);
  ExpectClose(b[2], 3.0);
  // Log returns the wrapped angle, not the 4.0 that went into Exp.
  const Eigen::Vector3d c = Pose2::Exp(Eigen::Vector3d(0, 0, 4.0)).Log();
  ExpectClose(c[2], -2.283185307179586);
  EXPECT_EQ(c[0], 0.0);
  EXPECT_EQ(c[1], 0.0);
}

TEST(Pose2, LogJacobianValuesFromReference) {
  ExpectClose(std::exp(LogExpJacobianCorrection(0.5)), 1.021096356289208);
  ExpectClose(LogExpJacobianCorrection(0.5), 0.020876909155799);
  ExpectClose(std::exp(LogExpJacobianCorrection(kPi)), 2.467401100272340);
  ExpectClose(std::exp(LogExpJacobianCorrection(kPi)), kPi * kPi / 4.0);
  // Even in theta; 1 below 1e-5 (the reference's cut-off) and ~theta^2/12 above.
  EXPECT_EQ(LogExpJacobianCorrection(-0.5), LogExpJacobianCorrection(0.5));
  EXPECT_EQ(LogExpJacobianCorrection(0.0), 0.0);
  EXPECT_EQ(LogExpJacobianCorrection(9e-6), 0.0);
  ExpectClose(LogExpJacobianCorrection(1e-3), 1e-6 / 12.0, 1e-9);
}

// J(theta) is |det d Log / d(x, y, theta)| (docs/MODEL.md §1.3): check it by
// central differences at random poses.
TEST(Pose2, LogJacobianIsTheDeterminantOfTheLogMap) {
  Rng rng(11);
  for (int trial = 0; trial < 50; ++trial) {
    const Pose2 p(rng.Uniform(-5, 5), rng.Uniform(-5, 5), rng.Uniform(-3.0, 3.0));
    const double h = 1e-6;
    Eigen::Matrix3d jac;
    for (int k = 0; k < 3; ++k) {
      double plus[3] = {p.x(), p.y(), p.theta()}, minus[3] = {p.x(), p.y(), p.theta()};
      plus[k] += h;
      minus[k] -= h;
      jac.col(k) = (Pose2::FromArray(plus).Log() - Pose2::FromArray(minus).Log()) / (2 * h);
    }
    EXPECT_NEAR(std::log(std::abs(jac.determinant())), LogExpJacobianCorrection(p.theta()), 1e-7)
        << "theta = " << p.theta();
  }
}

TEST(Pose2, WrapValuesFromReference) {
  EXPECT_EQ(WrapAngle(kPi), -kPi);
  EXPECT_EQ(WrapAngle(-kPi), -kPi);
  ExpectClose(WrapAngle(3 * kPi / 2), -kPi / 2, 1e-15);
  EXPECT_EQ(WrapAngle(0.0), 0.0);
  ExpectClose(WrapAngle(4.0), -2.283185307179586);
  ExpectClose(WrapAngle(-4.0), 2.283185307179586);
  ExpectClose(WrapAngle(7 * kPi), -kPi, 1e-15);
  // The constructor wraps.
  EXPECT_EQ(Pose2(0, 0, kPi).theta(), -kPi);
}

TEST(Pose2, WrapRangeIsHalfOpen) {
  Rng rng(3);
  for (int i = 0; i < 100000; ++i) {
    const double a = rng.Uniform(-1000.0, 1000.0);
    const double w = WrapAngle(a);
    ASSERT_GE(w, -kPi) << a;
    ASSERT_LT(w, kPi) << a;
    ASSERT_NEAR(std::remainder(w - a, kTwoPi), 0.0, 1e-12) << a;
  }
  // Just below -pi and just below +pi.
  EXPECT_LT(WrapAngle(std::nextafter(-kPi, -10.0)), kPi);
  EXPECT_GE(WrapAngle(std::nextafter(-kPi, -10.0)), -kPi);
  EXPECT_LT(WrapAngle(std::nextafter(kPi, 0.0)), kPi);
}

// BUG (problems/math.h WrapAngle): just above an odd multiple of pi (below
// it in the floor), a - 2 pi floor(a / 2 pi) rounds to slightly below 0, and
// the result is below -pi, e.g. WrapAngle(-8190.1320479085916) =
// -3.1415926535907026 (true value ~ +pi - 1e-12). The guard handles only the
// +pi side. Fix: also `if (wrapped < -kPi) wrapped += kTwoPi;`.
TEST(Pose2, WrapRangeHoldsNearOddMultiplesOfPi) {
  int out_of_range = 0;
  double example = 0.0;
  for (int k = -2000; k <= 2000; ++k) {
    for (double direction : {-1e300, 1e300}) {
      double a = kTwoPi * k - kPi;
      for (int j = 0; j < 40; ++j) {
        a = std::nextafter(a, direction);
        const double w = WrapAngle(a);
        if (!(w >= -kPi && w < kPi)) {
          ++out_of_range;
          example = a;
        }
      }
    }
  }
  EXPECT_EQ(out_of_range, 0) << "e.g. WrapAngle(" << std::setprecision(17) << example
                             << ") = " << WrapAngle(example);
}

// BUG (problems/math.h WrapAngle): beyond |angle| ~ 1e14 the floor-based
// reduction a - 2 pi floor(a / 2 pi) cancels catastrophically and returns
// values outside [-pi, pi) (WrapAngle(-8.54e15) ~ -4.14, WrapAngle(3e299)
// ~ -3.7e283). Fix: for doubles reduce with the exact std::fmod(a + pi, 2 pi)
// (+ 2 pi if negative), or clamp.
TEST(Pose2, WrapRangeHoldsForHugeAngles) {
  Rng rng(6);
  int out_of_range = 0;
  double worst = 0.0;
  for (int e = 10; e <= 300; ++e) {
    for (int i = 0; i < 100; ++i) {
      const double a = std::pow(10.0, e) * rng.Uniform(-1.0, 1.0);
      const double w = WrapAngle(a);
      if (!(w >= -kPi && w < kPi)) {
        ++out_of_range;
        worst = std::max(worst, std::abs(w));
      }
    }
  }
  EXPECT_EQ(out_of_range, 0) << "largest |WrapAngle(a)| = " << worst;
}

// BUG (minor, problems/math.h WrapAngle): wrap(a) = ((a + pi) mod 2 pi) - pi
// is the identity on [-pi, pi) in exact arithmetic, but computing a + pi
// first rounds a to a multiple of ulp(pi) ~ 4.4e-16: WrapAngle(1e-20) == 0,
// WrapAngle(1e-10) has a relative error ~1e-7, and WrapAngle is not
// idempotent, so an angle written and read back (wrapped again) changes.
TEST(Pose2, WrapIsTheIdentityOnItsRange) {
  for (double a : {1e-20, 1e-10, 0.1, -0.3, 1.0, -kPi, 3.0}) EXPECT_EQ(WrapAngle(a), a) << a;
  Rng rng(5);
  for (int i = 0; i < 1000; ++i) {
    const double w = WrapAngle(rng.Uniform(-20.0, 20.0));
    EXPECT_EQ(WrapAngle(w), w);
  }
}

TEST(Pose2, ExpOfLogIsIdentity) {
  Rng rng(1);
  for (int i = 0; i < 1000; ++i) {
    const Pose2 p = RandomPose(rng);
    ExpectSamePose(Pose2::Exp(p.Log()), p, 1e-11);
  }
  // Near the small-angle branch (|theta| < 1e-10) and across it.
  for (double th : {0.0, 1e-12, -1e-11, 2e-10, -5e-9, 1e-6}) {
    const Pose2 p(1.5, -2.5, th);
    ExpectSamePose(Pose2::Exp(p.Log()), p, 1e-12);
  }
}

TEST(Pose2, LogOfExpIsIdentityForWrappedAngles) {
  Rng rng(2);
  for (int i = 0; i < 1000; ++i) {
    const Eigen::Vector3d xi(rng.Uniform(-5, 5), rng.Uniform(-5, 5), rng.Uniform(-3.1, 3.1));
    const Eigen::Vector3d back = Pose2::Exp(xi).Log();
    for (int k = 0; k < 3; ++k) ExpectClose(back[k], xi[k], 1e-10);
  }
}

TEST(Pose2, ExpIsContinuousAtTheSmallAngleCutoff) {
  const Eigen::Vector3d v(2.0, -1.0, 0.0);
  const Pose2 zero = Pose2::Exp(v);
  for (double w : {1e-10, 1.1e-10, 1e-9, -1e-9}) {
    const Pose2 p = Pose2::Exp(Eigen::Vector3d(v[0], v[1], w));
    EXPECT_NEAR(p.x(), zero.x(), 1e-8);
    EXPECT_NEAR(p.y(), zero.y(), 1e-8);
  }
}

TEST(Pose2, ComposeInverseBetweenIdentities) {
  Rng rng(4);
  for (int i = 0; i < 1000; ++i) {
    const Pose2 a = RandomPose(rng), b = RandomPose(rng), c = RandomPose(rng);
    const Pose2 identity;
    ExpectSamePose(a * a.Inverse(), identity, 1e-12);
    ExpectSamePose(a.Inverse() * a, identity, 1e-12);
    ExpectSamePose((a * b) * c, a * (b * c), 1e-11);
    ExpectSamePose((a * b).Inverse(), b.Inverse() * a.Inverse(), 1e-11);
    ExpectSamePose(a.Between(b), a.Inverse() * b, 1e-12);
    ExpectSamePose(a * a.Between(b), b, 1e-11);
    ExpectSamePose(a.Inverse().Inverse(), a, 1e-12);
    // Right plus / minus.
    const Eigen::Vector3d d = b.Minus(a);
    ExpectSamePose(a.Plus(d), b, 1e-10);
    // Transform is the group action.
    const Eigen::Vector2d p(rng.Uniform(-3, 3), rng.Uniform(-3, 3));
    const Eigen::Vector2d lhs = (a * b).Transform(p), rhs = a.Transform(b.Transform(p));
    ExpectClose(lhs[0], rhs[0], 1e-11);
    ExpectClose(lhs[1], rhs[1], 1e-11);
    // The rotation is orthonormal with determinant 1.
    const Eigen::Matrix2d r = a.Rotation();
    EXPECT_NEAR((r.transpose() * r - Eigen::Matrix2d::Identity()).norm(), 0.0, 1e-15);
    EXPECT_NEAR(r.determinant(), 1.0, 1e-15);
    // Composed headings are wrapped.
    EXPECT_GE((a * b).theta(), -kPi);
    EXPECT_LT((a * b).theta(), kPi);
  }
}

TEST(Pose2, ComposeMatchesTheDefinition) {
  // T1 * T2 = (t1 + R(th1) t2, wrap(th1 + th2)) written out by hand.
  const Pose2 a(1.0, 2.0, 3.0), b(-0.5, 4.0, 1.0);
  const Pose2 ab = a * b;
  ExpectClose(ab.x(), 1.0 + std::cos(3.0) * -0.5 - std::sin(3.0) * 4.0, 1e-15);
  ExpectClose(ab.y(), 2.0 + std::sin(3.0) * -0.5 + std::cos(3.0) * 4.0, 1e-15);
  ExpectClose(ab.theta(), 4.0 - kTwoPi, 1e-15);
  const Pose2 inv = a.Inverse();
  ExpectClose(inv.x(), -(std::cos(3.0) * 1.0 + std::sin(3.0) * 2.0), 1e-15);
  ExpectClose(inv.y(), -(-std::sin(3.0) * 1.0 + std::cos(3.0) * 2.0), 1e-15);
  ExpectClose(inv.theta(), -3.0, 1e-15);
}

TEST(Pose2, ArrayRoundTrip) {
  const Pose2 p(1.25, -3.5, 0.75);
  double xyt[3];
  p.ToArray(xyt);
  EXPECT_EQ(xyt[0], 1.25);
  EXPECT_EQ(xyt[1], -3.5);
  EXPECT_EQ(xyt[2], 0.75);
  const Pose2 q = Pose2::FromArray(xyt);
  EXPECT_EQ(q.x(), p.x());
  EXPECT_EQ(q.y(), p.y());
  EXPECT_EQ(q.theta(), p.theta());
}

}  // namespace
}  // namespace nsfg
