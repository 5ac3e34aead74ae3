// One interface for every solver (Ceres' Solver::Options / Summary style):
//
//   SolverResult Solve(const FactorGraph& graph, const SolverOptions& options);
//
// `SolverOptions` has in-class defaults and `Validate()`, which throws
// std::invalid_argument naming the field before any work is done. Solvers
// never see ground truth. A graph a solver cannot work on (no root prior,
// disconnected) throws InputError with the reason; algorithmic failure (a
// budget spent, a stuck sampler) is reported in `status` and `message`.
//
// Solvers:
//  * "nsfg" — nested sampling for factor graphs (paper Algorithm 1): the
//    spanning tree of solvers/tree_split.h as the prior, the remaining
//    factors as the likelihood. Target `exact` (default, prod_f f) or
//    `authors` (docs/MODEL.md §14.1). Variables the tree cannot reach get
//    the hybrid prior `unreached_prior` (default: the uniform `box`;
//    solvers/tree_split.h UnreachedPrior); diagnostics["prior"] lists which
//    variables got which prior.
//  * "ns-uniform" — NS(UnifPr): every factor in the likelihood, a uniform box
//    prior over every coordinate (docs/MODEL.md §5).
//  * "map-laplace" — MAP by Levenberg-Marquardt plus a Laplace approximation
//    (solvers/map_laplace.h; the authors' GTSAM baseline, docs/MODEL.md §13.1).
//  * "smc" — likelihood-tempered sequential Monte Carlo under the uniform box
//    prior of NS(UnifPr) (solvers/smc.h; the PyMC SMC baseline, §13.2).
//  * "nuts" — the No-U-Turn sampler on the full log posterior sum_f l_f
//    (improper flat prior) with AD gradients, Stan's warm-up, several
//    chains in parallel, split-R-hat / bulk and tail ESS in `diagnostics`
//    (solvers/nuts.h; the PyMC NUTS baseline, §13.2).
//
// Each solver is one entry of the registry (solvers/registry.h: name,
// options from and to JSON, Validate, command-line flags, Solve); nsfg and
// ns-uniform are defined in solvers/nsfg_solver.cc, the others beside their
// algorithms. SolverOptions::ToJson records the fields the chosen solver
// reads: the common ones (solver, seed, threads), then the entry's.
#pragma once

#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "problems/factor_graph.h"
#include "problems/sample_set.h"
#include "solvers/map_laplace.h"
#include "solvers/nested_sampler.h"
#include "solvers/nuts.h"
#include "solvers/smc.h"
#include "solvers/tree_split.h"
#include "solvers/types.h"

namespace nsfg {

struct SolverOptions {
  // The name of a registry entry (solvers/registry.h): "nsfg",
  // "ns-uniform", "map-laplace", "smc" or "nuts".
  std::string solver = "nsfg";
  // Master seed: every random choice of the solve flows from it.
  std::uint64_t seed = 0;
  // Worker threads. Results are identical for the same seed whatever the
  // thread count (nested sampling's queue, see nested_sampler.h).
  int threads = 1;

  // Nested-sampling settings (the authors': nlive 1000, dlogz 0.01). Its
  // seed, threads and method are overridden by `seed`, `threads` and
  // `sampler`.
  NestedSamplerOptions nested;
  // LRPS, a SamplerChoice name (solvers/types.h): "auto" (dynesty 1.1's
  // rule as the authors' Plaza1 runs used it: rwalk up to 20 dimensions,
  // slice above), "rwalk" or "slice".
  std::string sampler = "auto";

  // NSFG target (docs/MODEL.md §14.1).
  NsfgTarget target = NsfgTarget::kExact;
  // NSFG spanning tree (solvers/tree_split.h TreeRule): "informative",
  // "authors", or "auto" (default: the authors' tree for the authors'
  // target, whose posterior depends on it; informative for the exact one).
  std::string tree = "auto";
  // Number of i.i.d. samples drawn when the tree prior is the posterior
  // (no likelihood factors; docs/MODEL.md §4.9). 0 means nested.nlive.
  int direct_samples = 0;

  // NS(UnifPr) and smc box (docs/MODEL.md §5; the range-only default [-100, 250]^2),
  // also the hybrid NSFG prior of unreached variables (below).
  UniformBox box;
  // True when the box was given (`--box`, a suite's "box"), not the default:
  // only then does nsfg solve a graph with no root prior at all (every
  // variable on the box, i.e. NS(UnifPr)).
  bool box_given = false;

  // Hybrid NSFG (nsfg only): the prior of the variables the spanning tree
  // cannot reach (solvers/tree_split.h UnreachedPrior). "box" (default):
  // uniform on `box`; "gaussian": x ~ N(unreached_mean_x, unreached_sigma^2),
  // y ~ N(unreached_mean_y, unreached_sigma^2), for graphs where a box makes
  // no sense; "none": refuse such graphs (plain Algorithm 1). Headings of
  // unreached SE2 variables are uniform on [-pi, pi).
  std::string unreached_prior = "box";
  double unreached_mean_x = 0.0, unreached_mean_y = 0.0;
  double unreached_sigma = 1.0;  // > 0

  // Data association (NSFG only).
  AssociationMode association = AssociationMode::kMixture;
  // kEvidence refuses graphs with more hypothesis combinations than this.
  int max_association_combinations = 256;

  // map-laplace settings (solvers/map_laplace.h).
  MapLaplaceOptions map_laplace;

  // smc settings (solvers/smc.h); box, seed and threads come from above.
  SmcOptions smc;

  // nuts settings (solvers/nuts.h); seed and threads come from above
  // (threads bound the chains run at once).
  NutsOptions nuts;

  // Throws std::invalid_argument naming the first invalid field: the
  // solver's name, the chosen entry's own fields, then the shared ones.
  void Validate() const;
  // The options the chosen solver uses, for the result's record: "solver",
  // "seed", "threads", then the chosen entry's fields.
  nlohmann::json ToJson() const;
};

// kConverged: the solver's own stopping rule was met. kMaxIterations,
// kMaxCalls and kTimeLimit: a budget stopped it first, so the result is not
// converged (`nsfg solve` exits with status 4, `nsfg bench` records the job
// as "unconverged"). kFailed: see `message`.
enum class SolverStatus { kConverged, kMaxIterations, kMaxCalls, kTimeLimit, kFailed };
const char* ToString(SolverStatus status);
// True for the budget stops kMaxIterations, kMaxCalls and kTimeLimit.
bool IsBudgetStop(SolverStatus status);

struct SolverResult {
  std::string solver;
  SolverStatus status = SolverStatus::kFailed;
  std::string message;
  std::uint64_t seed = 0;

  // Equal-weight posterior samples: rows in random order, except for nuts,
  // whose rows are chain-major (rows [c * draws, (c + 1) * draws) are chain
  // c's kept draws in order; diagnostics["nuts"]["chains"] chains), so that
  // the chain structure survives; take random rows, not a prefix.
  SampleSet samples;
  // Weighted points (nested sampling's dead + final live points) with
  // normalised log-weights; empty for direct sampling.
  SampleSet weighted;
  std::vector<double> weighted_log_likelihood;
  std::vector<double> weighted_log_volume;
  // Nested sampling only: the live-point slot (thread) of every weighted
  // point, the insertion index of every replacement, and nlive (see
  // NestedSamplerResult); empty / 0 otherwise.
  std::vector<int> weighted_thread;
  std::vector<int> insertion_index;
  int nlive = 0;

  bool has_evidence = false;
  double log_evidence = kNegInf;
  double log_evidence_error = 0.0;            // sqrt(H / nlive)
  double log_evidence_error_simulated = 0.0;  // shrinkage simulation
  double information = 0.0;

  std::int64_t num_iterations = 0;
  std::int64_t num_calls = 0;
  double efficiency = 0.0;
  double wall_seconds = 0.0;        // the solve itself (no file I/O)
  double likelihood_seconds = 0.0;  // inside factor evaluation, summed over threads

  // Convergence facts every solver reports in the same typed fields (NaN /
  // -1: this solver does not measure it), read by the bench records:
  //  * effective_sample_size: nested sampling's Kish ESS of the weighted
  //    points; nuts: the smallest bulk ESS over the coordinates;
  //  * max_rhat: nuts: the largest split R-hat over the coordinates;
  //  * divergences: nuts: divergent transitions among the kept draws.
  double effective_sample_size = std::numeric_limits<double>::quiet_NaN();
  double max_rhat = std::numeric_limits<double>::quiet_NaN();
  int divergences = -1;
  // True when the solver's own stopping rule ended the run (nested sampling:
  // dlogz; smc: beta reached 1; map-laplace: LM converged and the Laplace
  // step worked; nuts: every chain ran), not a budget or a failure.
  bool ConvergedByRule() const { return status == SolverStatus::kConverged; }

  // Solver-specific facts: the target, the tree split, hypothesis weights...
  nlohmann::json diagnostics = nlohmann::json::object();

  std::string BriefReport() const;
};

// Validates the options, then runs the registry entry options.solver names
// (solvers/registry.h) and adds the association weights to diagnostics.
SolverResult Solve(const FactorGraph& graph, const SolverOptions& options);

// The hybrid prior nsfg uses for these options (kind, box or Gaussian, and
// whether a graph with no root prior may be solved: box_given or the
// Gaussian chosen).
UnreachedPrior UnreachedPriorOf(const SolverOptions& options);
// The tree rule of `options.tree` ("auto" resolved by the target);
// std::invalid_argument for another name.
TreeRule TreeRuleOf(const SolverOptions& options);

// For every data-association factor of `graph`, the posterior weight of
// each hypothesis: the mean over `points` (weighted) of the responsibilities
// w_k f_k / sum_j w_j f_j. Returns a JSON array of
// {"factor": index, "observer": key, "observed": [keys], "prior": [w],
//  "posterior": [W]}.
nlohmann::json AssociationWeights(const FactorGraph& graph, const SampleSet& points);

}  // namespace nsfg
