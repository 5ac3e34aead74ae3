#include "problems/factors/between.h"

#include <cmath>
#include <memory>

#include "problems/internal/format.h"

namespace nsfg {

using internal::FormatDoubles;
using internal::MatrixFields;
using internal::RequireFinite;

// --- SE2BetweenFactor ------------------------------------------------------

SE2BetweenFactor::SE2BetweenFactor(Key key_i, Key key_j, const Eigen::Vector3d& measured_xyt,
                                   const Eigen::Matrix3d& covariance)
    : GaussianFactor({std::move(key_i), std::move(key_j)}),
      measured_raw_(measured_xyt),
      covariance_raw_(covariance) {
  for (int i = 0; i < 3; ++i)
    RequireFinite(measured_xyt[i], i == 0 ? "dx" : i == 1 ? "dy" : "dtheta");
  measured_ = FixedPose2(Pose2(measured_xyt[0], measured_xyt[1], measured_xyt[2]));
  measured_inv_ = measured_.pose().Inverse();
  inv_cos_ = std::cos(measured_inv_.theta());
  inv_sin_ = std::sin(measured_inv_.theta());
  noise_ = GaussianNoise<3>::FromCovariance(covariance, "covariance");
}

double SE2BetweenFactor::AnalyticLogLikelihoodAndGradient(const double* const* x,
                                                          double* const* gradient) const {
  // E = M^-1 (Xi^-1 Xj) with the operations of Error<double> (Pose2T's
  // Inverse and Compose), so that l is LogLikelihood's value. Xi^-1 has
  // heading wrap(-theta_i), whose rotation is Ri^T (cos is even and sin odd)
  // except at theta_i = -pi, where wrap(-theta_i) = -pi too.
  const double* ti = x[0];
  const double* tj = x[1];
  const double theta_i = WrapAngle(ti[2]), theta_j = WrapAngle(tj[2]);
  const double c = std::cos(theta_i), s = std::sin(theta_i);
  const double theta_inv = WrapAngle(-theta_i);
  const double s_inv = theta_inv == -theta_i ? -s : std::sin(theta_inv);
  const double ix = -(c * ti[0] + s * ti[1]), iy = -(-s * ti[0] + c * ti[1]);
  const double qx = ix + (c * tj[0] - s_inv * tj[1]), qy = iy + (s_inv * tj[0] + c * tj[1]);
  const double theta_q = WrapAngle(theta_inv + theta_j);
  const double px = measured_inv_.x() + (inv_cos_ * qx - inv_sin_ * qy);
  const double py = measured_inv_.y() + (inv_sin_ * qx + inv_cos_ * qy);
  Eigen::Vector3d g;  // dl/d(px, py, phi)
  const double l =
      SE2TangentLogLikelihoodAndGradient(Pose2(px, py, measured_inv_.theta() + theta_q), &g);
  // Through p = tm + Rm q: dl/dq = Rm^T dl/dp.
  const double gqx = inv_cos_ * g[0] + inv_sin_ * g[1];
  const double gqy = -inv_sin_ * g[0] + inv_cos_ * g[1];
  // Through q = Ri^T (tj - ti): dl/dtj = Ri dl/dq = -dl/dti.
  const double gx = c * gqx - s * gqy, gy = s * gqx + c * gqy;
  gradient[0][0] = -gx;
  gradient[0][1] = -gy;
  gradient[0][2] = gqx * qy - gqy * qx - g[2];
  gradient[1][0] = gx;
  gradient[1][1] = gy;
  gradient[1][2] = g[2];
  return l;
}

void SE2BetweenFactor::Generate(int child, const double* u, const double* const* x,
                                double* out) const {
  internal::GenerateThroughQuantiles<3>(*this, child, u, x, out);
}

void SE2BetweenFactor::GenerateFromNormals(int child, const double* z, const double* const* x,
                                           double* out) const {
  const Pose2 step = measured_.Compose(Pose2::Exp(noise_.Color(Eigen::Vector3d(z[0], z[1], z[2]))));
  if (child == 1) {
    Pose2::FromArray(x[0]).Compose(step).ToArray(out);
  } else {
    NSFG_CHECK(child == 0) << "bad child slot " << child;
    Pose2::FromArray(x[1]).Compose(step.Inverse()).ToArray(out);
  }
}

std::string SE2BetweenFactor::FgFields() const {
  return keys()[0] + " " + keys()[1] + " " + FormatDoubles(measured_raw_) + " covariance " +
         MatrixFields<3>(covariance_raw_);
}

std::vector<FactorClass> SE2BetweenFactor::FgClasses() {
  auto parse = [](const FgLine& line) -> FactorPtr {
    line.ExpectFields(15, "var1 var2 dx dy dtheta covariance <9 numbers>");
    line.Keyword(7, "covariance");
    return std::make_shared<SE2BetweenFactor>(
        line[2], line[3],
        Eigen::Vector3d(line.Number(4, "dx"), line.Number(5, "dy"), line.Number(6, "dtheta")),
        line.Matrix<3>(8, "covariance"));
  };
  auto component = [](const Key& key1, const Key& key2, const std::vector<double>& z,
                      const std::vector<double>& sigma) -> std::unique_ptr<Factor> {
    internal::CheckComponentFields("SE2RelativeGaussianLikelihoodFactor", z, sigma, 3,
                                   "a standard deviation or a 3x3 covariance");
    return std::make_unique<SE2BetweenFactor>(key1, key2, Eigen::Vector3d(z[0], z[1], z[2]),
                                              internal::ComponentCovariance<3>(sigma));
  };
  return {{"SE2RelativeGaussianLikelihoodFactor",
           parse,
           component,
           {"X0 X1 2 0.5 0.4 covariance 0.2 0.01 0 0.01 0.3 0 0 0 0.04",
            "X1 X2 -3 1.5 3.0 covariance 0.5 0 0.02 0 0.5 0 0.02 0 0.1"}}};
}

// --- R2BetweenFactor ---------------------------------------------------------

R2BetweenFactor::R2BetweenFactor(Key key1, Key key2, const Eigen::Vector2d& measured,
                                 const std::string& matrix_keyword, const Eigen::Matrix2d& matrix)
    : GaussianFactor({std::move(key1), std::move(key2)}),
      measured_(measured),
      keyword_(matrix_keyword),
      matrix_raw_(matrix) {
  RequireFinite(measured[0], "dx");
  RequireFinite(measured[1], "dy");
  if (keyword_ != "covariance" && keyword_ != "precision")
    throw InputError("expected \"covariance\" or \"precision\", got \"" + keyword_ + "\"");
  noise_ = internal::NoiseFrom<2>(keyword_, matrix);
}

void R2BetweenFactor::Generate(int child, const double* u, const double* const* x,
                               double* out) const {
  internal::GenerateThroughQuantiles<2>(*this, child, u, x, out);
}

void R2BetweenFactor::GenerateFromNormals(int child, const double* z, const double* const* x,
                                          double* out) const {
  const Eigen::Vector2d e = noise_.Color(Eigen::Vector2d(z[0], z[1]));
  const double sign = child == 1 ? 1.0 : -1.0;
  const double* parent = x[1 - child];
  out[0] = parent[0] + sign * (measured_[0] + e[0]);
  out[1] = parent[1] + sign * (measured_[1] + e[1]);
}

std::string R2BetweenFactor::FgFields() const {
  return keys()[0] + " " + keys()[1] + " " + FormatDoubles(measured_) + " " + keyword_ + " " +
         MatrixFields<2>(matrix_raw_);
}

std::vector<FactorClass> R2BetweenFactor::FgClasses() {
  auto parse = [](const FgLine& line) -> FactorPtr {
    line.ExpectFields(9, "var1 var2 dx dy covariance|precision <4 numbers>");
    const std::string& kw = line[6];
    if (kw != "covariance" && kw != "precision")
      line.Fail("expected keyword \"covariance\" or \"precision\", got \"" + kw + "\"");
    return std::make_shared<R2BetweenFactor>(
        line[2], line[3], Eigen::Vector2d(line.Number(4, "dx"), line.Number(5, "dy")), kw,
        line.Matrix<2>(7, kw));
  };
  auto component = [](const Key& key1, const Key& key2, const std::vector<double>& z,
                      const std::vector<double>& sigma) -> std::unique_ptr<Factor> {
    internal::CheckComponentFields("R2RelativeGaussianLikelihoodFactor", z, sigma, 2,
                                   "a standard deviation or a 2x2 covariance");
    return std::make_unique<R2BetweenFactor>(key1, key2, Eigen::Vector2d(z[0], z[1]), "covariance",
                                             internal::ComponentCovariance<2>(sigma));
  };
  return {{"R2RelativeGaussianLikelihoodFactor",
           parse,
           component,
           {"L0 L1 1 2 covariance 0.5 0.1 0.1 0.6", "L0 L2 -1 0.5 precision 3 0.5 0.5 2"}}};
}

// The members of the bases, instantiated here only (extern template in
// between.h; problems/factors/factor_impl.h "Compile time").
template class FactorImpl<SE2BetweenFactor>;
template class GaussianFactor<SE2BetweenFactor, GaussianNoise<3>, ErrorDensity::kSE2Tangent>;
template class FactorImpl<R2BetweenFactor>;
template class GaussianFactor<R2BetweenFactor, GaussianNoise<2>>;

}  // namespace nsfg
