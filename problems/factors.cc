#include "problems/factors.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <unordered_map>

#include "problems/internal/format.h"

namespace nsfg {
namespace {

using internal::FormatDouble;
using internal::FormatDoubles;

void RequirePositive(double value, const char* field) {
  if (!(std::isfinite(value) && value > 0.0))
    throw InputError(std::string(field) + " must be positive and finite, got " +
                     FormatDouble(value));
}

void RequireFinite(double value, const char* field) {
  if (!std::isfinite(value))
    throw InputError(std::string(field) + " must be finite, got " + FormatDouble(value));
}

template <int N>
GaussianNoise<N> NoiseFrom(const std::string& keyword, const Eigen::Matrix<double, N, N>& m) {
  if (keyword == "covariance") return GaussianNoise<N>::FromCovariance(m, "covariance");
  if (keyword == "information" || keyword == "precision")
    return GaussianNoise<N>::FromInformation(m, keyword);
  throw InputError("unknown matrix keyword \"" + keyword + "\"");
}

template <int N>
std::string MatrixFields(const Eigen::Matrix<double, N, N>& m) {
  std::vector<double> v;
  for (int r = 0; r < N; ++r)
    for (int c = 0; c < N; ++c) v.push_back(m(r, c));
  return FormatDoubles(v);
}

// child = centre + rho (cos phi, sin phi), rho = mean + scale Phi^-1(u0),
// phi = 2 pi (u1 - 0.5).
void RingPoint(const double* centre, double mean, double scale, const double* u,
               double* out) {
  const double rho = mean + scale * NormalQuantile(u[0]);
  const double phi = kTwoPi * (u[1] - 0.5);
  out[0] = centre[0] + rho * std::cos(phi);
  out[1] = centre[1] + rho * std::sin(phi);
}

double PlanarDistance(const double* a, const double* b) {
  return std::hypot(a[0] - b[0], a[1] - b[1]);
}

Eigen::Vector3d Quantiles3(const double* u) {
  return Eigen::Vector3d(NormalQuantile(u[0]), NormalQuantile(u[1]), NormalQuantile(u[2]));
}

}  // namespace

double Factor::LogLikelihood(const Values& values) const {
  std::vector<const double*> pointers;
  std::vector<Eigen::VectorXd> copies;
  copies.reserve(keys_.size());
  for (const Key& key : keys_) copies.push_back(values.At(key));
  for (const auto& c : copies) pointers.push_back(c.data());
  return LogLikelihood(pointers.data());
}

void Factor::Residual(const double* const*, double*) const {
  NSFG_CHECK(false) << TypeName() << " has no least-squares residual";
}

void Factor::Generate(int child, const double*, const double* const*, double*) const {
  NSFG_CHECK(false) << TypeName() << " cannot generate variable slot " << child;
}

double RingTreeCorrection(double d, double r, double sigma) {
  return std::log(kTwoPi * d) - std::log1p(std::exp(-2.0 * d * r / (sigma * sigma)));
}

// --- SE2PriorFactor --------------------------------------------------------

SE2PriorFactor::SE2PriorFactor(Key key, const Eigen::Vector3d& mean_xyt,
                               const std::string& matrix_keyword,
                               const Eigen::Matrix3d& matrix)
    : FactorImpl({std::move(key)}),
      mean_raw_(mean_xyt),
      keyword_(matrix_keyword),
      matrix_raw_(matrix) {
  for (int i = 0; i < 3; ++i) RequireFinite(mean_xyt[i], i == 0 ? "x" : i == 1 ? "y" : "theta");
  if (keyword_ != "covariance" && keyword_ != "information")
    throw InputError("expected \"covariance\" or \"information\", got \"" + keyword_ + "\"");
  mean_ = Pose2(mean_xyt[0], mean_xyt[1], mean_xyt[2]);
  noise_ = NoiseFrom<3>(keyword_, matrix);
}

SE2PriorFactor* SE2PriorFactor::Create(Key key, const Pose2& mean,
                                       const Eigen::Matrix3d& covariance) {
  return new SE2PriorFactor(std::move(key), Eigen::Vector3d(mean.x(), mean.y(), mean.theta()),
                            "covariance", covariance);
}

void SE2PriorFactor::Generate(int, const double* u, const double* const*, double* out) const {
  mean_.Compose(Pose2::Exp(noise_.Color(Quantiles3(u)))).ToArray(out);
}

std::string SE2PriorFactor::FgFields() const {
  return keys()[0] + " " + FormatDoubles(mean_raw_) + " " + keyword_ + " " +
         MatrixFields<3>(matrix_raw_);
}

// --- SE2BetweenFactor ------------------------------------------------------

SE2BetweenFactor::SE2BetweenFactor(Key key_i, Key key_j, const Eigen::Vector3d& measured_xyt,
                                   const Eigen::Matrix3d& covariance)
    : FactorImpl({std::move(key_i), std::move(key_j)}),
      measured_raw_(measured_xyt),
      covariance_raw_(covariance) {
  for (int i = 0; i < 3; ++i) RequireFinite(measured_xyt[i], i == 0 ? "dx" : i == 1 ? "dy" : "dtheta");
  measured_ = Pose2(measured_xyt[0], measured_xyt[1], measured_xyt[2]);
  measured_inv_ = measured_.Inverse();
  noise_ = GaussianNoise<3>::FromCovariance(covariance, "covariance");
}

void SE2BetweenFactor::Generate(int child, const double* u, const double* const* x,
                                double* out) const {
  const Pose2 step = measured_.Compose(Pose2::Exp(noise_.Color(Quantiles3(u))));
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

// --- RangeFactor -------------------------------------------------------------

RangeFactor::RangeFactor(Kind kind, Key key1, Key key2, double range, double sigma)
    : FactorImpl({std::move(key1), std::move(key2)}), kind_(kind), range_(range), sigma_(sigma) {
  RequireFinite(range, "range");
  if (range < 0.0) throw InputError("range must be non-negative, got " + FormatDouble(range));
  RequirePositive(sigma, "sigma");
}

const char* RangeFactor::TypeName() const {
  switch (kind_) {
    case Kind::kSE2R2: return "SE2R2RangeGaussianLikelihoodFactor";
    case Kind::kSE2SE2: return "SE2SE2RangeGaussianLikelihoodFactor";
    case Kind::kR2R2: return "R2RangeGaussianLikelihoodFactor";
  }
  return "?";
}

std::vector<Space> RangeFactor::KeySpaces() const {
  switch (kind_) {
    case Kind::kSE2R2: return {Space::kSE2, Space::kR2};
    case Kind::kSE2SE2: return {Space::kSE2, Space::kSE2};
    case Kind::kR2R2: return {Space::kR2, Space::kR2};
  }
  return {};
}

bool RangeFactor::CanGenerate(int child) const {
  if (kind_ == Kind::kSE2R2) return child == 1;
  return child == 0 || child == 1;
}

void RangeFactor::Generate(int child, const double* u, const double* const* x,
                           double* out) const {
  NSFG_CHECK(CanGenerate(child)) << TypeName() << " cannot generate slot " << child;
  const double* parent = x[1 - child];
  RingPoint(parent, range_, sigma_, u, out);
  if (kind_ == Kind::kSE2SE2) out[2] = WrapAngle(parent[2] + kTwoPi * (u[2] - 0.5));
}

double RangeFactor::LogTreeCorrection(int, const double* const* x) const {
  const double c = RingTreeCorrection(PlanarDistance(x[0], x[1]), range_, sigma_);
  return kind_ == Kind::kSE2SE2 ? c + kLogTwoPi : c;
}

std::string RangeFactor::FgFields() const {
  return keys()[0] + " " + keys()[1] + " " + FormatDouble(range_) + " " + FormatDouble(sigma_);
}

// --- R2BetweenFactor ---------------------------------------------------------

R2BetweenFactor::R2BetweenFactor(Key key1, Key key2, const Eigen::Vector2d& measured,
                                 const std::string& matrix_keyword,
                                 const Eigen::Matrix2d& matrix)
    : FactorImpl({std::move(key1), std::move(key2)}),
      measured_(measured),
      keyword_(matrix_keyword),
      matrix_raw_(matrix) {
  RequireFinite(measured[0], "dx");
  RequireFinite(measured[1], "dy");
  if (keyword_ != "covariance" && keyword_ != "precision")
    throw InputError("expected \"covariance\" or \"precision\", got \"" + keyword_ + "\"");
  noise_ = NoiseFrom<2>(keyword_, matrix);
}

void R2BetweenFactor::Generate(int child, const double* u, const double* const* x,
                               double* out) const {
  const Eigen::Vector2d e =
      noise_.Color(Eigen::Vector2d(NormalQuantile(u[0]), NormalQuantile(u[1])));
  const double sign = child == 1 ? 1.0 : -1.0;
  const double* parent = x[1 - child];
  out[0] = parent[0] + sign * (measured_[0] + e[0]);
  out[1] = parent[1] + sign * (measured_[1] + e[1]);
}

std::string R2BetweenFactor::FgFields() const {
  return keys()[0] + " " + keys()[1] + " " + FormatDoubles(measured_) + " " + keyword_ + " " +
         MatrixFields<2>(matrix_raw_);
}

// --- R2PriorFactor -----------------------------------------------------------

R2PriorFactor::R2PriorFactor(Key key, const Eigen::Vector2d& mean,
                             const std::string& matrix_keyword, const Eigen::Matrix2d& matrix)
    : FactorImpl({std::move(key)}), mean_(mean), keyword_(matrix_keyword), matrix_raw_(matrix) {
  RequireFinite(mean[0], "mx");
  RequireFinite(mean[1], "my");
  if (keyword_ != "covariance" && keyword_ != "precision")
    throw InputError("expected \"covariance\" or \"precision\", got \"" + keyword_ + "\"");
  noise_ = NoiseFrom<2>(keyword_, matrix);
}

void R2PriorFactor::Generate(int, const double* u, const double* const*, double* out) const {
  const Eigen::Vector2d p =
      mean_ + noise_.Color(Eigen::Vector2d(NormalQuantile(u[0]), NormalQuantile(u[1])));
  out[0] = p[0];
  out[1] = p[1];
}

std::string R2PriorFactor::FgFields() const {
  return keys()[0] + " " + FormatDoubles(mean_) + " " + keyword_ + " " +
         MatrixFields<2>(matrix_raw_);
}

// --- R2RangePriorFactor --------------------------------------------------------

R2RangePriorFactor::R2RangePriorFactor(Key key, const Eigen::Vector2d& center, double range,
                                       double sigma)
    : FactorImpl({std::move(key)}), center_(center), range_(range), sigma_(sigma) {
  RequireFinite(center[0], "cx");
  RequireFinite(center[1], "cy");
  RequireFinite(range, "mu");
  if (range < 0.0) throw InputError("mu must be non-negative, got " + FormatDouble(range));
  RequirePositive(sigma, "sigma");
}

void R2RangePriorFactor::Generate(int, const double* u, const double* const*, double* out) const {
  RingPoint(center_.data(), range_, sigma_, u, out);
}

double R2RangePriorFactor::LogTreeCorrection(int, const double* const* x) const {
  return RingTreeCorrection(PlanarDistance(x[0], center_.data()), range_, sigma_);
}

std::string R2RangePriorFactor::FgFields() const {
  return keys()[0] + " " + FormatDoubles(center_) + " " + FormatDouble(range_) + " " +
         FormatDouble(sigma_);
}

// --- SensorRangeFactor -----------------------------------------------------------

namespace {
void CheckSensorFields(double y, double sigma, int observed, double detection_scale) {
  RequireFinite(y, "y");
  if (y < 0.0) throw InputError("y must be non-negative, got " + FormatDouble(y));
  RequirePositive(sigma, "sigma");
  if (observed != 0 && observed != 1)
    throw InputError("observed_flag must be 0 or 1, got " + std::to_string(observed));
  RequirePositive(detection_scale, "unobserved_sigma");
}
}  // namespace

SensorRangeFactor::SensorRangeFactor(Key key, const Eigen::Vector2d& anchor, double y,
                                     double sigma, int observed, double detection_scale)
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
  RingPoint(centre, m_, s_, u, out);
}

double SensorRangeFactor::LogTreeCorrection(int, const double* const* x) const {
  // f = exp(-(d - m)^2 / (2 s^2)) is an unnormalised N(d; m, s):
  // log f - log q = RingTreeCorrection + log(s sqrt(2 pi)).
  const double d = unary_ ? PlanarDistance(x[0], anchor_.data()) : PlanarDistance(x[0], x[1]);
  return RingTreeCorrection(d, m_, s_) + std::log(s_) + 0.5 * kLogTwoPi;
}

std::string SensorRangeFactor::FgFields() const {
  if (unary_) {
    return keys()[0] + " center " + FormatDoubles(anchor_) + " mu " + FormatDouble(y_) +
           " sigma " + FormatDouble(sigma_) + " observed_flag " + std::to_string(observed_) +
           " unobserved_sigma " + FormatDouble(detection_scale_);
  }
  return keys()[0] + " " + keys()[1] + " " + FormatDouble(y_) + " " + FormatDouble(sigma_) +
         " " + std::to_string(observed_) + " " + FormatDouble(detection_scale_);
}

// --- mixture components ------------------------------------------------------

std::unique_ptr<Factor> MakeBinaryFactor(const std::string& type_name, const Key& key1,
                                         const Key& key2, const std::vector<double>& z,
                                         const std::vector<double>& sigma) {
  auto need = [&](std::size_t nz, const char* what) {
    if (z.size() != nz)
      throw InputError("Observation of " + type_name + " needs " + std::to_string(nz) +
                       " number(s), got " + std::to_string(z.size()));
    if (sigma.size() != 1 && sigma.size() != nz * nz)
      throw InputError(std::string("Sigma of ") + type_name + " needs 1 or " +
                       std::to_string(nz * nz) + " numbers (" + what + "), got " +
                       std::to_string(sigma.size()));
  };
  auto range = [&](RangeFactor::Kind kind) -> std::unique_ptr<Factor> {
    need(1, "a standard deviation");
    return std::make_unique<RangeFactor>(kind, key1, key2, z[0], sigma[0]);
  };
  if (type_name == "SE2R2RangeGaussianLikelihoodFactor") return range(RangeFactor::Kind::kSE2R2);
  if (type_name == "SE2SE2RangeGaussianLikelihoodFactor") return range(RangeFactor::Kind::kSE2SE2);
  if (type_name == "R2RangeGaussianLikelihoodFactor") return range(RangeFactor::Kind::kR2R2);
  if (type_name == "SE2RelativeGaussianLikelihoodFactor") {
    need(3, "a standard deviation or a 3x3 covariance");
    Eigen::Matrix3d cov = Eigen::Matrix3d::Identity();
    if (sigma.size() == 1) {
      RequirePositive(sigma[0], "Sigma");
      cov *= sigma[0] * sigma[0];
    } else {
      cov = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(sigma.data());
    }
    return std::make_unique<SE2BetweenFactor>(key1, key2, Eigen::Vector3d(z[0], z[1], z[2]), cov);
  }
  if (type_name == "R2RelativeGaussianLikelihoodFactor") {
    need(2, "a standard deviation or a 2x2 covariance");
    Eigen::Matrix2d cov = Eigen::Matrix2d::Identity();
    if (sigma.size() == 1) {
      RequirePositive(sigma[0], "Sigma");
      cov *= sigma[0] * sigma[0];
    } else {
      cov = Eigen::Map<const Eigen::Matrix<double, 2, 2, Eigen::RowMajor>>(sigma.data());
    }
    return std::make_unique<R2BetweenFactor>(key1, key2, Eigen::Vector2d(z[0], z[1]),
                                             "covariance", cov);
  }
  throw InputError("unknown Binary factor class \"" + type_name + "\"");
}

namespace {
std::vector<double> NormalizedWeights(const std::vector<double>& w) {
  double sum = 0.0;
  for (std::size_t k = 0; k < w.size(); ++k) {
    if (!std::isfinite(w[k]) || w[k] < 0.0)
      throw InputError("Weights must be non-negative and finite, got " + FormatDouble(w[k]));
    sum += w[k];
  }
  if (!(std::abs(sum - 1.0) <= 1e-6))
    throw InputError("Weights must sum to 1, got a sum of " + FormatDouble(sum));
  std::vector<double> out(w);
  for (double& v : out) v /= sum;
  return out;
}

std::vector<Key> ObserverAndDistinct(const Key& observer, const std::vector<Key>& observed) {
  std::vector<Key> keys{observer};
  for (const Key& k : observed) {
    if (k == observer) throw InputError("observed variable " + k + " is the observer");
    bool seen = false;
    for (const Key& e : keys) seen = seen || e == k;
    if (!seen) keys.push_back(k);
  }
  return keys;
}

std::string Joined(const std::vector<Key>& keys) {
  std::string out;
  for (const Key& k : keys) out += (out.empty() ? "" : " ") + k;
  return out;
}
}  // namespace

namespace internal {
BinaryKind BinaryKindOf(const Factor& component) {
  if (dynamic_cast<const RangeFactor*>(&component)) return BinaryKind::kRange;
  if (dynamic_cast<const SE2BetweenFactor*>(&component)) return BinaryKind::kSE2Between;
  if (dynamic_cast<const R2BetweenFactor*>(&component)) return BinaryKind::kR2Between;
  NSFG_CHECK(false) << "mixture component of class " << component.TypeName()
                    << " is not one MakeBinaryFactor builds";
  return BinaryKind::kRange;
}
}  // namespace internal

// --- DataAssociationFactor ---------------------------------------------------

DataAssociationFactor::DataAssociationFactor(Key observer, std::vector<Key> observed,
                                             std::vector<double> weights,
                                             std::string binary_type, std::vector<double> z,
                                             std::vector<double> sigma)
    : FactorImpl(ObserverAndDistinct(observer, observed)),
      observed_(std::move(observed)),
      weights_raw_(std::move(weights)),
      binary_type_(std::move(binary_type)),
      z_(std::move(z)),
      sigma_(std::move(sigma)) {
  if (observed_.empty()) throw InputError("Observed needs at least one variable");
  if (weights_raw_.size() != observed_.size())
    throw InputError("Weights needs " + std::to_string(observed_.size()) + " numbers, got " +
                     std::to_string(weights_raw_.size()));
  weights_ = NormalizedWeights(weights_raw_);
  for (double w : weights_) log_weights_.push_back(std::log(w));
  for (const Key& v : observed_) {
    components_.push_back(MakeBinaryFactor(binary_type_, keys()[0], v, z_, sigma_));
    kinds_.push_back(internal::BinaryKindOf(*components_.back()));
    int slot = 0;
    while (keys()[slot] != v) ++slot;
    slots_.push_back(slot);
  }
}

std::vector<Space> DataAssociationFactor::KeySpaces() const {
  std::vector<Space> spaces(keys().size());
  for (int k = 0; k < num_components(); ++k) {
    const std::vector<Space> s = components_[k]->KeySpaces();
    spaces[0] = s[0];
    spaces[slots_[k]] = s[1];
  }
  return spaces;
}

void DataAssociationFactor::ComponentLogLikelihoods(const double* const* x, double* a) const {
  for (int k = 0; k < num_components(); ++k) {
    const double* pair[2] = {x[0], x[slots_[k]]};
    a[k] = components_[k]->LogLikelihood(pair) + log_weights_[k];
  }
}

std::string DataAssociationFactor::FgFields() const {
  return "Observer " + keys()[0] + " Observed " + Joined(observed_) + " Weights " +
         FormatDoubles(weights_raw_) + " Binary " + binary_type_ + " Observation " +
         FormatDoubles(z_) + " Sigma " + FormatDoubles(sigma_);
}

// --- NullHypothesisFactor ----------------------------------------------------

NullHypothesisFactor::NullHypothesisFactor(Key key1, Key key2, double w1, double w2,
                                           std::string binary_type, std::vector<double> z,
                                           std::vector<double> sigma, double null_scale)
    : FactorImpl({key1, key2}),
      weights_raw_{w1, w2},
      binary_type_(std::move(binary_type)),
      z_(std::move(z)),
      sigma_(std::move(sigma)),
      null_scale_(null_scale) {
  if (key1 == key2) throw InputError("Observer and Observed are the same variable " + key1);
  const std::vector<double> w = NormalizedWeights({w1, w2});
  weights_[0] = w[0];
  weights_[1] = w[1];
  RequirePositive(null_scale, "NullSigmaScale");
  components_[0] = MakeBinaryFactor(binary_type_, key1, key2, z_, sigma_);
  // A standard deviation scales by k, a covariance by k (docs/FORMATS.md §2.3).
  std::vector<double> scaled(sigma_);
  for (double& s : scaled) s *= null_scale;
  components_[1] = MakeBinaryFactor(binary_type_, key1, key2, z_, scaled);
  kind_ = internal::BinaryKindOf(*components_[0]);
}

void NullHypothesisFactor::Generate(int child, const double* u, const double* const* x,
                                    double* out) const {
  // u0 < w1 picks component 0 (u0' = u0 / w1), else component 1
  // (u0' = (u0 - w1) / w2); the other coordinates pass unchanged.
  const int dim = SpaceDimension(KeySpaces()[child]);
  double v[3] = {0.0, 0.0, 0.0};
  for (int i = 1; i < dim; ++i) v[i] = u[i];
  const int k = (u[0] < weights_[0] || weights_[1] == 0.0) ? 0 : 1;
  v[0] = k == 0 ? u[0] / weights_[0] : (u[0] - weights_[0]) / weights_[1];
  v[0] = std::clamp(v[0], 0x1.0p-60, 1.0 - 0x1.0p-53);
  components_[k]->Generate(child, v, x, out);
}

double NullHypothesisFactor::LogTreeCorrection(int child, const double* const* x) const {
  // f = sum_k w_k f_k and q = sum_k w_k q_k with log q_k = l_k - c_k.
  double lf[2], lq[2];
  for (int k = 0; k < 2; ++k) {
    const double l = weights_[k] > 0.0 ? components_[k]->LogLikelihood(x) + std::log(weights_[k])
                                       : kNegInf;
    lf[k] = l;
    lq[k] = l - components_[k]->LogTreeCorrection(child, x);
  }
  return LogSumExp(lf, 2) - LogSumExp(lq, 2);
}

std::string NullHypothesisFactor::FgFields() const {
  return "Observer " + keys()[0] + " Observed " + keys()[1] + " Weights " +
         FormatDouble(weights_raw_[0]) + " " + FormatDouble(weights_raw_[1]) + " Binary " +
         binary_type_ + " Observation " + FormatDoubles(z_) + " Sigma " + FormatDoubles(sigma_) +
         " NullSigmaScale " + FormatDouble(null_scale_);
}

// --- SE2BearingFactor ----------------------------------------------------------

SE2BearingFactor::SE2BearingFactor(Key key1, Key key2, double bearing, double sigma,
                                   double min_range, double max_range, int num_range_fields)
    : FactorImpl({std::move(key1), std::move(key2)}),
      bearing_(bearing),
      sigma_(sigma),
      min_range_(min_range),
      max_range_(max_range),
      num_range_fields_(num_range_fields) {
  RequireFinite(bearing, "b");
  RequirePositive(sigma, "sigma");
  RequireFinite(min_range, "min_range");
  RequireFinite(max_range, "max_range");
}

std::string SE2BearingFactor::FgFields() const {
  std::string out = keys()[0] + " " + keys()[1] + " " + FormatDouble(bearing_) + " " +
                    FormatDouble(sigma_);
  if (num_range_fields_ >= 1) {
    out += ' ';
    out += FormatDouble(min_range_);
  }
  if (num_range_fields_ >= 2) {
    out += ' ';
    out += FormatDouble(max_range_);
  }
  return out;
}

}  // namespace nsfg
