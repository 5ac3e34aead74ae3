#include "solvers/solver.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "problems/factors.h"
#include "problems/math.h"
#include "problems/random.h"
#include "metrics/insertion_index.h"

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
    case NestedSamplerStatus::kConverged: return SolverStatus::kConverged;
    case NestedSamplerStatus::kMaxIterations: return SolverStatus::kMaxIterations;
    case NestedSamplerStatus::kMaxCalls: return SolverStatus::kMaxCalls;
    case NestedSamplerStatus::kTimeLimit: return SolverStatus::kTimeLimit;
    case NestedSamplerStatus::kFailed: return SolverStatus::kFailed;
  }
  return SolverStatus::kFailed;
}

// The dimension above which "auto" switches from rwalk to slice.
constexpr int kAutoSliceDimension = 20;

NestedSamplerOptions NestedOptions(const SolverOptions& options, int dim = 0) {
  NestedSamplerOptions nested = options.nested;
  nested.seed = options.seed;
  nested.threads = options.threads;
  if (options.sampler == "rwalk") nested.method = LrpsMethod::kRwalk;
  if (options.sampler == "slice") nested.method = LrpsMethod::kSlice;
  if (options.sampler == "auto")
    nested.method = dim > kAutoSliceDimension ? LrpsMethod::kSlice : LrpsMethod::kRwalk;
  return nested;
}

// Runs nested sampling on a model with PriorTransform / LogLikelihood.
template <typename Model>
SolverResult RunNested(const Model& model, const SolverOptions& options) {
  NestedSamplerProblem problem;
  problem.dim = model.dimension();
  problem.prior_transform = [&model](const double* u, double* x) { model.PriorTransform(u, x); };
  problem.log_likelihood = [&model](const double* x) { return model.LogLikelihood(x); };
  problem.periodic = model.PeriodicCoordinates();
  const NestedSamplerOptions nested = NestedOptions(options, problem.dim);
  const NestedSamplerResult ns = RunNestedSampler(problem, nested);

  SolverResult r;
  r.status = FromNested(ns.status);
  r.message = ns.message;
  r.seed = options.seed;
  r.samples.layout = model.layout();
  r.samples.samples = ns.equal_weight_x;
  r.weighted.layout = model.layout();
  r.weighted.samples = ns.x;
  r.weighted.log_weights = Eigen::Map<const Eigen::VectorXd>(ns.log_weight.data(),
                                                             static_cast<long>(ns.log_weight.size()));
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
  r.diagnostics["nested_sampling"] = {
      {"nlive", ns.nlive},
      {"sampler", nested.method == LrpsMethod::kRwalk ? "rwalk" : "slice"},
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
      {"calls_per_iteration",
       ns.num_iterations > 0 ? static_cast<double>(ns.num_calls) / ns.num_iterations : 0.0},
  };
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

nlohmann::json BoxJson(const UniformBox& box) {
  return {{"x_min", box.x_min}, {"x_max", box.x_max}, {"y_min", box.y_min}, {"y_max", box.y_max}};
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
    prior["box"] = BoxJson(p.box);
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
  const NsfgModel model(graph, options.target, UnreachedPriorOf(options));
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
      const auto& da = static_cast<const DataAssociationFactor&>(*graph.factors()[i]);
      const Factor& c = da.component(choice[m]);
      // A stand-alone copy of the component (components are owned by the
      // mixture, so they are rebuilt from their parameters).
      const std::string type = c.TypeName();
      const Key& k1 = c.keys()[0];
      const Key& k2 = c.keys()[1];
      FactorPtr f;
      if (const auto* range = dynamic_cast<const RangeFactor*>(&c)) {
        f = std::make_shared<RangeFactor>(range->kind(), k1, k2, range->range(), range->sigma());
      } else if (const auto* between = dynamic_cast<const SE2BetweenFactor*>(&c)) {
        const Pose2& mz = between->measured();
        f = std::make_shared<SE2BetweenFactor>(k1, k2, Eigen::Vector3d(mz.x(), mz.y(), mz.theta()),
                                               between->noise().covariance());
      } else if (const auto* r2 = dynamic_cast<const R2BetweenFactor*>(&c)) {
        f = std::make_shared<R2BetweenFactor>(k1, k2, r2->measured(), "covariance",
                                              r2->noise().covariance());
      } else {
        throw std::invalid_argument("association: unsupported component class " + type);
      }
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
      log_prior += std::log(
          static_cast<const DataAssociationFactor&>(*graph.factors()[mixtures[m]]).weight(choice[m]));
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
    per_combination.push_back({{"choice", choice},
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
  out.message = messages.empty() ? "evidence route over " + std::to_string(total) +
                                       " association combinations"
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

}  // namespace

const char* ToString(SolverStatus status) {
  switch (status) {
    case SolverStatus::kConverged: return "converged";
    case SolverStatus::kMaxIterations: return "max_iterations";
    case SolverStatus::kMaxCalls: return "max_calls";
    case SolverStatus::kTimeLimit: return "time_limit";
    case SolverStatus::kFailed: return "failed";
  }
  return "?";
}

bool IsBudgetStop(SolverStatus status) {
  return status == SolverStatus::kMaxIterations || status == SolverStatus::kMaxCalls ||
         status == SolverStatus::kTimeLimit;
}

void SolverOptions::Validate() const {
  if (solver != "nsfg" && solver != "ns-uniform" && solver != "map-laplace" && solver != "smc" &&
      solver != "nuts")
    throw std::invalid_argument("solver: unknown solver \"" + solver +
                                "\" (expected nsfg, ns-uniform, map-laplace, smc or nuts)");
  if (solver == "map-laplace") map_laplace.Validate();  // map-laplace
  if (solver == "smc") smc.Validate();                  // smc
  if (solver == "nuts") nuts.Validate();                // nuts
  if (sampler != "auto" && sampler != "rwalk" && sampler != "slice")
    throw std::invalid_argument("sampler: expected auto, rwalk or slice, got \"" + sampler + "\"");
  if (threads < 1) throw std::invalid_argument("threads: must be >= 1, got " + std::to_string(threads));
  if (direct_samples < 0)
    throw std::invalid_argument("direct_samples: must be >= 0, got " + std::to_string(direct_samples));
  if (max_association_combinations < 1)
    throw std::invalid_argument("max_association_combinations: must be >= 1");
  if (association == AssociationMode::kEvidence && solver != "nsfg")
    throw std::invalid_argument("association: the evidence route needs solver nsfg");
  if (association == AssociationMode::kEvidence && target != NsfgTarget::kExact)
    throw std::invalid_argument(
        "association: the evidence route needs target exact (evidences of the authors' target "
        "depend on the spanning tree, which changes between hypotheses)");
  if (solver == "ns-uniform" || solver == "smc") {
    if (!(std::isfinite(box.x_min) && std::isfinite(box.x_max) && box.x_min < box.x_max))
      throw std::invalid_argument("box: need finite x bounds with x_min < x_max");
    if (!(std::isfinite(box.y_min) && std::isfinite(box.y_max) && box.y_min < box.y_max))
      throw std::invalid_argument("box: need finite y bounds with y_min < y_max");
  }
  if (solver == "nsfg") UnreachedPriorOf(*this).Validate();
  NestedOptions(*this).Validate();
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

nlohmann::json SolverOptions::ToJson() const {
  nlohmann::json j = {{"solver", solver}, {"seed", seed}, {"threads", threads}};
  auto box_json = [&]() {
    return nlohmann::json{{"x_min", box.x_min}, {"x_max", box.x_max}, {"y_min", box.y_min},
                          {"y_max", box.y_max}};
  };
  if (solver == "map-laplace") {  // map-laplace
    j["map_laplace"] = map_laplace.ToJson();
    return j;
  }
  if (solver == "smc") {  // smc
    j["smc"] = smc.ToJson();
    j["box"] = box_json();
    return j;
  }
  if (solver == "nuts") {  // nuts
    j["nuts"] = nuts.ToJson();
    return j;
  }
  // Nested sampling (nsfg, ns-uniform).
  j.update({
      {"nlive", nested.nlive},
      {"dlogz", nested.dlogz},
      {"max_iterations", nested.max_iterations},
      {"max_calls", nested.max_calls},
      {"time_limit_seconds", nested.time_limit_seconds},
      {"sampler", sampler},
      {"space", LrpsSpaceName(nested.space)},
      {"walks", nested.walks},
      {"slices", nested.slices},
      {"adaptive_work", nested.adaptive_work},
      {"target_correlation", nested.target_correlation},
      {"max_moves", nested.max_moves},
      {"work_factor", nested.work_factor},
      {"enlarge", nested.enlarge},
      {"queue_size", nested.queue_size},
      {"add_live", nested.add_live},
  });
  if (solver == "nsfg") {
    j["target"] = NsfgTargetName(target);
    j["association"] = association == AssociationMode::kMixture ? "mixture" : "evidence";
    j["direct_samples"] = direct_samples;
    if (association == AssociationMode::kEvidence)
      j["max_association_combinations"] = max_association_combinations;
    j["unreached_prior"] = unreached_prior;
    if (unreached_prior == "box") j["box"] = box_json();
    if (unreached_prior == "gaussian") {
      j["unreached_mean"] = {unreached_mean_x, unreached_mean_y};
      j["unreached_sigma"] = unreached_sigma;
    }
  } else {
    j["box"] = box_json();
  }
  return j;
}

std::string SolverResult::BriefReport() const {
  std::ostringstream s;
  s << solver << ": " << ToString(status);
  if (has_evidence) s << ", log Z = " << log_evidence << " +- " << log_evidence_error;
  s << ", " << samples.size() << " samples, " << num_iterations << " iterations, " << num_calls
    << " calls, " << wall_seconds << " s";
  if (!message.empty()) s << " (" << message << ")";
  return s.str();
}

nlohmann::json AssociationWeights(const FactorGraph& graph, const SampleSet& points) {
  nlohmann::json out = nlohmann::json::array();
  if (points.size() == 0) return out;
  const Eigen::VectorXd w = points.NormalizedWeights();
  for (int i = 0; i < graph.num_factors(); ++i) {
    const auto* da = dynamic_cast<const DataAssociationFactor*>(graph.factors()[i].get());
    if (!da) continue;
    const int k = da->num_components();
    std::vector<int> offsets;
    for (const Key& key : da->keys()) offsets.push_back(points.layout.OffsetOf(key));
    std::vector<double> a(k), posterior(k, 0.0);
    std::vector<const double*> ptrs(offsets.size());
    for (int n = 0; n < points.size(); ++n) {
      if (w[n] == 0.0) continue;
      const Eigen::VectorXd row = points.samples.row(n);
      for (std::size_t j = 0; j < offsets.size(); ++j) ptrs[j] = row.data() + offsets[j];
      da->ComponentLogLikelihoods(ptrs.data(), a.data());
      const double norm = LogSumExp(a);
      if (!std::isfinite(norm)) {
        for (int c = 0; c < k; ++c) posterior[c] += w[n] / k;  // 1/K, REFERENCE.md §14.2
        continue;
      }
      for (int c = 0; c < k; ++c) posterior[c] += w[n] * std::exp(a[c] - norm);
    }
    std::vector<double> prior;
    for (int c = 0; c < k; ++c) prior.push_back(da->weight(c));
    out.push_back({{"factor", i},
                   {"observer", da->keys()[0]},
                   {"observed", da->observed()},
                   {"prior", prior},
                   {"posterior", posterior}});
  }
  return out;
}

SolverResult Solve(const FactorGraph& graph, const SolverOptions& options) {
  options.Validate();
  if (graph.num_variables() == 0) throw InputError("the graph has no variables");
  SolverResult r;
  if (options.solver == "map-laplace") {  // map-laplace
    r = SolveMapLaplace(graph, options);
  } else if (options.solver == "smc") {  // smc
    r = SolveSmc(graph, options);
  } else if (options.solver == "nuts") {  // nuts
    r = SolveNuts(graph, options);
  } else if (options.solver == "nsfg") {
    r = options.association == AssociationMode::kEvidence ? SolveNsfgEvidence(graph, options)
                                                          : SolveNsfgMixture(graph, options);
  } else {
    const auto start = std::chrono::steady_clock::now();
    const UniformPriorModel model(graph, options.box);
    r = RunNested(model, options);
    r.wall_seconds = Seconds(start);
    r.diagnostics["box_log_volume"] = options.box.LogVolume(model.layout());
  }
  r.solver = options.solver;
  const SampleSet& points = r.weighted.size() > 0 ? r.weighted : r.samples;
  nlohmann::json weights = AssociationWeights(graph, points);
  if (!weights.empty()) r.diagnostics["association_weights"] = weights;
  return r;
}

}  // namespace nsfg
