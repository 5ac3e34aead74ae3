// `nsfg info`: what a factor-graph file holds.
#include "bench/cli/cli_info.h"

#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "bench/cli/cli_common.h"
#include "problems/linear_gaussian.h"
#include "problems/problem_file.h"
#include "problems/steps.h"

namespace nsfg::cli {

namespace {

struct InfoOptions {
  std::string path;
  int step = -1;
  bool json = false;
};

nlohmann::json Describe(const FactorGraph& graph) {
  nlohmann::json j;
  j["dimension"] = graph.dimension();
  j["num_variables"] = graph.num_variables();
  j["num_factors"] = graph.num_factors();
  nlohmann::json counts = nlohmann::json::object();
  for (const auto& [type, n] : graph.FactorCounts()) counts[type] = n;
  j["factor_counts"] = counts;
  nlohmann::json kinds = nlohmann::json::object();
  for (const Variable& v : graph.variables())
    kinds[std::string(VariableKindName(v.kind)) + " " + SpaceName(v.space)] =
        kinds.value(std::string(VariableKindName(v.kind)) + " " + SpaceName(v.space), 0) + 1;
  j["variable_counts"] = kinds;
  const Connectivity c = graph.AnalyzeConnectivity();
  j["connected"] = c.connected;
  j["num_components"] = c.num_components;
  j["has_prior"] = c.has_prior;
  j["unanchored_variables"] = c.unanchored;
  // Exact log evidence of a linear-Gaussian graph (problems/linear_gaussian.h):
  // a dense Cholesky factorisation, skipped above kMaxExactDimension.
  constexpr int kMaxExactDimension = 3000;
  std::string reason;
  j["exact_log_evidence"] = nullptr;
  if (!IsLinearGaussian(graph, &reason)) {
    j["exact_log_evidence_note"] = "not linear-Gaussian: " + reason;
  } else if (graph.dimension() > kMaxExactDimension) {
    j["exact_log_evidence_note"] = "linear-Gaussian, but above " +
                                   std::to_string(kMaxExactDimension) +
                                   " dimensions (not computed: dense O(D^3))";
  } else {
    try {
      j["exact_log_evidence"] = ExactLinearGaussianPosterior(graph).log_evidence;
    } catch (const InputError& e) {
      j["exact_log_evidence_note"] = e.what();
    }
  }
  nlohmann::json names = nlohmann::json::array();
  for (const Variable& v : graph.variables()) names.push_back(v.key);
  j["variables"] = names;
  return j;
}

int RunInfo(const InfoOptions& options) {
  const Problem problem = ReadProblemFile(options.path);
  const StepPlan plan = PlanSteps(problem.graph);
  nlohmann::json j;
  j["file"] = options.path;
  if (options.step >= 0) {
    if (options.step >= plan.num_steps())
      throw InputError(options.path + ": --step " + std::to_string(options.step) +
                       " is out of range: the file has " + std::to_string(plan.num_steps()) +
                       " step(s), 0.." + std::to_string(plan.num_steps() - 1));
    j.update(Describe(StepGraph(problem.graph, plan, options.step)));
    j["step"] = options.step;
  } else {
    j.update(Describe(problem.graph));
  }
  j["num_steps"] = plan.num_steps();
  j["steps_grouped"] = plan.grouped;
  if (!plan.note.empty()) j["steps_note"] = plan.note;
  nlohmann::json dims = nlohmann::json::array();
  for (int k = 0; k < plan.num_steps(); ++k) {
    int d = 0;
    for (const Key& key : plan.new_variables[k]) d += problem.graph.variable(key).dimension();
    dims.push_back((dims.empty() ? 0 : dims.back().get<int>()) + d);
  }
  j["step_dimensions"] = dims;
  if (!plan.dropped_variables.empty()) j["dropped_variables"] = plan.dropped_variables;
  if (problem.metadata.contains("generator")) j["generator"] = problem.metadata["generator"];
  if (problem.metadata.contains("seed")) j["seed"] = problem.metadata["seed"];

  if (options.json) {
    std::cout << j.dump(2) << "\n";
    return 0;
  }
  std::cout << "file        " << options.path << "\n";
  if (options.step >= 0) std::cout << "step        " << options.step << "\n";
  std::cout << "dimension   " << j["dimension"] << "\n"
            << "variables   " << j["num_variables"];
  std::string sep = " (";
  for (const auto& [k, n] : j["variable_counts"].items()) {
    std::cout << sep << n.get<int>() << " " << k;
    sep = ", ";
  }
  std::cout << (sep == ", " ? ")" : "") << "\n";
  std::cout << "factors     " << j["num_factors"] << "\n";
  for (const auto& [type, n] : j["factor_counts"].items())
    std::cout << "  " << n.get<int>() << "  " << type << "\n";
  std::cout << "steps       " << plan.num_steps();
  if (!plan.grouped) std::cout << " (" << plan.note << ")";
  std::cout << "\n";
  std::cout << "connected   " << (j["connected"].get<bool>() ? "yes" : "no");
  if (!j["connected"].get<bool>()) std::cout << " (" << j["num_components"] << " components)";
  std::cout << "\n";
  std::cout << "root prior  " << (j["has_prior"].get<bool>() ? "yes" : "no") << "\n";
  if (!j["exact_log_evidence"].is_null()) {
    std::ostringstream v;
    v << std::setprecision(10) << j["exact_log_evidence"].get<double>();
    std::cout << "exact log Z " << v.str() << " (linear-Gaussian)\n";
  }
  if (!j["unanchored_variables"].empty()) {
    std::cout << "unanchored  " << j["unanchored_variables"].size()
              << " variable(s) in components without a prior factor:";
    for (const auto& k : j["unanchored_variables"]) std::cout << " " << k.get<std::string>();
    std::cout << "\n";
  }
  if (!plan.dropped_variables.empty()) {
    std::cout << "dropped     never-observed landmarks left out of every step:";
    for (const Key& k : plan.dropped_variables) std::cout << " " << k;
    std::cout << "\n";
  }
  return 0;
}

}  // namespace

void AddInfoCommand(CLI::App& app) {
  auto options = std::make_shared<InfoOptions>();
  CLI::App* info = app.add_subcommand(
      "info",
      "Describe a factor graph: variables, dimension, factors by type, steps, connectivity");
  info->add_option("file", options->path, "Factor-graph file (.fg, .g2o or TORO .graph)")
      ->required();
  info->add_option("--step", options->step, "Describe the graph of time step K (0-based)")
      ->check(CLI::NonNegativeNumber);
  info->add_flag("--json", options->json, "Print one JSON object instead of text");
  info->callback([options]() {
    const int code = RunInfo(*options);
    if (code != 0) throw CLI::RuntimeError(code);
  });
}

}  // namespace nsfg::cli
