// Sensor-network factors (docs/MODEL.md §3.8, the model of Tak et al. 2018).
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <string>
#include <vector>

#include "problems/factors/factor_class.h"
#include "problems/factors/factor_impl.h"

namespace nsfg {

// The classes of this header. Their bases' members are instantiated once,
// in sensor_network.cc, not in every file that includes this header
// (problems/factors/factor_impl.h, "Compile time").
class SensorRangeFactor;
extern template class FactorImpl<SensorRangeFactor>;

// Measured range y, std sigma, detection flag w, detection scale R;
// s^2 = sigma^2 R^2/(sigma^2 + R^2), m = R^2 y/(sigma^2 + R^2). At distance d:
//   w = 1: l = -(d - m)^2 / (2 s^2)       (constants dropped, as the authors)
//   w = 0: l = log(1 - exp(-d^2/(2 R^2)))  (-inf at d = 0)
// Rules (w = 1 only): ring with rho = m + s z. Not normalised (§14.8).
// Not a GaussianFactor: the w = 0 term is not Gaussian in any error, so the
// class writes its own MAP residual (MapResidualT).
// .fg: UncertainUnaryR2RangeGaussianPriorFactor P center cx cy mu y sigma s
//        observed_flag w unobserved_sigma R
//      UncertainR2RangeGaussianLikelihoodFactor P1 P2 y sigma w R
class SensorRangeFactor : public FactorImpl<SensorRangeFactor> {
 public:
  // Unary form: the other end is a known anchor.
  SensorRangeFactor(Key key, const Eigen::Vector2d& anchor, double y, double sigma, int observed,
                    double detection_scale);
  // Binary form between two sensors.
  SensorRangeFactor(Key key1, Key key2, double y, double sigma, int observed,
                    double detection_scale);
  static std::vector<FactorClass> FgClasses();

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
  void ResidualT(const T* const* x, T* r) const {
    r[0] = (Distance(x) - m_) / s_;
  }
  // MAP residual. w = 1: the whitened error above. w = 0: l <= 0, so
  //   r = sqrt(-2 l),  0.5 r^2 = -l  (exact value and gradient);
  // where -2 l underflows to 0 (far away: l -> 0) r = 0 with zero derivative
  // (sqrt has an infinite slope at 0; the true gradient there is ~0).
  template <typename T>
  bool MapResidualT(const T* const* x, T* r) const {
    if (observed_) {
      ResidualT(x, r);
      return true;
    }
    using std::sqrt;
    const T minus_two_l = T(-2.0) * Evaluate(x);
    if (!(minus_two_l > T(1e-300))) {
      r[0] = T(0.0) * x[0][0];
      return true;
    }
    r[0] = sqrt(minus_two_l);
    return true;
  }

  int ResidualDimension() const override { return observed_ ? 1 : 0; }
  void Residual(const double* const* x, double* r) const override;
  int MapResidualDimension() const override { return 1; }
  bool CanGenerate(int child) const override;
  void Generate(int child, const double* u, const double* const* x, double* out) const override;
  double LogTreeCorrection(int child, const double* const* x) const override;
  bool HasTreeCorrection() const override { return true; }
  std::vector<int> PeriodicGenerateCoordinates(int child) const override {
    return CanGenerate(child) ? std::vector<int>{1} : std::vector<int>{};  // the ring's bearing
  }
  std::string FgFields() const override;

  bool observed() const { return observed_; }
  bool unary() const { return unary_; }
  double measured_range() const { return y_; }               // y
  const Eigen::Vector2d& anchor() const { return anchor_; }  // unary form only

 private:
  // Validates the fields and derives s and m.
  void InitConstants();

  bool unary_;
  Eigen::Vector2d anchor_ = Eigen::Vector2d::Zero();
  double y_, sigma_, detection_scale_;
  int observed_;
  double s_, m_;
};

}  // namespace nsfg
