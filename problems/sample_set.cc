#include "problems/sample_set.h"

#include <cmath>

#include "problems/core.h"
#include "problems/math.h"

namespace nsfg {

Eigen::VectorXd SampleSet::NormalizedWeights() const {
  const int n = size();
  if (equal_weights()) return Eigen::VectorXd::Constant(n, n > 0 ? 1.0 / n : 0.0);
  NSFG_CHECK(log_weights.size() == n)
      << "log_weights has " << log_weights.size() << " entries for " << n << " samples";
  const double norm = LogSumExp(log_weights.data(), n);
  NSFG_CHECK(std::isfinite(norm)) << "log-weights do not normalise (log-sum-exp " << norm << ")";
  return (log_weights.array() - norm).exp().matrix();
}

double SampleSet::EffectiveSampleSize() const {
  if (equal_weights()) return size();
  const Eigen::VectorXd w = NormalizedWeights();
  return 1.0 / w.squaredNorm();
}

}  // namespace nsfg
