// `nsfg solve`: one solver on one problem (optionally one time step).
#include "bench/cli_solve.h"

#include <unistd.h>

#include <cstdio>
#include <iostream>
#include <memory>

#include "bench/cli_common.h"
#include "bench/solve_memory.h"
#include "bench/solve_output.h"
#include "problems/steps.h"
#include "solvers/solver.h"

namespace nsfg::cli {
namespace {

struct SolveCli {
  std::string path;
  std::string out;
  int step = -1;
  std::string target = "exact";
  std::string association = "mixture";
  std::vector<double> box;
  std::vector<double> unreached_mean;
  std::string init;  // map-laplace / nuts initialisation ("" = the solver's default)
  bool quiet = false;
  std::string space = LrpsSpaceName(NestedSamplerOptions{}.space);
  SolverOptions options;
};

int RunSolve(SolveCli& cli) {
  cli.options.nested.space = ParseLrpsSpace(cli.space);
  SolverOptions& o = cli.options;
  if (cli.target == "exact") o.target = NsfgTarget::kExact;
  else if (cli.target == "authors") o.target = NsfgTarget::kAuthors;
  else throw std::invalid_argument("--target: expected exact or authors, got \"" + cli.target + "\"");
  if (cli.association == "mixture") o.association = AssociationMode::kMixture;
  else if (cli.association == "evidence") o.association = AssociationMode::kEvidence;
  else
    throw std::invalid_argument("--association: expected mixture or evidence, got \"" +
                                cli.association + "\"");
  if (!cli.box.empty()) {
    if (cli.box.size() != 4) throw std::invalid_argument("--box: expected xmin,xmax,ymin,ymax");
    o.box = UniformBox{cli.box[0], cli.box[1], cli.box[2], cli.box[3]};
    o.box_given = true;
  }
  if (!cli.unreached_mean.empty()) {
    if (cli.unreached_mean.size() != 2) throw std::invalid_argument("--unreached-mean: expected x,y");
    o.unreached_mean_x = cli.unreached_mean[0];
    o.unreached_mean_y = cli.unreached_mean[1];
  }
  if (!cli.init.empty()) {
    o.map_laplace.init = cli.init;
    o.nuts.init = cli.init;
  }
  o.Validate();  // before any work

  const Problem problem = LoadProblem(cli.path);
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
  WriteSolveOutput(cli.out, result, problem_json, o.ToJson());
  if (!cli.quiet) std::cerr << result.BriefReport() << "\n";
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
  solve->add_option("file", cli->path, "Factor-graph file (.fg, .g2o or TORO .graph)")->required();
  solve->add_option("--out", cli->out, "Output directory")->required();
  solve->add_option("--solver", cli->options.solver, "nsfg, ns-uniform, map-laplace, smc or nuts")
      ->capture_default_str();
  solve->add_option("--step", cli->step, "Solve time step K (0-based) instead of the whole graph")
      ->check(CLI::NonNegativeNumber);
  solve->add_option("--seed", cli->options.seed, "Master seed")->capture_default_str();
  solve->add_option("--threads", cli->options.threads, "Worker threads (results do not depend on it)")
      ->capture_default_str();
  solve->add_option("--nlive", cli->options.nested.nlive, "Live points")->capture_default_str();
  solve->add_option("--dlogz", cli->options.nested.dlogz, "Stopping criterion on remaining log Z")
      ->capture_default_str();
  solve->add_option("--sampler", cli->options.sampler,
                    "LRPS: auto (rwalk up to 20 dimensions, slice above), rwalk or slice")
      ->capture_default_str();
  solve->add_option("--space", cli->space,
                    "LRPS coordinates: auto (cube up to 20 dimensions, gaussian above), gaussian "
                    "(z = Phi^-1(u), prior N(0, I)) or cube (the unit hypercube, as dynesty)")
      ->check(CLI::IsMember({"auto", "cube", "gaussian"}))
      ->capture_default_str();
  solve->add_option("--walks", cli->options.nested.walks, "rwalk: steps per new point (fixed) or their floor (adaptive)")
      ->capture_default_str();
  solve->add_option("--slices", cli->options.nested.slices,
                    "slice: moves per new point (fixed) or their floor (adaptive); 0 = max(5, dim + 3)")
      ->capture_default_str();
  solve->add_flag_callback("--fixed-work", [cli]() { cli->options.nested.adaptive_work = false; },
                    "Fixed work per point (exactly --walks / --slices moves) instead of the adaptive "
                    "rule (moves from the measured decorrelation, --walks / --slices as the floor)");
  solve->add_option("--work-factor", cli->options.nested.work_factor,
                    "Multiply the moves per new point (e.g. 2 to check that log Z is converged)")
      ->capture_default_str();
  solve->add_option("--target-correlation", cli->options.nested.target_correlation,
                    "Adaptive work: residual correlation of a new point with its start")
      ->capture_default_str();
  solve->add_option("--max-moves", cli->options.nested.max_moves,
                    "Adaptive work: cap on moves per new point (0 = max(floor, 10 (dim + 3)))")
      ->capture_default_str();
  solve->add_option("--queue-size", cli->options.nested.queue_size,
                    "Proposals per batch (results depend on it, not on --threads)")
      ->capture_default_str();
  solve->add_option("--max-iterations", cli->options.nested.max_iterations,
                    "Iteration budget (0 = no limit); a run stopped by it exits with status 4")
      ->capture_default_str();
  solve->add_option("--max-calls", cli->options.nested.max_calls,
                    "Likelihood-call budget (0 = no limit); a run stopped by it exits with status 4")
      ->capture_default_str();
  solve->add_option("--time-limit", cli->options.nested.time_limit_seconds,
                    "Wall-clock budget in seconds for nested sampling (0 = no limit); a run "
                    "stopped by it exits with status 4")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  solve->add_option("--target", cli->target,
                    "NSFG target: exact (the factor-graph posterior) or authors (uncorrected)")
      ->capture_default_str();
  solve->add_option("--association", cli->association,
                    "Data association: mixture (sum-mixture in the likelihood) or evidence "
                    "(one run per hypothesis combination, weighted by evidence)")
      ->capture_default_str();
  solve->add_option("--max-combinations", cli->options.max_association_combinations,
                    "Evidence route: refuse above this many combinations")
      ->capture_default_str();
  solve->add_option("--box", cli->box,
                    "ns-uniform / smc / --init box / nsfg's prior of variables the spanning tree "
                    "cannot reach: box xmin,xmax,ymin,ymax (default -100,250,-100,250)")
      ->delimiter(',');
  // Hybrid NSFG (solvers/tree_split.h UnreachedPrior).
  solve->add_option("--unreached-prior", cli->options.unreached_prior,
                    "nsfg: prior of the variables the spanning tree cannot reach: box (uniform in "
                    "--box), gaussian (--unreached-mean, --unreached-sigma) or none (refuse)")
      ->capture_default_str();
  solve->add_option("--unreached-mean", cli->unreached_mean,
                    "nsfg, --unreached-prior gaussian: mean x,y of every unreached position (default 0,0)")
      ->delimiter(',');
  solve->add_option("--unreached-sigma", cli->options.unreached_sigma,
                    "nsfg, --unreached-prior gaussian: standard deviation of x and y (> 0)")
      ->capture_default_str();
  // map-laplace (solvers/map_laplace.h).
  solve->add_option("--init", cli->init,
                    "map-laplace / nuts: initialisation, dead-reckoning, tree-prior or box (uniform in --box) "
                    "(default: dead-reckoning for map-laplace, tree-prior for nuts)");
  solve->add_option("--num-starts", cli->options.map_laplace.num_starts,
                    "map-laplace: LM starts (extra starts are seeded tree-prior draws)")
      ->capture_default_str();
  solve->add_option("--num-samples", cli->options.map_laplace.num_samples,
                    "map-laplace: Laplace samples drawn")
      ->capture_default_str();
  // smc (solvers/smc.h).
  solve->add_option("--num-particles", cli->options.smc.num_particles, "smc: particles")
      ->capture_default_str();
  solve->add_option("--ess-fraction", cli->options.smc.ess_fraction,
                    "smc: target ESS of each stage's incremental weights, as a fraction of N")
      ->capture_default_str();
  // nuts (solvers/nuts.h).
  solve->add_option("--chains", cli->options.nuts.chains,
                    "nuts: chains (run min(chains, threads) at a time; the paper ran 12)")
      ->capture_default_str();
  solve->add_option("--tune", cli->options.nuts.tune, "nuts: warm-up iterations per chain")
      ->capture_default_str();
  solve->add_option("--draws", cli->options.nuts.draws, "nuts: kept draws per chain")
      ->capture_default_str();
  solve->add_option("--target-accept", cli->options.nuts.target_accept,
                    "nuts: dual-averaging target acceptance statistic")
      ->capture_default_str();
  solve->add_option("--max-tree-depth", cli->options.nuts.max_tree_depth,
                    "nuts: at most 2^depth leapfrog steps per draw")
      ->capture_default_str();
  solve->add_flag("--quiet", cli->quiet, "No progress output on stderr");
  solve->add_flag("--profile", cli->options.nested.measure_likelihood_time,
                  "Measure the time spent inside factor evaluation (likelihood_seconds)");
  solve->callback([cli]() {
    const int code = RunSolve(*cli);
    if (code != 0) throw CLI::RuntimeError(code);
  });
}

}  // namespace nsfg::cli
