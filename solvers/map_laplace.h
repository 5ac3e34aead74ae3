// "map-laplace": the MAP estimate by Levenberg-Marquardt (Ceres) and a
// Laplace approximation around it, the GTSAM baseline of the authors
// (docs/MODEL.md §13.1) re-done in Ceres.
//
// Objective. Ceres minimises F(x) = sum_f 0.5 |r_f(x)|^2, r_f each factor's
// own MAP cost (Factor::MapResidual, values and Jacobians by forward AD
// inside the factor; solvers/internal/factor_cost.h makes it a Ceres cost),
// which is:
//  * Gaussian factors (priors, relative, range, bearing, point observation,
//    observed sensor ranges): their whitened residual (GaussianFactor,
//    problems/factors/gaussian_factor.h). F differs from
//    -sum_f l_f by constants, except for SE(2) factors, whose log J(theta)
//    term (docs/MODEL.md §1.3) is ignored in the MAP, as GTSAM does.
//  * the unobserved sensor-network term (w = 0, SensorRangeFactor::
//    MapResidualT), l = log(1 - exp(-d^2/2R^2))
//    <= 0: residual r = sqrt(-2 l) (i.e. r = sqrt(2 (C - l)) with C = 0), so
//    0.5 r^2 = -l exactly, in value and gradient (r dr = -dl). Only the
//    Gauss-Newton Hessian approximation (dr dr^T) differs from -d^2 l.
//  * data association and null-hypothesis mixtures: a max-mixture
//    (Olson & Agarwal 2013; the authors' GTSAM baseline;
//    internal::MaxMixtureCost, problems/factors/mixtures.h). Per evaluation the
//    component k with the smallest 0.5 |r_k|^2 - c_k, c_k = log w_k +
//    LogNormalizer_k, is chosen and r = [r_k; sqrt(2 (c_max - c_k))], so
//    0.5 |r|^2 = -log(w_k f_k) + const = -log max_k w_k f_k + const. Unlike
//    docs/MODEL.md §13.1 (which drops the normalisers) this includes them: with
//    equal-noise components (data association) both agree; for the null
//    hypothesis (sigma vs k sigma) this is the density's true max-mixture.
// SE(2) variables live on a manifold: Plus(x, d) = x (+) Exp(d) (right-plus,
// problems/pose2.h), Minus(y, x) = Log(x^-1 y); R2/R1/Bearing2D variables are
// Euclidean (no factor of nsfg's catalogue needs a wrapped R1/bearing).
//
// Laplace. Sigma = (J^T J)^-1 at the MAP, joint over all variables, in the
// tangent space (for SE(2) blocks: the right-plus perturbation), by
// ceres::Covariance; if that fails (rank deficient: a landmark seen by a
// single range, an unconstrained variable) by a dense SVD pseudo-inverse of
// J^T J; diagnostics["covariance_method"] says which ("ceres" |
// "svd-pseudo-inverse"). diagnostics["covariance"] is that tangent-space
// matrix; diagnostics["covariance_xyt"] is its first-order image in (x, y,
// theta) coordinates (J Sigma J^T, J = R(theta) on each pose's translation),
// which is what comparisons with (x, y, theta) samples use (`nsfg eval`).
// Samples: e ~ N(0, Sigma), landmarks/points
// MAP + e, poses MAP (+) Exp(e) (docs/MODEL.md §13.1), equal weights.
// Evidence: log Z ~= log p~(x*) + D/2 log 2 pi + 0.5 log det Sigma, with
// log p~(x*) = sum_f l_f(x*) (the factors' exact log-likelihoods at the MAP,
// log J and mixture log-sum-exp included). Exact for linear-Gaussian
// graphs; undefined (has_evidence = false) for a singular Hessian. It
// counts the mass of the one mode found: for a bimodal posterior (range-only
// mirror modes) it misses the others (about log 2 for two equal modes).
// Ceres' Hessian is Gauss-Newton (J^T J), as GTSAM's Marginals: exact for
// linear-Gaussian factors, an approximation otherwise.
//
// Initialisation (`init`):
//  * "dead-reckoning" (default, the paper's): the NSFG spanning tree's
//    prior transform (solvers/tree_split.h) with u = 0.5 for every
//    coordinate (roots at their prior means, children composed along the
//    tree edges' measurements) except ring rules (range trees), whose angle
//    (and SE2 heading) coordinates are seeded uniform: a new landmark on a
//    random point of its first range circle. (A null-hypothesis tree edge
//    rescales u0 = 0.5 when choosing its component, so it is not exactly at
//    the measurement.)
//  * "tree-prior": one seeded draw of the prior transform with uniform u.
//  * "box": one seeded uniform draw from SolverOptions::box (headings
//    uniform), for graphs without a prior that roots the tree (sensor
//    networks); extra starts are box draws too.
//  * "values": `initial_values` (test and study use; it may be ground truth,
//    which a benchmark solver must not see, so diagnostics["init"] records
//    "values" and diagnostics["init_from_values"] = true).
// Multi-start: start 0 uses `init`; starts 1..num_starts-1 are seeded
// tree-prior draws. The lowest final cost wins; every start's final cost is
// in diagnostics["starts"] (how often LM lands in a spurious mode).
//
// "dead-reckoning" and "tree-prior" need the NSFG spanning tree and throw
// its InputError when it cannot be built (no prior, unreachable variable).
// Failure: an unsupported factor class throws InputError naming it; LM
// failure or a failed covariance is status kFailed with the reason.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "problems/factor_graph.h"
#include "problems/values.h"

namespace nsfg {

struct SolverOptions;
struct SolverResult;

struct MapLaplaceOptions {
  // An InitMethod name (solvers/types.h): "dead-reckoning", "tree-prior",
  // "box" or "values" (see the file comment).
  std::string init = "dead-reckoning";
  // For init == "values": coordinates of every variable (x, y[, theta]).
  Values initial_values;
  // Number of LM runs (>= 1); see the file comment.
  int num_starts = 1;
  // Laplace samples drawn into SolverResult::samples (>= 0).
  int num_samples = 5000;
  // LM iteration budget per start.
  int max_iterations = 500;
  // Ceres convergence tolerances (tight: the tests compare to 1e-8).
  double function_tolerance = 1e-14;
  double gradient_tolerance = 1e-14;
  double parameter_tolerance = 1e-14;

  // Throws std::invalid_argument naming the field ("map_laplace.<field>").
  void Validate() const;
  nlohmann::json ToJson() const;
};

// The solver; options.map_laplace holds its settings, options.seed the seed,
// options.threads Ceres' thread count.
SolverResult SolveMapLaplace(const FactorGraph& graph, const SolverOptions& options);

}  // namespace nsfg
