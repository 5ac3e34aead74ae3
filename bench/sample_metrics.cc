#include "bench/sample_metrics.h"

#include <exception>
#include <string>

#include "metrics/distances.h"
#include "metrics/stein.h"
#include "solvers/solver.h"

namespace nsfg {

std::vector<HypothesisWeights> ParseAssociationWeights(const nlohmann::json& weights) {
  std::vector<HypothesisWeights> out;
  for (const auto& f : weights)
    out.push_back({f.at("factor").get<int>(), f.at("observer").get<std::string>(),
                   f.at("observed").get<std::vector<std::string>>(),
                   f.at("posterior").get<std::vector<double>>()});
  return out;
}

std::vector<HypothesisWeights> AssociationWeightsOfRows(const FactorGraph& graph,
                                                        const Layout& layout,
                                                        const Eigen::MatrixXd& rows) {
  SampleSet s;
  s.layout = layout;
  s.samples = rows;
  return ParseAssociationWeights(AssociationWeights(graph, s));
}

nlohmann::json C2stWithFloor(const Eigen::MatrixXd& candidate, const Eigen::MatrixXd& reference,
                             const Layout& layout, const C2stOptions& options) {
  const C2stResult c = C2st(candidate, reference, layout, options);
  C2stResult floor;
  NoiseFloor(
      reference,
      [&](const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
        floor = C2st(a, b, layout, options);
        return floor.accuracy;
      },
      options.seed);
  return {{"accuracy", c.accuracy},
          {"fold_accuracies", c.fold_accuracies},
          {"samples_per_class", c.samples_per_class},
          {"binomial_sd", c.binomial_sd},
          {"mean_epochs", c.mean_epochs},
          {"noise_floor", floor.accuracy},
          {"noise_floor_binomial_sd", floor.binomial_sd}};
}

nlohmann::json AssociationWeightErrorWithFloor(const FactorGraph& graph, const Layout& layout,
                                               const Eigen::MatrixXd& candidate,
                                               const Eigen::MatrixXd& reference,
                                               std::uint64_t seed) {
  const std::vector<HypothesisWeights> ref = AssociationWeightsOfRows(graph, layout, reference);
  if (ref.empty()) return nullptr;
  const std::vector<HypothesisWeights> cand = AssociationWeightsOfRows(graph, layout, candidate);
  const AssociationWeightError e = CompareAssociationWeights(cand, ref);
  const double floor = NoiseFloor(
      reference,
      [&](const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
        return CompareAssociationWeights(AssociationWeightsOfRows(graph, layout, a),
                                         AssociationWeightsOfRows(graph, layout, b))
            .max_total_variation;
      },
      seed);
  nlohmann::json factors = nlohmann::json::array();
  for (const FactorWeightError& f : e.factors)
    factors.push_back({{"factor", f.factor},
                       {"observer", f.observer},
                       {"max_abs_difference", f.max_abs_difference},
                       {"total_variation", f.total_variation}});
  auto weights_json = [](const std::vector<HypothesisWeights>& ws) {
    nlohmann::json out = nlohmann::json::array();
    for (const HypothesisWeights& h : ws)
      out.push_back({{"factor", h.factor}, {"observed", h.observed}, {"posterior", h.weights}});
    return out;
  };
  return {{"max_abs_difference", e.max_abs_difference},
          {"max_total_variation", e.max_total_variation},
          {"mean_total_variation", e.mean_total_variation},
          {"factors", factors},
          {"noise_floor_max_total_variation", floor},
          {"reference", weights_json(ref)},
          {"candidate", weights_json(cand)}};
}

nlohmann::json KsdWithFloor(const FactorGraph& graph, const Layout& layout,
                            const Eigen::MatrixXd& candidate, const Eigen::MatrixXd& reference,
                            std::uint64_t seed, int max_points) {
  const FlatEvaluator evaluator(graph, layout);
  const ScoreFunction score = [&](const double* x, double* gradient) {
    evaluator.LogPosteriorAndGradient(x, gradient);
  };
  SteinOptions o;
  o.seed = seed;
  o.max_points = max_points;
  o.length_scale = 0.0;  // median heuristic on the reference ...
  try {
    const KsdResult floor = KernelSteinDiscrepancyOfScore(reference, score, layout, o);
    o.length_scale = floor.length_scale;  // ... then fixed for the candidate
    const KsdResult c = KernelSteinDiscrepancyOfScore(candidate, score, layout, o);
    return {{"ksd2_u", c.ksd2_u},
            {"ksd2_v", c.ksd2_v},
            {"null_standard_error", c.null_standard_error},
            {"length_scale", c.length_scale},
            {"num_points", c.num_points},
            {"reference_ksd2_u", floor.ksd2_u},
            {"reference_null_standard_error", floor.null_standard_error}};
  } catch (const std::exception& e) {
    return {{"error", std::string("kernel Stein discrepancy not defined: ") + e.what()}};
  }
}

}  // namespace nsfg
