// `nsfg reference`: a certified reference posterior of one graph (or of
// every time step): R independent nested-sampling runs pooled, with the
// certificate of bench/reference.h and its provenance.
#include "bench/cli/cli_reference.h"

#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>

#include "bench/cli/cli_common.h"
#include "bench/reference.h"
#include "bench/reference_store.h"
#include "bench/solve_output.h"
#include "problems/fg_io.h"
#include "problems/steps.h"

namespace nsfg::cli {
namespace {

struct ReferenceCli {
  std::string path;
  std::string out;
  int step = -1;
  bool all_steps = false;
  std::string target = "exact";
  std::vector<double> box;
  std::vector<double> unreached_mean;
  std::vector<std::string> samplers;  // empty: by dimension (ReferenceOptions)
  bool no_c2st = false;
  bool quiet = false;
  std::string space = LrpsSpaceName(NestedSamplerOptions{}.space);
  ReferenceOptions options;
};

// Builds, writes and reports one reference; returns its exit status.
int OneReference(ReferenceCli& cli, const Problem& problem, const FactorGraph& graph, int step,
                 int num_steps, const std::string& dir) {
  ReferenceOptions o = cli.options;
  if (!cli.quiet) {
    o.progress = [](const std::string& message) {
      std::cerr << "nsfg reference: " << message << "\n";
    };
  }
  // Variables the spanning tree cannot reach (e.g. a sensor with only
  // "unobserved" relations) get the hybrid NSFG prior (--unreached-prior,
  // default the --box); a graph with no root prior at all needs --box (or a
  // Gaussian) and is refused with the reason otherwise.
  Reference ref;
  try {
    ref = BuildReference(graph, o);
  } catch (const InputError& e) {
    throw InputError(cli.path + (step >= 0 ? " step " + std::to_string(step) : std::string()) +
                     ": " + e.what());
  }
  if (!cli.quiet && !ref.runs.empty() && ref.pooled.diagnostics.contains("prior") &&
      ref.pooled.diagnostics["prior"].value("hybrid", false))
    std::cerr << "nsfg reference: hybrid prior: "
              << ref.pooled.diagnostics["prior"]["unreached_variables"].dump()
              << " cannot be reached by the spanning tree and get the "
              << ref.pooled.diagnostics["prior"]["unreached_prior"]["kind"].get<std::string>()
              << " prior\n";

  nlohmann::json problem_json = {
      {"file", cli.path},
      {"step", step >= 0 ? nlohmann::json(step) : nlohmann::json(nullptr)},
      {"num_steps", num_steps},
      {"dimension", graph.dimension()},
      {"num_variables", graph.num_variables()},
      {"num_factors", graph.num_factors()},
      {"graph_sha256", GraphSha256(graph, problem.ground_truth)},
  };
  if (problem.metadata.contains("generator")) problem_json["generator"] = problem.metadata;
  nlohmann::json options_json = o.ToJson();
  WriteReferenceDirectory(dir, ref, problem_json, options_json);

  std::cout << (ref.certified ? "certified" : "NOT CERTIFIED")
            << ": log Z = " << ref.pooled.log_evidence << " +- " << ref.pooled.log_evidence_error
            << " (" << ref.runs.size() << " runs, " << ref.pooled.samples.size() << " samples, "
            << ref.wall_seconds << " s); wrote " << dir << "/certificate.json\n";
  if (ref.pooled.status == SolverStatus::kFailed) {
    std::cerr << "nsfg reference: a run failed: " << ref.pooled.message << "\n";
    return kExitSolverFailed;
  }
  if (!ref.certified) {
    for (const ReferenceCheck& check : ref.checks) {
      if (!check.applicable || check.passed) continue;
      std::cerr << "nsfg reference: check " << check.name << " failed: statistic "
                << check.statistic << " " << check.comparison << " " << check.threshold
                << " is false (" << check.description << ")\n";
    }
    return IsBudgetStop(ref.pooled.status) ? kExitUnconverged : kExitNotCertified;
  }
  return 0;
}

int RunReference(ReferenceCli& cli) {
  ReferenceOptions& o = cli.options;
  o.solver.nested.space = ParseLrpsSpace(cli.space);
  if (cli.target == "exact")
    o.solver.target = NsfgTarget::kExact;
  else if (cli.target == "authors")
    o.solver.target = NsfgTarget::kAuthors;
  else
    throw std::invalid_argument("--target: expected exact or authors, got \"" + cli.target + "\"");
  if (!cli.box.empty()) {
    if (cli.box.size() != 4) throw std::invalid_argument("--box: expected xmin,xmax,ymin,ymax");
    o.solver.box = UniformBox{cli.box[0], cli.box[1], cli.box[2], cli.box[3]};
    o.solver.box_given = true;
  }
  if (!cli.unreached_mean.empty()) {
    if (cli.unreached_mean.size() != 2)
      throw std::invalid_argument("--unreached-mean: expected x,y");
    o.solver.unreached_mean_x = cli.unreached_mean[0];
    o.solver.unreached_mean_y = cli.unreached_mean[1];
  }
  o.samplers = cli.samplers;
  o.c2st = !cli.no_c2st;
  if (cli.all_steps && cli.step >= 0)
    throw std::invalid_argument("--step and --all-steps exclude each other");
  o.Validate();  // before any work

  const Problem problem = ReadProblemFile(cli.path);
  const StepPlan plan = PlanSteps(problem.graph);
  if (cli.step >= plan.num_steps())
    throw InputError(cli.path + ": --step " + std::to_string(cli.step) +
                     " is out of range: the file has " + std::to_string(plan.num_steps()) +
                     " step(s), 0.." + std::to_string(plan.num_steps() - 1));
  if (!cli.all_steps) {
    const FactorGraph graph =
        cli.step >= 0 ? StepGraph(problem.graph, plan, cli.step) : problem.graph;
    return OneReference(cli, problem, graph, cli.step, plan.num_steps(), cli.out);
  }
  int worst = 0;
  for (int k = 0; k < plan.num_steps(); ++k) {
    const FactorGraph graph = StepGraph(problem.graph, plan, k);
    const int code = OneReference(cli, problem, graph, k, plan.num_steps(),
                                  cli.out + "/step_" + std::to_string(k));
    // Failure (3) outranks unconverged (4) and not certified (5) in the
    // combined status only by being reported first; any non-zero stays.
    if (worst == 0 || code == kExitSolverFailed) worst = code == 0 ? worst : code;
  }
  return worst;
}

}  // namespace

void AddReferenceCommand(CLI::App& app) {
  auto cli = std::make_shared<ReferenceCli>();
  CLI::App* sub = app.add_subcommand(
      "reference",
      "Certified reference posterior: R independent nested-sampling runs pooled, with a "
      "certificate of checks (exit 0 only when certified)");
  sub->add_option("file", cli->path, "Factor-graph file (.fg, .g2o or TORO .graph)")->required();
  sub->add_option("--out", cli->out, "Output directory (with --all-steps: DIR/step_K per step)")
      ->required();
  sub->add_option("--step", cli->step, "Time step K (0-based); default the whole graph")
      ->check(CLI::NonNegativeNumber);
  sub->add_flag("--all-steps", cli->all_steps, "One reference per time step");
  sub->add_option("--runs", cli->options.runs, "Independent runs (>= 2 to certify)")
      ->capture_default_str();
  sub->add_option("--samplers", cli->samplers,
                  "Samplers cycled over the runs (rwalk, slice, unif, auto); default rwalk,slice "
                  "up to 20 dimensions, slice above")
      ->delimiter(',');
  sub->add_option("--threads", cli->options.threads, "Worker threads (results do not depend on it)")
      ->capture_default_str();
  sub->add_option("--time-limit", cli->options.time_limit_seconds,
                  "Wall-clock budget in seconds for the whole reference (0 = none); runs stopped "
                  "by it leave the reference uncertified (exit 4)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--seed", cli->options.seed, "Master seed (each run's seed derives from it)")
      ->capture_default_str();
  sub->add_option("--nlive", cli->options.solver.nested.nlive, "Live points per run")
      ->capture_default_str();
  sub->add_option("--dlogz", cli->options.solver.nested.dlogz, "Stopping criterion per run")
      ->capture_default_str();
  sub->add_option(
         "--space", cli->space,
         "LRPS coordinates: auto (nsfg: gaussian, except the unif sampler; ns-uniform: cube "
         "up to 20 dimensions, gaussian above), gaussian "
         "(z = Phi^-1(u), prior N(0, I)) or cube (the unit hypercube, as dynesty)")
      ->check(CLI::IsMember({"auto", "cube", "gaussian"}))
      ->capture_default_str();
  sub->add_option("--walks", cli->options.solver.nested.walks,
                  "rwalk: steps per new point (fixed) or their floor (adaptive)")
      ->capture_default_str();
  sub->add_option(
         "--slices", cli->options.solver.nested.slices,
         "slice: moves per new point (fixed) or their floor (adaptive); 0 = max(5, dim + 3)")
      ->capture_default_str();
  sub->add_flag_callback(
      "--fixed-work", [cli]() { cli->options.solver.nested.adaptive_work = false; },
      "Fixed work per point (exactly --walks / --slices moves) instead of the adaptive "
      "rule (moves from the measured decorrelation, --walks / --slices as the floor)");
  sub->add_option("--work-factor", cli->options.solver.nested.work_factor,
                  "Multiply the moves per new point (e.g. 2 to check that log Z is converged)")
      ->capture_default_str();
  sub->add_option("--target-correlation", cli->options.solver.nested.target_correlation,
                  "Adaptive work: residual correlation of a new point with its start")
      ->capture_default_str();
  sub->add_option("--max-moves", cli->options.solver.nested.max_moves,
                  "Adaptive work: cap on moves per new point (0 = max(floor, 10 (dim + 3)))")
      ->capture_default_str();
  sub->add_option("--mode-jumps", cli->options.solver.nested.mode_jumps,
                  "Mode-jump proposals per walk (0 = none)")
      ->capture_default_str();
  sub->add_option("--max-calls", cli->options.solver.nested.max_calls,
                  "Likelihood-call budget per run (0 = no limit)")
      ->capture_default_str();
  sub->add_option("--solver", cli->options.solver.solver,
                  "nsfg (variables the spanning tree cannot reach get --unreached-prior) or "
                  "ns-uniform (the --box prior on every variable)")
      ->capture_default_str();
  sub->add_option("--target", cli->target, "NSFG target: exact or authors")->capture_default_str();
  sub->add_option("--tree", cli->options.solver.tree,
                  "nsfg: spanning tree: informative, authors or auto (authors for --target "
                  "authors, else informative)")
      ->capture_default_str();
  sub->add_option("--box", cli->box,
                  "Box xmin,xmax,ymin,ymax: NS(UnifPr)'s prior, and nsfg's prior of variables the "
                  "spanning tree cannot reach (needed for a graph with no root prior)")
      ->delimiter(',');
  sub->add_option("--unreached-prior", cli->options.solver.unreached_prior,
                  "nsfg: prior of the variables the spanning tree cannot reach: box, gaussian or "
                  "none (refuse)")
      ->capture_default_str();
  sub->add_option("--unreached-mean", cli->unreached_mean,
                  "nsfg, --unreached-prior gaussian: mean x,y (default 0,0)")
      ->delimiter(',');
  sub->add_option("--unreached-sigma", cli->options.solver.unreached_sigma,
                  "nsfg, --unreached-prior gaussian: standard deviation (> 0)")
      ->capture_default_str();
  sub->add_option("--num-samples", cli->options.num_samples,
                  "Equal-weight samples written (at least; more if the pooled ESS is larger)")
      ->capture_default_str();
  sub->add_option("--alpha", cli->options.alpha, "Level of each statistical check")
      ->capture_default_str();
  sub->add_flag("--no-c2st", cli->no_c2st, "Skip the C2ST check (not applicable then)");
  sub->add_flag("--quiet", cli->quiet, "No progress output on stderr");
  sub->callback([cli]() {
    const int code = RunReference(*cli);
    if (code != 0) throw CLI::RuntimeError(code);
  });
}

}  // namespace nsfg::cli
