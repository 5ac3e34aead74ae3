// Range factors (docs/MODEL.md §3.3-§3.5 and the unary range prior): a
// Gaussian in the distance between two translations, sampled on a ring
// around the parent. The binary classes can be mixture components.
//
// Notation: N1(e; s) = -0.5 e^2/s^2 - 0.5 log(2 pi) - log s;
// ring(c, rho, phi) = c + rho (cos phi, sin phi) with rho = r + sigma z0,
// z0 = Phi^-1(u0), and phi = 2 pi (u1 - 0.5).
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <string>
#include <vector>

#include "problems/factors/factor_class.h"
#include "problems/factors/gaussian_factor.h"

namespace nsfg {

// The classes of this header. Their bases' members are instantiated once,
// in range.cc, not in every file that includes this header
// (problems/factors/factor_impl.h, "Compile time").
class RangeFactor;
class R2RangePriorFactor;
extern template class FactorImpl<RangeFactor>;
extern template class GaussianFactor<RangeFactor, ScalarNoise>;
extern template class FactorImpl<R2RangePriorFactor>;
extern template class GaussianFactor<R2RangePriorFactor, ScalarNoise>;

// log f - log q for a child drawn on a ring of radius rho = r + sigma z around
// its parent, at distance d: q(d) = [N(d; r, s) + N(-d; r, s)] / (2 pi d)
// (the second term folds negative radii), so
//   log f - log q = log(2 pi d) - log1p(exp(-2 d r / s^2))   (f = N(d; r, s)).
double RingTreeCorrection(double d, double r, double sigma);

namespace internal {
// child = centre + rho (cos phi, sin phi), rho = mean + scale Phi^-1(u0),
// phi = 2 pi (u1 - 0.5).
void RingPoint(const double* centre, double mean, double scale, const double* u, double* out);
// |a - b| over the first two coordinates.
double PlanarDistance(const double* a, const double* b);
}  // namespace internal

// Range factors between the translations of two variables:
// 3.3 SE2R2RangeGaussianLikelihoodFactor (pose, landmark; r; sigma),
// 3.4 SE2SE2RangeGaussianLikelihoodFactor (pose, pose),
// 3.5 R2RangeGaussianLikelihoodFactor (point, point).
//   d = |t_1 - t_2|, e = d - r, l = N1(e; sigma).
//   Rules: child = ring(parent, rho, phi); an SE2 child of SE2SE2 also gets
//   heading parent + 2 pi (u2 - 0.5), wrapped. SE2R2 generates only the
//   landmark (no pose from a landmark: docs/MODEL.md §14.18).
//   Tree correction: RingTreeCorrection, plus log 2 pi for the SE2SE2 heading.
// .fg: var1 var2 r sigma
class RangeFactor : public GaussianFactor<RangeFactor, ScalarNoise> {
 public:
  enum class Kind { kSE2R2, kSE2SE2, kR2R2 };
  RangeFactor(Kind kind, Key key1, Key key2, double range, double sigma);
  static std::vector<FactorClass> FgClasses();

  // The .fg class name of each kind.
  static const char* ClassName(Kind kind);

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
  Eigen::Matrix<T, 1, 1> Error(const T* const* x) const {
    Eigen::Matrix<T, 1, 1> e;
    e(0) = Distance(x) - range_;
    return e;
  }

  // l and its gradient in closed form (FactorImpl uses it instead of AD):
  // dl/dt_1 = -(e / sigma^2) (t_1 - t_2) / d = -dl/dt_2, 0 for headings (at
  // d = 0 the partials are NaN, which FactorImpl sets to 0, as with AD).
  double AnalyticLogLikelihoodAndGradient(const double* const* x, double* const* gradient) const;

  bool CanGenerate(int child) const override;
  void Generate(int child, const double* u, const double* const* x, double* out) const override;
  double LogTreeCorrection(int child, const double* const* x) const override;
  bool HasTreeCorrection() const override { return true; }
  // The bearing u[1]; an SE(2) child's heading u[2] too.
  std::vector<int> PeriodicGenerateCoordinates(int child) const override;
  std::string FgFields() const override;

  Kind kind() const { return kind_; }
  double range() const { return range_; }
  double sigma() const { return noise_.sigma(); }

 private:
  Kind kind_;
  double range_;
};

// UnaryR2RangeGaussianPriorFactor (P; centre c; mu; sigma): a range from a
// known point, l = N1(|P - c| - mu; sigma). (The reference's version is
// broken, docs/MODEL.md §14.17; this is the evident intent.) Rule: ring(c).
// .fg: P cx cy mu sigma
class R2RangePriorFactor : public GaussianFactor<R2RangePriorFactor, ScalarNoise> {
 public:
  R2RangePriorFactor(Key key, const Eigen::Vector2d& center, double range, double sigma);
  static std::vector<FactorClass> FgClasses();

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
  Eigen::Matrix<T, 1, 1> Error(const T* const* x) const {
    Eigen::Matrix<T, 1, 1> e;
    e(0) = Distance(x) - range_;
    return e;
  }

  // l and dl/dP = -(e / sigma^2) (P - c) / d in closed form (FactorImpl uses
  // it instead of AD; NaN at d = 0, set to 0 there).
  double AnalyticLogLikelihoodAndGradient(const double* const* x, double* const* gradient) const;

  bool CanGenerate(int child) const override { return child == 0; }
  void Generate(int child, const double* u, const double* const* x, double* out) const override;
  double LogTreeCorrection(int child, const double* const* x) const override;
  bool HasTreeCorrection() const override { return true; }
  std::vector<int> PeriodicGenerateCoordinates(int) const override { return {1}; }  // bearing
  std::string FgFields() const override;

  const Eigen::Vector2d& center() const { return center_; }
  double range() const { return range_; }

 private:
  Eigen::Vector2d center_;
  double range_;
};

}  // namespace nsfg
