// `nsfg solve`: one solver on one problem (optionally one time step).
#include "bench/cli/cli_solve.h"

#include <unistd.h>

#include <cstdio>
#include <iostream>
#include <memory>

#include "bench/cli/cli_common.h"
#include "bench/solve_memory.h"
#include "bench/solve_output.h"
#include "problems/steps.h"
#include "solvers/registry.h"
#include "solvers/solver.h"

namespace nsfg::cli {
namespace {

struct SolveCli {
  std::string path;
  std::string out;
  int step = -1;
  bool quiet = false;
  SolverOptions options;
  // The solvers' flags (solvers/registry.h) and their conversions.
  SolverFlags flags;
};

int RunSolve(SolveCli& cli) {
  SolverOptions& o = cli.options;
  for (const auto& convert : cli.flags.after_parse) convert();
  o.Validate();  // before any work

  const Problem problem = ReadProblemFile(cli.path);
  const StepPlan plan = PlanSteps(problem.graph);
  FactorGraph graph = problem.graph;
  if (cli.step >= 0) {
    if (cli.step >= plan.num_steps())
      throw InputError(cli.path + ": --step " + std::to_string(cli.step) +
                       " is out of range: the file has " + std::to_string(plan.num_steps()) +
                       " step(s), 0.." + std::to_string(plan.num_steps() - 1));
    graph = StepGraph(problem.graph, plan, cli.step);
  }

  CheckSolveMemory(o, graph.dimension());  // before any allocation or output
  const bool tty = isatty(fileno(stderr));
  if (!cli.quiet) {
    o.nested.progress = [tty](const NestedSamplerProgress& p) {
      std::fprintf(stderr, "%siter %lld  calls %lld  log Z %.4f  dlogz %.4g  eff %.1f%%  ell %d%s",
                   tty ? "\r" : "", static_cast<long long>(p.iteration),
                   static_cast<long long>(p.num_calls), p.log_evidence, p.delta_log_evidence,
                   100.0 * p.efficiency, p.num_ellipsoids, tty ? "   " : "\n");
      std::fflush(stderr);
    };
  }
  const SolverResult result = Solve(graph, o);
  if (!cli.quiet && tty) std::fprintf(stderr, "\n");
  if (!cli.quiet && result.diagnostics.contains("prior") && result.diagnostics["prior"]["hybrid"]) {
    // Hybrid NSFG: say which variables left the tree prior and what log Z means.
    const nlohmann::json& prior = result.diagnostics["prior"];
    const nlohmann::json& unreached = prior["unreached_variables"];
    std::string names;
    for (std::size_t k = 0; k < unreached.size() && k < 10; ++k)
      names += (k ? ", " : "") + unreached[k].get<std::string>();
    if (unreached.size() > 10) names += ", ...";
    std::cerr << "nsfg: hybrid prior: " << unreached.size()
              << " variable(s) the spanning tree cannot reach (" << names << ") get the "
              << prior["unreached_prior"]["kind"].get<std::string>() << " prior "
              << (prior["unreached_prior"]["kind"] == "box"
                      ? prior["unreached_prior"]["box"].dump()
                      : "mean " + prior["unreached_prior"]["mean"].dump() + " sigma " +
                            prior["unreached_prior"]["sigma"].dump())
              << "; log Z includes that prior (result.json diagnostics.prior)\n";
  }

  nlohmann::json problem_json = {
      {"file", cli.path},
      {"step", cli.step >= 0 ? nlohmann::json(cli.step) : nlohmann::json(nullptr)},
      {"num_steps", plan.num_steps()},
      {"dimension", graph.dimension()},
      {"num_variables", graph.num_variables()},
      {"num_factors", graph.num_factors()},
  };
  if (problem.metadata.contains("generator")) problem_json["generator"] = problem.metadata;
  WriteSolveOutput(cli.out, result, problem_json, o.ToJson(), /*write_csv=*/true, o.threads);
  if (!cli.quiet) std::cerr << result.BriefReport() << "\n";
  if (result.diagnostics.contains("nested_sampling") &&
      result.diagnostics["nested_sampling"].contains("warnings")) {
    for (const auto& w : result.diagnostics["nested_sampling"]["warnings"])
      std::cerr << "nsfg: warning: " << w.get<std::string>() << "\n";
  }
  std::cout << "wrote " << cli.out << "/result.json (" << ToString(result.status) << ")\n";
  if (result.status == SolverStatus::kFailed) return 3;
  if (IsBudgetStop(result.status)) {
    // Never a silent budget stop: the samples and log Z of an unconverged
    // run are not a posterior.
    std::cerr << "nsfg: not converged: " << result.message
              << "; the samples and log Z are not a converged result (raise the budget: "
                 "--max-calls / --max-iterations / --time-limit; 0 = no limit)\n";
    return kExitUnconverged;
  }
  return 0;
}

}  // namespace

void AddSolveCommand(CLI::App& app) {
  auto cli = std::make_shared<SolveCli>();
  CLI::App* solve = app.add_subcommand(
      "solve", "Solve a factor graph (or one time step) and write result.json and samples");
  solve
      ->add_option("file", cli->path,
                   "Factor-graph file: .fg, g2o or TORO (by suffix, else by content)")
      ->required();
  solve->add_option("--out", cli->out, "Output directory")->required();
  std::string solvers_help = "The solver: " + SolverNamesText() + ":";
  for (const SolverEntry* e : SolverRegistry())
    solvers_help += std::string("\n  ") + e->name + ": " + e->summary;
  solve->add_option("--solver", cli->options.solver, solvers_help)->capture_default_str();
  solve->add_option("--step", cli->step, "Solve time step K (0-based) instead of the whole graph")
      ->check(CLI::NonNegativeNumber);
  // Every solver's flags, in the registry's order (the shared ones first).
  cli->flags.app = solve;
  cli->flags.options = &cli->options;
  AddSolverFlags(&cli->flags);
  solve->add_flag("--quiet", cli->quiet, "No progress output on stderr");
  solve->callback([cli]() {
    const int code = RunSolve(*cli);
    if (code != 0) throw CLI::RuntimeError(code);
  });
}

}  // namespace nsfg::cli
