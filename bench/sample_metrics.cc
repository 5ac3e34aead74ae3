#include "bench/sample_metrics.h"

#include <algorithm>
#include <cmath>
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

namespace {

// KSD of `rows` against the graph's own score (AD gradients); length scale
// 0 = the median heuristic on `rows`. Throws where the score is not finite.
KsdResult GraphKsd(const FactorGraph& graph, const Layout& layout, const Eigen::MatrixXd& rows,
                   double length_scale, std::uint64_t seed, int max_points) {
  const FlatEvaluator evaluator(graph, layout);
  const ScoreFunction score = [&](const double* x, double* gradient) {
    evaluator.LogPosteriorAndGradient(x, gradient);
  };
  SteinOptions o;
  o.seed = seed;
  o.max_points = max_points;
  o.length_scale = length_scale;
  return KernelSteinDiscrepancyOfScore(rows, score, layout, o);
}

}  // namespace

nlohmann::json KsdWithFloor(const FactorGraph& graph, const Layout& layout,
                            const Eigen::MatrixXd& candidate, const Eigen::MatrixXd& reference,
                            std::uint64_t seed, int max_points) {
  try {
    // Median heuristic on the reference, then fixed for the candidate.
    const KsdResult floor = GraphKsd(graph, layout, reference, 0.0, seed, max_points);
    const KsdResult c = GraphKsd(graph, layout, candidate, floor.length_scale, seed, max_points);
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

nlohmann::json ReferenceFloors(const FactorGraph& graph, const Layout& layout,
                               const Eigen::MatrixXd& reference, std::uint64_t seed, int max_points,
                               C2stOptions c2st) {
  nlohmann::json f = {{"seed", seed},
                      {"max_points", max_points},
                      {"mmd2_floor", nullptr},
                      {"energy_floor", nullptr},
                      {"sliced_w2_floor", nullptr},
                      {"ks_max_floor", nullptr},
                      {"c2st_floor", nullptr},
                      {"c2st_floor_binomial_sd", nullptr},
                      {"association_weight_error_floor", nullptr},
                      {"ksd2_reference", nullptr},
                      {"ksd_reference_null_standard_error", nullptr},
                      {"ksd_length_scale", nullptr},
                      {"num_samples", reference.rows()}};
  if (reference.rows() < 4) return f;
  auto number = [](double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(); };
  DistanceOptions o;
  o.seed = seed;
  o.max_points = max_points;
  f["mmd2_floor"] = number(NoiseFloor(
      reference,
      [&](const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) { return Mmd(a, b, layout, o).mmd2; },
      seed));
  // The other distances of the table between the same two halves.
  f["energy_floor"] = number(NoiseFloor(
      reference,
      [&](const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
        return EnergyDistance(a, b, layout, o);
      },
      seed));
  f["sliced_w2_floor"] = number(NoiseFloor(
      reference,
      [&](const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
        return std::sqrt(std::max(0.0, SlicedWasserstein2Squared(a, b, layout, o)));
      },
      seed));
  f["ks_max_floor"] = number(NoiseFloor(
      reference,
      [&](const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
        double ks = 0.0;
        for (const KsResult& k : MarginalKs(a, b, layout)) ks = std::max(ks, k.statistic);
        return ks;
      },
      seed));
  c2st.seed = seed;
  C2stResult floor;
  NoiseFloor(
      reference,
      [&](const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
        floor = C2st(a, b, layout, c2st);
        return floor.accuracy;
      },
      seed);
  f["c2st_floor"] = number(floor.accuracy);
  f["c2st_floor_binomial_sd"] = number(floor.binomial_sd);
  if (!AssociationWeightsOfRows(graph, layout, reference).empty())
    f["association_weight_error_floor"] = number(NoiseFloor(
        reference,
        [&](const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
          return CompareAssociationWeights(AssociationWeightsOfRows(graph, layout, a),
                                           AssociationWeightsOfRows(graph, layout, b))
              .max_total_variation;
        },
        seed));
  try {
    // The median heuristic on the reference.
    const KsdResult k = GraphKsd(graph, layout, reference, 0.0, seed, max_points);
    f["ksd2_reference"] = number(k.ksd2_u);
    f["ksd_reference_null_standard_error"] = number(k.null_standard_error);
    f["ksd_length_scale"] = number(k.length_scale);
  } catch (const std::exception& e) {
    f["ksd_error"] = std::string("kernel Stein discrepancy not defined: ") + e.what();
  }
  return f;
}

nlohmann::json MaxAssociationTotalVariation(const FactorGraph& graph, const Layout& layout,
                                            const Eigen::MatrixXd& candidate,
                                            const Eigen::MatrixXd& reference) {
  const std::vector<HypothesisWeights> ref = AssociationWeightsOfRows(graph, layout, reference);
  if (ref.empty()) return nullptr;
  const AssociationWeightError e =
      CompareAssociationWeights(AssociationWeightsOfRows(graph, layout, candidate), ref);
  return std::isfinite(e.max_total_variation) ? nlohmann::json(e.max_total_variation)
                                              : nlohmann::json();
}

nlohmann::json KsdOfCandidate(const FactorGraph& graph, const Layout& layout,
                              const Eigen::MatrixXd& candidate, double length_scale,
                              std::uint64_t seed, int max_points) {
  if (!(length_scale > 0.0)) return nullptr;
  try {
    const double k = GraphKsd(graph, layout, candidate, length_scale, seed, max_points).ksd2_u;
    return std::isfinite(k) ? nlohmann::json(k) : nlohmann::json();
  } catch (const std::exception&) {
    return nullptr;  // a candidate sample outside the support
  }
}

}  // namespace nsfg
