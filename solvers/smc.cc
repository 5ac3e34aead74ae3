#include "solvers/smc.h"

#include <CLI/CLI.hpp>
#include <Eigen/Cholesky>
#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "problems/math.h"
#include "problems/random.h"
#include "solvers/internal/worker_pool.h"
#include "solvers/nested_sampler.h"
#include "solvers/registry.h"
#include "solvers/solver.h"
#include "solvers/tree_split.h"

namespace nsfg {
namespace {

// Particle i of stage s (s = 0: the prior draws; s >= 1: the MH steps of
// stage s) uses stream (s << 32) | i; stage-level draws use streams >= 2^61.
constexpr std::uint64_t kShuffleStream = 1ULL << 61;
constexpr std::uint64_t kResampleStreamBase = 1ULL << 62;
// Particles per pool task.
constexpr int kChunk = 32;

std::uint64_t ParticleStream(int stage, int particle) {
  return (static_cast<std::uint64_t>(stage) << 32) | static_cast<std::uint64_t>(particle);
}

double Sanitize(double v) { return std::isnan(v) ? kNegInf : v; }

// Kish ESS of exp(delta * log_l).
double EssAt(const std::vector<double>& log_l, double delta, std::vector<double>* log_w) {
  for (std::size_t i = 0; i < log_l.size(); ++i)
    (*log_w)[i] = log_l[i] == kNegInf ? kNegInf : delta * log_l[i];
  return KishEffectiveSampleSize(*log_w);
}

}  // namespace

void SmcOptions::Validate() const {
  if (num_particles < 2)
    throw std::invalid_argument("smc.num_particles: must be >= 2, got " +
                                std::to_string(num_particles));
  if (!(ess_fraction > 0.0 && ess_fraction < 1.0))
    throw std::invalid_argument("smc.ess_fraction: must be in (0, 1), got " +
                                std::to_string(ess_fraction));
  if (min_steps < 1)
    throw std::invalid_argument("smc.min_steps: must be >= 1, got " + std::to_string(min_steps));
  if (max_steps < min_steps)
    throw std::invalid_argument("smc.max_steps: must be >= min_steps (" +
                                std::to_string(min_steps) + "), got " + std::to_string(max_steps));
  if (!(correlation_threshold > 0.0 && correlation_threshold < 1.0))
    throw std::invalid_argument("smc.correlation_threshold: must be in (0, 1), got " +
                                std::to_string(correlation_threshold));
  if (!(target_acceptance > 0.0 && target_acceptance < 1.0))
    throw std::invalid_argument("smc.target_acceptance: must be in (0, 1), got " +
                                std::to_string(target_acceptance));
  if (max_stages < 1)
    throw std::invalid_argument("smc.max_stages: must be >= 1, got " + std::to_string(max_stages));
}

nlohmann::json SmcOptions::ToJson() const {
  return {{"num_particles", num_particles},
          {"ess_fraction", ess_fraction},
          {"min_steps", min_steps},
          {"max_steps", max_steps},
          {"correlation_threshold", correlation_threshold},
          {"target_acceptance", target_acceptance},
          {"max_stages", max_stages}};
}

SmcResult RunSmc(const SmcProblem& problem, const SmcOptions& options, std::uint64_t seed,
                 int threads) {
  options.Validate();
  if (problem.dim < 1) throw std::invalid_argument("smc: problem dimension must be >= 1");
  if (threads < 1) throw std::invalid_argument("smc: threads must be >= 1");
  const int n = options.num_particles;
  const int d = problem.dim;
  std::vector<bool> periodic(d, false);
  for (int j : problem.periodic) {
    if (j < 0 || j >= d) throw std::invalid_argument("smc: periodic coordinate out of range");
    periodic[j] = true;
  }

  internal::WorkerPool pool(threads);
  const int num_tasks = (n + kChunk - 1) / kChunk;
  const int workers = pool.num_threads();
  // Per-worker scratch.
  std::vector<std::vector<double>> scratch_z(workers, std::vector<double>(d)),
      scratch_u(workers, std::vector<double>(d)), scratch_x(workers, std::vector<double>(d));

  // Particle state (row-major n x d).
  std::vector<double> u(static_cast<std::size_t>(n) * d), x(u.size());
  std::vector<double> log_l(n);
  std::vector<std::int64_t> calls(n, 0);
  std::vector<Rng> rngs(n);

  pool.ParallelFor(num_tasks, [&](int task, int) {
    const int end = std::min(n, (task + 1) * kChunk);
    for (int i = task * kChunk; i < end; ++i) {
      Rng rng(seed, ParticleStream(0, i));
      double* ui = &u[static_cast<std::size_t>(i) * d];
      double* xi = &x[static_cast<std::size_t>(i) * d];
      for (int j = 0; j < d; ++j) ui[j] = rng.UniformOpen();
      problem.prior_transform(ui, xi);
      log_l[i] = Sanitize(problem.log_likelihood(xi));
      ++calls[i];
    }
  });

  SmcResult res;
  auto total_calls = [&]() {
    std::int64_t c = 0;
    for (std::int64_t v : calls) c += v;
    return c;
  };
  if (std::none_of(log_l.begin(), log_l.end(), [](double v) { return v > kNegInf; })) {
    res.message = "no prior particle has a finite likelihood";
    res.num_calls = total_calls();
    res.log_evidence = kNegInf;
    return res;
  }

  const double target_ess = options.ess_fraction * n;
  const double base_scale = 2.38 * 2.38 / d;
  double beta = 0.0, log_z = 0.0, log_z_var = 0.0, scale_factor = 1.0;
  std::vector<double> log_w(n);
  std::vector<double> u_new(u.size()), x_new(x.size()), log_l_new(n);
  std::vector<unsigned char> accepted(n);

  for (int stage = 1; stage <= options.max_stages && beta < 1.0; ++stage) {
    // Next beta by bisection on the ESS of the incremental weights.
    double hi = 1.0 - beta;
    double ess = EssAt(log_l, hi, &log_w);
    if (ess < target_ess) {
      double lo = 0.0;
      for (int it = 0; it < 60; ++it) {
        const double mid = 0.5 * (lo + hi);
        if (EssAt(log_l, mid, &log_w) >= target_ess)
          lo = mid;
        else
          hi = mid;
      }
      ess = EssAt(log_l, hi, &log_w);
    }
    double next = beta + hi;
    if (next > 1.0 - 1e-12) next = 1.0;
    const double log_mean = LogSumExp(log_w) - std::log(static_cast<double>(n));
    log_z += log_mean;
    log_z_var += (n / ess - 1.0) / n;
    beta = next;

    // Systematic resampling.
    Rng stage_rng(seed, kResampleStreamBase + static_cast<std::uint64_t>(stage));
    const std::vector<int> picked = SystematicResample(log_w, n, &stage_rng);
    for (int i = 0; i < n; ++i) {
      const int p = picked[i];
      std::copy_n(&u[static_cast<std::size_t>(p) * d], d, &u_new[static_cast<std::size_t>(i) * d]);
      std::copy_n(&x[static_cast<std::size_t>(p) * d], d, &x_new[static_cast<std::size_t>(i) * d]);
      log_l_new[i] = log_l[p];
    }
    u.swap(u_new);
    x.swap(x_new);
    log_l.swap(log_l_new);

    // Proposal covariance from the particles' u-space covariance.
    const Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>
        um(u.data(), n, d);
    Eigen::RowVectorXd mean = um.colwise().mean();
    Eigen::MatrixXd centered = um.rowwise() - mean;
    // Periodic coordinates: deviations from the circular mean, wrapped into
    // [-1/2, 1/2), so a cloud straddling the seam is one narrow cloud.
    for (int j = 0; j < d; ++j) {
      if (!periodic[j]) continue;
      double sum_s = 0.0, sum_c = 0.0;
      for (int i = 0; i < n; ++i) {
        sum_s += std::sin(2.0 * kPi * um(i, j));
        sum_c += std::cos(2.0 * kPi * um(i, j));
      }
      const double mu = std::atan2(sum_s, sum_c) / (2.0 * kPi);
      double dev_mean = 0.0;
      for (int i = 0; i < n; ++i) {
        double dev = um(i, j) - mu;
        dev -= std::floor(dev + 0.5);
        centered(i, j) = dev;
        dev_mean += dev;
      }
      centered.col(j).array() -= dev_mean / n;
    }
    Eigen::MatrixXd cov = (centered.transpose() * centered) / (n - 1.0);
    cov *= base_scale * scale_factor;
    Eigen::LLT<Eigen::MatrixXd> llt(cov);
    double jitter = 1e-14 * std::max(cov.trace() / d, 1e-300);
    while (llt.info() != Eigen::Success && jitter < 1.0) {
      llt.compute(cov + jitter * Eigen::MatrixXd::Identity(d, d));
      jitter *= 100.0;
    }
    if (llt.info() != Eigen::Success) {
      llt.compute(1e-12 * Eigen::MatrixXd::Identity(d, d));
    }
    const Eigen::MatrixXd chol = llt.matrixL();

    for (int i = 0; i < n; ++i) rngs[i] = Rng(seed, ParticleStream(stage, i));
    const double b = beta;
    auto step = [&](int task, int worker) {
      double* z = scratch_z[worker].data();
      double* up = scratch_u[worker].data();
      double* xp = scratch_x[worker].data();
      const int end = std::min(n, (task + 1) * kChunk);
      for (int i = task * kChunk; i < end; ++i) {
        Rng& rng = rngs[i];
        double* ui = &u[static_cast<std::size_t>(i) * d];
        for (int j = 0; j < d; ++j) z[j] = rng.Normal();
        bool inside = true;
        for (int r = 0; r < d; ++r) {
          double v = ui[r];
          for (int c = 0; c <= r; ++c) v += chol(r, c) * z[c];
          if (periodic[r]) {
            v -= std::floor(v);
            if (v >= 1.0) v = 0.0;
          } else if (!(v > 0.0 && v < 1.0)) {
            inside = false;
          }
          up[r] = v;
        }
        const double log_uniform = std::log(rng.UniformOpen());
        accepted[i] = 0;
        if (!inside) continue;
        problem.prior_transform(up, xp);
        const double ll = Sanitize(problem.log_likelihood(xp));
        ++calls[i];
        if (ll == kNegInf) continue;
        if (log_uniform < b * (ll - log_l[i])) {
          std::copy_n(up, d, ui);
          std::copy_n(xp, d, &x[static_cast<std::size_t>(i) * d]);
          log_l[i] = ll;
          accepted[i] = 1;
        }
      }
    };
    int steps = 0;
    double correlation = 1.0, acceptance_sum = 0.0;
    while (steps < options.min_steps ||
           (correlation >= options.correlation_threshold && steps < options.max_steps)) {
      pool.ParallelFor(num_tasks, step);
      int count = 0;
      for (unsigned char a : accepted) count += a;
      const double acc = static_cast<double>(count) / n;
      acceptance_sum += acc;
      correlation *= 1.0 - acc;
      ++steps;
    }
    SmcStage st;
    st.beta = beta;
    st.log_mean_weight = log_mean;
    st.ess = ess;
    st.steps = steps;
    st.acceptance = acceptance_sum / steps;
    st.scale_factor = scale_factor;
    res.stages.push_back(st);
    scale_factor *= std::exp(2.0 * (st.acceptance - options.target_acceptance));
  }

  res.converged = beta >= 1.0;
  res.message = res.converged ? "" : "max_stages reached before beta = 1";
  res.log_evidence = log_z;
  res.log_evidence_error = std::sqrt(log_z_var);
  res.num_calls = total_calls();
  // Final particles in random order.
  std::vector<int> order(n);
  for (int i = 0; i < n; ++i) order[i] = i;
  Rng shuffle(seed, kShuffleStream);
  for (int i = n - 1; i > 0; --i)
    std::swap(order[i], order[shuffle.UniformInt(static_cast<std::uint64_t>(i) + 1)]);
  res.x.resize(n, d);
  res.log_likelihood.resize(n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < d; ++j) res.x(i, j) = x[static_cast<std::size_t>(order[i]) * d + j];
    res.log_likelihood[i] = log_l[order[i]];
  }
  return res;
}

SolverResult SolveSmc(const FactorGraph& graph, const SolverOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const UniformPriorModel model(graph, options.box);
  SmcProblem problem;
  problem.dim = model.dimension();
  problem.prior_transform = [&model](const double* u, double* x) { model.PriorTransform(u, x); };
  problem.log_likelihood = [&model](const double* x) { return model.LogLikelihood(x); };
  problem.periodic = model.PeriodicCoordinates();
  const SmcResult smc = RunSmc(problem, options.smc, options.seed, options.threads);

  SolverResult r;
  r.seed = options.seed;
  r.message = smc.message;
  if (smc.stages.empty() && !smc.converged) {
    r.status = SolverStatus::kFailed;
  } else {
    r.status = smc.converged ? SolverStatus::kConverged : SolverStatus::kMaxIterations;
  }
  r.samples.layout = model.layout();
  r.samples.samples = smc.x;
  r.has_evidence = r.status != SolverStatus::kFailed;
  r.log_evidence = smc.log_evidence;
  r.log_evidence_error = smc.log_evidence_error;
  r.num_iterations = static_cast<std::int64_t>(smc.stages.size());
  r.num_calls = smc.num_calls;
  r.efficiency = smc.num_calls > 0 ? static_cast<double>(smc.x.rows()) / smc.num_calls : 0.0;
  nlohmann::json betas = nlohmann::json::array(), acceptance = nlohmann::json::array(),
                 steps = nlohmann::json::array(), ess = nlohmann::json::array(),
                 scales = nlohmann::json::array(), log_means = nlohmann::json::array();
  for (const SmcStage& s : smc.stages) {
    betas.push_back(s.beta);
    acceptance.push_back(s.acceptance);
    steps.push_back(s.steps);
    ess.push_back(s.ess);
    scales.push_back(s.scale_factor);
    log_means.push_back(s.log_mean_weight);
  }
  r.diagnostics["smc"] = {
      {"num_stages", smc.stages.size()},
      {"betas", betas},
      {"acceptance_rates", acceptance},
      {"steps", steps},
      {"ess", ess},
      {"scale_factors", scales},
      {"log_mean_weights", log_means},
      {"log_evidence_error_note",
       "approximate: sqrt(sum_stages (N/ESS - 1)/N), ignores resampling/MCMC correlation"},
  };
  r.diagnostics["box_log_volume"] = options.box.LogVolume(model.layout());
  r.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

namespace {

void SmcFromJson(JsonFields* f, SolverOptions* o) {
  if (!f->Has("smc")) return;
  JsonFields s(f->Raw("smc"), f->Where("smc"));
  s.Int("num_particles", &o->smc.num_particles);
  s.Double("ess_fraction", &o->smc.ess_fraction);
  s.Int("min_steps", &o->smc.min_steps);
  s.Int("max_steps", &o->smc.max_steps);
  s.Double("correlation_threshold", &o->smc.correlation_threshold);
  s.Double("target_acceptance", &o->smc.target_acceptance);
  s.Int("max_stages", &o->smc.max_stages);
  s.Done();
}

void SmcToJson(const SolverOptions& o, nlohmann::json* j) {
  (*j)["smc"] = o.smc.ToJson();
  (*j)["box"] = BoxToJson(o.box);
}

void SmcValidate(const SolverOptions& o) {
  o.smc.Validate();
  ValidateSolverBox(o.box);
}

void AddSmcFlags(SolverFlags* flags) {
  SmcOptions& s = flags->options->smc;
  flags->app->add_option("--num-particles", s.num_particles, "smc: particles")
      ->capture_default_str();
  flags->app
      ->add_option("--ess-fraction", s.ess_fraction,
                   "smc: target ESS of each stage's incremental weights, as a fraction of N")
      ->capture_default_str();
}

}  // namespace

const SolverEntry& SmcSolverEntry() {
  static const SolverEntry entry{
      "smc",
      "likelihood-tempered sequential Monte Carlo from the NS(UnifPr) --box prior (the PyMC SMC "
      "baseline)",
      &SmcFromJson,
      &SmcToJson,
      &SmcValidate,
      &AddSmcFlags,
      &SolveSmc};
  return entry;
}

}  // namespace nsfg
