// Evidence from posterior samples by bridge sampling: an estimator of
// Z = ∫ q(x) dx (q the unnormalised posterior) that is independent of the
// solver that drew the samples, so it can check nested sampling's log Z.
//
//   Meng & Wong (1996), "Simulating ratios of normalizing constants via a
//   simple identity", Statistica Sinica 6, 831-860: for any normalised
//   proposal g and bridge function a,
//     Z = E_g[q(x) a(x)] / E_p[g(x) a(x)],                       (M&W Eq. 2.1)
//   and the optimal a ∝ 1 / (s1 q(x) / Z + s2 g(x)) gives the fixed-point
//   iteration (M&W Eq. 4.1, as bridgesampling's `.run.iterative.scheme`)
//     r(t+1) = (N1/N2) sum_j [l2_j / (s1 l2_j + s2 r(t))]
//                      / sum_i [1 / (s1 l1_i + s2 r(t))],
//   l1_i = q(x_i)/g(x_i) on N1 posterior rows, l2_j = q(y_j)/g(y_j) on N2
//   proposal draws, s1 = N1eff / (N1eff + N2), s2 = N2 / (N1eff + N2).
//   Gronau, Sarafoglou, Matzke, Ly, Boehm, Marsman, Leslie, Forster,
//   Wagenmakers & Steingroever (2017), "A tutorial on bridge sampling",
//   J. Math. Psychol. 81, and the R package `bridgesampling` (Gronau, Singmann
//   & Wagenmakers 2020, J. Stat. Softw. 92(10)) fix the recipe followed here:
//    1. the first half of the rows fits g (mean and covariance), the other
//       N1 rows enter the iteration (so g is independent of them). Repeated
//       rows (nested sampling's resampled output) stay together: groups of
//       equal rows, in order of first occurrence, fill the fitting half up
//       to floor(N/2) rows, so no value is in both halves (bridgesampling
//       splits by position; with shared rows the fitted g is too high at
//       its own data, ~ its parameter count / N in log g, and log Z comes
//       out low: 0.017 nats = 4.5 reported errors in our 10-D test);
//    2. N2 = N1 proposal draws unless options say otherwise;
//    3. the iteration is run on the log scale (lstar = median(log l1)
//       shifts every term, like bridgesampling's Brobdingnag numbers), from
//       r = 1, until |r(t+1) - r(t)| / r(t+1) < tolerance ("r" criterion,
//       tol 1e-10, at most 1000 iterations; hitting the cap is reported as
//       kMaxIterations, never silently).
//
// Error: Frühwirth-Schnatter (2004), "Estimating marginal likelihoods for
// mixture and Markov switching models using bridge sampling techniques",
// Econometrics Journal 7, 143-167, Eq. 15, as bridgesampling's
// `error_measures`: with f1_j = p(y_j) / (s1 p(y_j) + s2 g(y_j)) over the
// proposal draws and f2_i = g(x_i) / (s1 p(x_i) + s2 g(x_i)) over the
// posterior rows (p = q / Z-hat),
//   RE^2 = Var(f1) / (N2 E(f1)^2) + Var(f2) / (N1eff E(f2)^2),
// sample variances with ddof 1. bridgesampling multiplies the second term
// by coda's unnormalised spectral density of f2 at 0; Frühwirth-Schnatter's
// rho(0) is the *normalised* one (the integrated autocorrelation time
// tau = N1 / ESS), which is what Var / N1eff uses. sqrt(RE^2) is reported as
// the standard deviation of log Z (delta method: sd(log Z) ~ sd(Z) / Z).
//
// Effective size of the posterior half (N1eff), the smaller of
//  * the autocorrelation ESS in row order: Geyer's initial monotone sequence
//    estimate of the spectral density at 0 (mcmc::Ess, ArviZ's `_ess`);
//    for s1/s2 the median over coordinates (as bridgesampling's `neff`,
//    the median of coda::effectiveSize), for the error term that of the
//    f2 series itself; this covers autocorrelated MCMC draws (NUTS rows are
//    chain-major, so chains appear one after the other);
//  * the duplicate-row ESS N1^2 / sum_u k_u^2 (k_u = how often unique row u
//    occurs): nested sampling's equal-weight samples are resampled dead
//    points, so rows repeat in random order, which no autocorrelation sees.
// Both are capped at N1.
//
// Headings (circular coordinates, wrapped to [-pi, pi)). g must be a
// normalised density on the actual domain R^a x [-pi, pi)^h. Each heading is
// moved to a tangent coordinate theta' = wrap(theta - c), c the circular
// mean of that column over the fitting rows; theta -> theta' is a bijection
// of [-pi, pi) with unit Jacobian, so q is unchanged. g is the fitted normal
// (or t) density g0 restricted to the box B = {theta'_k in [-pi, pi)}:
//   g(x') = g0(x') 1_B(x') / P0(B).
// Proposal draws are g0 draws kept if they fall in B (rejection: exact draws
// from g), and q is evaluated at theta = wrap(theta' + c). P0(B) depends only
// on g0's heading marginal (normal, or t with the same dof), so it is
// estimated from `truncation_draws` cheap draws of that marginal; its
// relative variance (1 - P) / (P M) is added to RE^2 (it scales Z-hat).
// Without headings P0(B) = 1 exactly.
//
// Proposals: kNormal, N(m, V) with the fitting rows' mean and covariance
// (ddof 1), as bridgesampling's "normal" method; kStudentT, a multivariate
// t with `dof` degrees of freedom, location m and scale V (dof - 2) / dof
// (same covariance as the fit; scale V when dof <= 2), whose heavier tails
// cover a posterior that is wider or more skewed than a Gaussian.
//
// Limits: bridge sampling needs g to overlap the posterior. For a
// multi-modal posterior, one normal or t fitted to all modes is a poor g (it
// spreads over the gap); the reported error then grows, but when g puts
// almost no draws in some mode the variance estimate itself is noisy, so
// check the result against a second proposal or seed. A posterior that is
// not resolved by the samples (too few rows, wrong distribution) biases the
// estimate; nothing in the samples alone can detect every such case.
#pragma once

#include <cstdint>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>

#include "problems/factor_graph.h"
#include "problems/math.h"
#include "problems/random.h"
#include "problems/sample_set.h"

namespace nsfg {

enum class BridgeProposal { kNormal, kStudentT };
// "normal", "student-t" and back (false for an unknown name).
const char* ToString(BridgeProposal proposal);
bool ParseBridgeProposal(const std::string& name, BridgeProposal* proposal);

enum class BridgeStatus {
  kConverged,      // the iteration met the tolerance
  kMaxIterations,  // max_iterations reached: log_evidence is the last iterate
  kFailed,         // no estimate (non-finite densities, no proposal mass in B)
};
const char* ToString(BridgeStatus status);

struct BridgeSamplingOptions {
  // Proposal family fitted to the first half of the samples.
  BridgeProposal proposal = BridgeProposal::kNormal;
  // Degrees of freedom of the Student-t proposal (> 0; 5 is a common choice
  // for heavier-than-Gaussian tails with a finite covariance).
  double dof = 5.0;
  // N2, proposal draws; 0 = N1, the size of the iteration half
  // (bridgesampling's choice).
  int num_proposal_draws = 0;
  // Stop when |r(t+1) - r(t)| / r(t+1) < tolerance (bridgesampling: 1e-10).
  double tolerance = 1e-10;
  // Cap on iterations (bridgesampling: 1000); reaching it is kMaxIterations.
  int max_iterations = 1000;
  // Draws of the proposal's heading marginal that estimate its mass P0(B)
  // in the heading box (ignored without headings). 1e5 gives a relative
  // error below 3e-3 / sqrt(P0(B)) of the normaliser.
  int truncation_draws = 100000;
  // Give up (kFailed) if P0(B) is below this: the proposal then lives mostly
  // outside the domain and rejection sampling would be wasteful.
  double min_truncation_mass = 1e-3;
  // Seed of the proposal draws (the Rng overload ignores it).
  std::uint64_t seed = 0;

  // Throws std::invalid_argument naming the first invalid field.
  void Validate() const;
  nlohmann::json ToJson() const;
};

struct BridgeSamplingResult {
  BridgeStatus status = BridgeStatus::kFailed;
  std::string message;

  // log Z-hat, and its error as an sd of log Z: sqrt(relative_mse).
  double log_evidence = kNegInf;
  double log_evidence_error = std::numeric_limits<double>::infinity();
  // Frühwirth-Schnatter's RE^2 (Eq. 15) plus truncation_relative_variance.
  double relative_mse = std::numeric_limits<double>::infinity();
  // The two terms of RE^2: proposal draws (f1) and posterior rows (f2).
  double relative_mse_proposal = std::numeric_limits<double>::quiet_NaN();
  double relative_mse_posterior = std::numeric_limits<double>::quiet_NaN();
  int iterations = 0;

  BridgeProposal proposal = BridgeProposal::kNormal;
  double dof = 0.0;  // Student-t only (0 for normal)
  int num_fit = 0;   // rows that fitted g (whole groups of repeats: about N/2)
  int n1 = 0;        // rows in the iteration
  int n2 = 0;        // proposal draws
  // N1eff used in s1, s2 (median coordinate ESS, duplicates) and in the
  // error (f2's ESS, duplicates), and their parts.
  double effective_n1 = 0.0;
  double effective_n1_error = 0.0;
  double effective_n1_autocorrelation = 0.0;  // median coordinate ESS
  double effective_n1_f2_autocorrelation = 0.0;
  double effective_n1_unique_rows = 0.0;  // N1^2 / sum k_u^2
  int num_unique_rows = 0;

  // Headings: how many, log P0(B) and its relative variance.
  int num_headings = 0;
  double log_truncation_mass = 0.0;
  double truncation_relative_variance = 0.0;
  std::int64_t proposal_attempts = 0;  // g0 draws to get n2 in B
  std::int64_t num_log_density_calls = 0;
  double wall_seconds = 0.0;

  bool IsUsable() const { return status == BridgeStatus::kConverged; }
  nlohmann::json ToJson() const;
  // "log Z = -2.8412 +- 0.0123 (normal proposal, ...)".
  std::string BriefReport() const;
};

// The log density to integrate: an unnormalised log posterior log q(x) of a
// flat vector over posterior.layout (headings in [-pi, pi)); -inf outside the
// support, never NaN. It is called from one thread.
using LogDensityFunction = std::function<double(const double*)>;

// Bridge-sampling log Z of `log_density` from equal-weight posterior samples
// (rows of posterior.samples, in the order drawn: MCMC chains in sequence,
// or nested sampling's resampled rows). Draws from `rng` only, so the result
// is a function of (inputs, rng state). Throws std::invalid_argument for bad
// options, weighted samples (resample them first), non-finite samples,
// fewer than 2 (D + 2) rows, or halves (after keeping repeats together) of
// fewer than D + 2 rows; an algorithmic failure (a singular fitted
// covariance, non-finite densities, no proposal mass in the heading box) is
// a kFailed status with a message, never an exception.
BridgeSamplingResult BridgeSamplingEvidence(const LogDensityFunction& log_density,
                                            const SampleSet& posterior,
                                            const BridgeSamplingOptions& options, Rng* rng);
// The same with Rng(options.seed).
BridgeSamplingResult BridgeSamplingEvidence(const LogDensityFunction& log_density,
                                            const SampleSet& posterior,
                                            const BridgeSamplingOptions& options);
// The graph's evidence log ∫ prod_f f(x) dx (FlatEvaluator::LogPosterior over
// posterior.layout, whose variables must be the graph's, by name and space,
// in any order; std::invalid_argument otherwise), with Rng(options.seed).
BridgeSamplingResult BridgeSamplingEvidence(const FactorGraph& graph, const SampleSet& posterior,
                                            const BridgeSamplingOptions& options);

}  // namespace nsfg
