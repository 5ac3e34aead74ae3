// SE(2) poses and R^2 points, modelled on manif's SE2 and Sophus' se2.hpp,
// with the conventions of docs/MODEL.md §1.3:
//   compose  T1 * T2 = (t1 + R(th1) t2, wrap(th1 + th2))
//   inverse  T^-1    = (-R(th)^T t, wrap(-th))
//   Exp(v_x, v_y, w) = (V(w) v, wrap(w)),  V(w) = [[sin w, -(1-cos w)],
//                                                  [1-cos w, sin w]] / w
//   Log is its inverse for headings in [-pi, pi).
// Headings are wrapped to [-pi, pi) by every constructor from a heading.
//
// The class is templated on the scalar so that Ceres Jets (or any type with
// sin, cos, floor) can flow through the same code as doubles.
#pragma once

#include <Eigen/Core>
#include <cmath>

#include "problems/math.h"

namespace nsfg {

template <typename T>
class Pose2T {
 public:
  using Vector2 = Eigen::Matrix<T, 2, 1>;
  using Vector3 = Eigen::Matrix<T, 3, 1>;
  using Matrix2 = Eigen::Matrix<T, 2, 2>;

  Pose2T() : t_(T(0), T(0)), theta_(T(0)) {}
  Pose2T(const T& x, const T& y, const T& theta) : t_(x, y), theta_(WrapAngle(theta)) {}
  Pose2T(const Vector2& t, const T& theta) : t_(t), theta_(WrapAngle(theta)) {}

  // From a flat (x, y, theta) array (theta is wrapped).
  static Pose2T FromArray(const T* xyt) { return Pose2T(xyt[0], xyt[1], xyt[2]); }

  const T& x() const { return t_[0]; }
  const T& y() const { return t_[1]; }
  const T& theta() const { return theta_; }
  const Vector2& translation() const { return t_; }

  Matrix2 Rotation() const {
    using std::cos;
    using std::sin;
    const T c = cos(theta_), s = sin(theta_);
    Matrix2 r;
    r << c, -s, s, c;
    return r;
  }

  Pose2T Compose(const Pose2T& other) const {
    return Pose2T(t_ + Rotation() * other.t_, theta_ + other.theta_);
  }
  Pose2T operator*(const Pose2T& other) const { return Compose(other); }

  Pose2T Inverse() const { return Pose2T(-(Rotation().transpose() * t_), -theta_); }

  // this^-1 * other: `other` expressed in this pose's frame.
  Pose2T Between(const Pose2T& other) const { return Inverse().Compose(other); }

  // Applies the pose to a point: t + R p.
  Vector2 Transform(const Vector2& p) const { return t_ + Rotation() * p; }

  // Exponential map se(2) -> SE(2), docs/MODEL.md §1.3.
  static Pose2T Exp(const Vector3& xi) {
    using std::abs;
    using std::cos;
    using std::sin;
    const T w = xi[2];
    if (abs(w) < T(1e-10)) return Pose2T(xi[0], xi[1], w);
    // (1 - cos w) / w written as 2 sin^2(w/2) / w: no cancellation.
    const T sh = sin(w / T(2));
    const T a = sin(w) / w, b = T(2) * sh * sh / w;
    return Pose2T(a * xi[0] - b * xi[1], b * xi[0] + a * xi[1], w);
  }

  // Logarithm SE(2) -> se(2) (inverse of Exp for theta in [-pi, pi)).
  Vector3 Log() const {
    using std::abs;
    using std::tan;
    const T th = theta_;
    if (abs(th) < T(1e-10)) return Vector3(t_[0], t_[1], th);
    // sin/(1 - cos) = cot(th/2), evaluated without cancellation (1 - cos th
    // is 0 in double precision for |th| < 1e-8).
    const T half = th / T(2);
    const T k = T(1) / tan(half);
    return Vector3(half * (k * t_[0] + t_[1]), half * (-t_[0] + k * t_[1]), th);
  }

  // Log with its Jacobian H = d Log / d(x, y, theta) (GTSAM's Pose2::Logmap
  // with OptionalJacobian): the same branch and the same operations as Log()
  // for the value, so it is Log()'s to the bit. With h = theta / 2, k = cot h
  // and e_xy = h [[k, 1], [-1, k]] t:
  //   d e_xy / d t     = h [[k, 1], [-1, k]],
  //   d e_xy / d theta = (t_y + c t_x, c t_y - t_x) / 2,  c = cot h - h / sin^2 h,
  //   d e_theta / d(x, y, theta) = (0, 0, 1).
  // c = (sin h cos h - h) / sin^2 h cancels as h -> 0 (c ~ -2h/3): below
  // |h| = 0.02 its series -2h/3 - 4h^3/45 - 4h^5/315 (truncation < 2e-13
  // relative), where differentiating Log's formula term by term, as forward
  // AD does, loses ~eps |t| / |theta| (1e-6 of 3 at theta = 2e-9, t = 30).
  // Below |theta| = 1e-10, where Log() is the identity, H = I (the
  // derivative of that branch, which is what forward AD through Log() gives).
  Vector3 Log(Eigen::Matrix<T, 3, 3>* H) const {
    using std::abs;
    using std::sin;
    using std::tan;
    const T th = theta_;
    H->setIdentity();
    if (abs(th) < T(1e-10)) return Vector3(t_[0], t_[1], th);
    const T half = th / T(2);
    const T k = T(1) / tan(half);
    T c;
    if (abs(half) < T(0.02)) {
      const T h2 = half * half;
      c = -half * (T(2) / T(3) + h2 * (T(4) / T(45) + h2 * (T(4) / T(315))));
    } else {
      const T s = sin(half);
      c = k - half / (s * s);
    }
    (*H)(0, 0) = half * k;
    (*H)(0, 1) = half;
    (*H)(1, 0) = -half;
    (*H)(1, 1) = half * k;
    (*H)(0, 2) = T(0.5) * (t_[1] + c * t_[0]);
    (*H)(1, 2) = T(0.5) * (c * t_[1] - t_[0]);
    return Vector3(half * (k * t_[0] + t_[1]), half * (-t_[0] + k * t_[1]), th);
  }

  // Right-plus (manif): this * Exp(xi).
  Pose2T Plus(const Vector3& xi) const { return Compose(Exp(xi)); }
  // Right-minus: Log(other^-1 * this).
  Vector3 Minus(const Pose2T& other) const { return other.Between(*this).Log(); }

  void ToArray(T* xyt) const {
    xyt[0] = t_[0];
    xyt[1] = t_[1];
    xyt[2] = theta_;
  }

 private:
  Vector2 t_;
  T theta_;
};

using Pose2 = Pose2T<double>;

// A fixed pose with its rotation computed once, for composing it with many
// poses (a factor's measurement or mean, in every ancestral draw): Compose
// is Pose2::Compose to the bit, without its cos and sin.
class FixedPose2 {
 public:
  FixedPose2() : rotation_(Eigen::Matrix2d::Identity()) {}
  explicit FixedPose2(const Pose2& pose) : pose_(pose), rotation_(pose.Rotation()) {}
  const Pose2& pose() const { return pose_; }
  Pose2 Compose(const Pose2& other) const {
    return Pose2(pose_.translation() + rotation_ * other.translation(),
                 pose_.theta() + other.theta());
  }

 private:
  Pose2 pose_;
  Eigen::Matrix2d rotation_;
};
using Point2 = Eigen::Vector2d;

// log J(theta) of the log map, J(theta) = theta^2 / (4 sin^2(theta/2)) for
// |theta| >= 1e-5, else 1 (docs/MODEL.md §1.3): |det d Log / d(x, y, theta)|.
// It makes an SE(2) Gaussian in the Lie algebra a density in (x, y, theta).
template <typename T>
T LogExpJacobianCorrection(const T& theta) {
  using std::abs;
  using std::log;
  using std::sin;
  if (abs(theta) < T(1e-5)) return T(0);
  const T s = sin(theta / T(2));
  return log(theta * theta / (T(4) * s * s));
}

// d log J(theta) / d theta = 2 / theta - cot(theta / 2) = 1/h - cot h
// (h = theta / 2): 0 below |theta| = 1e-5, where LogExpJacobianCorrection is
// the constant 0; below |h| = 0.02 its series h/3 + h^3/45 + 2h^5/945
// (truncation < 1e-13 relative; the difference cancels as ~h/3 of 1/h).
// The derivative of the log-map density correction, for the analytic SE(2)
// gradients.
inline double LogExpJacobianCorrectionDerivative(double theta) {
  if (std::abs(theta) < 1e-5) return 0.0;
  const double h = 0.5 * theta;
  if (std::abs(h) < 0.02) {
    const double h2 = h * h;
    return h * (1.0 / 3.0 + h2 * (1.0 / 45.0 + h2 * (2.0 / 945.0)));
  }
  return 1.0 / h - 1.0 / std::tan(h);
}

}  // namespace nsfg
