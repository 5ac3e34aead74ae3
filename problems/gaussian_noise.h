// A validated N-dimensional Gaussian noise model: covariance Sigma, its
// whitening square root U (upper triangular, U^T U = Sigma^-1, so
// |U e|^2 = e^T Sigma^-1 e), its symmetric square root S = Sigma^{1/2} (what
// the authors' hypercube transforms use, docs/MODEL.md §1.4) and the
// normaliser -0.5 log det(2 pi Sigma).
#pragma once

#include <Eigen/Core>
#include <string>

#include "problems/core.h"
#include "problems/math.h"

namespace nsfg {

template <int N>
class GaussianNoise {
 public:
  static constexpr int kDim = N;
  using Matrix = Eigen::Matrix<double, N, N>;
  using Vector = Eigen::Matrix<double, N, 1>;

  GaussianNoise() = default;

  // Throws InputError("<field> ...") if the matrix is not finite, not
  // symmetric, or not positive definite. (Defined in gaussian_noise.cc and
  // instantiated there for N = 2, 3: the eigen-decompositions cost seconds
  // of compile time in every file that would instantiate them.)
  static GaussianNoise FromCovariance(const Matrix& covariance,
                                      const std::string& field = "covariance");
  static GaussianNoise FromInformation(const Matrix& information,
                                       const std::string& field = "information");
  static GaussianNoise Isotropic(double sigma);

  const Matrix& covariance() const { return covariance_; }
  const Matrix& sqrt_information() const { return sqrt_information_; }
  const Matrix& sqrt_covariance() const { return sqrt_covariance_; }
  double log_normalizer() const { return log_normalizer_; }

  // Whitened error U e.
  template <typename T>
  Eigen::Matrix<T, N, 1> Whiten(const Eigen::Matrix<T, N, 1>& e) const {
    return sqrt_information_.template cast<T>() * e;
  }
  // log N(e; 0, Sigma).
  template <typename T>
  T LogDensity(const Eigen::Matrix<T, N, 1>& e) const {
    return T(-0.5) * Whiten(e).squaredNorm() + log_normalizer_;
  }
  // Sigma^{1/2} z for standard normal z.
  Vector Color(const Vector& z) const { return sqrt_covariance_ * z; }

 private:
  static void Check(const Matrix& m, const std::string& field);

  Matrix covariance_ = Matrix::Identity();
  Matrix sqrt_information_ = Matrix::Identity();
  Matrix sqrt_covariance_ = Matrix::Identity();
  double log_normalizer_ = -0.5 * N * kLogTwoPi;
};

extern template class GaussianNoise<2>;
extern template class GaussianNoise<3>;

// The inverse of a symmetric positive definite matrix, by LDLT, symmetrised;
// relative error about cond(m) * epsilon. (Eigen's inverse() of a fixed 3x3
// is the cofactor formula, which loses every digit once cond(m) is ~1e11: for
// the covariance of a g2o information matrix with eigenvalues 1, 4e10,
// 2.6e11 it returns a matrix 100 % off, not positive definite.) Instantiated
// in gaussian_noise.cc for N = 2, 3.
template <int N>
Eigen::Matrix<double, N, N> SpdInverse(const Eigen::Matrix<double, N, N>& m);

}  // namespace nsfg
