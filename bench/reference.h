// Certified reference posteriors (`nsfg reference`, and the references of
// `nsfg bench` suites).
//
// A reference is R independent nested-sampling runs of one graph (NSFG; the
// NS(UnifPr) box prior for graphs without a prior that roots a spanning
// tree), seeded independently and alternating the likelihood-restricted
// samplers (rwalk, slice, rwalk, ...) so that a sampler that fails on a
// problem cannot hide behind another. The runs are merged into one run of
// R nlive live points (solvers/ns_runs.h): its weights give the pooled
// posterior and its log Z the reference evidence. The reference carries a
// certificate: named checks, each with its statistic, threshold and
// outcome, and `certified` = every applicable check passed:
//
//  converged            every run stopped by its own rule (dlogz), none by a
//                       budget or a failure. statistic = unconverged runs.
//  log_evidence_chi2    the runs' log Z agree: chi^2 = sum_r (lnZ_r -
//                       lnZ_w)^2 / s_r^2 about their inverse-variance mean,
//                       s_r = each run's bootstrap error (threads resampled,
//                       Higson et al. 2018); p-value of chi^2_(R-1)
//                       must exceed alpha (0.01).
//  insertion_index      each run's insertion indices are uniform (Fowlie,
//                       Handley & Su 2020; metrics/insertion_index.h), on
//                       the whole run and on windows of nlive iterations;
//                       the smallest of the 2R p-values must exceed
//                       alpha / (2R) (Bonferroni).
//  posterior_c2st       each run against the others merged: C2ST accuracy
//                       (metrics/c2st.h) at most max(0.5, floor) + 3
//                       binomial sd, floor = C2ST between the first and the
//                       second half of the runs (independent runs, so the
//                       floor includes nested sampling's run-to-run noise).
//  marginal_ks          each run against the others: every coordinate's
//                       weighted two-sample KS p-value above alpha / (R D)
//                       (Bonferroni over runs and coordinates), with
//                       effective sizes from a bootstrap of the marginal
//                       CDFs at the pooled quartiles (threads resampled): the Kish size of the
//                       weights ignores how nested sampling's volume noise moves mass between
//                       regions, and overstates the information by 10-100x. The bootstrap
//                       in turn misses that a walk's new point is correlated with the live
//                       point it starts from: the runs' CDFs scatter more between runs than
//                       their bootstraps say (about 1.4x the variance from 30- to 95-D,
//                       linear-Gaussian graphs included). So the effective sizes are divided by
//                       that factor, phi = median over all (column, quartile) cells of the
//                       between-run variance over the mean bootstrap variance / the median of
//                       chi^2_(R-1) / (R - 1), clamped to [1, kMaxMarginalSpreadInflation]:
//                       one estimate for all columns, so a column where the runs disagree
//                       still fails, and runs that all scatter more than that fail too.
//  association_weights  graphs with data-association factors: the largest
//                       total variation of one factor's hypothesis weights
//                       between a run and the others at most 3 x floor +
//                       0.01, floor = the same TV between the first and the
//                       second half of the runs (independent runs, so the
//                       floor includes the run-to-run noise of how nested
//                       sampling splits its live points between modes).
//
// The reported error of the reference log Z is the larger of the runs'
// spread (sample sd / sqrt(R)) and the bootstrap error of the merged run,
// so it is honest when the runs' own errors are too small (correlated
// walks, mode splitting) and is never smaller than the shrinkage error.
//
// Statistical checks at level alpha each: a correct reference fails one of
// them with probability of roughly 5 % (alpha for chi^2, insertion indices
// and KS, ~0.1 % per run for the 3-sd C2ST, the heuristic association
// check rarely). Every random choice flows from ReferenceOptions::seed.
#pragma once

#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "problems/factor_graph.h"
#include "solvers/solver.h"

namespace nsfg {

// The largest factor by which marginal_ks divides the bootstrap effective
// sizes for the measured scatter between runs (above).
inline constexpr double kMaxMarginalSpreadInflation = 3.0;

struct ReferenceOptions {
  // Independent runs (>= 2 for a certificate; 1 gives an uncertified
  // reference with the per-run checks only).
  int runs = 4;
  // Samplers cycled over the runs ("rwalk", "slice", "unif" or "auto").
  // Empty (the default): rwalk, slice up to kAutoSliceDimension (20)
  // dimensions, slice only above, where rwalk runs are not trustworthy
  // (they disagree with slice and with exact values there; README,
  // "Certified references").
  std::vector<std::string> samplers;
  // Per-run solver options: solver nsfg (or ns-uniform with its box), the
  // nested-sampling settings and the target. Its seed, threads, sampler
  // and time limit are set per run from the fields here.
  SolverOptions solver;
  // Master seed; run r uses a seed derived from (seed, r).
  std::uint64_t seed = 0;
  // Worker threads: the runs are spread over them (results do not depend
  // on the number).
  int threads = 1;
  // Wall-clock budget for the whole reference (0 = none): a run still going
  // at the deadline stops with status time_limit and the reference is not
  // certified.
  double time_limit_seconds = 0.0;
  // Equal-weight rows drawn from the pooled run (at least this many; more
  // when its effective sample size is larger).
  int num_samples = 10000;
  // Bootstrap replicates per run and for the pooled run.
  int bootstrap_replicates = 200;
  // Level of each statistical check.
  double alpha = 0.01;
  // C2ST: rows per class (at most; fewer when a run's ESS is small) and the
  // hidden-width cap of the classifier.
  bool c2st = true;
  int c2st_samples = 500;
  int c2st_max_hidden_width = 64;
  // Insertion-index window in iterations (0 = nlive).
  int insertion_window = 0;
  // Called from the calling thread when a run finishes and when the checks
  // start (message), may be empty.
  std::function<void(const std::string&)> progress;

  // Throws std::invalid_argument naming the first invalid field.
  void Validate() const;
  nlohmann::json ToJson() const;
  // The samplers cycled over the runs of a graph of dimension `dim`.
  std::vector<std::string> SamplersFor(int dim) const;
};

struct ReferenceCheck {
  std::string name;
  std::string description;
  bool applicable = true;  // false: not evaluated (e.g. no association factor)
  bool passed = false;
  double statistic = 0.0;
  std::string comparison;  // "<=" or ">": passed iff statistic comparison threshold
  double threshold = 0.0;
  nlohmann::json details = nlohmann::json::object();
};

struct Reference {
  // The pooled run: samples, weighted points (of all runs), log Z with the
  // honest error, summed calls and iterations; status converged only if
  // every run converged.
  SolverResult pooled;
  std::vector<SolverResult> runs;
  std::vector<std::string> run_samplers;
  std::vector<std::uint64_t> run_seeds;
  std::vector<ReferenceCheck> checks;
  bool certified = false;
  double wall_seconds = 0.0;
  // Wall seconds of each phase ("runs", "run_bootstrap", "pooled",
  // "marginal_ks", "posterior_c2st", "bridge_sampling",
  // "association_weights"), in the order they ran.
  nlohmann::json phase_seconds = nlohmann::json::object();
  // Per-run table: seed, sampler, status, log Z, reported error, bootstrap
  // error, calls, seconds, insertion-index p-values.
  nlohmann::json runs_json = nlohmann::json::array();

  // Names of the checks that failed.
  std::vector<std::string> FailedChecks() const;
  // {"certified", "checks": [...], "runs": [...], "log_evidence", ...};
  // the caller adds "provenance".
  nlohmann::json CertificateJson() const;
  // A short Markdown summary (one table of checks, one of runs).
  std::string SummaryMarkdown() const;
};

// The marginal_ks check alone, of nested-sampling runs of one graph (R >=
// 2, each with its weighted points, their log L and threads) against
// `pooled`, equal-weight samples of all of them (the cuts of the effective
// sizes are its quartiles); uses options.alpha, seed and threads. For
// tests and for checking runs made elsewhere.
ReferenceCheck MarginalKsCheck(const std::vector<SolverResult>& runs, const SampleSet& pooled,
                               const ReferenceOptions& options);

// Runs and certifies the reference of `graph`. Throws InputError if the
// graph cannot be solved (as Solve does) and std::invalid_argument for bad
// options; every algorithmic outcome is in the certificate.
Reference BuildReference(const FactorGraph& graph, const ReferenceOptions& options);

}  // namespace nsfg
