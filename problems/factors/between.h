// Relative Gaussian factors between two variables of the same space
// (docs/MODEL.md §3.2, §3.6): odometry and loop closures. Both can be
// mixture components.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "problems/factors/factor_class.h"
#include "problems/factors/gaussian_factor.h"
#include "problems/pose2.h"

namespace nsfg {

// The classes of this header. Their bases' members are instantiated once,
// in between.cc, not in every file that includes this header
// (problems/factors/factor_impl.h, "Compile time").
class SE2BetweenFactor;
class R2BetweenFactor;
extern template class FactorImpl<SE2BetweenFactor>;
extern template class GaussianFactor<SE2BetweenFactor, GaussianNoise<3>, ErrorDensity::kSE2Tangent>;
extern template class FactorImpl<R2BetweenFactor>;
extern template class GaussianFactor<R2BetweenFactor, GaussianNoise<2>>;

// 3.2 SE2RelativeGaussianLikelihoodFactor (Xi, Xj; measurement M; Sigma)
//   xi = Log(M^-1 Xi^-1 Xj), l = log N(xi; 0, Sigma) + log J(xi_theta).
//   Rules: Xj = Xi M Exp(S z); Xi = Xj (M Exp(S z))^-1.
// .fg: Xi Xj dx dy dtheta covariance <9 numbers, row-major>
class SE2BetweenFactor
    : public GaussianFactor<SE2BetweenFactor, GaussianNoise<3>, ErrorDensity::kSE2Tangent> {
 public:
  SE2BetweenFactor(Key key_i, Key key_j, const Eigen::Vector3d& measured_xyt,
                   const Eigen::Matrix3d& covariance);
  static std::vector<FactorClass> FgClasses();

  const char* TypeName() const override { return "SE2RelativeGaussianLikelihoodFactor"; }
  FactorRole Role() const override { return FactorRole::kBinary; }
  std::vector<Space> KeySpaces() const override { return {Space::kSE2, Space::kSE2}; }

  template <typename T>
  Eigen::Matrix<T, 3, 1> Error(const T* const* x) const {
    const Pose2T<T> xi = Pose2T<T>::FromArray(x[0]);
    const Pose2T<T> xj = Pose2T<T>::FromArray(x[1]);
    const Pose2T<T> m_inv(T(measured_inv_.x()), T(measured_inv_.y()), T(measured_inv_.theta()));
    return m_inv.Compose(xi.Between(xj)).Log();
  }

  // l and its gradient in closed form (FactorImpl uses it instead of AD):
  // E = M^-1 Xi^-1 Xj = (p, phi) with q = Ri^T (tj - ti), p = tm + Rm q,
  // phi = theta_m + theta_j - theta_i; dl/dE from
  // SE2TangentLogLikelihoodAndGradient (the Gaussian in Log E and the
  // log J(phi) correction), then dq/dti = -Ri^T, dq/dtj = Ri^T,
  // dq/dtheta_i = (q_y, -q_x), dphi/dtheta_i = -1, dphi/dtheta_j = 1.
  double AnalyticLogLikelihoodAndGradient(const double* const* x, double* const* gradient) const;

  bool CanGenerate(int child) const override { return child == 0 || child == 1; }
  void Generate(int child, const double* u, const double* const* x, double* out) const override;
  bool NormalGenerate() const override { return true; }
  void GenerateFromNormals(int child, const double* z, const double* const* x,
                           double* out) const override;
  std::string FgFields() const override;

  const Pose2& measured() const { return measured_.pose(); }

 private:
  Eigen::Vector3d measured_raw_;
  FixedPose2 measured_;  // with its rotation, for GenerateFromNormals
  Pose2 measured_inv_;
  // cos and sin of measured_inv_'s heading (its rotation Rm in the analytic
  // gradient; what Pose2T::Rotation computes in Error).
  double inv_cos_, inv_sin_;
  Eigen::Matrix3d covariance_raw_;
};

// 3.6 R2RelativeGaussianLikelihoodFactor (P1, P2; m; Sigma)
//   delta = P2 - P1 - m, l = log N(delta; 0, Sigma).
//   Rules: P2 = P1 + m + S z; P1 = P2 - m - S z.
// .fg: P1 P2 dx dy covariance|precision <4 numbers, row-major>
class R2BetweenFactor : public GaussianFactor<R2BetweenFactor, GaussianNoise<2>> {
 public:
  // `matrix_keyword` is "covariance" or "precision".
  R2BetweenFactor(Key key1, Key key2, const Eigen::Vector2d& measured,
                  const std::string& matrix_keyword, const Eigen::Matrix2d& matrix);
  static std::vector<FactorClass> FgClasses();

  const char* TypeName() const override { return "R2RelativeGaussianLikelihoodFactor"; }
  FactorRole Role() const override { return FactorRole::kBinary; }
  std::vector<Space> KeySpaces() const override { return {Space::kR2, Space::kR2}; }

  template <typename T>
  Eigen::Matrix<T, 2, 1> Error(const T* const* x) const {
    return Eigen::Matrix<T, 2, 1>(x[1][0] - x[0][0] - measured_[0],
                                  x[1][1] - x[0][1] - measured_[1]);
  }

  bool CanGenerate(int child) const override { return child == 0 || child == 1; }
  void Generate(int child, const double* u, const double* const* x, double* out) const override;
  bool NormalGenerate() const override { return true; }
  void GenerateFromNormals(int child, const double* z, const double* const* x,
                           double* out) const override;
  std::string FgFields() const override;

  const Eigen::Vector2d& measured() const { return measured_; }

 private:
  Eigen::Vector2d measured_;
  std::string keyword_;
  Eigen::Matrix2d matrix_raw_;
};

}  // namespace nsfg
