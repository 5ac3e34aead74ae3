// Translation and heading RMSE of a sample set (or a point estimate) against
// ground truth.
//
// docs/MODEL.md §9.1, with two deliberate differences: all rows are used (no
// 500-row subsample), and weighted sets use their normalised weights w_i
// (equal weights if the set has no log-weights). For every variable v of the
// layout that has a translation (SE2 and R2 variables; R1 and Bearing2D
// variables have no x, y and are skipped):
//
//   xbar_v = sum_i w_i x_{i,v},  ybar_v = sum_i w_i y_{i,v}
//   RMSE   = sqrt( 1/(2|V|) sum_v [(xbar_v - x*_v)^2 + (ybar_v - y*_v)^2] )
//
// i.e. per *coordinate*, not per variable (the authors' translation_distance
// would be sqrt(2) larger). Headings of SE2 variables use the circular
// weighted mean (Mardia & Jupp 2000, §2.2.1):
//
//   thetabar_v = atan2(sum_i w_i sin theta_i, sum_i w_i cos theta_i)
//   e_v        = |wrap(thetabar_v - theta*_v)|   in [0, pi]
//   heading RMSE = sqrt( 1/|S| sum_{v in SE2} e_v^2 )
//
// Gauge: none is removed; truth and estimate must share the same frame
// (the benchmark problems have an anchoring prior on the first pose).
//
// Cost: O(N D) time, O(D) memory.
#pragma once

#include <Eigen/Core>
#include <limits>
#include <string>
#include <vector>

#include "problems/sample_set.h"
#include "problems/values.h"

namespace nsfg {

struct VariableError {
  Key key;
  // Euclidean distance between the (weighted) mean x, y and the truth.
  double translation_error = 0.0;
  // |wrap(circular mean heading - true heading)| in radians, in [0, pi];
  // NaN for variables without a heading (R2).
  double heading_error_radians = std::numeric_limits<double>::quiet_NaN();
};

struct RmseReport {
  // Per-coordinate translation RMSE over all translated variables (0 if
  // there are none).
  double rmse = 0.0;
  // RMS of the heading errors over SE2 variables, radians; NaN if none.
  double heading_rmse_radians = std::numeric_limits<double>::quiet_NaN();
  // Number of variables with a translation (|V|) and with a heading (|S|).
  int num_translation_variables = 0;
  int num_heading_variables = 0;
  // One entry per translated variable, in layout order.
  std::vector<VariableError> variables;
};

// RMSE of the (weighted) sample mean. Throws InputError naming the key if
// `truth` lacks a variable of the layout, or has too few coordinates for it;
// throws InputError for an empty sample set or a column count that does not
// match the layout. NSFG_CHECK fails on non-finite sample means.
RmseReport Rmse(const SampleSet& samples, const Values& truth);

// The same metric for one point (e.g. a MAP estimate, docs/MODEL.md §9.1
// step 4): `estimate` is a flat vector over `layout`. The heading error is
// simply |wrap(theta - theta*)|.
RmseReport RmseOfPoint(const Eigen::VectorXd& estimate, const Layout& layout, const Values& truth);

}  // namespace nsfg
