// SE2PointObservationFactor: a landmark position measured in the frame of a
// pose (g2o's EDGE_SE2_XY). An nsfg extension: the authors' catalogue
// (docs/MODEL.md §3) has no such factor; the .fg class name
// "SE2R2RelativeGaussianLikelihoodFactor" is ours, chosen after the authors'
// naming so that g2o landmark graphs round-trip through .fg files.
//
// Pose X = (t, theta), landmark L in R^2, measurement z in X's frame,
// covariance Sigma (2x2, of z):
//   e = R(theta)^T (L - t) - z,        l(X, L) = log N(e; 0, Sigma).
// Normalised over L (L -> e is a rigid motion: Jacobian 1), so no log J term.
// Sampling rule (child = the landmark only; no pose from a landmark,
// docs/MODEL.md §14.18): L = t + R(theta) (z + S w), w = Phi^-1(u),
// S = Sigma^{1/2} (symmetric root, as every nsfg Gaussian rule). It draws
// exactly from the factor, so LogTreeCorrection is 0.
//
// Header-only, so that it needs no build-system change: the class, its .fg
// reader and example (FgClasses) are all here; the residual, normaliser,
// log-likelihood, gradient and MAP cost come from Error through
// GaussianFactor.
//
// .fg line:
//   Factor SE2R2RelativeGaussianLikelihoodFactor <pose> <landmark> <dx> <dy>
//          covariance <c11> <c12> <c21> <c22>          (row-major Sigma)
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "problems/factors/factor_class.h"
#include "problems/factors/gaussian_factor.h"
#include "problems/internal/format.h"
#include "problems/pose2.h"

namespace nsfg {

class SE2PointObservationFactor
    : public GaussianFactor<SE2PointObservationFactor, GaussianNoise<2>> {
 public:
  static constexpr const char* kTypeName = "SE2R2RelativeGaussianLikelihoodFactor";

  // Throws InputError naming the field for a non-finite measurement ("dx",
  // "dy") or a covariance that is not finite, symmetric and positive
  // definite ("covariance ...").
  SE2PointObservationFactor(Key pose, Key landmark, const Eigen::Vector2d& measured,
                            const Eigen::Matrix2d& covariance)
      : GaussianFactor({std::move(pose), std::move(landmark)}),
        measured_(measured),
        covariance_raw_(covariance) {
    for (int i = 0; i < 2; ++i)
      if (!std::isfinite(measured[i]))
        throw InputError(std::string(i == 0 ? "dx" : "dy") + " must be finite, got " +
                         internal::FormatDouble(measured[i]));
    noise_ = GaussianNoise<2>::FromCovariance(covariance, "covariance");
  }

  static std::vector<FactorClass> FgClasses() {
    auto parse = [](const FgLine& line) -> FactorPtr {
      line.ExpectFields(9, "pose landmark dx dy covariance <4 numbers>");
      line.Keyword(6, "covariance");
      return std::make_shared<SE2PointObservationFactor>(
          line[2], line[3], Eigen::Vector2d(line.Number(4, "dx"), line.Number(5, "dy")),
          line.Matrix<2>(7, "covariance"));
    };
    return {{kTypeName, parse, nullptr, {"X0 L0 2 1 covariance 0.3 0.05 0.05 0.4"}}};
  }

  const char* TypeName() const override { return kTypeName; }
  FactorRole Role() const override { return FactorRole::kBinary; }
  std::vector<Space> KeySpaces() const override { return {Space::kSE2, Space::kR2}; }

  // e = R(theta)^T (L - t) - z. Overflow to NaN at finite inputs is mapped
  // to -inf by FactorImpl.
  template <typename T>
  Eigen::Matrix<T, 2, 1> Error(const T* const* x) const {
    using std::cos;
    using std::sin;
    const T c = cos(x[0][2]), s = sin(x[0][2]);
    const T dx = x[1][0] - x[0][0], dy = x[1][1] - x[0][1];
    return Eigen::Matrix<T, 2, 1>(c * dx + s * dy - measured_[0], -s * dx + c * dy - measured_[1]);
  }

  bool CanGenerate(int child) const override { return child == 1; }
  // L = t + R(theta) (z + S w), w = Phi^-1(u).
  void Generate(int child, const double* u, const double* const* x, double* out) const override {
    NSFG_CHECK(child == 1) << TypeName() << " generates only the landmark (slot 1), not slot "
                           << child;
    const Eigen::Vector2d local =
        measured_ + noise_.Color(Eigen::Vector2d(NormalQuantile(u[0]), NormalQuantile(u[1])));
    const Eigen::Vector2d l = Pose2::FromArray(x[0]).Transform(local);
    out[0] = l[0];
    out[1] = l[1];
  }
  std::string FgFields() const override {
    using internal::FormatDouble;
    std::string out = keys()[0];
    for (const std::string& s :
         {keys()[1], FormatDouble(measured_[0]), FormatDouble(measured_[1]),
          std::string("covariance"), FormatDouble(covariance_raw_(0, 0)),
          FormatDouble(covariance_raw_(0, 1)), FormatDouble(covariance_raw_(1, 0)),
          FormatDouble(covariance_raw_(1, 1))}) {
      out += ' ';
      out += s;
    }
    return out;
  }

  const Eigen::Vector2d& measured() const { return measured_; }

 private:
  Eigen::Vector2d measured_;
  Eigen::Matrix2d covariance_raw_;
};

}  // namespace nsfg
