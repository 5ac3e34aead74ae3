#include "problems/factors/sensor_network.h"

#include <memory>

#include "problems/factors/range.h"
#include "problems/internal/format.h"
#include "problems/math.h"

namespace nsfg {
namespace {

using internal::FormatDouble;
using internal::FormatDoubles;
using internal::RequireFinite;
using internal::RequirePositive;

void CheckSensorFields(double y, double sigma, int observed, double detection_scale) {
  RequireFinite(y, "y");
  if (y < 0.0) throw InputError("y must be non-negative, got " + FormatDouble(y));
  RequirePositive(sigma, "sigma");
  if (observed != 0 && observed != 1)
    throw InputError("observed_flag must be 0 or 1, got " + std::to_string(observed));
  RequirePositive(detection_scale, "unobserved_sigma");
}

}  // namespace

SensorRangeFactor::SensorRangeFactor(Key key, const Eigen::Vector2d& anchor, double y, double sigma,
                                     int observed, double detection_scale)
    : FactorImpl({std::move(key)}),
      unary_(true),
      anchor_(anchor),
      y_(y),
      sigma_(sigma),
      detection_scale_(detection_scale),
      observed_(observed) {
  RequireFinite(anchor[0], "center x");
  RequireFinite(anchor[1], "center y");
  InitConstants();
}

SensorRangeFactor::SensorRangeFactor(Key key1, Key key2, double y, double sigma, int observed,
                                     double detection_scale)
    : FactorImpl({std::move(key1), std::move(key2)}),
      unary_(false),
      y_(y),
      sigma_(sigma),
      detection_scale_(detection_scale),
      observed_(observed) {
  InitConstants();
}

void SensorRangeFactor::InitConstants() {
  CheckSensorFields(y_, sigma_, observed_, detection_scale_);
  const double s2 = sigma_ * sigma_, r2 = detection_scale_ * detection_scale_;
  s_ = std::sqrt(s2 * r2 / (s2 + r2));
  m_ = r2 * y_ / (s2 + r2);
}

const char* SensorRangeFactor::TypeName() const {
  return unary_ ? "UncertainUnaryR2RangeGaussianPriorFactor"
                : "UncertainR2RangeGaussianLikelihoodFactor";
}

std::vector<Space> SensorRangeFactor::KeySpaces() const {
  if (unary_) return {Space::kR2};
  return {Space::kR2, Space::kR2};
}

void SensorRangeFactor::Residual(const double* const* x, double* r) const {
  NSFG_CHECK(observed_) << "an unobserved sensor pair has no least-squares residual";
  ResidualT(x, r);
  FinishResidual(x, r);
}

bool SensorRangeFactor::CanGenerate(int child) const {
  if (!observed_) return false;
  return unary_ ? child == 0 : (child == 0 || child == 1);
}

void SensorRangeFactor::Generate(int child, const double* u, const double* const* x,
                                 double* out) const {
  NSFG_CHECK(CanGenerate(child)) << TypeName() << " cannot generate slot " << child;
  const double* centre = unary_ ? anchor_.data() : x[1 - child];
  internal::RingPoint(centre, m_, s_, u, out);
}

double SensorRangeFactor::LogTreeCorrection(int, const double* const* x) const {
  // f = exp(-(d - m)^2 / (2 s^2)) is an unnormalised N(d; m, s):
  // log f - log q = RingTreeCorrection + log(s sqrt(2 pi)).
  const double d = unary_ ? internal::PlanarDistance(x[0], anchor_.data())
                          : internal::PlanarDistance(x[0], x[1]);
  return RingTreeCorrection(d, m_, s_) + std::log(s_) + 0.5 * kLogTwoPi;
}

std::string SensorRangeFactor::FgFields() const {
  if (unary_) {
    return keys()[0] + " center " + FormatDoubles(anchor_) + " mu " + FormatDouble(y_) + " sigma " +
           FormatDouble(sigma_) + " observed_flag " + std::to_string(observed_) +
           " unobserved_sigma " + FormatDouble(detection_scale_);
  }
  return keys()[0] + " " + keys()[1] + " " + FormatDouble(y_) + " " + FormatDouble(sigma_) + " " +
         std::to_string(observed_) + " " + FormatDouble(detection_scale_);
}

std::vector<FactorClass> SensorRangeFactor::FgClasses() {
  auto unary = [](const FgLine& line) -> FactorPtr {
    line.ExpectFields(12, "var center cx cy mu y sigma s observed_flag w unobserved_sigma R");
    line.Keyword(3, "center");
    line.Keyword(6, "mu");
    line.Keyword(8, "sigma");
    line.Keyword(10, "observed_flag");
    line.Keyword(12, "unobserved_sigma");
    const double w = line.Number(11, "observed_flag");
    if (w != 0.0 && w != 1.0) line.Fail("observed_flag must be 0 or 1, got \"" + line[11] + "\"");
    return std::make_shared<SensorRangeFactor>(
        line[2], Eigen::Vector2d(line.Number(4, "cx"), line.Number(5, "cy")), line.Number(7, "mu"),
        line.Number(9, "sigma"), static_cast<int>(w), line.Number(13, "unobserved_sigma"));
  };
  auto binary = [](const FgLine& line) -> FactorPtr {
    line.ExpectFields(6, "var1 var2 y sigma observed_flag unobserved_sigma");
    const double w = line.Number(6, "observed_flag");
    if (w != 0.0 && w != 1.0) line.Fail("observed_flag must be 0 or 1, got \"" + line[6] + "\"");
    return std::make_shared<SensorRangeFactor>(line[2], line[3], line.Number(4, "y"),
                                               line.Number(5, "sigma"), static_cast<int>(w),
                                               line.Number(7, "unobserved_sigma"));
  };
  return {{"UncertainUnaryR2RangeGaussianPriorFactor",
           unary,
           nullptr,
           {"L0 center 1 1 mu 3 sigma 0.5 observed_flag 1 unobserved_sigma 4",
            "L1 center 1 1 mu 3 sigma 0.5 observed_flag 0 unobserved_sigma 4"}},
          {"UncertainR2RangeGaussianLikelihoodFactor",
           binary,
           nullptr,
           {"L0 L1 3 0.5 1 4", "L0 L2 3 0.5 0 4"}}};
}

// The members of the bases, instantiated here only (extern template in
// sensor_network.h; problems/factors/factor_impl.h "Compile time").
template class FactorImpl<SensorRangeFactor>;

}  // namespace nsfg
