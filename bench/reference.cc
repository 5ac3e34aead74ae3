#include "bench/reference.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <memory>
#include <mutex>
#include <numeric>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "bench/parallel_tasks.h"
#include "bench/sample_metrics.h"
#include "metrics/association.h"
#include "metrics/c2st.h"
#include "metrics/distances.h"
#include "metrics/insertion_index.h"
#include "problems/math.h"
#include "problems/random.h"
#include "solvers/bridge_sampling.h"
#include "solvers/ns_runs.h"

namespace nsfg {
namespace {

// Stream ids of the reference's own generators.
constexpr std::uint64_t kRunSeedStream = 0x5EED0000ULL;
constexpr std::uint64_t kBootstrapStream = 0xB0075000ULL;
constexpr std::uint64_t kPoolStream = 0x9001ULL;
constexpr std::uint64_t kC2stStream = 0xC257ULL;
// Bootstrap replicates of the marginal CDFs (effective sizes for KS).
constexpr int kCdfReplicates = 60;

double Seconds(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

std::string Format(double v, int precision = 4) {
  std::ostringstream os;
  os.precision(precision);
  os << v;
  return os.str();
}

NsThreadedRun ThreadedRun(const SolverResult& r) {
  NsThreadedRun run;
  run.Append(r.weighted_log_likelihood, r.weighted_thread, r.nlive);
  return run;
}

// The weighted points of `runs[i]` for i in `which`, merged (weights of the
// merged run).
SampleSet MergedPoints(const std::vector<SolverResult>& runs, const std::vector<int>& which,
                       NsRunWeights* weights_out = nullptr) {
  NsThreadedRun merged;
  int rows = 0;
  for (int i : which) {
    merged.Append(runs[i].weighted_log_likelihood, runs[i].weighted_thread, runs[i].nlive);
    rows += runs[i].weighted.size();
  }
  const NsRunWeights w = ComputeRunWeights(merged);
  SampleSet s;
  s.layout = runs[which[0]].weighted.layout;
  s.samples.resize(rows, s.layout.dimension());
  int row = 0;
  for (int i : which) {
    s.samples.middleRows(row, runs[i].weighted.size()) = runs[i].weighted.samples;
    row += runs[i].weighted.size();
  }
  s.log_weights = Eigen::Map<const Eigen::VectorXd>(w.log_weight.data(), rows);
  if (weights_out) *weights_out = w;
  return s;
}

// A run's (or merged runs') weighted marginal CDFs at the pooled quartiles
// and the bootstrap variance of each (threads resampled): the bootstrap
// carries the nested sampling noise of how much mass each region gets,
// which Kish's weight count does not see.
struct CdfAtCuts {
  Eigen::MatrixXd f;    // d x nq: F_c(cut q)
  Eigen::MatrixXd var;  // d x nq: bootstrap variance of F_c(cut q)
  double kish = 0.0;    // Kish size of the weights
};

CdfAtCuts BootstrapCdfAtCuts(const NsThreadedRun& run, const SampleSet& points,
                             const Eigen::MatrixXd& cuts, int replicates, std::uint64_t seed) {
  const Eigen::VectorXd w = points.NormalizedWeights();
  const int d = static_cast<int>(points.samples.cols());
  const int nq = static_cast<int>(cuts.rows());
  const int n = points.size();
  // bin(k, c): how many of column c's cuts lie below the value of the k-th
  // point in death order, so F(q) is the mass of the bins 0..q.
  const std::vector<int> order = DeathOrder(run);
  std::vector<std::uint8_t> bin(static_cast<std::size_t>(n) * d);
  for (int k = 0; k < n; ++k) {
    for (int c = 0; c < d; ++c) {
      const double x = points.samples(order[k], c);
      const double v = points.layout.IsCircularCoordinate(c) ? WrapAngle(x) : x;
      int j = 0;
      while (j < nq && v > cuts(j, c)) ++j;
      bin[static_cast<std::size_t>(k) * d + c] = static_cast<std::uint8_t>(j);
    }
  }
  const int nbins = nq + 1;
  std::vector<double> mass(static_cast<std::size_t>(d) * nbins);
  auto cdf = [&](const auto& weight_of, double* f) {  // f: d nq values
    std::fill(mass.begin(), mass.end(), 0.0);
    for (int k = 0; k < n; ++k) {
      const double wk = weight_of(k);
      const std::uint8_t* bk = &bin[static_cast<std::size_t>(k) * d];
      for (int c = 0; c < d; ++c) mass[c * nbins + bk[c]] += wk;
    }
    for (int c = 0; c < d; ++c) {
      double cum = 0.0;
      for (int q = 0; q < nq; ++q) f[c * nq + q] = cum += mass[c * nbins + q];
    }
  };
  Eigen::MatrixXd f_boot(replicates, d * nq);
  Eigen::RowVectorXd f(d * nq);
  cdf([&](int k) { return w[order[k]]; }, f.data());
  std::vector<double> row(d * nq);
  ForEachBootstrapWeights(run, replicates, seed, [&](int b, const std::vector<double>& weights) {
    cdf([&](int k) { return weights[k]; }, row.data());
    f_boot.row(b) = Eigen::Map<const Eigen::RowVectorXd>(row.data(), d * nq);
  });
  CdfAtCuts out;
  out.f.resize(d, nq);
  out.var.resize(d, nq);
  out.kish = points.EffectiveSampleSize();
  for (int c = 0; c < d; ++c) {
    for (int q = 0; q < nq; ++q) {
      const int k = c * nq + q;
      const double mean = f_boot.col(k).mean();
      out.f(c, q) = f[k];
      out.var(c, q) = std::max(
          (f_boot.col(k).array() - mean).square().sum() / std::max(replicates - 1, 1), 1e-300);
    }
  }
  return out;
}

// single[r] = the weighted points of run r, others[r] = those of the other
// runs merged.
void EachRunAndTheOthers(const std::vector<SolverResult>& runs, int threads,
                         std::vector<SampleSet>* single, std::vector<SampleSet>* others) {
  const int num_runs = static_cast<int>(runs.size());
  single->assign(num_runs, SampleSet{});
  others->assign(num_runs, SampleSet{});
  ParallelTasks(2 * num_runs, threads, [&](int t) {
    const int r = t / 2;
    if (t % 2 == 0) {
      (*single)[r] = MergedPoints(runs, {r});
      return;
    }
    std::vector<int> rest;
    for (int q = 0; q < num_runs; ++q)
      if (q != r) rest.push_back(q);
    (*others)[r] = MergedPoints(runs, rest);
  });
}

// Per column, the effective sample size of a weighted marginal CDF: min
// over the cuts of F (1 - F) / (inflation x bootstrap variance), at most
// the Kish size / inflation.
std::vector<double> CdfEffectiveSizes(const CdfAtCuts& cdf, double inflation) {
  const int d = static_cast<int>(cdf.f.rows());
  std::vector<double> out(d, cdf.kish / inflation);
  for (int c = 0; c < d; ++c) {
    for (int q = 0; q < cdf.f.cols(); ++q) {
      const double fq = std::clamp(cdf.f(c, q), 1e-6, 1 - 1e-6);
      out[c] = std::min(out[c], fq * (1 - fq) / (inflation * cdf.var(c, q)));
    }
  }
  return out;
}

// The median of chi^2_k / k (bisection on the survival function).
double ChiSquareMedianOverDof(double k) {
  double lo = 0.0, hi = k + 10.0;
  for (int i = 0; i < 100; ++i) {
    const double mid = 0.5 * (lo + hi);
    (ChiSquareSurvival(mid, k) > 0.5 ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi) / k;
}

// How much more the runs' marginal CDFs scatter between runs than their
// bootstraps say. Per cell (column, cut) the ratio of the sample variance
// of F over the R runs to the runs' mean bootstrap variance is about
// phi chi^2_(R-1) / (R - 1) if every run's variance is phi x its bootstrap
// variance; phi = the median ratio over the cells / the median of
// chi^2_(R-1) / (R - 1), robust to a few columns where the runs disagree.
// Cells with no bootstrap variance (a constant column) are skipped.
// Returns the median ratio in *median_ratio and the cells in *cells.
double SpreadInflation(const std::vector<CdfAtCuts>& runs, double* median_ratio, int* cells) {
  const int num_runs = static_cast<int>(runs.size());
  std::vector<double> ratio;
  for (int c = 0; c < runs[0].f.rows(); ++c) {
    for (int q = 0; q < runs[0].f.cols(); ++q) {
      double mean = 0.0, boot = 0.0;
      for (const CdfAtCuts& r : runs) {
        mean += r.f(c, q) / num_runs;
        boot += r.var(c, q) / num_runs;
      }
      if (!(boot > 1e-12)) continue;
      double s2 = 0.0;
      for (const CdfAtCuts& r : runs) s2 += (r.f(c, q) - mean) * (r.f(c, q) - mean);
      ratio.push_back(s2 / (num_runs - 1) / boot);
    }
  }
  *cells = static_cast<int>(ratio.size());
  if (ratio.empty()) {
    *median_ratio = 1.0;
    return 1.0;
  }
  const auto mid = ratio.begin() + ratio.size() / 2;
  std::nth_element(ratio.begin(), mid, ratio.end());
  *median_ratio = *mid;
  return *mid / ChiSquareMedianOverDof(num_runs - 1);
}

double MaxTotalVariation(const std::vector<HypothesisWeights>& a,
                         const std::vector<HypothesisWeights>& b) {
  double worst = 0.0;
  for (std::size_t f = 0; f < a.size() && f < b.size(); ++f) {
    double tv = 0.0;
    for (std::size_t k = 0; k < a[f].weights.size() && k < b[f].weights.size(); ++k)
      tv += 0.5 * std::abs(a[f].weights[k] - b[f].weights[k]);
    worst = std::max(worst, tv);
  }
  return worst;
}

ReferenceCheck Check(std::string name, std::string description, double statistic,
                     std::string comparison, double threshold) {
  ReferenceCheck c;
  c.name = std::move(name);
  c.description = std::move(description);
  c.statistic = statistic;
  c.comparison = std::move(comparison);
  c.threshold = threshold;
  c.passed = c.comparison == "<=" ? statistic <= threshold : statistic > threshold;
  if (!std::isfinite(statistic)) c.passed = false;
  return c;
}

// The marginal_ks check of `runs` (R >= 2): single[r] = run r's weighted
// points, others[r] = the other runs merged, `pooled` = the pooled
// equal-weight samples (their quartiles are the cuts).
ReferenceCheck MarginalKs(const std::vector<SolverResult>& runs,
                          const std::vector<SampleSet>& single,
                          const std::vector<SampleSet>& others, const SampleSet& pooled,
                          const ReferenceOptions& options) {
  const int num_runs = static_cast<int>(runs.size());
  const int d = pooled.layout.dimension();
  double min_p = 1.0;
  std::string worst_column;
  nlohmann::json ks_runs = nlohmann::json::array();
  // Quartiles of the pooled marginals, where the CDFs' effective sizes
  // are measured.
  Eigen::MatrixXd cuts(3, d);
  {
    const Eigen::MatrixXd& rows = pooled.samples;
    for (int c = 0; c < d; ++c) {
      std::vector<double> v(rows.rows());
      for (int i = 0; i < rows.rows(); ++i)
        v[i] = pooled.layout.IsCircularCoordinate(c) ? WrapAngle(rows(i, c)) : rows(i, c);
      for (int q = 0; q < 3; ++q) {
        const auto at = v.begin() + (q + 1) * (v.size() - 1) / 4;
        std::nth_element(v.begin(), at, v.end());
        cuts(q, c) = *at;
      }
    }
  }
  std::vector<CdfAtCuts> cdf_single(num_runs), cdf_others(num_runs);
  ParallelTasks(2 * num_runs, options.threads, [&](int t) {
    const int r = t / 2;
    std::vector<int> which;
    for (int q = 0; q < num_runs; ++q)
      if ((t % 2 == 0) == (q == r)) which.push_back(q);
    NsThreadedRun run;
    for (int q : which)
      run.Append(runs[q].weighted_log_likelihood, runs[q].weighted_thread, runs[q].nlive);
    const std::uint64_t seed = Rng(options.seed, kBootstrapStream + 2000 + t)();
    (t % 2 == 0 ? cdf_single[r] : cdf_others[r]) =
        BootstrapCdfAtCuts(run, t % 2 == 0 ? single[r] : others[r], cuts, kCdfReplicates, seed);
  });
  // The runs' marginals scatter more than their bootstraps say (the
  // walks' new points are correlated with the live points they start
  // from, which resampling threads does not see): about 1.4x the variance
  // (1.0-2.2, now and then above 3) from 30- to 95-D, also on
  // linear-Gaussian graphs where the sampler is right.
  // The effective sizes are divided by that factor (at least 1), measured
  // on all columns at once, so a column where the runs disagree still
  // fails.
  double spread_ratio = 1.0;
  int spread_cells = 0;
  const double inflation = std::clamp(SpreadInflation(cdf_single, &spread_ratio, &spread_cells),
                                      1.0, kMaxMarginalSpreadInflation);
  std::vector<std::vector<double>> ess_single(num_runs), ess_others(num_runs);
  for (int r = 0; r < num_runs; ++r) {
    ess_single[r] = CdfEffectiveSizes(cdf_single[r], inflation);
    ess_others[r] = CdfEffectiveSizes(cdf_others[r], inflation);
  }
  std::vector<std::vector<KsResult>> run_ks(num_runs);
  ParallelTasks(num_runs, options.threads, [&](int r) {
    run_ks[r] = WeightedMarginalKs(single[r], others[r], &ess_single[r], &ess_others[r]);
  });
  for (int r = 0; r < num_runs; ++r) {
    const std::vector<KsResult>& ks = run_ks[r];
    double run_min = 1.0;
    std::string run_worst;
    for (const KsResult& k : ks) {
      if (k.p_value < run_min) {
        run_min = k.p_value;
        run_worst = k.column;
      }
    }
    double min_ess = 1e300;
    for (double e : ess_single[r]) min_ess = std::min(min_ess, e);
    ks_runs.push_back({{"min_p_value", run_min},
                       {"column", run_worst},
                       {"min_effective_size", min_ess},
                       {"kish_size", single[r].EffectiveSampleSize()}});
    if (run_min < min_p) {
      min_p = run_min;
      worst_column = run_worst;
    }
  }
  ReferenceCheck ks = Check("marginal_ks",
                            "every marginal of each run agrees with the other runs: smallest "
                            "weighted two-sample KS p-value, Bonferroni over R D tests",
                            min_p, ">", options.alpha / (num_runs * d));
  ks.details = {{"worst_column", worst_column},
                {"spread_inflation", inflation},
                {"spread_median_ratio", spread_ratio},
                {"spread_cells", spread_cells},
                {"runs", ks_runs}};
  return ks;
}

ReferenceCheck NotApplicable(std::string name, std::string why) {
  ReferenceCheck c;
  c.name = std::move(name);
  c.description = std::move(why);
  c.applicable = false;
  c.passed = true;
  return c;
}

nlohmann::json Number(double v) {
  if (std::isfinite(v)) return v;
  return nullptr;
}

}  // namespace

ReferenceCheck MarginalKsCheck(const std::vector<SolverResult>& runs, const SampleSet& pooled,
                               const ReferenceOptions& options) {
  const int num_runs = static_cast<int>(runs.size());
  if (num_runs < 2) throw std::invalid_argument("MarginalKsCheck: needs at least 2 runs");
  std::vector<SampleSet> single, others;
  EachRunAndTheOthers(runs, options.threads, &single, &others);
  return MarginalKs(runs, single, others, pooled, options);
}

void ReferenceOptions::Validate() const {
  if (runs < 1) throw std::invalid_argument("runs: must be >= 1, got " + std::to_string(runs));
  for (const std::string& s : samplers)
    if (s != "rwalk" && s != "slice" && s != "unif" && s != "auto")
      throw std::invalid_argument("samplers: expected rwalk, slice, unif or auto, got \"" + s +
                                  "\"");
  if (solver.solver != "nsfg" && solver.solver != "ns-uniform")
    throw std::invalid_argument(
        "solver: a reference is built by nested sampling (nsfg or "
        "ns-uniform), got \"" +
        solver.solver + "\"");
  if (solver.association != AssociationMode::kMixture)
    throw std::invalid_argument(
        "association: a reference needs the mixture mode (the evidence route has no single "
        "run to certify)");
  if (threads < 1) throw std::invalid_argument("threads: must be >= 1");
  if (!(time_limit_seconds >= 0.0) || !std::isfinite(time_limit_seconds))
    throw std::invalid_argument("time_limit: must be finite and >= 0 (0 = none)");
  if (num_samples < 1) throw std::invalid_argument("num_samples: must be >= 1");
  if (bootstrap_replicates < 2) throw std::invalid_argument("bootstrap_replicates: must be >= 2");
  if (!(alpha > 0.0 && alpha < 0.5)) throw std::invalid_argument("alpha: must be in (0, 0.5)");
  if (c2st_samples < 20) throw std::invalid_argument("c2st_samples: must be >= 20");
  if (c2st_max_hidden_width < 0) throw std::invalid_argument("c2st_max_hidden_width: must be >= 0");
  if (insertion_window < 0) throw std::invalid_argument("insertion_window: must be >= 0");
  SolverOptions probe = solver;
  probe.sampler = samplers.empty() ? "rwalk" : samplers[0];
  probe.Validate();
}

std::vector<std::string> ReferenceOptions::SamplersFor(int dim) const {
  if (!samplers.empty()) return samplers;
  if (dim > kAutoSliceDimension) return {"slice"};
  return {"rwalk", "slice"};
}

nlohmann::json ReferenceOptions::ToJson() const {
  return {{"runs", runs},
          {"samplers", samplers},
          {"seed", seed},
          {"threads", threads},
          {"time_limit_seconds", time_limit_seconds},
          {"num_samples", num_samples},
          {"bootstrap_replicates", bootstrap_replicates},
          {"alpha", alpha},
          {"c2st", c2st},
          {"c2st_samples", c2st_samples},
          {"c2st_max_hidden_width", c2st_max_hidden_width},
          {"insertion_window", insertion_window},
          {"solver", solver.ToJson()}};
}

std::vector<std::string> Reference::FailedChecks() const {
  std::vector<std::string> failed;
  for (const ReferenceCheck& c : checks)
    if (c.applicable && !c.passed) failed.push_back(c.name);
  return failed;
}

nlohmann::json Reference::CertificateJson() const {
  nlohmann::json checks_json = nlohmann::json::array();
  for (const ReferenceCheck& c : checks) {
    checks_json.push_back({{"name", c.name},
                           {"description", c.description},
                           {"applicable", c.applicable},
                           {"passed", c.passed},
                           {"statistic", c.applicable ? Number(c.statistic) : nullptr},
                           {"comparison", c.comparison},
                           {"threshold", c.applicable ? Number(c.threshold) : nullptr},
                           {"details", c.details}});
  }
  return {{"certified", certified},
          {"failed_checks", FailedChecks()},
          {"log_evidence", Number(pooled.log_evidence)},
          {"log_evidence_error", Number(pooled.log_evidence_error)},
          {"num_samples", pooled.samples.size()},
          {"num_runs", static_cast<int>(runs.size())},
          {"wall_seconds", wall_seconds},
          {"num_calls", pooled.num_calls},
          {"phase_seconds", phase_seconds},
          {"checks", checks_json},
          {"runs", runs_json}};
}

std::string Reference::SummaryMarkdown() const {
  std::ostringstream md;
  md << "# Reference certificate: " << (certified ? "CERTIFIED" : "NOT CERTIFIED") << "\n\n";
  md << "log Z = " << Format(pooled.log_evidence, 6) << " +- "
     << Format(pooled.log_evidence_error, 3) << " (" << runs.size() << " runs, "
     << pooled.samples.size() << " equal-weight samples, " << pooled.num_calls << " calls, "
     << Format(wall_seconds, 3) << " s)\n\n";
  md << "| check | statistic | threshold | result |\n| --- | --- | --- | --- |\n";
  for (const ReferenceCheck& c : checks) {
    if (!c.applicable) {
      md << "| " << c.name << " | | | n/a (" << c.description << ") |\n";
      continue;
    }
    md << "| " << c.name << " | " << Format(c.statistic) << " | " << c.comparison << " "
       << Format(c.threshold) << " | " << (c.passed ? "pass" : "**FAIL**") << " |\n";
  }
  md << "\n| run | sampler | seed | status | log Z | error | calls | seconds | insertion p |\n"
     << "| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
  for (std::size_t r = 0; r < runs_json.size(); ++r) {
    const nlohmann::json& j = runs_json[r];
    auto num = [&](const char* key, int precision) {
      return j[key].is_number() ? Format(j[key].get<double>(), precision) : std::string("-");
    };
    md << "| " << r << " | " << j["sampler"].get<std::string>() << " | "
       << j["seed"].get<std::uint64_t>() << " | " << j["status"].get<std::string>() << " | "
       << num("log_evidence", 6) << " | " << num("log_evidence_error_bootstrap", 3) << " | "
       << j["num_calls"].get<std::int64_t>() << " | " << num("wall_seconds", 3) << " | "
       << num("insertion_p_value", 3) << " |\n";
  }
  return md.str();
}

Reference BuildReference(const FactorGraph& graph, const ReferenceOptions& options) {
  options.Validate();
  const auto start = std::chrono::steady_clock::now();
  const int num_runs = options.runs;
  Reference ref;
  ref.runs.resize(num_runs);
  const std::vector<std::string> samplers = options.SamplersFor(graph.dimension());
  for (int r = 0; r < num_runs; ++r) {
    Rng rng(options.seed, kRunSeedStream + static_cast<std::uint64_t>(r));
    ref.run_seeds.push_back(rng());
    ref.run_samplers.push_back(samplers[r % samplers.size()]);
  }

  // The runs, spread over the threads (each result is independent of the
  // thread count, so this only changes the wall time).
  const int concurrent = std::min(options.threads, num_runs);
  const int per_run_threads = std::max(1, options.threads / concurrent);
  std::mutex progress_mutex;
  // Progress: one line every few seconds with each running run's state.
  std::vector<std::string> run_state(num_runs, "waiting");
  auto last_line = std::chrono::steady_clock::now();
  // Slice runs start first: they make more calls per iteration than rwalk
  // runs (seed1 step 3: 1.1 s against 0.7 s), and when the runs outnumber
  // the threads, starting the long ones first shortens the wall time
  // (longest first). Each run's result does not depend on when it starts.
  std::vector<int> start_order(num_runs);
  std::iota(start_order.begin(), start_order.end(), 0);
  std::stable_partition(start_order.begin(), start_order.end(),
                        [&](int r) { return ref.run_samplers[r] == "slice"; });
  ParallelTasks(num_runs, concurrent, [&](int t) {
    const int r = start_order[t];
    SolverOptions o = options.solver;
    o.seed = ref.run_seeds[r];
    o.sampler = ref.run_samplers[r];
    o.threads = per_run_threads;
    o.nested.progress = nullptr;
    if (options.progress) {
      o.nested.progress_interval = 100;
      o.nested.progress = [&, r](const NestedSamplerProgress& p) {
        std::lock_guard<std::mutex> lock(progress_mutex);
        std::ostringstream os;
        os << "iter " << p.iteration << " dlogz " << Format(p.delta_log_evidence, 3);
        run_state[r] = os.str();
        if (Seconds(last_line) < 5.0) return;
        last_line = std::chrono::steady_clock::now();
        std::string line = Format(Seconds(start), 3) + " s:";
        for (int q = 0; q < num_runs; ++q)
          line += " | run " + std::to_string(q) + " " + run_state[q];
        options.progress(line);
      };
    }
    if (options.time_limit_seconds > 0) {
      o.nested.time_limit_seconds = std::max(1e-3, options.time_limit_seconds - Seconds(start));
    }
    ref.runs[r] = Solve(graph, o);
    if (options.progress) {
      std::lock_guard<std::mutex> lock(progress_mutex);
      run_state[r] = "done";
      options.progress("run " + std::to_string(r) + " (" + ref.run_samplers[r] +
                       "): " + ref.runs[r].BriefReport());
    }
  });

  auto phase_start = start;
  auto end_phase = [&](const char* name) {
    ref.phase_seconds[name] = Seconds(phase_start);
    phase_start = std::chrono::steady_clock::now();
  };
  end_phase("runs");
  const std::vector<SolverResult>& runs = ref.runs;
  // No likelihood factors: every run sampled the tree prior directly.
  const bool direct = runs[0].diagnostics.contains("direct_sampling");
  int unconverged = 0;
  SolverStatus pooled_status = SolverStatus::kConverged;
  std::string messages;
  for (int r = 0; r < num_runs; ++r) {
    if (runs[r].status != SolverStatus::kConverged) {
      ++unconverged;
      if (pooled_status == SolverStatus::kConverged || runs[r].status == SolverStatus::kFailed)
        pooled_status = runs[r].status;
      messages += "run " + std::to_string(r) + ": " + ToString(runs[r].status) + " (" +
                  runs[r].message + "); ";
    }
  }

  // Per-run bootstrap errors and insertion-index tests.
  std::vector<double> run_error(num_runs, 0.0);
  std::vector<InsertionIndexTest> insertion(num_runs);
  if (!direct) {
    ParallelTasks(num_runs, options.threads, [&](int r) {
      if (runs[r].weighted.size() == 0) return;
      const NsBootstrap b =
          BootstrapEvidence(ThreadedRun(runs[r]), options.bootstrap_replicates,
                            Rng(options.seed, kBootstrapStream + r)(), true, false, 1);
      run_error[r] = std::max(b.sd, runs[r].log_evidence_error);
      insertion[r] =
          TestInsertionIndices(runs[r].insertion_index, runs[r].nlive, options.insertion_window);
    });
  }

  end_phase("run_bootstrap");
  // The pooled run.
  SolverResult& pooled = ref.pooled;
  pooled.solver = options.solver.solver;
  pooled.status = pooled_status;
  pooled.message =
      messages.empty() ? "reference of " + std::to_string(num_runs) + " runs" : messages;
  pooled.seed = options.seed;
  pooled.has_evidence = true;
  for (const SolverResult& r : runs) {
    pooled.num_calls += r.num_calls;
    pooled.num_iterations += r.num_iterations;
    pooled.likelihood_seconds += r.likelihood_seconds;
  }
  std::vector<int> all(num_runs);
  for (int r = 0; r < num_runs; ++r) all[r] = r;
  double spread_error = 0.0, bootstrap_error = 0.0;
  std::vector<double> pooled_thread_logl;
  std::vector<int> pooled_threads;
  if (direct) {
    // The tree prior is the posterior: every run drew i.i.d. samples.
    pooled.samples.layout = runs[0].samples.layout;
    int rows = 0;
    for (const SolverResult& r : runs) rows += r.samples.size();
    pooled.samples.samples.resize(rows, pooled.samples.layout.dimension());
    int row = 0;
    for (const SolverResult& r : runs) {
      pooled.samples.samples.middleRows(row, r.samples.size()) = r.samples.samples;
      row += r.samples.size();
    }
    pooled.log_evidence = 0.0;
    pooled.log_evidence_error = 0.0;
  } else {
    NsRunWeights w;
    pooled.weighted = MergedPoints(runs, all, &w);
    for (int r = 0; r < num_runs; ++r) {
      const SolverResult& run = runs[r];
      pooled.weighted_log_likelihood.insert(pooled.weighted_log_likelihood.end(),
                                            run.weighted_log_likelihood.begin(),
                                            run.weighted_log_likelihood.end());
    }
    pooled.weighted_log_volume = w.log_volume;
    {
      int offset = 0;
      for (const SolverResult& run : runs) {
        for (int t : run.weighted_thread) pooled_threads.push_back(t + offset);
        offset += run.nlive;
      }
    }
    pooled_thread_logl = pooled.weighted_log_likelihood;
    pooled.weighted_thread = pooled_threads;
    pooled.nlive = 0;
    for (const SolverResult& run : runs) pooled.nlive += run.nlive;
    pooled.log_evidence = w.log_evidence;
    pooled.information = w.information;
    NsThreadedRun merged;
    merged.log_likelihood = pooled_thread_logl;
    merged.thread = pooled_threads;
    merged.num_threads = pooled.nlive;
    bootstrap_error =
        BootstrapEvidence(merged, options.bootstrap_replicates,
                          Rng(options.seed, kBootstrapStream + 999)(), true, false, options.threads)
            .sd;
    if (num_runs >= 2) {
      double mean = 0.0, var = 0.0;
      for (const SolverResult& r : runs) mean += r.log_evidence / num_runs;
      for (const SolverResult& r : runs) var += (r.log_evidence - mean) * (r.log_evidence - mean);
      spread_error = std::sqrt(var / (num_runs - 1) / num_runs);
    }
    pooled.log_evidence_error = std::max(spread_error, bootstrap_error);
    pooled.log_evidence_error_simulated = bootstrap_error;
    const int n =
        std::max(options.num_samples, static_cast<int>(std::ceil(w.effective_sample_size)));
    pooled.samples.layout = pooled.weighted.layout;
    Rng rng(options.seed, kPoolStream);
    std::vector<int> picked = SystematicResample(w.log_weight, n, &rng);
    for (int i = n - 1; i > 0; --i)
      std::swap(picked[i], picked[rng.UniformInt(static_cast<std::uint64_t>(i) + 1)]);
    pooled.samples.samples.resize(n, pooled.samples.layout.dimension());
    for (int i = 0; i < n; ++i)
      pooled.samples.samples.row(i) = pooled.weighted.samples.row(picked[i]);
    pooled.efficiency =
        pooled.num_calls > 0 ? static_cast<double>(pooled.num_iterations) / pooled.num_calls : 0.0;
  }
  pooled.diagnostics = runs[0].diagnostics;
  pooled.diagnostics.erase("nested_sampling");
  pooled.diagnostics.erase("association_weights");
  {
    const SampleSet& points = pooled.weighted.size() > 0 ? pooled.weighted : pooled.samples;
    const nlohmann::json weights = AssociationWeights(graph, points);
    if (!weights.empty()) pooled.diagnostics["association_weights"] = weights;
  }
  pooled.diagnostics["reference"] = {
      {"runs", num_runs}, {"spread_error", spread_error}, {"bootstrap_error", bootstrap_error}};

  end_phase("pooled");
  // Per-run table.
  for (int r = 0; r < num_runs; ++r) {
    const SolverResult& run = runs[r];
    nlohmann::json j = {{"seed", ref.run_seeds[r]},
                        {"sampler", ref.run_samplers[r]},
                        {"status", ToString(run.status)},
                        {"message", run.message},
                        {"log_evidence", Number(run.log_evidence)},
                        {"log_evidence_error", Number(run.log_evidence_error)},
                        {"log_evidence_error_bootstrap", Number(run_error[r])},
                        {"num_calls", run.num_calls},
                        {"num_iterations", run.num_iterations},
                        {"wall_seconds", run.wall_seconds}};
    if (!direct) {
      j["insertion_p_value"] = insertion[r].p_value;
      j["insertion_window_p_value"] = insertion[r].window_p_value;
      j["insertion_mean_relative_index"] = insertion[r].mean_relative_index;
    }
    ref.runs_json.push_back(j);
  }

  // --- Checks ---------------------------------------------------------------
  {
    ReferenceCheck c =
        Check("converged", "every run stopped by its own rule (no budget stop, no failure)",
              unconverged, "<=", 0);
    if (!messages.empty()) c.details["runs"] = messages;
    ref.checks.push_back(c);
  }
  if (options.progress) options.progress("checks");
  const bool comparable = !direct && num_runs >= 2 && unconverged == 0;
  if (direct) {
    ref.checks.push_back(NotApplicable(
        "log_evidence_chi2", "no likelihood factors: the tree prior is the posterior, log Z = 0"));
  } else if (num_runs < 2) {
    ref.checks.push_back(
        Check("runs", "a certificate needs at least 2 independent runs", num_runs, ">", 1));
  }
  if (!direct && unconverged == 0) {
    // Insertion indices (every run, also for R = 1).
    double worst = 1.0;
    nlohmann::json per_run = nlohmann::json::array();
    for (int r = 0; r < num_runs; ++r) {
      worst = std::min({worst, insertion[r].p_value, insertion[r].window_p_value});
      per_run.push_back({{"p_value", insertion[r].p_value},
                         {"window_p_value", insertion[r].window_p_value},
                         {"window", insertion[r].window},
                         {"num_windows", insertion[r].num_windows},
                         {"ks_statistic", insertion[r].ks_statistic},
                         {"mean_relative_index", insertion[r].mean_relative_index},
                         {"num_indices", insertion[r].num_indices}});
    }
    ReferenceCheck c =
        Check("insertion_index",
              "insertion indices of every run uniform (Fowlie et al. 2020): smallest of the "
              "whole-run and windowed KS p-values, Bonferroni over 2 R tests",
              worst, ">", options.alpha / (2.0 * num_runs));
    c.details["runs"] = per_run;
    ref.checks.push_back(c);
  }
  if (comparable) {
    // log Z agreement.
    double sw = 0.0, swz = 0.0;
    for (int r = 0; r < num_runs; ++r) {
      const double w = 1.0 / (run_error[r] * run_error[r]);
      sw += w;
      swz += w * runs[r].log_evidence;
    }
    const double mean = swz / sw;
    double chi2 = 0.0;
    for (int r = 0; r < num_runs; ++r)
      chi2 += std::pow((runs[r].log_evidence - mean) / run_error[r], 2);
    const double p = ChiSquareSurvival(chi2, num_runs - 1);
    ReferenceCheck c = Check("log_evidence_chi2",
                             "runs' log Z agree within their bootstrap errors: p-value of "
                             "chi^2 with R - 1 degrees of freedom",
                             p, ">", options.alpha);
    c.details = {{"chi2", chi2},
                 {"dof", num_runs - 1},
                 {"weighted_mean", mean},
                 {"spread_error", spread_error},
                 {"bootstrap_error", bootstrap_error}};
    ref.checks.push_back(c);

    // One run against the others: KS (and the sets for C2ST).
    std::vector<SampleSet> single, others;
    EachRunAndTheOthers(runs, options.threads, &single, &others);
    ref.checks.push_back(MarginalKs(runs, single, others, pooled.samples, options));
    end_phase("marginal_ks");

    // The first against the second half of the runs: the floors of the
    // C2ST and association checks (independent runs, so they include the
    // run-to-run noise of nested sampling).
    std::vector<int> first_runs, second_runs;
    for (int r = 0; r < num_runs; ++r) (r < num_runs / 2 ? first_runs : second_runs).push_back(r);
    const SampleSet half_a = MergedPoints(runs, first_runs);
    const SampleSet half_b = MergedPoints(runs, second_runs);

    if (options.c2st) {
      // Rows per class: at most c2st_samples, at most half of any set's ESS.
      double min_ess = pooled.weighted.EffectiveSampleSize();
      for (int r = 0; r < num_runs; ++r)
        min_ess =
            std::min({min_ess, single[r].EffectiveSampleSize(), others[r].EffectiveSampleSize()});
      min_ess = std::min({min_ess, half_a.EffectiveSampleSize(), half_b.EffectiveSampleSize()});
      const int n = std::max(20, std::min(options.c2st_samples, static_cast<int>(min_ess / 2)));
      std::vector<double> accuracy(num_runs + 1, 0.5);
      ParallelTasks(num_runs + 1, options.threads, [&](int t) {
        const SampleSet& a = t < num_runs ? single[t] : half_a;
        const SampleSet& b = t < num_runs ? others[t] : half_b;
        const std::uint64_t seed = Rng(options.seed, kC2stStream + t)();
        C2stOptions co;
        co.seed = seed;
        co.max_samples_per_class = n;
        co.max_hidden_width = options.c2st_max_hidden_width;
        accuracy[t] = C2st(ResampleEqualWeights(a, n, seed ^ 1),
                           ResampleEqualWeights(b, n, seed ^ 2), a.layout, co)
                          .accuracy;
      });
      const double floor = accuracy[num_runs];
      const double sd = std::sqrt(0.25 / (2.0 * n));
      double worst_accuracy = 0.0;
      for (int r = 0; r < num_runs; ++r) worst_accuracy = std::max(worst_accuracy, accuracy[r]);
      ReferenceCheck c2 = Check("posterior_c2st",
                                "C2ST of each run against the others: largest accuracy, at most "
                                "max(0.5, floor) + 3 binomial sd (floor: first against second "
                                "half of the runs)",
                                worst_accuracy, "<=", std::max(0.5, floor) + 3.0 * sd);
      c2.details = {{"accuracies", std::vector<double>(accuracy.begin(), accuracy.end() - 1)},
                    {"floor", floor},
                    {"binomial_sd", sd},
                    {"samples_per_class", n}};
      ref.checks.push_back(c2);
    } else {
      ref.checks.push_back(NotApplicable("posterior_c2st", "disabled (--no-c2st)"));
    }
    end_phase("posterior_c2st");

    // An independent evidence: bridge sampling from the pooled samples
    // against a normal proposal fitted to them (solvers/bridge_sampling.h).
    // The nested sampler's log Z comes from prior volumes, bridge
    // sampling's from density values at posterior and proposal draws, so a
    // sampler that misses posterior mass or mis-weights it cannot bias both
    // the same way.
    if (options.solver.solver == "nsfg" && options.solver.target != NsfgTarget::kExact) {
      ref.checks.push_back(NotApplicable(
          "bridge_sampling", "the authors' target is not the graph's density (no bridge)"));
    } else {
      const FlatEvaluator evaluator(graph, pooled.samples.layout);
      LogDensityFunction log_density;
      if (options.solver.solver == "ns-uniform") {
        // NS(UnifPr): the box prior's density times the factors.
        const double log_volume = options.solver.box.LogVolume(pooled.samples.layout);
        const Layout& layout = pooled.samples.layout;
        const UniformBox box = options.solver.box;
        log_density = [&evaluator, &layout, box, log_volume](const double* x) {
          for (int v = 0; v < layout.num_variables(); ++v) {
            const int o = layout.Offset(v);
            if (!(x[o] >= box.x_min && x[o] <= box.x_max && x[o + 1] >= box.y_min &&
                  x[o + 1] <= box.y_max))
              return kNegInf;
          }
          return evaluator.LogPosterior(x) - log_volume;
        };
      } else {
        // NSFG: the factors times the hybrid prior of the variables the
        // spanning tree cannot reach (none: 0).
        const auto model = std::make_shared<NsfgModel>(graph, options.solver.target,
                                                       UnreachedPriorOf(options.solver));
        log_density = [&evaluator, model](const double* x) {
          return evaluator.LogPosterior(x) + model->LogUnreachedPrior(x);
        };
      }
      BridgeSamplingOptions bo;
      bo.seed = Rng(options.seed, kC2stStream + 1000)();
      const BridgeSamplingResult b = BridgeSamplingEvidence(log_density, pooled.samples, bo);
      if (!b.IsUsable()) {
        ReferenceCheck c =
            NotApplicable("bridge_sampling", "bridge sampling did not converge: " + b.message);
        ref.checks.push_back(c);
      } else {
        const double combined = std::hypot(pooled.log_evidence_error, b.log_evidence_error);
        const double z = std::abs(pooled.log_evidence - b.log_evidence) / combined;
        ReferenceCheck c = Check("bridge_sampling",
                                 "log Z agrees with bridge sampling from the pooled samples "
                                 "(normal proposal): |difference| / combined error",
                                 z, "<=", 3.0);
        c.details = {{"log_evidence", b.log_evidence},
                     {"log_evidence_error", b.log_evidence_error},
                     {"effective_n1", b.effective_n1}};
        ref.checks.push_back(c);
      }
    }

    end_phase("bridge_sampling");
    // Data-association weights.
    const std::vector<HypothesisWeights> pooled_weights =
        ParseAssociationWeights(AssociationWeights(graph, pooled.weighted));
    if (pooled_weights.empty()) {
      ref.checks.push_back(
          NotApplicable("association_weights", "the graph has no data-association factor"));
    } else {
      double worst_tv = 0.0;
      nlohmann::json tvs = nlohmann::json::array();
      std::vector<double> run_tv(num_runs);
      ParallelTasks(num_runs, options.threads, [&](int r) {
        run_tv[r] =
            MaxTotalVariation(ParseAssociationWeights(AssociationWeights(graph, single[r])),
                              ParseAssociationWeights(AssociationWeights(graph, others[r])));
      });
      for (double tv : run_tv) {
        tvs.push_back(tv);
        worst_tv = std::max(worst_tv, tv);
      }
      const double floor =
          MaxTotalVariation(ParseAssociationWeights(AssociationWeights(graph, half_a)),
                            ParseAssociationWeights(AssociationWeights(graph, half_b)));
      ReferenceCheck c = Check("association_weights",
                               "hypothesis weights of each run agree with the other runs: "
                               "largest total variation, at most 3 floor + 0.01 (floor: first "
                               "against second half of the runs)",
                               worst_tv, "<=", 3.0 * floor + 0.01);
      c.details = {{"total_variation", tvs}, {"floor", floor}};
      ref.checks.push_back(c);
    }
    end_phase("association_weights");
  }
  ref.certified = true;
  for (const ReferenceCheck& c : ref.checks)
    if (c.applicable && !c.passed) ref.certified = false;
  ref.wall_seconds = Seconds(start);
  pooled.wall_seconds = ref.wall_seconds;
  return ref;
}

}  // namespace nsfg
