// "nuts": the No-U-Turn sampler, the paper's PyMC3 NUTS baseline
// (docs/MODEL.md §13.2), implemented as Stan's (Hoffman & Gelman 2014;
// Betancourt 2017, "A Conceptual Introduction to Hamiltonian Monte Carlo",
// appendix A):
//  * Euclidean HMC with a diagonal inverse metric M^-1 (momenta p ~ N(0, M),
//    H = -log p(q) + p^T M^-1 p / 2), leapfrog steps;
//  * trajectories doubled forward or backward at random up to
//    max_tree_depth; the state is drawn by multinomial sampling over the
//    trajectory (uniform progressive sampling inside each new subtree,
//    biased progressive sampling when merging it with the old trajectory);
//  * the generalised No-U-Turn criterion p#_-.rho > 0 and p#_+.rho > 0
//    (p# = M^-1 p, rho the summed momenta) on every subtree, with Stan's
//    extra checks across the two halves of each merge (Stan >= 2.26);
//  * a divergence when H - H0 > 1000 (the subtree is dropped, the
//    trajectory ends);
//  * warm-up: dual-averaging step size (Nesterov 2009; gamma 0.05, t0 10,
//    kappa 0.75, mu = log(10 eps)) towards the mean acceptance statistic
//    target_accept, and the diagonal metric from the draws of Stan's
//    windows: a 75-draw initial buffer, slow windows of 25, 50, 100, ...
//    draws (the last one stretched to the end), a 50-draw terminal buffer;
//    after each window M^-1 = (n/(n+5)) var + 1e-3 (5/(n+5)), the step size
//    is re-initialised by Stan's doubling/halving heuristic and dual
//    averaging restarts. After warm-up the step size is exp(x_bar).
//    (Stan's defaults, scaled as Stan scales them when tune < 150 + 25.)
// Draws of warm-up are discarded; the kept draws of all chains form the
// equal-weight samples (chain-major order).
//
// Graph target (SolveNuts): the full log posterior sum_f l_f over every
// factor (docs/MODEL.md §3.12/§13.2: an improper flat prior), with the AD
// gradient of FlatEvaluator::LogPosteriorAndGradient. Headings are
// unconstrained reals during sampling (the density is 2 pi-periodic in
// them); the output samples wrap them to [-pi, pi). Diagnostics (split-R-hat,
// bulk/tail ESS: solvers/mcmc_diagnostics.h) see each heading as
// mu + wrap(theta - mu), mu the circular mean of all kept draws, so chains
// at different 2 pi lifts of one mode are not mistaken for different modes.
//
// Initialisation (`init`), one start per chain:
//  * "tree-prior" (default): a draw from the NSFG spanning-tree prior
//    (solvers/tree_split.h) with chain c's own stream: overdispersed starts,
//    so that R-hat can see chains that settle in different modes;
//  * "dead-reckoning": map-laplace's start (tree means, landmarks on a random
//    point of their first range circle; random per chain);
//  * "box": a uniform draw from SolverOptions::box (headings uniform), for
//    graphs without a prior that roots the tree (sensor networks);
//  * "values": `initial_values` for every chain (tests, studies).
// A start with log p = -inf is redrawn (up to 100 times, then the chain fails).
//
// Determinism: chain c uses Rng(seed, kNutsStreamBase + c) only, and chains
// run independently on min(threads, chains) std::threads, so results are
// bit-identical for the same seed whatever the thread count.
//
// Default chain count: 4 (Stan's and PyMC's default, and what fits 2
// cores); the paper ran 12 chains (`--chains 12` reproduces that setting).
// Defaults otherwise as the paper: tune 2000, draws 500, target_accept 0.9,
// max_tree_depth 10.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "problems/factor_graph.h"
#include "problems/random.h"
#include "problems/values.h"

namespace nsfg {

struct SolverOptions;
struct SolverResult;

struct NutsOptions {
  // Independent chains (see the file comment for the default).
  int chains = 4;
  // Warm-up iterations per chain (discarded) and kept draws per chain.
  int tune = 2000;
  int draws = 500;
  // Dual-averaging target of the mean acceptance statistic (paper: 0.9).
  double target_accept = 0.9;
  // Trajectories have at most 2^max_tree_depth leapfrog steps.
  int max_tree_depth = 10;
  // An InitMethod name (solvers/types.h): "tree-prior", "dead-reckoning",
  // "box" or "values" (see the file comment).
  std::string init = "tree-prior";
  Values initial_values;
  // First step size, before Stan's heuristic adjusts it.
  double initial_step_size = 1.0;
  // Adapt the diagonal metric (else M = I throughout).
  bool adapt_metric = true;

  // Throws std::invalid_argument naming the field ("nuts.<field>").
  void Validate() const;
  nlohmann::json ToJson() const;
};

// A generic differentiable target for RunNuts.
struct NutsProblem {
  int dim = 0;
  // log p(x) (up to a constant) and its gradient; -inf outside the support.
  std::function<double(const double* x, double* gradient)> log_density;
  // Writes chain `chain`'s starting point (may use rng, the chain's stream).
  std::function<void(int chain, Rng* rng, double* x)> initial_point;
};

struct NutsChain {
  Eigen::MatrixXd draws;  // draws x dim, kept draws only
  bool ok = true;
  std::string message;
  double step_size = 0.0;  // after warm-up
  Eigen::VectorXd inverse_metric;
  int divergences = 0;            // kept draws
  int warmup_divergences = 0;     // warm-up
  double mean_accept_stat = 0.0;  // kept draws
  double mean_tree_depth = 0.0;
  int max_tree_depth_seen = 0;
  int max_depth_hits = 0;          // kept draws that stopped at max_tree_depth
  std::int64_t num_gradients = 0;  // every log-density call, warm-up included
  std::vector<int> tree_depth;     // per kept draw
};

struct NutsResult {
  std::vector<NutsChain> chains;
  std::int64_t num_gradients = 0;
  bool ok = true;  // every chain started
  std::string message;
};

inline constexpr std::uint64_t kNutsStreamBase = (1ULL << 63) + 200;

NutsResult RunNuts(const NutsProblem& problem, const NutsOptions& options, std::uint64_t seed,
                   int threads);

// The "nuts" solver over a graph (options.nuts, seed, threads).
SolverResult SolveNuts(const FactorGraph& graph, const SolverOptions& options);

}  // namespace nsfg
