#include "problems/factors/bearing.h"

#include <memory>

#include "problems/internal/format.h"

namespace nsfg {

using internal::FormatDouble;
using internal::RequireFinite;
using internal::RequirePositive;

SE2BearingFactor::SE2BearingFactor(Key key1, Key key2, double bearing, double sigma,
                                   double min_range, double max_range, int num_range_fields)
    : GaussianFactor({std::move(key1), std::move(key2)}),
      bearing_(bearing),
      min_range_(min_range),
      max_range_(max_range),
      num_range_fields_(num_range_fields) {
  RequireFinite(bearing, "b");
  RequirePositive(sigma, "sigma");
  RequireFinite(min_range, "min_range");
  RequireFinite(max_range, "max_range");
  noise_ = ScalarNoise(sigma);
}

std::string SE2BearingFactor::FgFields() const {
  std::string out = keys()[0] + " " + keys()[1] + " " + FormatDouble(bearing_) + " " +
                    FormatDouble(noise_.sigma());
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

std::vector<FactorClass> SE2BearingFactor::FgClasses() {
  auto parse = [](const FgLine& line) -> FactorPtr {
    if (line.size() - 2 < 4 || line.size() - 2 > 6)
      line.Fail(line[1] +
                " needs 4 to 6 fields (var1 var2 b sigma [min_range "
                "[max_range]]), got " +
                std::to_string(line.size() - 2));
    const int extra = line.size() - 6;
    return std::make_shared<SE2BearingFactor>(
        line[2], line[3], line.Number(4, "b"), line.Number(5, "sigma"),
        extra >= 1 ? line.Number(6, "min_range") : 0.1,
        extra >= 2 ? line.Number(7, "max_range") : 1.0, extra);
  };
  return {
      {"SE2BearingLikelihoodFactor", parse, nullptr, {"X0 X1 0.3 0.2", "X1 X2 -0.5 0.3 0.5 4"}}};
}

// The members of the bases, instantiated here only (extern template in
// bearing.h; problems/factors/factor_impl.h "Compile time").
template class FactorImpl<SE2BearingFactor>;
template class GaussianFactor<SE2BearingFactor, ScalarNoise>;

}  // namespace nsfg
