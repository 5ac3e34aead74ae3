// Error of data-association hypothesis weights: for every data-association
// factor, the posterior weights W_k of its K hypotheses under a candidate
// estimate against those under the reference (docs/MODEL.md §3.9; the
// solvers' AssociationWeights computes them from a sample set as the mean
// responsibility w_k f_k / sum_j w_j f_j).
//
// Per factor f with weight vectors W^c, W^r (each summing to 1):
//   max_abs_difference_f = max_k |W^c_k - W^r_k|
//   total_variation_f    = 1/2 sum_k |W^c_k - W^r_k|   in [0, 1]
// and overall the maximum of both over factors and the mean total
// variation. For K = 2 both numbers coincide.
//
// Noise floor: the same error between the weights of two halves of the
// reference (the caller computes it; weights are Monte-Carlo means over
// samples, so their error is ~ sqrt(W (1 - W) / N_eff) for nearly
// deterministic responsibilities).
//
// Cost O(sum_f K_f).
#pragma once

#include <string>
#include <vector>

namespace nsfg {

struct HypothesisWeights {
  int factor = -1;                    // index of the factor in its graph
  std::string observer;               // key of the observing variable
  std::vector<std::string> observed;  // keys of the K hypotheses
  std::vector<double> weights;        // W_k, >= 0, summing to 1
};

struct FactorWeightError {
  int factor = -1;
  std::string observer;
  double max_abs_difference = 0.0;
  double total_variation = 0.0;
};

struct AssociationWeightError {
  std::vector<FactorWeightError> factors;  // in the reference's order
  double max_abs_difference = 0.0;         // over all factors
  double max_total_variation = 0.0;
  double mean_total_variation = 0.0;
};

// Compares factor by factor (matched by `factor` index). Throws InputError
// if the two lists do not name the same factors, or a factor's observer,
// observed keys or hypothesis count differ, or weights are negative,
// non-finite or do not sum to 1 within 1e-6. Empty lists give all zeros.
AssociationWeightError CompareAssociationWeights(const std::vector<HypothesisWeights>& candidate,
                                                 const std::vector<HypothesisWeights>& reference);

}  // namespace nsfg
