#include "problems/factors/priors.h"

#include <cmath>
#include <memory>

#include "problems/internal/format.h"

namespace nsfg {

using internal::FormatDoubles;
using internal::MatrixFields;
using internal::RequireFinite;

// --- SE2PriorFactor --------------------------------------------------------

SE2PriorFactor::SE2PriorFactor(Key key, const Eigen::Vector3d& mean_xyt,
                               const std::string& matrix_keyword, const Eigen::Matrix3d& matrix)
    : GaussianFactor({std::move(key)}),
      mean_raw_(mean_xyt),
      keyword_(matrix_keyword),
      matrix_raw_(matrix) {
  for (int i = 0; i < 3; ++i) RequireFinite(mean_xyt[i], i == 0 ? "x" : i == 1 ? "y" : "theta");
  if (keyword_ != "covariance" && keyword_ != "information")
    throw InputError("expected \"covariance\" or \"information\", got \"" + keyword_ + "\"");
  mean_ = FixedPose2(Pose2(mean_xyt[0], mean_xyt[1], mean_xyt[2]));
  mean_inv_ = mean_.pose().Inverse();
  inv_cos_ = std::cos(mean_inv_.theta());
  inv_sin_ = std::sin(mean_inv_.theta());
  noise_ = internal::NoiseFrom<3>(keyword_, matrix);
}

double SE2PriorFactor::AnalyticLogLikelihoodAndGradient(const double* const* x,
                                                        double* const* gradient) const {
  // E = P^-1 X with the operations of Error<double> (P^-1 composed with X),
  // so that l is LogLikelihood's value.
  const double* t = x[0];
  const double px = mean_inv_.x() + (inv_cos_ * t[0] - inv_sin_ * t[1]);
  const double py = mean_inv_.y() + (inv_sin_ * t[0] + inv_cos_ * t[1]);
  Eigen::Vector3d g;  // dl/d(px, py, phi)
  const double l =
      SE2TangentLogLikelihoodAndGradient(Pose2(px, py, mean_inv_.theta() + WrapAngle(t[2])), &g);
  gradient[0][0] = inv_cos_ * g[0] + inv_sin_ * g[1];
  gradient[0][1] = -inv_sin_ * g[0] + inv_cos_ * g[1];
  gradient[0][2] = g[2];
  return l;
}

SE2PriorFactor* SE2PriorFactor::Create(Key key, const Pose2& mean,
                                       const Eigen::Matrix3d& covariance) {
  return new SE2PriorFactor(std::move(key), Eigen::Vector3d(mean.x(), mean.y(), mean.theta()),
                            "covariance", covariance);
}

void SE2PriorFactor::Generate(int child, const double* u, const double* const* x,
                              double* out) const {
  internal::GenerateThroughQuantiles<3>(*this, child, u, x, out);
}

void SE2PriorFactor::GenerateFromNormals(int, const double* z, const double* const*,
                                         double* out) const {
  mean_.Compose(Pose2::Exp(noise_.Color(Eigen::Vector3d(z[0], z[1], z[2])))).ToArray(out);
}

std::string SE2PriorFactor::FgFields() const {
  return keys()[0] + " " + FormatDoubles(mean_raw_) + " " + keyword_ + " " +
         MatrixFields<3>(matrix_raw_);
}

std::vector<FactorClass> SE2PriorFactor::FgClasses() {
  auto parse = [](const FgLine& line) -> FactorPtr {
    line.ExpectFields(14, "var x y theta covariance|information <9 numbers>");
    const std::string& kw = line[6];
    if (kw != "covariance" && kw != "information")
      line.Fail("expected keyword \"covariance\" or \"information\", got \"" + kw + "\"");
    return std::make_shared<SE2PriorFactor>(
        line[2], Eigen::Vector3d(line.Number(3, "x"), line.Number(4, "y"), line.Number(5, "theta")),
        kw, line.Matrix<3>(7, kw));
  };
  return {{"UnarySE2ApproximateGaussianPriorFactor",
           parse,
           nullptr,
           {"X0 1 2 0.3 covariance 0.5 0.1 0 0.1 0.4 0 0 0 0.05",
            "X2 -1 2 3.1 information 4 0.5 0.1 0.5 3 0 0.1 0 20"}}};
}

// --- R2PriorFactor -----------------------------------------------------------

R2PriorFactor::R2PriorFactor(Key key, const Eigen::Vector2d& mean,
                             const std::string& matrix_keyword, const Eigen::Matrix2d& matrix)
    : GaussianFactor({std::move(key)}), mean_(mean), keyword_(matrix_keyword), matrix_raw_(matrix) {
  RequireFinite(mean[0], "mx");
  RequireFinite(mean[1], "my");
  if (keyword_ != "covariance" && keyword_ != "precision")
    throw InputError("expected \"covariance\" or \"precision\", got \"" + keyword_ + "\"");
  noise_ = internal::NoiseFrom<2>(keyword_, matrix);
}

void R2PriorFactor::Generate(int child, const double* u, const double* const* x,
                             double* out) const {
  internal::GenerateThroughQuantiles<2>(*this, child, u, x, out);
}

void R2PriorFactor::GenerateFromNormals(int, const double* z, const double* const*,
                                        double* out) const {
  const Eigen::Vector2d p = mean_ + noise_.Color(Eigen::Vector2d(z[0], z[1]));
  out[0] = p[0];
  out[1] = p[1];
}

std::string R2PriorFactor::FgFields() const {
  return keys()[0] + " " + FormatDoubles(mean_) + " " + keyword_ + " " +
         MatrixFields<2>(matrix_raw_);
}

std::vector<FactorClass> R2PriorFactor::FgClasses() {
  auto parse = [](const FgLine& line) -> FactorPtr {
    line.ExpectFields(8, "var mx my covariance|precision <4 numbers>");
    const std::string& kw = line[5];
    if (kw != "covariance" && kw != "precision")
      line.Fail("expected keyword \"covariance\" or \"precision\", got \"" + kw + "\"");
    return std::make_shared<R2PriorFactor>(
        line[2], Eigen::Vector2d(line.Number(3, "mx"), line.Number(4, "my")), kw,
        line.Matrix<2>(6, kw));
  };
  return {{"UnaryR2GaussianPriorFactor", parse, nullptr, {"L0 1 2 covariance 0.5 0.1 0.1 0.6"}}};
}

// The members of the bases, instantiated here only (extern template in
// priors.h; problems/factors/factor_impl.h "Compile time").
template class FactorImpl<SE2PriorFactor>;
template class GaussianFactor<SE2PriorFactor, GaussianNoise<3>, ErrorDensity::kSE2Tangent>;
template class FactorImpl<R2PriorFactor>;
template class GaussianFactor<R2PriorFactor, GaussianNoise<2>>;

}  // namespace nsfg
