// GaussianFactor: the base of every factor that is Gaussian in an error
// e(x) (GTSAM's NoiseModelFactor with evaluateError). A class provides one
// templated error function,
//   template <typename T> Eigen::Matrix<T, kErrorDim, 1> Error(const T* const* x) const;
// and a noise model in `noise_` (set by its constructor); the base derives
//   l(x)  = log N(e; 0, Sigma)                     (ErrorDensity::kEuclidean)
//   l(x)  = log N(e; 0, Sigma) + log J(e_theta)    (ErrorDensity::kSE2Tangent:
//           e is an SE(2) tangent vector, docs/MODEL.md §1.3)
//   r(x)  = U e (whitened, U^T U = Sigma^-1), so l = -0.5 |r|^2 +
//           LogNormalizer() [+ log J]
//   the MAP residual r with its Jacobian (FactorImpl), and LogNormalizer().
// The sampling rule, the .fg fields and the table entry stay with the class.
//
// Noise models: GaussianNoise<N> (problems/gaussian_noise.h, a covariance)
// and ScalarNoise (one standard deviation, l = N1(e; sigma) of
// docs/MODEL.md §3).
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <string>
#include <vector>

#include "problems/core.h"
#include "problems/factors/factor_impl.h"
#include "problems/gaussian_noise.h"
#include "problems/internal/format.h"
#include "problems/math.h"
#include "problems/pose2.h"

namespace nsfg {

// One standard deviation sigma > 0 (the caller validates it):
// l = N1(e; sigma) = -0.5 e^2 / sigma^2 - 0.5 log(2 pi) - log sigma,
// whitened error e / sigma.
class ScalarNoise {
 public:
  static constexpr int kDim = 1;

  ScalarNoise() = default;
  explicit ScalarNoise(double sigma)
      : sigma_(sigma), log_normalizer_(-0.5 * kLogTwoPi - std::log(sigma)) {}

  double sigma() const { return sigma_; }
  double log_normalizer() const { return log_normalizer_; }

  template <typename T>
  Eigen::Matrix<T, 1, 1> Whiten(const Eigen::Matrix<T, 1, 1>& e) const {
    Eigen::Matrix<T, 1, 1> w;
    w(0) = e(0) / sigma_;
    return w;
  }
  template <typename T>
  T LogDensity(const Eigen::Matrix<T, 1, 1>& e) const {
    return LogNormal1(e(0), sigma_);
  }

 private:
  double sigma_ = 1.0;
  double log_normalizer_ = -0.5 * kLogTwoPi;
};

// How the Gaussian in e becomes a density in the variables' coordinates.
enum class ErrorDensity {
  kEuclidean,   // e is a difference of coordinates (or a rigid motion of one)
  kSE2Tangent,  // e = Log(...) of SE(2): add log J(e_theta)
};

template <typename Derived, typename Noise, ErrorDensity kDensity = ErrorDensity::kEuclidean>
class GaussianFactor : public FactorImpl<Derived> {
 public:
  static constexpr int kErrorDim = Noise::kDim;
  template <typename T>
  using ErrorVector = Eigen::Matrix<T, kErrorDim, 1>;

  using FactorImpl<Derived>::FactorImpl;

  template <typename T>
  T Evaluate(const T* const* x) const {
    const ErrorVector<T> e = derived().Error(x);
    if constexpr (kDensity == ErrorDensity::kSE2Tangent) {
      return noise_.LogDensity(e) + LogExpJacobianCorrection(e[2]);
    } else {
      return noise_.LogDensity(e);
    }
  }
  // The whitened error U e.
  template <typename T>
  void ResidualT(const T* const* x, T* r) const {
    Eigen::Map<ErrorVector<T>> out(r);
    out = noise_.Whiten(derived().Error(x));
  }
  // The MAP residual is the whitened error: 0.5 |r|^2 = -l + LogNormalizer()
  // [+ log J, which the MAP cost leaves out, as GTSAM's NoiseModelFactor].
  template <typename T>
  bool MapResidualT(const T* const* x, T* r) const {
    ResidualT(x, r);
    return true;
  }

  // For kSE2Tangent classes whose error is e = Log(E) of an SE(2) pose E
  // computed in closed form: l at E (Evaluate<double>'s value, to the bit,
  // when E is computed with Error's operations) and *grad = dl/dE over E's
  // (x, y, theta), by the chain rule through Pose2T::Log's Jacobian H:
  //   dl/de = -U^T U e,   dl/dE = H^T dl/de + (0, 0, d log J(e_theta) / d theta)
  // (docs/MODEL.md §1.3). The analytic gradients of the SE(2) prior and
  // between factors chain this through their E(x).
  // (A member template, so that the explicit instantiations of the classes'
  // bases do not instantiate it for the other densities: clang 14 ignores
  // the constraint of a plain member there.)
  template <ErrorDensity kD = kDensity>
  double SE2TangentLogLikelihoodAndGradient(const Pose2& pose, Eigen::Vector3d* grad) const
      requires(kD == ErrorDensity::kSE2Tangent) {
    Eigen::Matrix3d h;
    const Eigen::Vector3d e = pose.Log(&h);
    const Eigen::Vector3d r = noise_.Whiten(e);
    const double l = -0.5 * r.squaredNorm() + noise_.log_normalizer();
    *grad = -(h.transpose() * (noise_.sqrt_information().transpose() * r));
    (*grad)[2] += LogExpJacobianCorrectionDerivative(e[2]);
    return l + LogExpJacobianCorrection(e[2]);
  }

  int ResidualDimension() const override { return kErrorDim; }
  void Residual(const double* const* x, double* r) const override {
    ResidualT(x, r);
    this->FinishResidual(x, r);
  }
  int MapResidualDimension() const override { return kErrorDim; }
  double LogNormalizer() const override { return noise_.log_normalizer(); }

  const Noise& noise() const { return noise_; }

 protected:
  Noise noise_;

 private:
  const Derived& derived() const { return static_cast<const Derived&>(*this); }
};

namespace internal {

// The noise of a matrix given as "covariance" or "information"/"precision".
template <int N>
GaussianNoise<N> NoiseFrom(const std::string& keyword, const Eigen::Matrix<double, N, N>& m) {
  if (keyword == "covariance") return GaussianNoise<N>::FromCovariance(m, "covariance");
  if (keyword == "information" || keyword == "precision")
    return GaussianNoise<N>::FromInformation(m, keyword);
  throw InputError("unknown matrix keyword \"" + keyword + "\"");
}

// A matrix's entries row-major, in shortest round-trip form.
template <int N>
std::string MatrixFields(const Eigen::Matrix<double, N, N>& m) {
  std::vector<double> v;
  for (int r = 0; r < N; ++r)
    for (int c = 0; c < N; ++c) v.push_back(m(r, c));
  return FormatDoubles(v);
}

// Generate of a factor whose rule starts with the normal quantile of each of
// the child's N coordinates (Factor::NormalGenerate): z = Phi^-1(u)
// element-wise, then the factor's GenerateFromNormals.
template <int N, typename F>
void GenerateThroughQuantiles(const F& factor, int child, const double* u, const double* const* x,
                              double* out) {
  double z[N];
  for (int k = 0; k < N; ++k) z[k] = NormalQuantile(u[k]);
  factor.GenerateFromNormals(child, z, x, out);
}

}  // namespace internal

}  // namespace nsfg
