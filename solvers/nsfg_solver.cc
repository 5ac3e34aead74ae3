// The nested-sampling solvers "nsfg" (paper Algorithm 1: the spanning-tree
// prior of solvers/tree_split.h, the hybrid prior of unreached variables,
// the evidence route of data association) and "ns-uniform" (NS(UnifPr)):
// adapters of the engine in solvers/nested_sampler.h, with their registry
// entries and nested sampling's options (flags, suite JSON, record).
#include "solvers/nsfg_solver.h"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <stdexcept>

#include "metrics/insertion_index.h"
#include "problems/factors.h"
#include "problems/math.h"
#include "problems/random.h"
#include "solvers/registry.h"

namespace nsfg {
namespace {

// Stream ids of the solver's own generators (the nested sampler uses
// streams below 2^62 for proposals and its reserved ones above).
constexpr std::uint64_t kDirectStream = (1ULL << 63) + 1;
constexpr std::uint64_t kPoolStream = (1ULL << 63) + 2;

double Seconds(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

SolverStatus FromNested(NestedSamplerStatus s) {
  switch (s) {
    case NestedSamplerStatus::kConverged:
      return SolverStatus::kConverged;
    case NestedSamplerStatus::kMaxIterations:
      return SolverStatus::kMaxIterations;
    case NestedSamplerStatus::kMaxCalls:
      return SolverStatus::kMaxCalls;
    case NestedSamplerStatus::kTimeLimit:
      return SolverStatus::kTimeLimit;
    case NestedSamplerStatus::kFailed:
      return SolverStatus::kFailed;
  }
  return SolverStatus::kFailed;
}

// Runs nested sampling on a model with PriorTransform / LogLikelihood.
template <typename Model>
SolverResult RunNested(const Model& model, const SolverOptions& options) {
  NestedSamplerProblem problem;
  problem.dim = model.dimension();
  problem.prior_transform = [&model](const double* u, double* x) { model.PriorTransform(u, x); };
  problem.log_likelihood = [&model](const double* x) { return model.LogLikelihood(x); };
  problem.periodic = model.PeriodicCoordinates();
  // NSFG's Gaussian tree factors take the Gaussian space's latent normals
  // directly (NestedSamplerProblem::normal_coords).
  NestedSamplerOptions nested = NestedOptionsOf(options, problem.dim);
  if constexpr (requires { model.NormalCoordinates(); }) {
    problem.normal_coords = model.NormalCoordinates();
    problem.prior_transform_from_normals = [&model](const double* v, double* x) {
      model.PriorTransformFromNormals(v, x);
    };
    // NSFG samples in the Gaussian space at every dimension unless told
    // otherwise (README, "The LRPS space"): its tree prior is mostly
    // Gaussian factors, which take the latent normals as they are, and on
    // seed1 step 3 the runs need 2.6x (rwalk 1.7x, slice 3.8x) fewer calls
    // than in the cube with the same calibration.
    if (nested.space == LrpsSpace::kAuto && nested.method != LrpsMethod::kUnif)
      nested.space = LrpsSpace::kGaussian;
  }
  const NestedSamplerResult ns = RunNestedSampler(problem, nested);

  SolverResult r;
  r.status = FromNested(ns.status);
  r.message = ns.message;
  r.seed = options.seed;
  r.samples.layout = model.layout();
  r.samples.samples = ns.equal_weight_x;
  r.weighted.layout = model.layout();
  r.weighted.samples = ns.x;
  r.weighted.log_weights = Eigen::Map<const Eigen::VectorXd>(
      ns.log_weight.data(), static_cast<long>(ns.log_weight.size()));
  r.weighted_log_likelihood = ns.log_likelihood;
  r.weighted_log_volume = ns.log_volume;
  r.weighted_thread = ns.thread;
  r.insertion_index = ns.insertion_index;
  r.nlive = ns.nlive;
  r.has_evidence = true;
  r.log_evidence = ns.log_evidence;
  r.log_evidence_error = ns.log_evidence_error;
  r.log_evidence_error_simulated = ns.log_evidence_error_simulated;
  r.information = ns.information;
  r.num_iterations = ns.num_iterations;
  r.num_calls = ns.num_calls;
  r.efficiency = ns.efficiency;
  r.wall_seconds = ns.wall_seconds;
  r.likelihood_seconds = ns.likelihood_seconds;
  r.effective_sample_size = ns.effective_sample_size;
  r.diagnostics["nested_sampling"] = {
      {"nlive", ns.nlive},
      {"sampler", nested.method == LrpsMethod::kRwalk   ? "rwalk"
                  : nested.method == LrpsMethod::kSlice ? "slice"
                                                        : "unif"},
      {"space", LrpsSpaceName(ResolveLrpsSpace(nested.space, model.dimension()))},
      {"num_bound_updates", ns.num_bound_updates},
      {"num_ellipsoids", ns.num_ellipsoids},
      {"final_scale", ns.final_scale},
      {"effective_sample_size", ns.effective_sample_size},
      {"adaptive_work", nested.adaptive_work},
      {"work_factor", nested.work_factor},
      {"final_moves", ns.final_moves},
      {"mean_moves", ns.mean_moves},
      {"lag1_correlation", ns.lag1_correlation},
      {"sweep_logl_correlation", std::isfinite(ns.sweep_logl_correlation)
                                     ? nlohmann::json(ns.sweep_logl_correlation)
                                     : nlohmann::json(nullptr)},
      {"mode_jumps", nested.mode_jumps},
      {"mode_jump_proposals", ns.mode_jump_proposals},
      {"mode_jump_accepts", ns.mode_jump_accepts},
      {"calls_per_iteration",
       ns.num_iterations > 0 ? static_cast<double>(ns.num_calls) / ns.num_iterations : 0.0},
  };
  // Too few live points for the dimension: the walks' metric comes from the
  // live points' covariance, whose eigenvalues spread like (1 +- sqrt(dim /
  // nlive))^2 (Marchenko-Pastur). Measured (README, "Closed form at high
  // dimension"): 150-D linear-Gaussian at nlive 200, log Z +6.8 nats (+10.7
  // sigma); 90-D at nlive 200-250, ~+0.4 nats over 10 runs.
  r.diagnostics["nested_sampling"]["warnings"] = nlohmann::json::array();
  if (ns.nlive < 2 * model.dimension() && nested.method == LrpsMethod::kSlice) {
    r.diagnostics["nested_sampling"]["warnings"].push_back(
        "nlive " + std::to_string(ns.nlive) + " < 2 x dimension " +
        std::to_string(model.dimension()) +
        ": the walks' metric is poorly estimated and log Z can be biased "
        "upwards far beyond its error (150-D at nlive 200: +10.7 sigma); use "
        "nlive >= 2 x dimension");
  }
  // Insertion-index test of the run (Fowlie, Handley & Su 2020): p > 0.01 is
  // expected of a sampler that decorrelates (metrics/insertion_index.h).
  if (ns.nlive >= 2 && !ns.insertion_index.empty()) {
    const InsertionIndexTest t = TestInsertionIndices(ns.insertion_index, ns.nlive);
    r.diagnostics["nested_sampling"]["insertion_index"] = {
        {"num_indices", t.num_indices},
        {"ks_statistic", t.ks_statistic},
        {"p_value", t.p_value},
        {"window", t.window},
        {"num_windows", t.num_windows},
        {"window_p_value", t.window_p_value},
        {"mean_relative_index", t.mean_relative_index},
    };
  }
  return r;
}

nlohmann::json SplitJson(const FactorGraph& graph, const TreeSplit& split) {
  auto describe = [&](int i) {
    const Factor& f = *graph.factors()[i];
    std::string s = std::string(f.TypeName()) + "(";
    for (int k = 0; k < f.num_keys(); ++k) s += (k ? "," : "") + f.keys()[k];
    return s + ")";
  };
  nlohmann::json roots = nlohmann::json::array(), edges = nlohmann::json::array(),
                 likelihood = nlohmann::json::array();
  for (int i : split.roots) roots.push_back(describe(i));
  for (const TreeEdge& e : split.edges) {
    const Factor& f = *graph.factors()[e.factor];
    edges.push_back(f.keys()[1 - e.child] + " -> " + f.keys()[e.child] + " by " +
                    describe(e.factor));
  }
  for (int i : split.likelihood) likelihood.push_back(describe(i));
  return {{"roots", roots}, {"edges", edges}, {"likelihood", likelihood}};
}

// Which variables got which prior (result.json diagnostics["prior"]).
nlohmann::json PriorJson(const FactorGraph& graph, const NsfgModel& model) {
  const TreeSplit& split = model.split();
  std::vector<Key> tree;
  for (const Variable& v : graph.variables())
    if (std::find(split.unreached.begin(), split.unreached.end(), v.key) == split.unreached.end())
      tree.push_back(v.key);
  nlohmann::json j = {{"hybrid", model.IsHybrid()},
                      {"tree_variables", tree},
                      {"unreached_variables", split.unreached}};
  if (!model.IsHybrid()) return j;
  const UnreachedPrior& p = model.unreached_prior();
  nlohmann::json prior = {{"kind", UnreachedPriorKindName(p.kind)}};
  if (p.kind == UnreachedPrior::Kind::kBox) {
    prior["box"] = BoxToJson(p.box);
    prior["log_volume"] = model.UnreachedLogVolume();
  } else {
    prior["mean"] = {p.mean_x, p.mean_y};
    prior["sigma"] = p.sigma;
  }
  prior["headings"] = "uniform on [-pi, pi)";
  j["unreached_prior"] = prior;
  j["evidence"] =
      p.kind == UnreachedPrior::Kind::kBox
          ? "log Z = log of the integral of prod_f f(x) p(x_U) dx, p = the uniform box on the "
            "unreached variables x_U; log Z + log_volume = log of the integral of prod_f f over "
            "x_U in the box, NS(UnifPr)'s log Z + box_log_volume for the same box when the "
            "reached variables' posterior lies inside it"
          : "log Z = log of the integral of prod_f f(x) p(x_U) dx, p = the Gaussian on the "
            "unreached variables x_U; comparable only with evidences under the same prior on x_U";
  return j;
}

SolverResult SolveNsfgMixture(const FactorGraph& graph, const SolverOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const NsfgModel model(graph, options.target, UnreachedPriorOf(options), TreeRuleOf(options));
  SolverResult r;
  if (!model.HasLikelihood()) {
    // The tree prior is the posterior: i.i.d. ancestral samples, log Z = 0.
    const int n = options.direct_samples > 0 ? options.direct_samples : options.nested.nlive;
    Rng rng(options.seed, kDirectStream);
    const int d = model.dimension();
    r.samples.layout = model.layout();
    r.samples.samples.resize(n, d);
    std::vector<double> u(d), x(d);
    for (int i = 0; i < n; ++i) {
      for (double& v : u) v = rng.UniformOpen();
      model.PriorTransform(u.data(), x.data());
      for (int j = 0; j < d; ++j) r.samples.samples(i, j) = x[j];
    }
    r.status = SolverStatus::kConverged;
    r.message = "no likelihood factors: sampled the spanning-tree prior directly";
    r.seed = options.seed;
    r.has_evidence = true;
    r.log_evidence = 0.0;
    r.num_calls = 0;
    r.diagnostics["direct_sampling"] = true;
  } else {
    r = RunNested(model, options);
  }
  r.wall_seconds = Seconds(start);
  r.diagnostics["target"] = NsfgTargetName(options.target);
  r.diagnostics["tree"] = SplitJson(graph, model.split());
  r.diagnostics["tree"]["rule"] = TreeRuleName(model.tree_rule());
  r.diagnostics["prior"] = PriorJson(graph, model);
  return r;
}

// The graph with mixture factor m (index into `mixtures`) replaced by its
// component choice[m], for the evidence route.
FactorGraph WithAssociation(const FactorGraph& graph, const std::vector<int>& mixtures,
                            const std::vector<int>& choice) {
  FactorGraph g;
  for (const Variable& v : graph.variables()) g.AddVariable(v);
  std::size_t m = 0;
  for (int i = 0; i < graph.num_factors(); ++i) {
    if (m < mixtures.size() && mixtures[m] == i) {
      // The component is a stand-alone factor over (observer, V_k), built
      // through the factor-class table like any other (whatever its class).
      const auto& da = static_cast<const DataAssociationFactor&>(*graph.factors()[i]);
      const FactorPtr& f = da.component_ptr(choice[m]);
      g.AddFactor(f);
      ++m;
    } else {
      g.AddFactor(graph.factors()[i]);
    }
  }
  return g;
}

SolverResult SolveNsfgEvidence(const FactorGraph& graph, const SolverOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  std::vector<int> mixtures;
  std::vector<int> sizes;
  double combinations = 1.0;
  for (int i = 0; i < graph.num_factors(); ++i) {
    if (const auto* da = dynamic_cast<const DataAssociationFactor*>(graph.factors()[i].get())) {
      mixtures.push_back(i);
      sizes.push_back(da->num_components());
      combinations *= da->num_components();
    }
  }
  if (mixtures.empty()) return SolveNsfgMixture(graph, options);
  if (combinations > options.max_association_combinations)
    throw InputError("association evidence route: the graph has " +
                     std::to_string(static_cast<long long>(combinations)) +
                     " combinations of hypotheses (" + std::to_string(mixtures.size()) +
                     " mixture factors), more than max_association_combinations = " +
                     std::to_string(options.max_association_combinations) +
                     "; use the mixture mode or raise the limit");
  const int total = static_cast<int>(combinations);
  std::vector<SolverResult> runs;
  std::vector<double> log_weights;  // log Z_i + log p(d_i)
  nlohmann::json per_combination = nlohmann::json::array();
  std::vector<int> choice(mixtures.size(), 0);
  std::int64_t calls = 0, iterations = 0;
  double likelihood_seconds = 0.0;
  SolverStatus worst = SolverStatus::kConverged;
  std::string messages;
  for (int c = 0; c < total; ++c) {
    int rest = c;
    double log_prior = 0.0;
    for (std::size_t m = 0; m < mixtures.size(); ++m) {
      choice[m] = rest % sizes[m];
      rest /= sizes[m];
      log_prior += std::log(static_cast<const DataAssociationFactor&>(*graph.factors()[mixtures[m]])
                                .weight(choice[m]));
    }
    SolverOptions sub = options;
    sub.association = AssociationMode::kMixture;
    sub.seed = options.seed + 0x9E3779B97F4A7C15ULL * static_cast<std::uint64_t>(c + 1);
    const FactorGraph g = WithAssociation(graph, mixtures, choice);
    SolverResult r = SolveNsfgMixture(g, sub);
    if (r.status != SolverStatus::kConverged) {
      worst = r.status;
      messages += "combination " + std::to_string(c) + ": " + r.message + "; ";
    }
    calls += r.num_calls;
    iterations += r.num_iterations;
    likelihood_seconds += r.likelihood_seconds;
    const double lw = log_prior + r.log_evidence;
    log_weights.push_back(lw);
    per_combination.push_back(
        {{"choice", choice},
         {"log_prior", log_prior},
         {"log_evidence", r.log_evidence},
         {"log_evidence_error", r.log_evidence_error},
         {"unreached_variables", r.diagnostics["prior"]["unreached_variables"]},
         {"seed", sub.seed}});
    runs.push_back(std::move(r));
  }
  const double log_z = LogSumExp(log_weights);
  SolverResult out;
  out.seed = options.seed;
  out.status = worst;
  out.message = messages.empty()
                    ? "evidence route over " + std::to_string(total) + " association combinations"
                    : messages;
  out.has_evidence = true;
  out.log_evidence = log_z;
  // Errors of independent runs combine with the posterior combination weights.
  double var = 0.0, var_sim = 0.0;
  for (int c = 0; c < total; ++c) {
    const double w = std::exp(log_weights[c] - log_z);
    var += w * w * runs[c].log_evidence_error * runs[c].log_evidence_error;
    var_sim += w * w * runs[c].log_evidence_error_simulated * runs[c].log_evidence_error_simulated;
    per_combination[c]["posterior_weight"] = w;
  }
  out.log_evidence_error = std::sqrt(var);
  out.log_evidence_error_simulated = std::sqrt(var_sim);
  out.num_calls = calls;
  out.num_iterations = iterations;
  out.likelihood_seconds = likelihood_seconds;
  // Pool: each run's equal-weight samples carry the combination's weight
  // split over its rows; resample as many rows as the largest run has.
  out.samples.layout = graph.MakeLayout();
  std::vector<double> row_log_weights;
  std::vector<std::pair<int, int>> rows;
  int max_rows = 0;
  for (int c = 0; c < total; ++c) {
    const int n = runs[c].samples.size();
    max_rows = std::max(max_rows, n);
    for (int i = 0; i < n; ++i) {
      row_log_weights.push_back(log_weights[c] - std::log(static_cast<double>(n)));
      rows.emplace_back(c, i);
    }
  }
  Rng rng(options.seed, kPoolStream);
  std::vector<int> picked = SystematicResample(row_log_weights, max_rows, &rng);
  for (int i = static_cast<int>(picked.size()) - 1; i > 0; --i)
    std::swap(picked[i], picked[rng.UniformInt(static_cast<std::uint64_t>(i) + 1)]);
  out.samples.samples.resize(static_cast<long>(picked.size()), out.samples.layout.dimension());
  for (std::size_t i = 0; i < picked.size(); ++i) {
    const auto [c, row] = rows[picked[i]];
    out.samples.samples.row(static_cast<long>(i)) = runs[c].samples.samples.row(row);
  }
  out.wall_seconds = Seconds(start);
  out.diagnostics["target"] = NsfgTargetName(options.target);
  out.diagnostics["association_mode"] = "evidence";
  out.diagnostics["combinations"] = per_combination;
  return out;
}

SolverResult SolveNsfg(const FactorGraph& graph, const SolverOptions& options) {
  return options.association == AssociationMode::kEvidence ? SolveNsfgEvidence(graph, options)
                                                           : SolveNsfgMixture(graph, options);
}

// NS(UnifPr): every factor in the likelihood, the uniform box prior.
SolverResult SolveNsUniform(const FactorGraph& graph, const SolverOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const UniformPriorModel model(graph, options.box);
  SolverResult r = RunNested(model, options);
  r.wall_seconds = Seconds(start);
  r.diagnostics["box_log_volume"] = options.box.LogVolume(model.layout());
  return r;
}

// Nested sampling's options (nsfg and ns-uniform), suite JSON and record.
void NestedSamplingFromJson(JsonFields* f, SolverOptions* o) {
  NestedSamplerOptions& n = o->nested;
  f->Int("nlive", &n.nlive);
  f->Double("dlogz", &n.dlogz);
  f->Int64("max_iterations", &n.max_iterations);
  f->Int64("max_calls", &n.max_calls);
  f->String("sampler", &o->sampler);
  std::string space = LrpsSpaceName(n.space);
  f->String("space", &space);
  try {
    n.space = ParseLrpsSpace(space);
  } catch (const std::invalid_argument& e) {
    throw InputError(f->Where("space") + ": " + e.what());
  }
  f->Int("walks", &n.walks);
  f->Int("slices", &n.slices);
  f->Bool("slice_step_out", &n.slice_step_out);
  f->Bool("sweep_basis_per_batch", &n.sweep_basis_per_batch);
  f->Bool("adaptive_work", &n.adaptive_work);
  f->Double("target_correlation", &n.target_correlation);
  f->Int("max_moves", &n.max_moves);
  f->Double("work_factor", &n.work_factor);
  f->Int("mode_jumps", &n.mode_jumps);
  f->Double("enlarge", &n.enlarge);
  f->Int("queue_size", &n.queue_size);
  f->Bool("add_live", &n.add_live);
}

void NestedSamplingToJson(const SolverOptions& o, nlohmann::json* j) {
  const NestedSamplerOptions& n = o.nested;
  j->update({
      {"nlive", n.nlive},
      {"dlogz", n.dlogz},
      {"max_iterations", n.max_iterations},
      {"max_calls", n.max_calls},
      {"time_limit_seconds", n.time_limit_seconds},
      {"sampler", o.sampler},
      {"space", LrpsSpaceName(n.space)},
      {"walks", n.walks},
      {"slices", n.slices},
      {"slice_step_out", n.slice_step_out},
      {"sweep_basis_per_batch", n.sweep_basis_per_batch},
      {"adaptive_work", n.adaptive_work},
      {"target_correlation", n.target_correlation},
      {"max_moves", n.max_moves},
      {"work_factor", n.work_factor},
      {"mode_jumps", n.mode_jumps},
      {"enlarge", n.enlarge},
      {"queue_size", n.queue_size},
      {"add_live", n.add_live},
  });
}

void AddNestedSamplingFlags(SolverFlags* flags) {
  CLI::App* app = flags->app;
  SolverOptions* o = flags->options;
  NestedSamplerOptions& n = o->nested;
  app->add_option("--nlive", n.nlive, "Live points")->capture_default_str();
  app->add_option("--dlogz", n.dlogz, "Stopping criterion on remaining log Z")
      ->capture_default_str();
  app->add_option(
         "--sampler", o->sampler,
         "LRPS: auto (rwalk up to 20 dimensions, slice above), rwalk, slice or unif (uniform "
         "draws from the bound, for multi-modal graphs below ~10 dimensions)")
      ->capture_default_str();
  auto space = std::make_shared<std::string>(LrpsSpaceName(n.space));
  app->add_option(
         "--space", *space,
         "LRPS coordinates: auto (nsfg: gaussian, except the unif sampler; ns-uniform: cube "
         "up to 20 dimensions, gaussian above), gaussian "
         "(z = Phi^-1(u), prior N(0, I)) or cube (the unit hypercube, as dynesty)")
      ->check(CLI::IsMember({"auto", "cube", "gaussian"}))
      ->capture_default_str();
  flags->after_parse.push_back([space, &n]() { n.space = ParseLrpsSpace(*space); });
  app->add_option("--walks", n.walks,
                  "rwalk: steps per new point (fixed) or their floor (adaptive)")
      ->capture_default_str();
  app->add_option("--slices", n.slices,
                  "slice: moves per new point (fixed) or their floor (adaptive); "
                  "0 = max(5, dim + 3)")
      ->capture_default_str();
  app->add_flag_callback(
      "--slice-step-out", [&n]() { n.slice_step_out = true; },
      "slice: step the window's ends out until outside the slice (dynesty's "
      "rslice, ~3-4 calls per move) instead of only shrinking it (~1.3-2)");
  app->add_flag_callback(
      "--sweep-basis-per-walk", [&n]() { n.sweep_basis_per_batch = false; },
      "slice: every walk draws and orthonormalises its own sweep directions (O(dim^3) per "
      "walk, the rule before) instead of reflecting one Haar basis per batch");
  app->add_flag_callback(
      "--fixed-work", [&n]() { n.adaptive_work = false; },
      "Fixed work per point (exactly --walks / --slices moves) instead of the "
      "adaptive rule (moves from the measured decorrelation, --walks / --slices "
      "as the floor)");
  app->add_option("--work-factor", n.work_factor,
                  "Multiply the moves per new point (e.g. 2 to check that log Z is converged)")
      ->capture_default_str();
  app->add_option("--target-correlation", n.target_correlation,
                  "Adaptive work: residual correlation of a new point with its start")
      ->capture_default_str();
  app->add_option("--max-moves", n.max_moves,
                  "Adaptive work: cap on moves per new point (0 = max(floor, 10 (dim + 3)))")
      ->capture_default_str();
  app->add_option("--mode-jumps", n.mode_jumps,
                  "rwalk/slice: mode-jump proposals per walk (from one ellipsoid of the bound to "
                  "another; they move new points between modes by constrained prior mass, not "
                  "by live points); 0 = none")
      ->capture_default_str();
  app->add_option("--queue-size", n.queue_size,
                  "Proposals per batch (results depend on it, not on --threads)")
      ->capture_default_str();
  app->add_option("--max-iterations", n.max_iterations,
                  "Iteration budget (0 = no limit); a run stopped by it exits with status 4")
      ->capture_default_str();
  app->add_option("--max-calls", n.max_calls,
                  "Likelihood-call budget (0 = no limit); a run stopped by it exits with status 4")
      ->capture_default_str();
  app->add_option("--time-limit", n.time_limit_seconds,
                  "Wall-clock budget in seconds for nested sampling (0 = no limit); a run "
                  "stopped by it exits with status 4")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  app->add_flag("--profile", n.measure_likelihood_time,
                "Measure the time spent inside factor evaluation (likelihood_seconds)");
}

// --- nsfg ---

void NsfgFromJson(JsonFields* f, SolverOptions* o) {
  NestedSamplingFromJson(f, o);
  std::string target = NsfgTargetName(o->target);
  std::string association = AssociationModeName(o->association);
  f->String("target", &target);
  f->String("association", &association);
  try {
    o->target = ParseNsfgTarget(target);
  } catch (const std::invalid_argument& e) {
    throw InputError(f->Where("target") + ": " + e.what());
  }
  try {
    o->association = ParseAssociationMode(association);
  } catch (const std::invalid_argument& e) {
    throw InputError(f->Where("association") + ": " + e.what());
  }
  f->String("tree", &o->tree);
  f->Int("direct_samples", &o->direct_samples);
  f->Int("max_association_combinations", &o->max_association_combinations);
  // Hybrid NSFG: the prior of the variables the spanning tree cannot reach.
  f->String("unreached_prior", &o->unreached_prior);
  std::vector<double> mean;
  f->Numbers("unreached_mean", 2, "2 numbers [x, y]", &mean);
  if (!mean.empty()) {
    o->unreached_mean_x = mean[0];
    o->unreached_mean_y = mean[1];
  }
  f->Double("unreached_sigma", &o->unreached_sigma);
}

void NsfgToJson(const SolverOptions& o, nlohmann::json* j) {
  NestedSamplingToJson(o, j);
  (*j)["target"] = NsfgTargetName(o.target);
  (*j)["association"] = AssociationModeName(o.association);
  (*j)["tree"] = o.tree;
  (*j)["direct_samples"] = o.direct_samples;
  if (o.association == AssociationMode::kEvidence)
    (*j)["max_association_combinations"] = o.max_association_combinations;
  (*j)["unreached_prior"] = o.unreached_prior;
  if (o.unreached_prior == "box") (*j)["box"] = BoxToJson(o.box);
  if (o.unreached_prior == "gaussian") {
    (*j)["unreached_mean"] = {o.unreached_mean_x, o.unreached_mean_y};
    (*j)["unreached_sigma"] = o.unreached_sigma;
  }
}

void NsfgValidate(const SolverOptions& o) {
  if (o.association == AssociationMode::kEvidence && o.target != NsfgTarget::kExact)
    throw std::invalid_argument(
        "association: the evidence route needs target exact (evidences of the authors' target "
        "depend on the spanning tree, which changes between hypotheses)");
  UnreachedPriorOf(o).Validate();
  if (o.tree != "auto") ParseTreeRule(o.tree);
}

void AddNsfgFlags(SolverFlags* flags) {
  AddNestedSamplingFlags(flags);
  CLI::App* app = flags->app;
  SolverOptions* o = flags->options;
  auto target = std::make_shared<std::string>(NsfgTargetName(o->target));
  app->add_option("--target", *target,
                  "NSFG target: exact (the factor-graph posterior) or authors (uncorrected)")
      ->capture_default_str();
  auto association = std::make_shared<std::string>(AssociationModeName(o->association));
  app->add_option("--association", *association,
                  "Data association: mixture (sum-mixture in the likelihood) or evidence "
                  "(one run per hypothesis combination, weighted by evidence)")
      ->capture_default_str();
  flags->after_parse.push_back([target, association, o]() {
    try {
      o->target = ParseNsfgTarget(*target);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(std::string("--target: ") + e.what());
    }
    try {
      o->association = ParseAssociationMode(*association);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(std::string("--association: ") + e.what());
    }
  });
  app->add_option("--tree", o->tree,
                  "nsfg: spanning tree: informative (Gaussian edges first, a range ring only "
                  "where none reaches), authors (Algorithm 1's queue order) or auto (authors "
                  "for --target authors, else informative)")
      ->capture_default_str();
  app->add_option("--max-combinations", o->max_association_combinations,
                  "Evidence route: refuse above this many combinations")
      ->capture_default_str();
  // Hybrid NSFG (solvers/tree_split.h UnreachedPrior).
  app->add_option("--unreached-prior", o->unreached_prior,
                  "nsfg: prior of the variables the spanning tree cannot reach: box (uniform in "
                  "--box), gaussian (--unreached-mean, --unreached-sigma) or none (refuse)")
      ->capture_default_str();
  auto mean = std::make_shared<std::vector<double>>();
  app->add_option("--unreached-mean", *mean,
                  "nsfg, --unreached-prior gaussian: mean x,y of every unreached position "
                  "(default 0,0)")
      ->delimiter(',');
  flags->after_parse.push_back([mean, o]() {
    if (mean->empty()) return;
    if (mean->size() != 2) throw std::invalid_argument("--unreached-mean: expected x,y");
    o->unreached_mean_x = (*mean)[0];
    o->unreached_mean_y = (*mean)[1];
  });
  app->add_option("--unreached-sigma", o->unreached_sigma,
                  "nsfg, --unreached-prior gaussian: standard deviation of x and y (> 0)")
      ->capture_default_str();
}

// --- ns-uniform (nested sampling's flags and fields are the nsfg entry's) ---

void NsUniformToJson(const SolverOptions& o, nlohmann::json* j) {
  NestedSamplingToJson(o, j);
  (*j)["box"] = BoxToJson(o.box);
}

void NsUniformValidate(const SolverOptions& o) { ValidateSolverBox(o.box); }

}  // namespace

NestedSamplerOptions NestedOptionsOf(const SolverOptions& options, int dim) {
  NestedSamplerOptions nested = options.nested;
  nested.seed = options.seed;
  nested.threads = options.threads;
  switch (ParseSamplerChoice(options.sampler)) {
    case SamplerChoice::kRwalk:
      nested.method = LrpsMethod::kRwalk;
      break;
    case SamplerChoice::kSlice:
      nested.method = LrpsMethod::kSlice;
      break;
    case SamplerChoice::kUnif:
      nested.method = LrpsMethod::kUnif;
      break;
    case SamplerChoice::kAuto:
      nested.method = dim > kAutoSliceDimension ? LrpsMethod::kSlice : LrpsMethod::kRwalk;
      break;
  }
  return nested;
}

TreeRule TreeRuleOf(const SolverOptions& options) {
  if (options.tree == "auto")
    return options.target == NsfgTarget::kAuthors ? TreeRule::kAuthors : TreeRule::kInformative;
  return ParseTreeRule(options.tree);
}

UnreachedPrior UnreachedPriorOf(const SolverOptions& options) {
  UnreachedPrior p;
  p.kind = ParseUnreachedPriorKind(options.unreached_prior);
  p.box = options.box;
  p.mean_x = options.unreached_mean_x;
  p.mean_y = options.unreached_mean_y;
  p.sigma = options.unreached_sigma;
  p.allow_no_tree = (p.kind == UnreachedPrior::Kind::kBox && options.box_given) ||
                    p.kind == UnreachedPrior::Kind::kGaussian;
  return p;
}

const SolverEntry& NsfgSolverEntry() {
  static const SolverEntry entry{
      "nsfg",
      "nested sampling for factor graphs: the spanning-tree prior, the other factors as the "
      "likelihood (paper Algorithm 1; hybrid prior for variables the tree cannot reach)",
      &NsfgFromJson,
      &NsfgToJson,
      &NsfgValidate,
      &AddNsfgFlags,
      &SolveNsfg};
  return entry;
}

const SolverEntry& NsUniformSolverEntry() {
  static const SolverEntry entry{
      "ns-uniform",
      "NS(UnifPr): nested sampling with a uniform --box prior, every factor in the likelihood",
      nullptr,
      &NsUniformToJson,
      &NsUniformValidate,
      nullptr,
      &SolveNsUniform};
  return entry;
}

}  // namespace nsfg
