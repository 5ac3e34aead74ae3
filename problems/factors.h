// Every factor type of docs/MODEL.md §3, with the .fg class names as type
// names. Log-likelihoods are templated on the scalar (`Evaluate<T>`) so that
// solvers can differentiate them with Ceres Jets; the virtual interface
// (problems/factor.h) evaluates them in double precision.
//
// Notation: N1(e; s) = -0.5 e^2/s^2 - 0.5 log(2 pi) - log s; Phi^-1 the
// standard normal quantile; z = Phi^-1(u) element-wise; "ring(c, rho, phi)" is
// the point c + rho (cos phi, sin phi) with rho = r + sigma z0 and
// phi = 2 pi (u1 - 0.5).
#pragma once

#include <cmath>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <ceres/jet.h>  // header-only forward-mode AD type

#include "problems/factor.h"
#include "problems/gaussian_noise.h"
#include "problems/math.h"
#include "problems/pose2.h"

namespace nsfg {

namespace internal {

// The value part of a scalar: itself for double, .a for a Jet.
inline double ScalarPart(double v) { return v; }
template <int N>
double ScalarPart(const ceres::Jet<double, N>& v) {
  return v.a;
}

// log(sum_i exp(a_i)) in any scalar, shifted by the largest term (so its
// derivative is exact: sum_i softmax_i da_i); -inf terms are skipped, and an
// all -inf (or empty) input gives -inf.
template <typename T>
T LogSumExpT(const T* a, int n) {
  using std::exp;
  using std::log;
  int best = -1;
  double m = kNegInf;
  for (int i = 0; i < n; ++i)
    if (ScalarPart(a[i]) > m) {
      m = ScalarPart(a[i]);
      best = i;
    }
  if (best < 0) return T(kNegInf);
  T sum(0.0);
  for (int i = 0; i < n; ++i)
    if (ScalarPart(a[i]) > kNegInf) sum += exp(a[i] - a[best]);
  return a[best] + log(sum);
}

}  // namespace internal

// CRTP helper: implements the double LogLikelihood and the AD gradient
// (Factor::LogLikelihoodAndGradient) through Derived::Evaluate<T>, the one
// templated log-likelihood every factor class provides.
//
// Gradient: forward mode with ceres::Jet<double, N>, N = 3 for factors of at
// most 3 coordinates, 6 up to 6 coordinates (every binary factor), and
// chunks of 8 derivative directions otherwise (data-association mixtures
// over many landmarks: one pass per chunk).
template <typename Derived>
class FactorImpl : public Factor {
 public:
  using Factor::Factor;
  using Factor::LogLikelihood;
  double LogLikelihood(const double* const* x) const override {
    const double l = static_cast<const Derived*>(this)->template Evaluate<double>(x);
    // Finite inputs whose error overflows (|x| ~ 1e308) give 0 * inf or
    // inf - inf: that is "outside the support", -inf, not NaN.
    if (std::isnan(l) && !HasNaNInput(x)) return kNegInf;
    return l;
  }

  double LogLikelihoodAndGradient(const double* const* x,
                                  double* const* gradient) const override {
    std::call_once(dims_once_, [this] {
      for (Space s : this->KeySpaces()) {
        dims_.push_back(SpaceDimension(s));
        total_dim_ += dims_.back();
      }
    });
    double l;
    if (total_dim_ <= 3) {
      l = Gradient<3>(x, gradient);
    } else if (total_dim_ <= 6) {
      l = Gradient<6>(x, gradient);
    } else {
      l = Gradient<8>(x, gradient);
    }
    if (std::isnan(l)) {
      if (HasNaNInput(x)) return l;
      l = kNegInf;
    }
    const int n = num_keys();
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < dims_[i]; ++j) {
        double& g = gradient[i][j];
        if (l == kNegInf || !std::isfinite(g)) g = 0.0;
      }
    return l;
  }

 private:
  // One forward pass per chunk of N derivative directions.
  template <int N>
  double Gradient(const double* const* x, double* const* gradient) const {
    using J = ceres::Jet<double, N>;
    constexpr int kStackJets = 8, kMaxKeys = 32;
    const int n = num_keys();
    NSFG_CHECK(n <= kMaxKeys) << TypeName() << " with " << n << " keys";
    J stack[kStackJets];
    std::vector<J> heap;
    J* jets = stack;
    if (total_dim_ > kStackJets) {
      heap.resize(total_dim_);
      jets = heap.data();
    }
    const J* pointers[kMaxKeys];
    {
      int k = 0;
      for (int i = 0; i < n; ++i) {
        pointers[i] = jets + k;
        k += dims_[i];
      }
    }
    double value = kNegInf;
    for (int start = 0; start < total_dim_; start += N) {
      int k = 0;
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < dims_[i]; ++j, ++k) {
          jets[k] = J(x[i][j]);
          if (k >= start && k < start + N) jets[k].v[k - start] = 1.0;
        }
      const J l = static_cast<const Derived*>(this)->template Evaluate<J>(pointers);
      value = l.a;
      k = 0;
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < dims_[i]; ++j, ++k)
          if (k >= start && k < start + N) gradient[i][j] = l.v[k - start];
    }
    return value;
  }

 protected:
  // Residual entries that overflowed to NaN at finite inputs (inf - inf or
  // 0 * inf, |x| ~ 1e308) become +inf: the log-likelihood there is -inf,
  // and |r| = inf says the same. NaN inputs give NaN, as LogLikelihood.
  void FinishResidual(const double* const* x, double* r) const {
    const int n = this->ResidualDimension();
    for (int i = 0; i < n; ++i)
      if (std::isnan(r[i]) && !HasNaNInput(x)) r[i] = std::numeric_limits<double>::infinity();
  }

 private:
  bool HasNaNInput(const double* const* x) const {
    const std::vector<Space> spaces = this->KeySpaces();
    for (std::size_t i = 0; i < spaces.size(); ++i)
      for (int j = 0; j < SpaceDimension(spaces[i]); ++j)
        if (std::isnan(x[i][j])) return true;
    return false;
  }

  // Coordinates per key and their sum, computed on the first gradient call
  // (KeySpaces is virtual, so not in the constructor).
  mutable std::once_flag dims_once_;
  mutable std::vector<int> dims_;
  mutable int total_dim_ = 0;
};

// log f - log q for a child drawn on a ring of radius rho = r + sigma z around
// its parent, at distance d: q(d) = [N(d; r, s) + N(-d; r, s)] / (2 pi d)
// (the second term folds negative radii), so
//   log f - log q = log(2 pi d) - log1p(exp(-2 d r / s^2))   (f = N(d; r, s)).
double RingTreeCorrection(double d, double r, double sigma);

// ---------------------------------------------------------------------------
// 3.1 UnarySE2ApproximateGaussianPriorFactor (pose X; mean P; Sigma)
//   xi = Log(P^-1 X), l = log N(xi; 0, Sigma) + log J(xi_theta).
//   Rule: X = P Exp(S z), S = Sigma^{1/2}.
class SE2PriorFactor : public FactorImpl<SE2PriorFactor> {
 public:
  // `matrix_keyword` is "covariance" or "information" (how `matrix` is meant).
  SE2PriorFactor(Key key, const Eigen::Vector3d& mean_xyt,
                 const std::string& matrix_keyword, const Eigen::Matrix3d& matrix);
  static SE2PriorFactor* Create(Key key, const Pose2& mean, const Eigen::Matrix3d& covariance);

  const char* TypeName() const override { return "UnarySE2ApproximateGaussianPriorFactor"; }
  FactorRole Role() const override { return FactorRole::kUnary; }
  std::vector<Space> KeySpaces() const override { return {Space::kSE2}; }

  template <typename T>
  T Evaluate(const T* const* x) const {
    const Eigen::Matrix<T, 3, 1> xi = Error(x);
    return noise_.LogDensity(xi) + LogExpJacobianCorrection(xi[2]);
  }
  template <typename T>
  Eigen::Matrix<T, 3, 1> Error(const T* const* x) const {
    const Pose2T<T> pose = Pose2T<T>::FromArray(x[0]);
    const Pose2T<T> mean(T(mean_.x()), T(mean_.y()), T(mean_.theta()));
    return mean.Between(pose).Log();
  }
  template <typename T>
  void ResidualT(const T* const* x, T* r) const {
    Eigen::Map<Eigen::Matrix<T, 3, 1>> out(r);
    out = noise_.Whiten(Error(x));
  }

  int ResidualDimension() const override { return 3; }
  void Residual(const double* const* x, double* r) const override {
    ResidualT(x, r);
    FinishResidual(x, r);
  }
  double LogNormalizer() const override { return noise_.log_normalizer(); }
  bool CanGenerate(int child) const override { return child == 0; }
  void Generate(int child, const double* u, const double* const* x, double* out) const override;
  std::string FgFields() const override;

  const Pose2& mean() const { return mean_; }
  const GaussianNoise<3>& noise() const { return noise_; }

 private:
  Eigen::Vector3d mean_raw_;
  Pose2 mean_;
  std::string keyword_;
  Eigen::Matrix3d matrix_raw_;
  GaussianNoise<3> noise_;
};

// 3.2 SE2RelativeGaussianLikelihoodFactor (Xi, Xj; measurement M; Sigma)
//   xi = Log(M^-1 Xi^-1 Xj), l = log N(xi; 0, Sigma) + log J(xi_theta).
//   Rules: Xj = Xi M Exp(S z); Xi = Xj (M Exp(S z))^-1.
class SE2BetweenFactor : public FactorImpl<SE2BetweenFactor> {
 public:
  SE2BetweenFactor(Key key_i, Key key_j, const Eigen::Vector3d& measured_xyt,
                   const Eigen::Matrix3d& covariance);

  const char* TypeName() const override { return "SE2RelativeGaussianLikelihoodFactor"; }
  FactorRole Role() const override { return FactorRole::kBinary; }
  std::vector<Space> KeySpaces() const override { return {Space::kSE2, Space::kSE2}; }

  template <typename T>
  Eigen::Matrix<T, 3, 1> Error(const T* const* x) const {
    const Pose2T<T> xi = Pose2T<T>::FromArray(x[0]);
    const Pose2T<T> xj = Pose2T<T>::FromArray(x[1]);
    const Pose2T<T> m_inv(T(measured_inv_.x()), T(measured_inv_.y()),
                          T(measured_inv_.theta()));
    return m_inv.Compose(xi.Between(xj)).Log();
  }
  template <typename T>
  T Evaluate(const T* const* x) const {
    const Eigen::Matrix<T, 3, 1> e = Error(x);
    return noise_.LogDensity(e) + LogExpJacobianCorrection(e[2]);
  }
  template <typename T>
  void ResidualT(const T* const* x, T* r) const {
    Eigen::Map<Eigen::Matrix<T, 3, 1>> out(r);
    out = noise_.Whiten(Error(x));
  }

  int ResidualDimension() const override { return 3; }
  void Residual(const double* const* x, double* r) const override {
    ResidualT(x, r);
    FinishResidual(x, r);
  }
  double LogNormalizer() const override { return noise_.log_normalizer(); }
  bool CanGenerate(int child) const override { return child == 0 || child == 1; }
  void Generate(int child, const double* u, const double* const* x, double* out) const override;
  std::string FgFields() const override;

  const Pose2& measured() const { return measured_; }
  const GaussianNoise<3>& noise() const { return noise_; }

 private:
  Eigen::Vector3d measured_raw_;
  Pose2 measured_;
  Pose2 measured_inv_;
  Eigen::Matrix3d covariance_raw_;
  GaussianNoise<3> noise_;
};

// Range factors between the translations of two variables:
// 3.3 SE2R2RangeGaussianLikelihoodFactor (pose, landmark; r; sigma),
// 3.4 SE2SE2RangeGaussianLikelihoodFactor (pose, pose),
// 3.5 R2RangeGaussianLikelihoodFactor (point, point).
//   d = |t_1 - t_2|, l = N1(d - r; sigma).
//   Rules: child = ring(parent, rho, phi); an SE2 child of SE2SE2 also gets
//   heading parent + 2 pi (u2 - 0.5), wrapped. SE2R2 generates only the
//   landmark (no pose from a landmark: docs/MODEL.md §14.18).
//   Tree correction: RingTreeCorrection, plus log 2 pi for the SE2SE2 heading.
class RangeFactor : public FactorImpl<RangeFactor> {
 public:
  enum class Kind { kSE2R2, kSE2SE2, kR2R2 };
  RangeFactor(Kind kind, Key key1, Key key2, double range, double sigma);

  const char* TypeName() const override;
  FactorRole Role() const override { return FactorRole::kBinary; }
  std::vector<Space> KeySpaces() const override;

  template <typename T>
  T Distance(const T* const* x) const {
    using std::sqrt;
    const T dx = x[0][0] - x[1][0], dy = x[0][1] - x[1][1];
    return sqrt(dx * dx + dy * dy);
  }
  template <typename T>
  T Evaluate(const T* const* x) const {
    return LogNormal1(Distance(x) - range_, sigma_);
  }
  template <typename T>
  void ResidualT(const T* const* x, T* r) const {
    r[0] = (Distance(x) - range_) / sigma_;
  }

  int ResidualDimension() const override { return 1; }
  void Residual(const double* const* x, double* r) const override {
    ResidualT(x, r);
    FinishResidual(x, r);
  }
  double LogNormalizer() const override { return -0.5 * kLogTwoPi - std::log(sigma_); }
  bool CanGenerate(int child) const override;
  void Generate(int child, const double* u, const double* const* x, double* out) const override;
  double LogTreeCorrection(int child, const double* const* x) const override;
  bool HasTreeCorrection() const override { return true; }
  std::string FgFields() const override;

  Kind kind() const { return kind_; }
  double range() const { return range_; }
  double sigma() const { return sigma_; }

 private:
  Kind kind_;
  double range_;
  double sigma_;
};

// 3.6 R2RelativeGaussianLikelihoodFactor (P1, P2; m; Sigma)
//   delta = P2 - P1 - m, l = log N(delta; 0, Sigma).
//   Rules: P2 = P1 + m + S z; P1 = P2 - m - S z.
class R2BetweenFactor : public FactorImpl<R2BetweenFactor> {
 public:
  // `matrix_keyword` is "covariance" or "precision".
  R2BetweenFactor(Key key1, Key key2, const Eigen::Vector2d& measured,
                  const std::string& matrix_keyword, const Eigen::Matrix2d& matrix);

  const char* TypeName() const override { return "R2RelativeGaussianLikelihoodFactor"; }
  FactorRole Role() const override { return FactorRole::kBinary; }
  std::vector<Space> KeySpaces() const override { return {Space::kR2, Space::kR2}; }

  template <typename T>
  Eigen::Matrix<T, 2, 1> Error(const T* const* x) const {
    return Eigen::Matrix<T, 2, 1>(x[1][0] - x[0][0] - measured_[0],
                                  x[1][1] - x[0][1] - measured_[1]);
  }
  template <typename T>
  T Evaluate(const T* const* x) const { return noise_.LogDensity(Error(x)); }
  template <typename T>
  void ResidualT(const T* const* x, T* r) const {
    Eigen::Map<Eigen::Matrix<T, 2, 1>> out(r);
    out = noise_.Whiten(Error(x));
  }

  int ResidualDimension() const override { return 2; }
  void Residual(const double* const* x, double* r) const override {
    ResidualT(x, r);
    FinishResidual(x, r);
  }
  double LogNormalizer() const override { return noise_.log_normalizer(); }
  bool CanGenerate(int child) const override { return child == 0 || child == 1; }
  void Generate(int child, const double* u, const double* const* x, double* out) const override;
  std::string FgFields() const override;

  const Eigen::Vector2d& measured() const { return measured_; }
  const GaussianNoise<2>& noise() const { return noise_; }

 private:
  Eigen::Vector2d measured_;
  std::string keyword_;
  Eigen::Matrix2d matrix_raw_;
  GaussianNoise<2> noise_;
};

// 3.7 UnaryR2GaussianPriorFactor (P; mu; Sigma): l = log N(P - mu; 0, Sigma).
//   Rule: P = mu + S z.
class R2PriorFactor : public FactorImpl<R2PriorFactor> {
 public:
  R2PriorFactor(Key key, const Eigen::Vector2d& mean, const std::string& matrix_keyword,
                const Eigen::Matrix2d& matrix);

  const char* TypeName() const override { return "UnaryR2GaussianPriorFactor"; }
  FactorRole Role() const override { return FactorRole::kUnary; }
  std::vector<Space> KeySpaces() const override { return {Space::kR2}; }

  template <typename T>
  Eigen::Matrix<T, 2, 1> Error(const T* const* x) const {
    return Eigen::Matrix<T, 2, 1>(x[0][0] - mean_[0], x[0][1] - mean_[1]);
  }
  template <typename T>
  T Evaluate(const T* const* x) const { return noise_.LogDensity(Error(x)); }
  template <typename T>
  void ResidualT(const T* const* x, T* r) const {
    Eigen::Map<Eigen::Matrix<T, 2, 1>> out(r);
    out = noise_.Whiten(Error(x));
  }

  int ResidualDimension() const override { return 2; }
  void Residual(const double* const* x, double* r) const override {
    ResidualT(x, r);
    FinishResidual(x, r);
  }
  double LogNormalizer() const override { return noise_.log_normalizer(); }
  bool CanGenerate(int child) const override { return child == 0; }
  void Generate(int child, const double* u, const double* const* x, double* out) const override;
  std::string FgFields() const override;

  const Eigen::Vector2d& mean() const { return mean_; }
  const GaussianNoise<2>& noise() const { return noise_; }

 private:
  Eigen::Vector2d mean_;
  std::string keyword_;
  Eigen::Matrix2d matrix_raw_;
  GaussianNoise<2> noise_;
};

// UnaryR2RangeGaussianPriorFactor (P; centre c; mu; sigma): a range from a
// known point, l = N1(|P - c| - mu; sigma). (The reference's version is
// broken, docs/MODEL.md §14.17; this is the evident intent.) Rule: ring(c).
class R2RangePriorFactor : public FactorImpl<R2RangePriorFactor> {
 public:
  R2RangePriorFactor(Key key, const Eigen::Vector2d& center, double range, double sigma);

  const char* TypeName() const override { return "UnaryR2RangeGaussianPriorFactor"; }
  FactorRole Role() const override { return FactorRole::kUnary; }
  std::vector<Space> KeySpaces() const override { return {Space::kR2}; }

  template <typename T>
  T Distance(const T* const* x) const {
    using std::sqrt;
    const T dx = x[0][0] - center_[0], dy = x[0][1] - center_[1];
    return sqrt(dx * dx + dy * dy);
  }
  template <typename T>
  T Evaluate(const T* const* x) const { return LogNormal1(Distance(x) - range_, sigma_); }
  template <typename T>
  void ResidualT(const T* const* x, T* r) const { r[0] = (Distance(x) - range_) / sigma_; }

  int ResidualDimension() const override { return 1; }
  void Residual(const double* const* x, double* r) const override {
    ResidualT(x, r);
    FinishResidual(x, r);
  }
  double LogNormalizer() const override { return -0.5 * kLogTwoPi - std::log(sigma_); }
  bool CanGenerate(int child) const override { return child == 0; }
  void Generate(int child, const double* u, const double* const* x, double* out) const override;
  double LogTreeCorrection(int child, const double* const* x) const override;
  bool HasTreeCorrection() const override { return true; }
  std::string FgFields() const override;

  const Eigen::Vector2d& center() const { return center_; }
  double range() const { return range_; }

 private:
  Eigen::Vector2d center_;
  double range_;
  double sigma_;
};

// 3.8 Sensor-network factors (Tak et al. 2018). Measured range y, std sigma,
// detection flag w, detection scale R; s^2 = sigma^2 R^2/(sigma^2 + R^2),
// m = R^2 y/(sigma^2 + R^2). At distance d:
//   w = 1: l = -(d - m)^2 / (2 s^2)       (constants dropped, as the authors)
//   w = 0: l = log(1 - exp(-d^2/(2 R^2)))  (-inf at d = 0)
// Rules (w = 1 only): ring with rho = m + s z. Not normalised (§14.8).
class SensorRangeFactor : public FactorImpl<SensorRangeFactor> {
 public:
  // Unary form: the other end is a known anchor.
  SensorRangeFactor(Key key, const Eigen::Vector2d& anchor, double y, double sigma,
                    int observed, double detection_scale);
  // Binary form between two sensors.
  SensorRangeFactor(Key key1, Key key2, double y, double sigma, int observed,
                    double detection_scale);

  const char* TypeName() const override;
  FactorRole Role() const override { return unary_ ? FactorRole::kUnary : FactorRole::kBinary; }
  std::vector<Space> KeySpaces() const override;
  bool IsNormalized() const override { return false; }

  template <typename T>
  T Distance(const T* const* x) const {
    using std::sqrt;
    const T ox = unary_ ? T(anchor_[0]) : x[1][0];
    const T oy = unary_ ? T(anchor_[1]) : x[1][1];
    const T dx = x[0][0] - ox, dy = x[0][1] - oy;
    return sqrt(dx * dx + dy * dy);
  }
  template <typename T>
  T Evaluate(const T* const* x) const {
    using std::expm1;
    using std::log;
    const T d = Distance(x);
    if (observed_) {
      const T e = (d - m_) / s_;
      return T(-0.5) * e * e;
    }
    const T q = d * d / (2.0 * detection_scale_ * detection_scale_);
    return log(-expm1(-q));
  }
  template <typename T>
  void ResidualT(const T* const* x, T* r) const { r[0] = (Distance(x) - m_) / s_; }

  int ResidualDimension() const override { return observed_ ? 1 : 0; }
  void Residual(const double* const* x, double* r) const override;
  bool CanGenerate(int child) const override;
  void Generate(int child, const double* u, const double* const* x, double* out) const override;
  double LogTreeCorrection(int child, const double* const* x) const override;
  bool HasTreeCorrection() const override { return true; }
  std::string FgFields() const override;

  bool observed() const { return observed_; }
  bool unary() const { return unary_; }
  double measured_range() const { return y_; }                 // y
  const Eigen::Vector2d& anchor() const { return anchor_; }    // unary form only

 private:
  // Validates the fields and derives s and m.
  void InitConstants();

  bool unary_;
  Eigen::Vector2d anchor_ = Eigen::Vector2d::Zero();
  double y_, sigma_, detection_scale_;
  int observed_;
  double s_, m_;
};

// Builds the binary factor of class `type_name` between key1 and key2 with
// measurement z and noise `sigma` (one std-dev, or n*n row-major covariance
// numbers for an n-dimensional measurement), as the mixture factors' "Binary"
// field does. Throws InputError naming the field for an unknown class or
// wrong field sizes.
std::unique_ptr<Factor> MakeBinaryFactor(const std::string& type_name, const Key& key1,
                                         const Key& key2, const std::vector<double>& z,
                                         const std::vector<double>& sigma);

namespace internal {

// The classes MakeBinaryFactor builds, for typed (templated) evaluation of
// mixture components.
enum class BinaryKind { kRange, kSE2Between, kR2Between };
BinaryKind BinaryKindOf(const Factor& component);  // NSFG_CHECKs the class

template <typename T>
T EvaluateBinary(const Factor& f, BinaryKind kind, const T* const* x) {
  switch (kind) {
    case BinaryKind::kRange: return static_cast<const RangeFactor&>(f).Evaluate(x);
    case BinaryKind::kSE2Between: return static_cast<const SE2BetweenFactor&>(f).Evaluate(x);
    case BinaryKind::kR2Between: return static_cast<const R2BetweenFactor&>(f).Evaluate(x);
  }
  return T(kNegInf);
}

// A component's log-likelihood as its own LogLikelihood reports it: NaN from
// overflow at finite inputs is -inf (the component is outside its support),
// so one overflowing hypothesis does not poison the mixture.
template <typename T>
void SanitizeComponent(T* v) {
  if (std::isnan(ScalarPart(*v))) *v = T(kNegInf);
}

}  // namespace internal

// 3.9 AmbiguousDataAssociationFactor (observer O; observed V_1..V_K; weights)
//   a_k = l_{C_k}(O, V_k) + log w_k,  l = logsumexp_k a_k  (exact, shifted).
// Keys are O followed by the distinct V_k in first-seen order; one component
// per listed V_k. Always in the likelihood (never a tree edge).
class DataAssociationFactor : public FactorImpl<DataAssociationFactor> {
 public:
  DataAssociationFactor(Key observer, std::vector<Key> observed, std::vector<double> weights,
                        std::string binary_type, std::vector<double> z,
                        std::vector<double> sigma);

  const char* TypeName() const override { return "AmbiguousDataAssociationFactor"; }
  FactorRole Role() const override { return FactorRole::kMixture; }
  std::vector<Space> KeySpaces() const override;

  template <typename T>
  T Evaluate(const T* const* x) const {
    constexpr int kStack = 16;
    T stack[kStack];
    std::vector<T> heap;
    T* a = stack;
    if (num_components() > kStack) {
      heap.resize(num_components());
      a = heap.data();
    }
    for (int k = 0; k < num_components(); ++k) {
      const T* pair[2] = {x[0], x[slots_[k]]};
      a[k] = internal::EvaluateBinary(*components_[k], kinds_[k], pair);
      internal::SanitizeComponent(&a[k]);
      a[k] += log_weights_[k];
    }
    return internal::LogSumExpT(a, num_components());
  }
  // a_k for each component (length num_components()).
  void ComponentLogLikelihoods(const double* const* x, double* a) const;
  int num_components() const { return static_cast<int>(components_.size()); }
  const Factor& component(int k) const { return *components_[k]; }
  // Key index (into keys()) of component k's observed variable.
  int component_slot(int k) const { return slots_[k]; }
  double weight(int k) const { return weights_[k]; }
  const std::vector<Key>& observed() const { return observed_; }
  std::string FgFields() const override;

 private:
  std::vector<Key> observed_;
  std::vector<double> weights_raw_, weights_, log_weights_;
  std::string binary_type_;
  std::vector<double> z_, sigma_;
  std::vector<std::unique_ptr<Factor>> components_;
  std::vector<internal::BinaryKind> kinds_;
  std::vector<int> slots_;
};

// 3.10 BinaryFactorWithNullHypo (V1, V2; weights w1, w2; z; sigma; scale k):
// the mixture of the binary factor with noise sigma (weight w1) and with
// noise k sigma (weight w2). May be a tree edge: u0 picks the component
// (u0 < w1), is rescaled, and that component's rule runs.
class NullHypothesisFactor : public FactorImpl<NullHypothesisFactor> {
 public:
  NullHypothesisFactor(Key key1, Key key2, double w1, double w2, std::string binary_type,
                       std::vector<double> z, std::vector<double> sigma, double null_scale);

  const char* TypeName() const override { return "BinaryFactorWithNullHypo"; }
  FactorRole Role() const override { return FactorRole::kNullHypo; }
  std::vector<Space> KeySpaces() const override { return components_[0]->KeySpaces(); }

  // l = log(w1 f1 + w2 f2) (exact log-sum-exp).
  template <typename T>
  T Evaluate(const T* const* x) const {
    T a[2];
    for (int k = 0; k < 2; ++k) {
      if (!(weights_[k] > 0.0)) {
        a[k] = T(kNegInf);
        continue;
      }
      a[k] = internal::EvaluateBinary(*components_[k], kind_, x);
      internal::SanitizeComponent(&a[k]);
      a[k] += std::log(weights_[k]);
    }
    return internal::LogSumExpT(a, 2);
  }
  bool CanGenerate(int child) const override { return components_[0]->CanGenerate(child); }
  void Generate(int child, const double* u, const double* const* x, double* out) const override;
  double LogTreeCorrection(int child, const double* const* x) const override;
  bool HasTreeCorrection() const override { return components_[0]->HasTreeCorrection(); }
  std::string FgFields() const override;
  const Factor& component(int k) const { return *components_[k]; }
  double weight(int k) const { return weights_[k]; }

 private:
  double weights_raw_[2];
  double weights_[2];
  std::string binary_type_;
  std::vector<double> z_, sigma_;
  double null_scale_;
  std::unique_ptr<Factor> components_[2];
  internal::BinaryKind kind_;
};

// 3.11 SE2BearingLikelihoodFactor (X1, X2; b; sigma; min/max range):
// l = N1(theta2 - theta1 - b; sigma), unwrapped as in the reference (it
// constrains the relative heading). Its reference sampling rule places the
// child on a line segment, which has no density in the plane, so it is never
// used as a tree edge here (CanGenerate is false).
class SE2BearingFactor : public FactorImpl<SE2BearingFactor> {
 public:
  SE2BearingFactor(Key key1, Key key2, double bearing, double sigma, double min_range,
                   double max_range, int num_range_fields);

  const char* TypeName() const override { return "SE2BearingLikelihoodFactor"; }
  FactorRole Role() const override { return FactorRole::kBinary; }
  std::vector<Space> KeySpaces() const override { return {Space::kSE2, Space::kSE2}; }

  template <typename T>
  T Evaluate(const T* const* x) const {
    return LogNormal1(x[1][2] - x[0][2] - bearing_, sigma_);
  }
  template <typename T>
  void ResidualT(const T* const* x, T* r) const {
    r[0] = (x[1][2] - x[0][2] - bearing_) / sigma_;
  }
  int ResidualDimension() const override { return 1; }
  void Residual(const double* const* x, double* r) const override {
    ResidualT(x, r);
    FinishResidual(x, r);
  }
  double LogNormalizer() const override { return -0.5 * kLogTwoPi - std::log(sigma_); }
  std::string FgFields() const override;

 private:
  double bearing_, sigma_, min_range_, max_range_;
  int num_range_fields_;
};

}  // namespace nsfg
