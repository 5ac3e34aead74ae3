// `nsfg reference`: a certified reference posterior of one graph (or of
// every time step): R independent nested-sampling runs pooled, with the
// certificate of bench/reference.h and its provenance.
#include "bench/cli_reference.h"

#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>

#include "bench/cli_common.h"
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
  std::vector<std::string> samplers = {"rwalk", "slice"};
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
    o.progress = [](const std::string& message) { std::cerr << "nsfg reference: " << message << "\n"; };
  }
  // Graphs without a prior that roots a spanning tree: NS(UnifPr) on the box.
  const Connectivity c = graph.AnalyzeConnectivity();
  if (o.solver.solver == "nsfg" && (!c.has_prior || !c.unanchored.empty())) {
    if (cli.box.empty())
      throw InputError(cli.path + (step >= 0 ? " step " + std::to_string(step) : std::string()) +
                       ": no prior roots an NSFG spanning tree for " +
                       std::to_string(c.unanchored.size()) +
                       " variable(s); give --box xmin,xmax,ymin,ymax to use NS(UnifPr) with "
                       "that box prior");
    o.solver.solver = "ns-uniform";
  }
  Reference ref;
  try {
    ref = BuildReference(graph, o);
  } catch (const InputError& e) {
    // A variable the spanning tree cannot generate (e.g. a sensor with only
    // "unobserved" relations): NS(UnifPr) on the box if one is given.
    if (o.solver.solver != "nsfg") throw;
    if (cli.box.empty())
      throw InputError(std::string(e.what()) +
                       "; give --box xmin,xmax,ymin,ymax to build the reference with NS(UnifPr) "
                       "on that box prior instead");
    if (!cli.quiet)
      std::cerr << "nsfg reference: " << e.what() << "; using NS(UnifPr) on the --box prior\n";
    o.solver.solver = "ns-uniform";
    ref = BuildReference(graph, o);
  }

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

  std::cout << (ref.certified ? "certified" : "NOT CERTIFIED") << ": log Z = "
            << ref.pooled.log_evidence << " +- " << ref.pooled.log_evidence_error << " ("
            << ref.runs.size() << " runs, " << ref.pooled.samples.size() << " samples, "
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
  if (cli.target == "exact") o.solver.target = NsfgTarget::kExact;
  else if (cli.target == "authors") o.solver.target = NsfgTarget::kAuthors;
  else throw std::invalid_argument("--target: expected exact or authors, got \"" + cli.target + "\"");
  if (!cli.box.empty()) {
    if (cli.box.size() != 4) throw std::invalid_argument("--box: expected xmin,xmax,ymin,ymax");
    o.solver.box = UniformBox{cli.box[0], cli.box[1], cli.box[2], cli.box[3]};
  }
  o.samplers = cli.samplers;
  o.c2st = !cli.no_c2st;
  if (cli.all_steps && cli.step >= 0)
    throw std::invalid_argument("--step and --all-steps exclude each other");
  o.Validate();  // before any work

  const Problem problem = LoadProblem(cli.path);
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
    const int code =
        OneReference(cli, problem, graph, k, plan.num_steps(), cli.out + "/step_" + std::to_string(k));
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
  sub->add_option("--samplers", cli->samplers, "Samplers cycled over the runs (rwalk, slice, auto)")
      ->delimiter(',')
      ->capture_default_str();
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
  sub->add_option("--space", cli->space,
                  "LRPS coordinates: gaussian (z = Phi^-1(u), prior N(0, I); the default) or cube "
                  "(the unit hypercube, as dynesty)")
      ->check(CLI::IsMember({"cube", "gaussian"}))
      ->capture_default_str();
  sub->add_option("--walks", cli->options.solver.nested.walks, "rwalk: steps per new point (fixed) or their floor (adaptive)")
      ->capture_default_str();
  sub->add_option("--slices", cli->options.solver.nested.slices,
                  "slice: moves per new point (fixed) or their floor (adaptive); 0 = max(5, dim + 3)")
      ->capture_default_str();
  sub->add_flag_callback("--fixed-work", [cli]() { cli->options.solver.nested.adaptive_work = false; },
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
  sub->add_option("--max-calls", cli->options.solver.nested.max_calls,
                  "Likelihood-call budget per run (0 = no limit)")
      ->capture_default_str();
  sub->add_option("--solver", cli->options.solver.solver,
                  "nsfg, or ns-uniform (box prior; chosen automatically with --box for graphs "
                  "without a root prior)")
      ->capture_default_str();
  sub->add_option("--target", cli->target, "NSFG target: exact or authors")->capture_default_str();
  sub->add_option("--box", cli->box, "NS(UnifPr) box xmin,xmax,ymin,ymax")->delimiter(',');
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
