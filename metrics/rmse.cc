#include "metrics/rmse.h"

#include <cmath>
#include <string>

#include "problems/core.h"
#include "problems/math.h"

namespace nsfg {
namespace {

// The truth vector of a layout variable, or InputError naming the key.
const Eigen::VectorXd& TruthOf(const Values& truth, const Variable& variable) {
  if (!truth.Has(variable.key)) {
    throw InputError("ground truth has no value for variable '" + variable.key + "'");
  }
  const Eigen::VectorXd& value = truth.At(variable.key);
  if (value.size() < variable.dimension()) {
    throw InputError("ground truth for variable '" + variable.key + "' has " +
                     std::to_string(value.size()) + " coordinates, expected " +
                     std::to_string(variable.dimension()));
  }
  return value;
}

bool HasTranslation(Space space) { return space == Space::kSE2 || space == Space::kR2; }

// Shared core: `mean_xy(offset)` gives the estimated x (offset) or y (offset+1)
// and `heading(offset)` the estimated heading of the coordinate at offset.
template <typename MeanFn, typename HeadingFn>
RmseReport Assemble(const Layout& layout, const Values& truth, MeanFn mean, HeadingFn heading) {
  RmseReport report;
  double sum_sq = 0.0;
  double heading_sum_sq = 0.0;
  for (int v = 0; v < layout.num_variables(); ++v) {
    const Variable& variable = layout.variables()[v];
    if (!HasTranslation(variable.space)) continue;
    const Eigen::VectorXd& t = TruthOf(truth, variable);
    const int off = layout.Offset(v);
    const double dx = mean(off) - t[0];
    const double dy = mean(off + 1) - t[1];
    NSFG_CHECK(std::isfinite(dx) && std::isfinite(dy))
        << "non-finite mean position for variable " << variable.key;
    VariableError error;
    error.key = variable.key;
    error.translation_error = std::hypot(dx, dy);
    sum_sq += dx * dx + dy * dy;
    ++report.num_translation_variables;
    if (variable.space == Space::kSE2) {
      const double h = heading(off + 2);
      NSFG_CHECK(std::isfinite(h)) << "non-finite mean heading for variable " << variable.key;
      error.heading_error_radians = std::abs(WrapAngle(h - t[2]));
      heading_sum_sq += error.heading_error_radians * error.heading_error_radians;
      ++report.num_heading_variables;
    }
    report.variables.push_back(std::move(error));
  }
  if (report.num_translation_variables > 0) {
    report.rmse = std::sqrt(sum_sq / (2.0 * report.num_translation_variables));
  }
  if (report.num_heading_variables > 0) {
    report.heading_rmse_radians = std::sqrt(heading_sum_sq / report.num_heading_variables);
  }
  return report;
}

}  // namespace

RmseReport Rmse(const SampleSet& samples, const Values& truth) {
  if (samples.size() == 0) throw InputError("Rmse: the sample set is empty");
  if (samples.samples.cols() != samples.layout.dimension()) {
    throw InputError("Rmse: samples have " + std::to_string(samples.samples.cols()) +
                     " columns, the layout has " + std::to_string(samples.layout.dimension()));
  }
  const Eigen::VectorXd w = samples.NormalizedWeights();
  const Eigen::MatrixXd& s = samples.samples;
  auto mean = [&](int col) { return w.dot(s.col(col)); };
  // Circular weighted mean: the argument of the weighted resultant vector.
  auto heading = [&](int col) {
    const double sum_sin = w.dot(s.col(col).array().sin().matrix());
    const double sum_cos = w.dot(s.col(col).array().cos().matrix());
    return std::atan2(sum_sin, sum_cos);
  };
  return Assemble(samples.layout, truth, mean, heading);
}

RmseReport RmseOfPoint(const Eigen::VectorXd& estimate, const Layout& layout, const Values& truth) {
  if (estimate.size() != layout.dimension()) {
    throw InputError("RmseOfPoint: estimate has " + std::to_string(estimate.size()) +
                     " coordinates, the layout has " + std::to_string(layout.dimension()));
  }
  auto value = [&](int col) { return estimate[col]; };
  return Assemble(layout, truth, value, value);
}

}  // namespace nsfg
