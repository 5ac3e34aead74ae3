// "smc": likelihood-tempered sequential Monte Carlo (the paper's PyMC SMC
// baseline, docs/MODEL.md §13.2) under the uniform box prior of NS(UnifPr):
// target_beta(x) ∝ prior(x) L(x)^beta, beta from 0 to 1.
//
// Work is in u-space [0, 1]^d mapped by the model's PriorTransform (the prior
// is uniform there; heading coordinates are periodic).
//  * N = num_particles particles drawn from the prior (beta = 0).
//  * Each stage picks the next beta' by bisection so that the Kish ESS of the
//    incremental weights w_i = exp((beta' - beta) log L_i) is ess_fraction N
//    (or beta' = 1 if that is already above it); log Z += log mean(w).
//  * Systematic resampling to N equal-weight particles.
//  * Rejuvenation: random-walk Metropolis in u-space targeting
//    beta' log L (uniform prior in u), Gaussian proposals with covariance
//    c (2.38^2 / d) Sigma_u (Sigma_u the particles' u-space covariance, c
//    an adaptive factor multiplied between stages by exp(2 (acc - target)),
//    target_acceptance 0.23 by default). Periodic coordinates wrap, other
//    proposals outside the cube are rejected (no likelihood call); for
//    periodic coordinates Sigma_u uses the deviations from the circular mean
//    (wrapped into [-1/2, 1/2)), so a heading cloud straddling +-pi stays
//    narrow. Steps are
//    repeated until the expected correlation prod_k (1 - acc_k) is below
//    correlation_threshold, at least min_steps and at most max_steps.
//  * Stop after the stage that reaches beta = 1 (its particles rejuvenated).
// log_evidence_error is approximate: sqrt(sum over stages of
// (N / ESS_stage - 1) / N), the delta-method variance of each stage's
// log mean weight for independent particles; it ignores the correlation
// left by resampling and finite MCMC.
// Determinism: particle i of stage s uses Rng(seed, ((s + 1) << 32) | i),
// stage-level draws (resampling, final shuffle) their own streams, so
// results are bit-identical for any thread count.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "problems/factor_graph.h"

namespace nsfg {

struct SolverOptions;
struct SolverResult;

struct SmcOptions {
  int num_particles = 2000;
  // Target ESS of each stage's incremental weights, as a fraction of N.
  double ess_fraction = 0.5;
  // MH steps per stage: adapted within [min_steps, max_steps].
  int min_steps = 2;
  int max_steps = 50;
  // Stop stepping once prod_k (1 - acc_k) < correlation_threshold (PyMC's
  // default 0.01: with 0.1 the 10-D test's log Z scattered 3.5x more than
  // the reported error, with 0.01 about 1.6x).
  double correlation_threshold = 0.01;
  // Acceptance rate the proposal scale factor is adapted towards.
  double target_acceptance = 0.23;
  // Give up (status max_iterations) after this many stages.
  int max_stages = 1000;

  // Throws std::invalid_argument naming the field ("smc.<field>").
  void Validate() const;
  nlohmann::json ToJson() const;
};

// A model on the unit hypercube (as NestedSamplerProblem).
struct SmcProblem {
  int dim = 0;
  std::function<void(const double* u, double* x)> prior_transform;
  std::function<double(const double* x)> log_likelihood;
  std::vector<int> periodic;  // u coordinates that wrap around
};

struct SmcStage {
  double beta = 0.0;             // after the stage
  double log_mean_weight = 0.0;  // log mean of the incremental weights
  double ess = 0.0;              // Kish ESS of the incremental weights
  int steps = 0;                 // MH steps
  double acceptance = 0.0;       // mean acceptance over the steps
  double scale_factor = 1.0;     // adaptive factor c used in the stage
};

struct SmcResult {
  bool converged = false;  // reached beta = 1
  std::string message;
  Eigen::MatrixXd x;  // N x dim final particles (random order)
  std::vector<double> log_likelihood;
  double log_evidence = 0.0;
  double log_evidence_error = 0.0;
  std::int64_t num_calls = 0;
  std::vector<SmcStage> stages;
};

// Runs the sampler; seed and threads as SolverOptions'.
SmcResult RunSmc(const SmcProblem& problem, const SmcOptions& options, std::uint64_t seed,
                 int threads);

// The "smc" solver over a graph: every factor in the likelihood, the
// uniform box prior options.box (UniformPriorModel).
SolverResult SolveSmc(const FactorGraph& graph, const SolverOptions& options);

}  // namespace nsfg
