#include "metrics/insertion_index.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "metrics/distances.h"

namespace nsfg {

void DiscreteUniformKs(const int* indices, int count, int n, double* statistic, double* p_value) {
  *statistic = 0.0;
  *p_value = 1.0;
  if (count <= 0) return;
  std::vector<int> histogram(n, 0);
  for (int i = 0; i < count; ++i) ++histogram[indices[i]];
  // The ECDF and the uniform CDF are both step functions on the integers;
  // their largest difference is at an integer k (right limits).
  double d = 0.0;
  long cumulative = 0;
  for (int k = 0; k < n; ++k) {
    cumulative += histogram[k];
    const double empirical = static_cast<double>(cumulative) / count;
    const double uniform = static_cast<double>(k + 1) / n;
    d = std::max(d, std::abs(empirical - uniform));
  }
  const double sqrt_n = std::sqrt(static_cast<double>(count));
  *statistic = d;
  *p_value = KolmogorovSurvival((sqrt_n + 0.12 + 0.11 / sqrt_n) * d);
}

InsertionIndexTest TestInsertionIndices(const std::vector<int>& indices, int nlive, int window) {
  if (nlive < 2)
    throw std::invalid_argument("insertion index test: nlive must be >= 2, got " +
                                std::to_string(nlive));
  if (window < 0) throw std::invalid_argument("insertion index test: window must be >= 0");
  for (std::size_t i = 0; i < indices.size(); ++i) {
    if (indices[i] < 0 || indices[i] >= nlive)
      throw std::invalid_argument("insertion index test: index " + std::to_string(i) + " is " +
                                  std::to_string(indices[i]) +
                                  ", outside [0, nlive = " + std::to_string(nlive) + ")");
  }
  InsertionIndexTest t;
  t.nlive = nlive;
  t.num_indices = static_cast<int>(indices.size());
  t.window = window > 0 ? window : nlive;
  if (indices.empty()) return t;
  DiscreteUniformKs(indices.data(), t.num_indices, nlive, &t.ks_statistic, &t.p_value);
  double sum = 0.0;
  for (int i : indices) sum += i;
  t.mean_relative_index = sum / t.num_indices / (nlive - 1);
  t.num_windows = t.num_indices / t.window;
  for (int w = 0; w < t.num_windows; ++w) {
    const int begin = w * t.window;
    const int end = w + 1 == t.num_windows ? t.num_indices : begin + t.window;
    double d = 0.0, p = 1.0;
    DiscreteUniformKs(indices.data() + begin, end - begin, nlive, &d, &p);
    if (p < t.min_window_p_value || t.worst_window < 0) {
      t.min_window_p_value = p;
      t.worst_window = w;
    }
  }
  if (t.num_windows > 0) t.window_p_value = std::min(1.0, t.num_windows * t.min_window_p_value);
  return t;
}

}  // namespace nsfg
