// Metrics of a candidate sample set that both `nsfg eval` and `nsfg bench`
// report, each beside its noise floor (metrics/ holds the pure functions;
// this file applies them to a factor graph's samples):
//  * C2ST (metrics/c2st.h), floor = C2ST between two halves of the reference;
//  * the data-association hypothesis weight error (metrics/association.h),
//    floor = the error between two halves of the reference;
//  * the kernel Stein discrepancy against the graph's own score
//    grad log p (metrics/stein.h; gradients by automatic differentiation,
//    FlatEvaluator::LogPosteriorAndGradient), floor = the KSD of the
//    reference samples with the same kernel.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <vector>

#include "metrics/association.h"
#include "metrics/c2st.h"
#include "problems/factor_graph.h"

namespace nsfg {

// The solvers' AssociationWeights JSON as typed weights.
std::vector<HypothesisWeights> ParseAssociationWeights(const nlohmann::json& weights);
// Posterior hypothesis weights of equal-weight `rows` on `graph`.
std::vector<HypothesisWeights> AssociationWeightsOfRows(const FactorGraph& graph,
                                                        const Layout& layout,
                                                        const Eigen::MatrixXd& rows);

// {"accuracy", "fold_accuracies", "samples_per_class", "binomial_sd",
//  "mean_epochs", "noise_floor", "noise_floor_binomial_sd"}.
nlohmann::json C2stWithFloor(const Eigen::MatrixXd& candidate, const Eigen::MatrixXd& reference,
                             const Layout& layout, const C2stOptions& options);

// null when `graph` has no data-association factor; else
// {"max_abs_difference", "max_total_variation", "mean_total_variation",
//  "factors": [...], "noise_floor_max_total_variation", "reference": [...],
//  "candidate": [...]}.
nlohmann::json AssociationWeightErrorWithFloor(const FactorGraph& graph, const Layout& layout,
                                               const Eigen::MatrixXd& candidate,
                                               const Eigen::MatrixXd& reference,
                                               std::uint64_t seed);

// {"ksd2_u", "ksd2_v", "null_standard_error", "length_scale", "num_points",
//  "reference_ksd2_u", "reference_null_standard_error"}: the IMQ kernel's
// length scale is the median heuristic on the reference, then fixed for
// both sets so the two numbers compare. {"error": message} instead when a
// sample lies outside the support (a non-finite score).
nlohmann::json KsdWithFloor(const FactorGraph& graph, const Layout& layout,
                            const Eigen::MatrixXd& candidate, const Eigen::MatrixXd& reference,
                            std::uint64_t seed, int max_points);

// The reference-only halves of the metrics above and of `nsfg bench`'s
// MMD², computed once per reference (DIR/references/<address>/floors.json)
// and reused for every candidate:
// {"seed", "max_points", "mmd2_floor", "c2st_floor",
//  "c2st_floor_binomial_sd", "association_weight_error_floor" (null
//  without data-association factors), "ksd2_reference",
//  "ksd_reference_null_standard_error", "ksd_length_scale" (the median
//  heuristic on the reference; null with "ksd_error" when the KSD is not
//  defined)}. `max_points` rows per side of the O(n²) sums; the C2ST uses
//  `c2st` (its seed is replaced by `seed`).
nlohmann::json ReferenceFloors(const FactorGraph& graph, const Layout& layout,
                               const Eigen::MatrixXd& reference, std::uint64_t seed, int max_points,
                               C2stOptions c2st);

// The candidate halves: the largest total variation of the hypothesis
// weights (null without data-association factors) and the candidate's KSD²
// (U-statistic) with a fixed IMQ length scale (null if not defined).
nlohmann::json MaxAssociationTotalVariation(const FactorGraph& graph, const Layout& layout,
                                            const Eigen::MatrixXd& candidate,
                                            const Eigen::MatrixXd& reference);
nlohmann::json KsdOfCandidate(const FactorGraph& graph, const Layout& layout,
                              const Eigen::MatrixXd& candidate, double length_scale,
                              std::uint64_t seed, int max_points);

}  // namespace nsfg
