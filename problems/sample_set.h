// A set of samples over a Layout: an N x D matrix (rows = samples, columns =
// the layout's flat coordinates, x y [theta] per variable) with log-weights.
// Equal-weight sets (MCMC draws, resampled nested-sampling output) have all
// log-weights 0; weighted sets (nested-sampling dead points) are normalised
// with log-sum-exp by `NormalizedWeights`.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "problems/values.h"

namespace nsfg {

struct SampleSet {
  Layout layout;
  Eigen::MatrixXd samples;      // N x layout.dimension()
  Eigen::VectorXd log_weights;  // N (empty = equal weights)

  int size() const { return static_cast<int>(samples.rows()); }
  bool equal_weights() const { return log_weights.size() == 0; }
  // Weights summing to 1 (uniform for equal-weight sets).
  Eigen::VectorXd NormalizedWeights() const;
  // Kish effective sample size (sum w)^2 / sum w^2.
  double EffectiveSampleSize() const;
};

}  // namespace nsfg
