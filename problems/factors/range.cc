#include "problems/factors/range.h"

#include <cmath>
#include <memory>

#include "problems/internal/format.h"
#include "problems/math.h"

namespace nsfg {

using internal::FormatDouble;
using internal::FormatDoubles;
using internal::RequireFinite;
using internal::RequirePositive;

double RingTreeCorrection(double d, double r, double sigma) {
  return std::log(kTwoPi * d) - std::log1p(std::exp(-2.0 * d * r / (sigma * sigma)));
}

namespace internal {

void RingPoint(const double* centre, double mean, double scale, const double* u, double* out) {
  const double rho = mean + scale * NormalQuantile(u[0]);
  const double phi = kTwoPi * (u[1] - 0.5);
  out[0] = centre[0] + rho * std::cos(phi);
  out[1] = centre[1] + rho * std::sin(phi);
}

double PlanarDistance(const double* a, const double* b) {
  return std::hypot(a[0] - b[0], a[1] - b[1]);
}

}  // namespace internal

namespace {

// l = N1(d - range; sigma) of d = |(dx, dy)| and k = (dl/dd) / d, so that
// dl/d(dx, dy) = k (dx, dy); d and l with the operations of the classes'
// Distance and ScalarNoise::LogDensity, so that l is LogLikelihood's value.
double RangeLogLikelihood(double dx, double dy, double range, double sigma, double* k) {
  const double d = std::sqrt(dx * dx + dy * dy);
  const double e = d - range;
  *k = -e / (sigma * sigma) / d;
  return LogNormal1(e, sigma);
}

}  // namespace

// --- RangeFactor -------------------------------------------------------------

RangeFactor::RangeFactor(Kind kind, Key key1, Key key2, double range, double sigma)
    : GaussianFactor({std::move(key1), std::move(key2)}), kind_(kind), range_(range) {
  RequireFinite(range, "range");
  if (range < 0.0) throw InputError("range must be non-negative, got " + FormatDouble(range));
  RequirePositive(sigma, "sigma");
  noise_ = ScalarNoise(sigma);
}

double RangeFactor::AnalyticLogLikelihoodAndGradient(const double* const* x,
                                                     double* const* gradient) const {
  const double dx = x[0][0] - x[1][0], dy = x[0][1] - x[1][1];
  double k;
  const double l = RangeLogLikelihood(dx, dy, range_, noise_.sigma(), &k);
  gradient[0][0] = k * dx;
  gradient[0][1] = k * dy;
  gradient[1][0] = -k * dx;
  gradient[1][1] = -k * dy;
  // The headings of SE(2) keys do not enter d.
  if (kind_ != Kind::kR2R2) gradient[0][2] = 0.0;
  if (kind_ == Kind::kSE2SE2) gradient[1][2] = 0.0;
  return l;
}

const char* RangeFactor::TypeName() const { return ClassName(kind_); }

const char* RangeFactor::ClassName(Kind kind) {
  switch (kind) {
    case Kind::kSE2R2:
      return "SE2R2RangeGaussianLikelihoodFactor";
    case Kind::kSE2SE2:
      return "SE2SE2RangeGaussianLikelihoodFactor";
    case Kind::kR2R2:
      return "R2RangeGaussianLikelihoodFactor";
  }
  return "?";
}

std::vector<Space> RangeFactor::KeySpaces() const {
  switch (kind_) {
    case Kind::kSE2R2:
      return {Space::kSE2, Space::kR2};
    case Kind::kSE2SE2:
      return {Space::kSE2, Space::kSE2};
    case Kind::kR2R2:
      return {Space::kR2, Space::kR2};
  }
  return {};
}

bool RangeFactor::CanGenerate(int child) const {
  if (kind_ == Kind::kSE2R2) return child == 1;
  return child == 0 || child == 1;
}

void RangeFactor::Generate(int child, const double* u, const double* const* x, double* out) const {
  NSFG_CHECK(CanGenerate(child)) << TypeName() << " cannot generate slot " << child;
  const double* parent = x[1 - child];
  internal::RingPoint(parent, range_, sigma(), u, out);
  if (kind_ == Kind::kSE2SE2) out[2] = WrapAngle(parent[2] + kTwoPi * (u[2] - 0.5));
}

std::vector<int> RangeFactor::PeriodicGenerateCoordinates(int child) const {
  if (!CanGenerate(child)) return {};
  return kind_ == Kind::kSE2SE2 ? std::vector<int>{1, 2} : std::vector<int>{1};
}

double RangeFactor::LogTreeCorrection(int, const double* const* x) const {
  const double c = RingTreeCorrection(internal::PlanarDistance(x[0], x[1]), range_, sigma());
  return kind_ == Kind::kSE2SE2 ? c + kLogTwoPi : c;
}

std::string RangeFactor::FgFields() const {
  return keys()[0] + " " + keys()[1] + " " + FormatDouble(range_) + " " + FormatDouble(sigma());
}

namespace {

template <RangeFactor::Kind kKind>
FactorPtr ParseRange(const FgLine& line) {
  line.ExpectFields(4, "var1 var2 r sigma");
  return std::make_shared<RangeFactor>(kKind, line[2], line[3], line.Number(4, "r"),
                                       line.Number(5, "sigma"));
}

template <RangeFactor::Kind kKind>
std::unique_ptr<Factor> RangeComponent(const Key& key1, const Key& key2,
                                       const std::vector<double>& z,
                                       const std::vector<double>& sigma) {
  internal::CheckComponentFields(RangeFactor::ClassName(kKind), z, sigma, 1,
                                 "a standard deviation");
  return std::make_unique<RangeFactor>(kKind, key1, key2, z[0], sigma[0]);
}

}  // namespace

std::vector<FactorClass> RangeFactor::FgClasses() {
  using K = RangeFactor::Kind;
  return {{"SE2R2RangeGaussianLikelihoodFactor",
           &ParseRange<K::kSE2R2>,
           &RangeComponent<K::kSE2R2>,
           {"X0 L0 5 0.5"}},
          {"SE2SE2RangeGaussianLikelihoodFactor",
           &ParseRange<K::kSE2SE2>,
           &RangeComponent<K::kSE2SE2>,
           {"X0 X1 3 0.5"}},
          {"R2RangeGaussianLikelihoodFactor",
           &ParseRange<K::kR2R2>,
           &RangeComponent<K::kR2R2>,
           {"L0 L1 4 0.7"}}};
}

// --- R2RangePriorFactor
// --------------------------------------------------------

R2RangePriorFactor::R2RangePriorFactor(Key key, const Eigen::Vector2d& center, double range,
                                       double sigma)
    : GaussianFactor({std::move(key)}), center_(center), range_(range) {
  RequireFinite(center[0], "cx");
  RequireFinite(center[1], "cy");
  RequireFinite(range, "mu");
  if (range < 0.0) throw InputError("mu must be non-negative, got " + FormatDouble(range));
  RequirePositive(sigma, "sigma");
  noise_ = ScalarNoise(sigma);
}

double R2RangePriorFactor::AnalyticLogLikelihoodAndGradient(const double* const* x,
                                                            double* const* gradient) const {
  const double dx = x[0][0] - center_[0], dy = x[0][1] - center_[1];
  double k;
  const double l = RangeLogLikelihood(dx, dy, range_, noise_.sigma(), &k);
  gradient[0][0] = k * dx;
  gradient[0][1] = k * dy;
  return l;
}

void R2RangePriorFactor::Generate(int, const double* u, const double* const*, double* out) const {
  internal::RingPoint(center_.data(), range_, noise_.sigma(), u, out);
}

double R2RangePriorFactor::LogTreeCorrection(int, const double* const* x) const {
  return RingTreeCorrection(internal::PlanarDistance(x[0], center_.data()), range_, noise_.sigma());
}

std::string R2RangePriorFactor::FgFields() const {
  return keys()[0] + " " + FormatDoubles(center_) + " " + FormatDouble(range_) + " " +
         FormatDouble(noise_.sigma());
}

std::vector<FactorClass> R2RangePriorFactor::FgClasses() {
  auto parse = [](const FgLine& line) -> FactorPtr {
    line.ExpectFields(5, "var cx cy mu sigma");
    return std::make_shared<R2RangePriorFactor>(
        line[2], Eigen::Vector2d(line.Number(3, "cx"), line.Number(4, "cy")), line.Number(5, "mu"),
        line.Number(6, "sigma"));
  };
  return {{"UnaryR2RangeGaussianPriorFactor", parse, nullptr, {"L0 1 1 3 0.5"}}};
}

// The members of the bases, instantiated here only (extern template in
// range.h; problems/factors/factor_impl.h "Compile time").
template class FactorImpl<RangeFactor>;
template class GaussianFactor<RangeFactor, ScalarNoise>;
template class FactorImpl<R2RangePriorFactor>;
template class GaussianFactor<R2RangePriorFactor, ScalarNoise>;

}  // namespace nsfg
