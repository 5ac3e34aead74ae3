// Gaussian priors on one variable (docs/MODEL.md §3.1, §3.7): the roots of
// the spanning tree.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "problems/factors/factor_class.h"
#include "problems/factors/gaussian_factor.h"
#include "problems/pose2.h"

namespace nsfg {

// The classes of this header. Their bases' members are instantiated once,
// in priors.cc, not in every file that includes this header
// (problems/factors/factor_impl.h, "Compile time").
class SE2PriorFactor;
class R2PriorFactor;
extern template class FactorImpl<SE2PriorFactor>;
extern template class GaussianFactor<SE2PriorFactor, GaussianNoise<3>, ErrorDensity::kSE2Tangent>;
extern template class FactorImpl<R2PriorFactor>;
extern template class GaussianFactor<R2PriorFactor, GaussianNoise<2>>;

// 3.1 UnarySE2ApproximateGaussianPriorFactor (pose X; mean P; Sigma)
//   xi = Log(P^-1 X), l = log N(xi; 0, Sigma) + log J(xi_theta).
//   Rule: X = P Exp(S z), S = Sigma^{1/2}.
// .fg: X x y theta covariance|information <9 numbers, row-major>
class SE2PriorFactor
    : public GaussianFactor<SE2PriorFactor, GaussianNoise<3>, ErrorDensity::kSE2Tangent> {
 public:
  // `matrix_keyword` is "covariance" or "information" (how `matrix` is meant).
  SE2PriorFactor(Key key, const Eigen::Vector3d& mean_xyt, const std::string& matrix_keyword,
                 const Eigen::Matrix3d& matrix);
  static SE2PriorFactor* Create(Key key, const Pose2& mean, const Eigen::Matrix3d& covariance);
  static std::vector<FactorClass> FgClasses();

  const char* TypeName() const override { return "UnarySE2ApproximateGaussianPriorFactor"; }
  FactorRole Role() const override { return FactorRole::kUnary; }
  std::vector<Space> KeySpaces() const override { return {Space::kSE2}; }

  template <typename T>
  Eigen::Matrix<T, 3, 1> Error(const T* const* x) const {
    const Pose2T<T> pose = Pose2T<T>::FromArray(x[0]);
    const Pose2T<T> mean(T(mean_.pose().x()), T(mean_.pose().y()), T(mean_.pose().theta()));
    return mean.Between(pose).Log();
  }

  // l and its gradient in closed form (FactorImpl uses it instead of AD):
  // E = P^-1 X = (p, phi), p = t_inv + R(-theta_P) t, phi = theta - theta_P;
  // dl/dE from SE2TangentLogLikelihoodAndGradient, then dl/dt = R(-theta_P)^T
  // dl/dp and dl/dtheta = dl/dphi.
  double AnalyticLogLikelihoodAndGradient(const double* const* x, double* const* gradient) const;

  bool CanGenerate(int child) const override { return child == 0; }
  void Generate(int child, const double* u, const double* const* x, double* out) const override;
  bool NormalGenerate() const override { return true; }
  void GenerateFromNormals(int child, const double* z, const double* const* x,
                           double* out) const override;
  std::string FgFields() const override;

  const Pose2& mean() const { return mean_.pose(); }

 private:
  Eigen::Vector3d mean_raw_;
  FixedPose2 mean_;  // with its rotation, for GenerateFromNormals
  // P^-1 and the cos and sin of its heading (what Error computes from mean_
  // at every call).
  Pose2 mean_inv_;
  double inv_cos_, inv_sin_;
  std::string keyword_;
  Eigen::Matrix3d matrix_raw_;
};

// 3.7 UnaryR2GaussianPriorFactor (P; mu; Sigma): l = log N(P - mu; 0, Sigma).
//   Rule: P = mu + S z.
// .fg: P mx my covariance|precision <4 numbers, row-major>
class R2PriorFactor : public GaussianFactor<R2PriorFactor, GaussianNoise<2>> {
 public:
  R2PriorFactor(Key key, const Eigen::Vector2d& mean, const std::string& matrix_keyword,
                const Eigen::Matrix2d& matrix);
  static std::vector<FactorClass> FgClasses();

  const char* TypeName() const override { return "UnaryR2GaussianPriorFactor"; }
  FactorRole Role() const override { return FactorRole::kUnary; }
  std::vector<Space> KeySpaces() const override { return {Space::kR2}; }

  template <typename T>
  Eigen::Matrix<T, 2, 1> Error(const T* const* x) const {
    return Eigen::Matrix<T, 2, 1>(x[0][0] - mean_[0], x[0][1] - mean_[1]);
  }

  bool CanGenerate(int child) const override { return child == 0; }
  void Generate(int child, const double* u, const double* const* x, double* out) const override;
  bool NormalGenerate() const override { return true; }
  void GenerateFromNormals(int child, const double* z, const double* const* x,
                           double* out) const override;
  std::string FgFields() const override;

  const Eigen::Vector2d& mean() const { return mean_; }

 private:
  Eigen::Vector2d mean_;
  std::string keyword_;
  Eigen::Matrix2d matrix_raw_;
};

}  // namespace nsfg
