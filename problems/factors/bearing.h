// 3.11 The relative-heading factor (docs/MODEL.md §3.11).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "problems/factors/factor_class.h"
#include "problems/factors/gaussian_factor.h"

namespace nsfg {

// The classes of this header. Their bases' members are instantiated once,
// in bearing.cc, not in every file that includes this header
// (problems/factors/factor_impl.h, "Compile time").
class SE2BearingFactor;
extern template class FactorImpl<SE2BearingFactor>;
extern template class GaussianFactor<SE2BearingFactor, ScalarNoise>;

// SE2BearingLikelihoodFactor (X1, X2; b; sigma; min/max range):
// e = theta2 - theta1 - b, l = N1(e; sigma), unwrapped as in the reference
// (it constrains the relative heading). Its reference sampling rule places
// the child on a line segment, which has no density in the plane, so it is
// never used as a tree edge here (CanGenerate is false).
// .fg: X1 X2 b sigma [min_range [max_range]]
class SE2BearingFactor : public GaussianFactor<SE2BearingFactor, ScalarNoise> {
 public:
  SE2BearingFactor(Key key1, Key key2, double bearing, double sigma, double min_range,
                   double max_range, int num_range_fields);
  static std::vector<FactorClass> FgClasses();

  const char* TypeName() const override { return "SE2BearingLikelihoodFactor"; }
  FactorRole Role() const override { return FactorRole::kBinary; }
  std::vector<Space> KeySpaces() const override { return {Space::kSE2, Space::kSE2}; }

  template <typename T>
  Eigen::Matrix<T, 1, 1> Error(const T* const* x) const {
    Eigen::Matrix<T, 1, 1> e;
    e(0) = x[1][2] - x[0][2] - bearing_;
    return e;
  }
  std::string FgFields() const override;

 private:
  double bearing_, min_range_, max_range_;
  int num_range_fields_;
};

}  // namespace nsfg
