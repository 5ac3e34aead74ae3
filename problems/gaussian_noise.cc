#include "problems/gaussian_noise.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

namespace nsfg {

template <int N>
GaussianNoise<N> GaussianNoise<N>::FromCovariance(const Matrix& covariance,
                                                  const std::string& field) {
  Check(covariance, field);
  GaussianNoise noise;
  noise.covariance_ = covariance;
  const Matrix information = SpdInverse<N>(covariance);
  Eigen::LLT<Matrix> llt(information);
  if (llt.info() != Eigen::Success)
    throw InputError(field +
                     " is too ill-conditioned: its inverse is not numerically positive definite");
  noise.sqrt_information_ = llt.matrixU();
  Eigen::SelfAdjointEigenSolver<Matrix> eig(covariance);
  noise.sqrt_covariance_ = eig.eigenvectors() * eig.eigenvalues().cwiseSqrt().asDiagonal() *
                           eig.eigenvectors().transpose();
  noise.log_normalizer_ = -0.5 * (N * kLogTwoPi + eig.eigenvalues().array().log().sum());
  return noise;
}

template <int N>
GaussianNoise<N> GaussianNoise<N>::FromInformation(const Matrix& information,
                                                   const std::string& field) {
  Check(information, field);
  return FromCovariance(SpdInverse<N>(information), field);
}

template <int N>
GaussianNoise<N> GaussianNoise<N>::Isotropic(double sigma) {
  return FromCovariance(Matrix::Identity() * sigma * sigma, "sigma");
}

template <int N>
void GaussianNoise<N>::Check(const Matrix& m, const std::string& field) {
  if (!m.allFinite()) throw InputError(field + " has a non-finite entry");
  const double scale = m.cwiseAbs().maxCoeff();
  if (!((m - m.transpose()).cwiseAbs().maxCoeff() <= 1e-9 * scale))
    throw InputError(field + " is not symmetric");
  Eigen::SelfAdjointEigenSolver<Matrix> eig(m);
  if (!(eig.eigenvalues().minCoeff() > 0.0)) throw InputError(field + " is not positive definite");
}

template <int N>
Eigen::Matrix<double, N, N> SpdInverse(const Eigen::Matrix<double, N, N>& m) {
  using Matrix = Eigen::Matrix<double, N, N>;
  const Matrix inverse = m.ldlt().solve(Matrix::Identity());
  return 0.5 * (inverse + inverse.transpose());
}

template class GaussianNoise<2>;
template class GaussianNoise<3>;
template Eigen::Matrix2d SpdInverse<2>(const Eigen::Matrix2d&);
template Eigen::Matrix3d SpdInverse<3>(const Eigen::Matrix3d&);

}  // namespace nsfg
