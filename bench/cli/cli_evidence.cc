// `nsfg evidence`: bridge-sampling evidence from posterior samples, as an
// independent check of a solver's log Z.
#include "bench/cli/cli_evidence.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "bench/cli/cli_common.h"
#include "bench/estimate_io.h"
#include "problems/fg_io.h"
#include "problems/steps.h"
#include "results/context.h"
#include "solvers/bridge_sampling.h"

namespace nsfg::cli {
namespace {

namespace fs = std::filesystem;

struct EvidenceCli {
  std::string problem;
  int step = -1;
  std::string samples;
  std::string proposal = "normal";
  double dof = BridgeSamplingOptions().dof;
  std::uint64_t seed = 0;
  bool json = false;
  std::string out;
};

// The solver's log Z and error from an `nsfg solve` result directory, if it
// has one (null otherwise).
nlohmann::json SolverEvidence(const std::string& path) {
  const fs::path result = fs::path(path) / "result.json";
  if (!fs::is_directory(path) || !fs::is_regular_file(result)) return nullptr;
  std::ifstream in(result);
  std::stringstream text;
  text << in.rdbuf();
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text.str());
  } catch (const nlohmann::json::exception& e) {
    throw InputError(result.string() + ": not JSON: " + e.what());
  }
  const nlohmann::json& s = j.value("statistics", nlohmann::json::object());
  if (!s.contains("log_evidence") || !s["log_evidence"].is_number()) return nullptr;
  nlohmann::json out = {{"solver", j.value("solver", std::string("unknown"))},
                        {"log_evidence", s["log_evidence"].get<double>()},
                        {"log_evidence_error", nullptr}};
  if (s.contains("log_evidence_error") && s["log_evidence_error"].is_number())
    out["log_evidence_error"] = s["log_evidence_error"].get<double>();
  return out;
}

int RunEvidence(const EvidenceCli& cli) {
  BridgeSamplingOptions options;
  if (!ParseBridgeProposal(cli.proposal, &options.proposal))
    throw InputError("--proposal: expected normal or student-t, got '" + cli.proposal + "'");
  options.dof = cli.dof;
  options.seed = cli.seed;
  options.Validate();

  const Problem problem = ReadProblemFile(cli.problem);
  FactorGraph graph = problem.graph;
  if (cli.step >= 0) {
    const StepPlan plan = PlanSteps(problem.graph);
    if (cli.step >= plan.num_steps())
      throw InputError(cli.problem + ": --step " + std::to_string(cli.step) +
                       " is out of range: the file has " + std::to_string(plan.num_steps()) +
                       " step(s), 0.." + std::to_string(plan.num_steps() - 1));
    graph = StepGraph(problem.graph, plan, cli.step);
  }
  const Layout layout = graph.MakeLayout();
  const Estimate estimate = ReadEstimate(cli.samples, layout);
  if (!estimate.samples)
    throw InputError(cli.samples + ": holds a " + estimate.kind +
                     " estimate; bridge sampling needs posterior samples");
  BridgeSamplingResult r;
  try {
    r = BridgeSamplingEvidence(graph, *estimate.samples, options);
  } catch (const std::invalid_argument& e) {
    throw InputError(cli.samples + ": " + e.what());
  }

  nlohmann::json j;
  j["context"] = ContextBlock();
  j["problem"] = {{"file", cli.problem},
                  {"step", cli.step >= 0 ? nlohmann::json(cli.step) : nlohmann::json(nullptr)},
                  {"dimension", layout.dimension()}};
  j["samples"] = {{"path", cli.samples}, {"num_samples", estimate.samples->size()}};
  j["options"] = options.ToJson();
  j["bridge_sampling"] = r.ToJson();
  const nlohmann::json solver = SolverEvidence(cli.samples);
  j["solver_evidence"] = solver;
  if (solver.is_object() && r.status != BridgeStatus::kFailed) {
    const double diff = r.log_evidence - solver["log_evidence"].get<double>();
    const double solver_err =
        solver["log_evidence_error"].is_number() ? solver["log_evidence_error"].get<double>() : 0.0;
    const double sigma = std::hypot(r.log_evidence_error, solver_err);
    j["difference"] = {{"bridge_minus_solver", diff},
                       {"combined_sigma", sigma},
                       {"difference_in_combined_sigmas", sigma > 0 ? diff / sigma : 0.0}};
  }
  if (!cli.out.empty()) WriteFileAtomically(cli.out, j.dump(2) + "\n");
  if (cli.json) {
    std::cout << j.dump(2) << "\n";
  } else {
    std::printf("%s\n", r.BriefReport().c_str());
    if (r.status == BridgeStatus::kMaxIterations)
      std::printf("NOT CONVERGED: %s\n", r.message.c_str());
    if (solver.is_object()) {
      std::printf(
          "log Z = %.4f +- %.4f (%s, %s/result.json)\n", solver["log_evidence"].get<double>(),
          solver["log_evidence_error"].is_number() ? solver["log_evidence_error"].get<double>()
                                                   : 0.0,
          solver["solver"].get<std::string>().c_str(), cli.samples.c_str());
      if (j.contains("difference"))
        std::printf(
            "difference (bridge - solver) = %.4f = %.2f combined sigma "
            "(%.4f)\n",
            j["difference"]["bridge_minus_solver"].get<double>(),
            j["difference"]["difference_in_combined_sigmas"].get<double>(),
            j["difference"]["combined_sigma"].get<double>());
    }
  }
  if (r.status == BridgeStatus::kFailed) std::cerr << "nsfg: " << r.BriefReport() << "\n";
  return r.IsUsable() ? 0 : 3;
}

}  // namespace

void AddEvidenceCommand(CLI::App& app) {
  auto cli = std::make_shared<EvidenceCli>();
  CLI::App* cmd = app.add_subcommand("evidence",
                                     "Bridge-sampling log Z from posterior samples (an "
                                     "independent check of a solver)");
  cmd->add_option("--problem", cli->problem, "The problem's factor-graph file")->required();
  cmd->add_option("--step", cli->step, "Time step K of the problem")->check(CLI::NonNegativeNumber);
  cmd->add_option("--samples", cli->samples,
                  "Posterior samples: a result directory of nsfg solve, .csv, "
                  "or the authors' "
                  "FILE + FILE_ordering (as nsfg eval reads a candidate)")
      ->required();
  cmd->add_option("--proposal", cli->proposal,
                  "Proposal fitted to half the samples: normal or student-t")
      ->capture_default_str();
  cmd->add_option("--dof", cli->dof, "Degrees of freedom of the student-t proposal")
      ->capture_default_str();
  cmd->add_option("--seed", cli->seed, "Seed of the proposal draws")->capture_default_str();
  cmd->add_flag("--json", cli->json, "Print JSON instead of text");
  cmd->add_option("--out", cli->out, "Also write the JSON to this file");
  cmd->callback([cli]() {
    const int code = RunEvidence(*cli);
    if (code != 0) throw CLI::RuntimeError(code);
  });
}

}  // namespace nsfg::cli
