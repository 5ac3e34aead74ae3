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

#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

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

}  // namespace nsfg
