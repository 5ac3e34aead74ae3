// The insertion-index test of a nested-sampling run (Fowlie, Handley & Su
// 2020, "Nested sampling cross-checks using order statistics", MNRAS 497,
// 5256).
//
// When a live point dies and its replacement is drawn from the prior
// restricted to L > L*, the replacement's rank among the other nlive - 1
// live points (its insertion index, 0..nlive-1) is uniform if the draw is
// independent of the live points. A likelihood-restricted sampler that does
// not decorrelate from its start point (too few random-walk steps or slice
// moves, a bound that cuts off part of the constrained prior) inserts
// systematically close to its start and the indices are not uniform.
//
// The test compares the empirical distribution of the indices with the
// discrete uniform distribution on {0, ..., nlive - 1} by the one-sample
// Kolmogorov-Smirnov statistic D = max_k |F_n(k) - (k + 1) / nlive| and its
// asymptotic p-value Q_KS((sqrt(N) + 0.12 + 0.11 / sqrt(N)) D) (Numerical
// Recipes §14.3.3). The distribution is discrete, which makes the p-value
// conservative (too large), never anti-conservative. The indices of
// successive iterations are close to independent under the null (Fowlie et
// al. §2), so N is the number of indices.
//
// A run that is right on average can still be wrong in a phase (e.g. where
// modes separate), so the test is also applied to consecutive windows of
// `window` indices; the smallest window p-value is Bonferroni-corrected by
// the number of windows (min(1, K p_min)).
#pragma once

#include <vector>

namespace nsfg {

struct InsertionIndexTest {
  int nlive = 0;
  int num_indices = 0;
  // Whole run.
  double ks_statistic = 0.0;
  double p_value = 1.0;
  // Windows of `window` consecutive indices (the last, shorter one is
  // merged into its predecessor); 0 windows if num_indices < window.
  int window = 0;
  int num_windows = 0;
  double min_window_p_value = 1.0;  // uncorrected
  int worst_window = -1;            // index of the window with the smallest p
  double window_p_value = 1.0;      // Bonferroni: min(1, num_windows * min p)
  // Mean index / (nlive - 1): 0.5 under the null; below 0.5 a sampler that
  // inserts too low (new points stay near their low start).
  double mean_relative_index = 0.5;
};

// Requires nlive >= 2, every index in [0, nlive) (std::invalid_argument
// otherwise) and window >= 1 (0 means nlive). An empty index list gives
// p-values 1.
InsertionIndexTest TestInsertionIndices(const std::vector<int>& indices, int nlive, int window = 0);

// One-sample KS statistic of integer data against the discrete uniform
// distribution on {0, ..., n - 1}, and its asymptotic p-value.
void DiscreteUniformKs(const int* indices, int count, int n, double* statistic, double* p_value);

}  // namespace nsfg
