#include "solvers/nuts.h"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "problems/core.h"
#include "problems/math.h"
#include "solvers/internal/worker_pool.h"
#include "solvers/mcmc_diagnostics.h"
#include "solvers/registry.h"
#include "solvers/solver.h"
#include "solvers/tree_split.h"

namespace nsfg {
namespace {

using Vec = Eigen::VectorXd;

constexpr double kMaxDeltaH = 1000.0;  // Stan's divergence threshold
constexpr int kMaxInitTries = 100;

// A point in phase space: position, momentum, log p and its gradient.
struct PhasePoint {
  Vec q, p, grad;
  double log_p = kNegInf;
  void Resize(int d) {
    q.setZero(d);
    p.setZero(d);
    grad.setZero(d);
  }
};

// Stan's stepsize_adaptation (dual averaging, Hoffman & Gelman 2014 §3.2).
struct DualAveraging {
  double mu = 0.0, delta = 0.9, gamma = 0.05, kappa = 0.75, t0 = 10.0;
  double counter = 0.0, s_bar = 0.0, x_bar = 0.0;
  void Restart() { counter = s_bar = x_bar = 0.0; }
  void Learn(double* epsilon, double accept_stat) {
    counter += 1.0;
    accept_stat = std::min(accept_stat, 1.0);
    const double eta = 1.0 / (counter + t0);
    s_bar = (1.0 - eta) * s_bar + eta * (delta - accept_stat);
    const double x = mu - s_bar * std::sqrt(counter) / gamma;
    const double x_eta = std::pow(counter, -kappa);
    x_bar = (1.0 - x_eta) * x_bar + x_eta * x;
    *epsilon = std::exp(x);
  }
  double Final() const { return std::exp(x_bar); }
};

// Stan's windowed_adaptation + welford_var_estimator for the diagonal metric.
class MetricWindows {
 public:
  MetricWindows(int num_warmup, int dim) : num_warmup_(num_warmup), dim_(dim) {
    init_buffer_ = 75;
    term_buffer_ = 50;
    base_window_ = 25;
    if (num_warmup < 20) {
      active_ = false;
    } else if (init_buffer_ + base_window_ + term_buffer_ > num_warmup) {
      init_buffer_ = static_cast<int>(0.15 * num_warmup);
      term_buffer_ = static_cast<int>(0.1 * num_warmup);
      base_window_ = num_warmup - (init_buffer_ + term_buffer_);
    }
    window_size_ = base_window_;
    next_window_ = init_buffer_ + window_size_ - 1;
    Reset();
  }

  // Adds the draw of warm-up iteration `counter_`; returns true (and writes
  // the regularised variance) at the end of a slow window.
  bool Learn(const Vec& q, Vec* inverse_metric) {
    if (!active_) {
      ++counter_;
      return false;
    }
    if (InWindow()) Add(q);
    if (EndOfWindow()) {
      ComputeNextWindow();
      const double n = static_cast<double>(n_);
      Vec var = n > 1 ? Vec(m2_ / (n - 1.0)) : Vec(Vec::Ones(dim_));
      *inverse_metric = (n / (n + 5.0)) * var.array() + 1e-3 * (5.0 / (n + 5.0));
      Reset();
      ++counter_;
      return true;
    }
    ++counter_;
    return false;
  }

 private:
  bool InWindow() const {
    return counter_ >= init_buffer_ && counter_ < num_warmup_ - term_buffer_ &&
           counter_ != num_warmup_;
  }
  bool EndOfWindow() const { return counter_ == next_window_ && counter_ != num_warmup_; }
  void ComputeNextWindow() {
    if (next_window_ == num_warmup_ - term_buffer_ - 1) return;
    window_size_ *= 2;
    next_window_ = counter_ + window_size_;
    if (next_window_ != num_warmup_ - term_buffer_ - 1) {
      const int boundary = next_window_ + 2 * window_size_;
      if (boundary >= num_warmup_ - term_buffer_) next_window_ = num_warmup_ - term_buffer_ - 1;
    }
  }
  void Reset() {
    n_ = 0;
    mean_.setZero(dim_);
    m2_.setZero(dim_);
  }
  void Add(const Vec& q) {
    ++n_;
    const Vec delta = q - mean_;
    mean_ += delta / static_cast<double>(n_);
    m2_ += (q - mean_).cwiseProduct(delta);
  }

  int num_warmup_, dim_;
  int init_buffer_, term_buffer_, base_window_;
  int window_size_ = 0, next_window_ = 0, counter_ = 0;
  bool active_ = true;
  long n_ = 0;
  Vec mean_, m2_;
};

// One chain's sampler state and the trajectory builder (Stan's base_nuts).
class Chain {
 public:
  Chain(const NutsProblem& problem, const NutsOptions& options, Rng rng)
      : problem_(problem), options_(options), rng_(rng), d_(problem.dim) {
    z_.Resize(d_);
    inverse_metric_ = Vec::Ones(d_);
    levels_.resize(options.max_tree_depth + 1);
    for (Level& l : levels_) {
      l.p_init_end.setZero(d_);
      l.p_sharp_init_end.setZero(d_);
      l.rho_init.setZero(d_);
      l.p_final_beg.setZero(d_);
      l.p_sharp_final_beg.setZero(d_);
      l.rho_final.setZero(d_);
      l.z_propose_final.Resize(d_);
    }
  }

  bool Initialise(int chain, std::string* message) {
    for (int attempt = 0; attempt < kMaxInitTries; ++attempt) {
      problem_.initial_point(chain, &rng_, z_.q.data());
      Evaluate(&z_);
      if (std::isfinite(z_.log_p) && z_.grad.allFinite()) return true;
    }
    *message = "no finite starting point in " + std::to_string(kMaxInitTries) + " tries";
    return false;
  }

  void Run(NutsChain* out) {
    const int tune = options_.tune, draws = options_.draws;
    epsilon_ = options_.initial_step_size;
    InitStepSize();
    DualAveraging da;
    da.delta = options_.target_accept;
    da.mu = std::log(10.0 * epsilon_);
    MetricWindows windows(tune, d_);
    out->draws.resize(draws, d_);
    out->tree_depth.reserve(draws);
    double accept_sum = 0.0, depth_sum = 0.0;
    for (int it = 0; it < tune + draws; ++it) {
      const bool warmup = it < tune;
      Transition();
      if (warmup) {
        out->warmup_divergences += divergent_;
        da.Learn(&epsilon_, accept_stat_);
        if (options_.adapt_metric && windows.Learn(z_.q, &inverse_metric_)) {
          InitStepSize();
          da.mu = std::log(10.0 * epsilon_);
          da.Restart();
        }
        if (it == tune - 1) epsilon_ = da.Final();
        continue;
      }
      const int k = it - tune;
      out->draws.row(k) = z_.q.transpose();
      out->divergences += divergent_;
      accept_sum += accept_stat_;
      depth_sum += depth_;
      out->tree_depth.push_back(depth_);
      out->max_tree_depth_seen = std::max(out->max_tree_depth_seen, depth_);
      out->max_depth_hits += depth_ >= options_.max_tree_depth;
    }
    out->step_size = epsilon_;
    out->inverse_metric = inverse_metric_;
    out->mean_accept_stat = draws > 0 ? accept_sum / draws : 0.0;
    out->mean_tree_depth = draws > 0 ? depth_sum / draws : 0.0;
    out->num_gradients = num_gradients_;
  }

  std::int64_t num_gradients() const { return num_gradients_; }

 private:
  // Scratch of one recursion depth (at most one frame per depth is live).
  struct Level {
    Vec p_init_end, p_sharp_init_end, rho_init;
    Vec p_final_beg, p_sharp_final_beg, rho_final;
    PhasePoint z_propose_final;
  };

  void Evaluate(PhasePoint* z) {
    ++num_gradients_;
    z->log_p = problem_.log_density(z->q.data(), z->grad.data());
    if (std::isnan(z->log_p)) z->log_p = kNegInf;
  }
  double Kinetic(const Vec& p) const { return 0.5 * p.cwiseProduct(inverse_metric_).dot(p); }
  double Hamiltonian(const PhasePoint& z) const {
    const double h = -z.log_p + Kinetic(z.p);
    return std::isnan(h) ? std::numeric_limits<double>::infinity() : h;
  }
  void SampleMomentum(PhasePoint* z) {
    for (int i = 0; i < d_; ++i) z->p[i] = rng_.Normal() / std::sqrt(inverse_metric_[i]);
  }
  void Leapfrog(PhasePoint* z, double eps) {
    z->p += 0.5 * eps * z->grad;
    z->q += eps * inverse_metric_.cwiseProduct(z->p);
    Evaluate(z);
    if (z->log_p == kNegInf) return;  // H = inf: divergent
    z->p += 0.5 * eps * z->grad;
  }
  static bool Criterion(const Vec& p_sharp_minus, const Vec& p_sharp_plus, const Vec& rho) {
    return p_sharp_plus.dot(rho) > 0.0 && p_sharp_minus.dot(rho) > 0.0;
  }

  // Stan's base_hmc::init_stepsize.
  void InitStepSize() {
    if (epsilon_ == 0.0 || epsilon_ > 1e7 || std::isnan(epsilon_)) return;
    const PhasePoint init = z_;
    auto delta_h = [&]() {
      z_ = init;
      SampleMomentum(&z_);
      const double h0 = Hamiltonian(z_);
      Leapfrog(&z_, epsilon_);
      return h0 - Hamiltonian(z_);
    };
    const double log_08 = std::log(0.8);
    const int direction = delta_h() > log_08 ? 1 : -1;
    for (int i = 0; i < 200; ++i) {
      const double dh = delta_h();
      if (direction == 1 && !(dh > log_08)) break;
      if (direction == -1 && !(dh < log_08)) break;
      epsilon_ = direction == 1 ? 2.0 * epsilon_ : 0.5 * epsilon_;
      if (epsilon_ > 1e7 || epsilon_ < 1e-300) break;
    }
    z_ = init;
  }

  // One NUTS transition from z_ (Stan's base_nuts::transition).
  void Transition() {
    SampleMomentum(&z_);
    PhasePoint z_fwd = z_, z_bck = z_, z_sample = z_, z_propose = z_;
    Vec p_fwd_fwd = z_.p, p_sharp_fwd_fwd = inverse_metric_.cwiseProduct(z_.p);
    Vec p_fwd_bck = z_.p, p_sharp_fwd_bck = p_sharp_fwd_fwd;
    Vec p_bck_fwd = z_.p, p_sharp_bck_fwd = p_sharp_fwd_fwd;
    Vec p_bck_bck = z_.p, p_sharp_bck_bck = p_sharp_fwd_fwd;
    Vec rho = z_.p, rho_fwd(d_), rho_bck(d_), rho_extended(d_);
    double log_sum_weight = 0.0;
    const double h0 = Hamiltonian(z_);
    int n_leapfrog = 0;
    double sum_metro_prob = 0.0;
    depth_ = 0;
    divergent_ = false;
    while (depth_ < options_.max_tree_depth) {
      rho_fwd.setZero();
      rho_bck.setZero();
      bool valid = false;
      double log_sum_weight_subtree = kNegInf;
      if (rng_.Uniform() > 0.5) {
        z_ = z_fwd;
        rho_bck = rho;
        p_bck_fwd = p_fwd_bck;
        p_sharp_bck_fwd = p_sharp_fwd_bck;
        valid = BuildTree(depth_, 1, h0, &z_propose, &p_sharp_fwd_bck, &p_sharp_fwd_fwd, &rho_fwd,
                          &p_fwd_bck, &p_fwd_fwd, &n_leapfrog, &log_sum_weight_subtree,
                          &sum_metro_prob);
        z_fwd = z_;
      } else {
        z_ = z_bck;
        rho_fwd = rho;
        p_fwd_bck = p_bck_fwd;
        p_sharp_fwd_bck = p_sharp_bck_fwd;
        valid = BuildTree(depth_, -1, h0, &z_propose, &p_sharp_bck_fwd, &p_sharp_bck_bck, &rho_bck,
                          &p_bck_fwd, &p_bck_bck, &n_leapfrog, &log_sum_weight_subtree,
                          &sum_metro_prob);
        z_bck = z_;
      }
      if (!valid) break;
      ++depth_;
      if (log_sum_weight_subtree > log_sum_weight) {
        z_sample = z_propose;
      } else if (rng_.Uniform() < std::exp(log_sum_weight_subtree - log_sum_weight)) {
        z_sample = z_propose;
      }
      log_sum_weight = LogAddExp(log_sum_weight, log_sum_weight_subtree);
      rho = rho_bck + rho_fwd;
      bool persist = Criterion(p_sharp_bck_bck, p_sharp_fwd_fwd, rho);
      rho_extended = rho_bck + p_fwd_bck;
      persist = persist && Criterion(p_sharp_bck_bck, p_sharp_fwd_bck, rho_extended);
      rho_extended = rho_fwd + p_bck_fwd;
      persist = persist && Criterion(p_sharp_bck_fwd, p_sharp_fwd_fwd, rho_extended);
      if (!persist) break;
    }
    accept_stat_ = n_leapfrog > 0 ? sum_metro_prob / n_leapfrog : 0.0;
    z_ = z_sample;
  }

  // Stan's base_nuts::build_tree: 2^depth leapfrog steps from z_ in
  // direction `sign`; z_ ends at the subtree's far end.
  bool BuildTree(int depth, int sign, double h0, PhasePoint* z_propose, Vec* p_sharp_beg,
                 Vec* p_sharp_end, Vec* rho, Vec* p_beg, Vec* p_end, int* n_leapfrog,
                 double* log_sum_weight, double* sum_metro_prob) {
    if (depth == 0) {
      Leapfrog(&z_, sign * epsilon_);
      ++*n_leapfrog;
      const double h = Hamiltonian(z_);
      if (h - h0 > kMaxDeltaH) divergent_ = true;
      *log_sum_weight = LogAddExp(*log_sum_weight, h0 - h);
      *sum_metro_prob += h0 - h > 0.0 ? 1.0 : std::exp(h0 - h);
      *z_propose = z_;
      *p_sharp_beg = inverse_metric_.cwiseProduct(z_.p);
      *p_sharp_end = *p_sharp_beg;
      *rho += z_.p;
      *p_beg = z_.p;
      *p_end = *p_beg;
      return !divergent_;
    }
    Level& l = levels_[depth];
    double log_sum_weight_init = kNegInf;
    l.rho_init.setZero();
    if (!BuildTree(depth - 1, sign, h0, z_propose, p_sharp_beg, &l.p_sharp_init_end, &l.rho_init,
                   p_beg, &l.p_init_end, n_leapfrog, &log_sum_weight_init, sum_metro_prob))
      return false;
    l.z_propose_final = z_;
    double log_sum_weight_final = kNegInf;
    l.rho_final.setZero();
    if (!BuildTree(depth - 1, sign, h0, &l.z_propose_final, &l.p_sharp_final_beg, p_sharp_end,
                   &l.rho_final, &l.p_final_beg, p_end, n_leapfrog, &log_sum_weight_final,
                   sum_metro_prob))
      return false;
    const double log_sum_weight_subtree = LogAddExp(log_sum_weight_init, log_sum_weight_final);
    *log_sum_weight = LogAddExp(*log_sum_weight, log_sum_weight_subtree);
    if (log_sum_weight_final > log_sum_weight_subtree) {
      *z_propose = l.z_propose_final;
    } else if (rng_.Uniform() < std::exp(log_sum_weight_final - log_sum_weight_subtree)) {
      *z_propose = l.z_propose_final;
    }
    const Vec rho_subtree = l.rho_init + l.rho_final;
    *rho += rho_subtree;
    bool persist = Criterion(*p_sharp_beg, *p_sharp_end, rho_subtree);
    persist = persist && Criterion(*p_sharp_beg, l.p_sharp_final_beg, l.rho_init + l.p_final_beg);
    persist = persist && Criterion(l.p_sharp_init_end, *p_sharp_end, l.rho_final + l.p_init_end);
    return persist;
  }

  const NutsProblem& problem_;
  const NutsOptions& options_;
  Rng rng_;
  int d_;
  PhasePoint z_;
  Vec inverse_metric_;
  std::vector<Level> levels_;
  double epsilon_ = 1.0;
  int depth_ = 0;
  bool divergent_ = false;
  double accept_stat_ = 0.0;
  std::int64_t num_gradients_ = 0;
};

}  // namespace

void NutsOptions::Validate() const {
  if (chains < 1)
    throw std::invalid_argument("nuts.chains: must be >= 1, got " + std::to_string(chains));
  if (tune < 0) throw std::invalid_argument("nuts.tune: must be >= 0, got " + std::to_string(tune));
  if (draws < 4)
    throw std::invalid_argument("nuts.draws: must be >= 4 (for the diagnostics), got " +
                                std::to_string(draws));
  if (!(target_accept > 0.0 && target_accept < 1.0))
    throw std::invalid_argument("nuts.target_accept: must be in (0, 1), got " +
                                std::to_string(target_accept));
  if (max_tree_depth < 1 || max_tree_depth > 30)
    throw std::invalid_argument("nuts.max_tree_depth: must be in [1, 30], got " +
                                std::to_string(max_tree_depth));
  try {
    ParseInitMethod(init);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("nuts.init: ") + e.what());
  }
  if (init == "values" && initial_values.size() == 0)
    throw std::invalid_argument("nuts.initial_values: init \"values\" needs initial values");
  if (!(initial_step_size > 0.0 && std::isfinite(initial_step_size)))
    throw std::invalid_argument("nuts.initial_step_size: must be positive and finite");
}

nlohmann::json NutsOptions::ToJson() const {
  return {{"chains", chains},
          {"tune", tune},
          {"draws", draws},
          {"target_accept", target_accept},
          {"max_tree_depth", max_tree_depth},
          {"init", init},
          {"initial_step_size", initial_step_size},
          {"adapt_metric", adapt_metric}};
}

NutsResult RunNuts(const NutsProblem& problem, const NutsOptions& options, std::uint64_t seed,
                   int threads) {
  options.Validate();
  if (problem.dim < 1) throw std::invalid_argument("nuts: problem dimension must be >= 1");
  if (threads < 1) throw std::invalid_argument("nuts: threads must be >= 1");
  NutsResult res;
  res.chains.resize(options.chains);
  internal::WorkerPool pool(std::min(threads, options.chains));
  pool.ParallelFor(options.chains, [&](int c, int) {
    Chain chain(problem, options, Rng(seed, kNutsStreamBase + static_cast<std::uint64_t>(c)));
    NutsChain& out = res.chains[c];
    if (!chain.Initialise(c, &out.message)) {
      out.ok = false;
      out.num_gradients = chain.num_gradients();
      return;
    }
    chain.Run(&out);
  });
  for (int c = 0; c < options.chains; ++c) {
    res.num_gradients += res.chains[c].num_gradients;
    if (!res.chains[c].ok) {
      res.ok = false;
      res.message += "chain " + std::to_string(c) + ": " + res.chains[c].message + "; ";
    }
  }
  return res;
}

SolverResult SolveNuts(const FactorGraph& graph, const SolverOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const NutsOptions& no = options.nuts;
  const Layout layout = graph.MakeLayout();
  const FlatEvaluator evaluator(graph, layout);
  const int dim = layout.dimension();
  std::unique_ptr<NsfgModel> model;
  std::unique_ptr<UniformPriorModel> box_model;
  if (no.init == "box")
    box_model = std::make_unique<UniformPriorModel>(graph, options.box);
  else if (no.init != "values")
    model = std::make_unique<NsfgModel>(graph, NsfgTarget::kExact);
  Eigen::VectorXd given;
  if (no.init == "values") given = layout.Flatten(no.initial_values);

  NutsProblem problem;
  problem.dim = dim;
  problem.log_density = [&evaluator](const double* x, double* g) {
    return evaluator.LogPosteriorAndGradient(x, g);
  };
  problem.initial_point = [&](int, Rng* rng, double* x) {
    std::vector<double> v;
    if (no.init == "values") {
      std::copy(given.data(), given.data() + dim, x);
      return;
    }
    if (no.init == "box")
      v = BoxPoint(*box_model, rng);
    else
      v = no.init == "tree-prior" ? TreePriorPoint(*model, rng)
                                  : DeadReckoningPoint(*model, graph, rng);
    std::copy(v.begin(), v.end(), x);
  };
  const NutsResult nuts = RunNuts(problem, no, options.seed, options.threads);

  SolverResult r;
  r.seed = options.seed;
  r.samples.layout = layout;
  r.num_calls = nuts.num_gradients;
  r.num_iterations = static_cast<std::int64_t>(no.chains) * (no.tune + no.draws);
  if (!nuts.ok) {
    r.status = SolverStatus::kFailed;
    r.message = nuts.message;
    r.wall_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return r;
  }
  const int n = no.draws;
  r.samples.samples.resize(static_cast<long>(no.chains) * n, dim);
  std::vector<Eigen::MatrixXd> chains;
  nlohmann::json per_chain = nlohmann::json::array();
  int divergences = 0, warmup_divergences = 0, max_depth = 0, max_hits = 0;
  double accept = 0.0, depth = 0.0;
  for (int c = 0; c < no.chains; ++c) {
    const NutsChain& ch = nuts.chains[c];
    chains.push_back(ch.draws);
    Eigen::MatrixXd wrapped = ch.draws;
    for (int j = 0; j < dim; ++j)
      if (layout.IsCircularCoordinate(j))
        for (int i = 0; i < n; ++i) wrapped(i, j) = WrapAngle(wrapped(i, j));
    r.samples.samples.middleRows(static_cast<long>(c) * n, n) = wrapped;
    divergences += ch.divergences;
    warmup_divergences += ch.warmup_divergences;
    max_depth = std::max(max_depth, ch.max_tree_depth_seen);
    max_hits += ch.max_depth_hits;
    accept += ch.mean_accept_stat / no.chains;
    depth += ch.mean_tree_depth / no.chains;
    per_chain.push_back({{"step_size", ch.step_size},
                         {"divergences", ch.divergences},
                         {"warmup_divergences", ch.warmup_divergences},
                         {"mean_accept_stat", ch.mean_accept_stat},
                         {"mean_tree_depth", ch.mean_tree_depth},
                         {"max_tree_depth", ch.max_tree_depth_seen},
                         {"max_depth_hits", ch.max_depth_hits},
                         {"num_gradients", ch.num_gradients},
                         {"inverse_metric", std::vector<double>(ch.inverse_metric.data(),
                                                                ch.inverse_metric.data() + dim)}});
  }
  // Headings: the density is 2 pi-periodic, so chains started on either side
  // of the +-pi seam sample the same mode at lifts 2 pi apart. Diagnose
  // them as mu + wrap(theta - mu) around the pooled circular mean mu: equal
  // lifts of one mode coincide, distinct heading modes still differ.
  for (int j = 0; j < dim; ++j) {
    if (!layout.IsCircularCoordinate(j)) continue;
    double sum_s = 0.0, sum_c = 0.0;
    for (const Eigen::MatrixXd& ch : chains)
      for (int i = 0; i < n; ++i) {
        sum_s += std::sin(ch(i, j));
        sum_c += std::cos(ch(i, j));
      }
    const double mu = std::atan2(sum_s, sum_c);
    for (Eigen::MatrixXd& ch : chains)
      for (int i = 0; i < n; ++i) ch(i, j) = mu + WrapAngle(ch(i, j) - mu);
  }
  const ChainDiagnostics diag = DiagnoseChains(chains);
  r.status = SolverStatus::kConverged;
  r.effective_sample_size = diag.min_bulk_ess;
  r.max_rhat = diag.max_split_rhat;
  r.divergences = divergences;
  r.message = divergences > 0 ? std::to_string(divergences) + " divergent transitions" : "";
  r.efficiency = r.num_calls > 0 ? static_cast<double>(r.samples.size()) / r.num_calls : 0.0;
  r.diagnostics["init"] = no.init;
  if (no.init == "values") r.diagnostics["init_from_values"] = true;
  r.diagnostics["target"] = "sum of all factors' log-likelihoods (improper flat prior)";
  r.diagnostics["nuts"] = {
      {"chains", no.chains},
      {"divergences", divergences},
      {"warmup_divergences", warmup_divergences},
      {"mean_accept_stat", accept},
      {"mean_tree_depth", depth},
      {"max_tree_depth", max_depth},
      {"max_depth_hits", max_hits},
      {"num_gradients", nuts.num_gradients},
      {"per_chain", per_chain},
      {"convergence", diag.ToJson(layout.ColumnNames())},
      {"headings",
       "sampled unwrapped; samples wrapped to [-pi, pi); diagnostics on mu + wrap(theta - mu), "
       "mu the pooled circular mean"},
  };
  r.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

namespace {

void NutsFromJson(JsonFields* f, SolverOptions* o) {
  if (!f->Has("nuts")) return;
  JsonFields u(f->Raw("nuts"), f->Where("nuts"));
  u.Int("chains", &o->nuts.chains);
  u.Int("tune", &o->nuts.tune);
  u.Int("draws", &o->nuts.draws);
  u.Double("target_accept", &o->nuts.target_accept);
  u.Int("max_tree_depth", &o->nuts.max_tree_depth);
  u.String("init", &o->nuts.init);
  u.Done();
}

void NutsToJson(const SolverOptions& o, nlohmann::json* j) { (*j)["nuts"] = o.nuts.ToJson(); }

void NutsValidate(const SolverOptions& o) { o.nuts.Validate(); }

// --init is a shared flag (solvers/registry.cc): map-laplace reads it too.
void AddNutsFlags(SolverFlags* flags) {
  NutsOptions& n = flags->options->nuts;
  CLI::App* app = flags->app;
  app->add_option("--chains", n.chains,
                  "nuts: chains (run min(chains, threads) at a time; the paper ran 12)")
      ->capture_default_str();
  app->add_option("--tune", n.tune, "nuts: warm-up iterations per chain")->capture_default_str();
  app->add_option("--draws", n.draws, "nuts: kept draws per chain")->capture_default_str();
  app->add_option("--target-accept", n.target_accept,
                  "nuts: dual-averaging target acceptance statistic")
      ->capture_default_str();
  app->add_option("--max-tree-depth", n.max_tree_depth,
                  "nuts: at most 2^depth leapfrog steps per draw")
      ->capture_default_str();
}

}  // namespace

const SolverEntry& NutsSolverEntry() {
  static const SolverEntry entry{
      "nuts",
      "No-U-Turn sampler on the full log posterior with AD gradients (Stan's multinomial NUTS "
      "and windowed warm-up, chains in parallel)",
      &NutsFromJson,
      &NutsToJson,
      &NutsValidate,
      &AddNutsFlags,
      &SolveNuts};
  return entry;
}

}  // namespace nsfg
