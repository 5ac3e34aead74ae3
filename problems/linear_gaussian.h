// Gaussian ground truth for factor graphs whose posterior is (or is nearly)
// Gaussian, and the `linear-gaussian` generator that makes such graphs at
// any size (issue 16: closed-form checks of the evidence up to 300-D).
//
// Conventions. A factor graph defines the unnormalised density
//   p~(x) = prod_f f(x),   log f = l_f (Factor::LogLikelihood, normalised
// Gaussians), and its evidence Z = integral of p~ over R^D in the layout's
// coordinates (x, y[, theta] per variable, graph order: FactorGraph::
// MakeLayout). This is the quantity nested sampling estimates (paper Eq. 1-2).
//
// Linear-Gaussian graphs (every variable R2, every factor an
// UnaryR2GaussianPriorFactor or R2RelativeGaussianLikelihoodFactor). Each
// factor is e_f = A_f x - b_f ~ N(0, C_f) with
//   prior    A_f = [.. I ..] at the key,            b_f = mu,
//   between  A_f = [.. -I .. I ..] at (key1, key2), b_f = m   (e = P2 - P1 -
//   m),
// so log p~(x) = sum_f [c_f - 0.5 |U_f (A_f x - b_f)|^2] with U_f^T U_f =
// C_f^-1 and c_f = -0.5 log det(2 pi C_f). In information form
//   J = sum_f A_f^T W_f A_f,  h = sum_f A_f^T W_f b_f,  W_f = C_f^-1,
// the posterior is N(mu, J^-1) with J mu = h, and
//   log Z = log p~(mu) + (D/2) log 2 pi - 0.5 log det J            (1)
// exactly (a Gaussian integral). (1) is evaluated through the residuals at
// mu, not as c + 0.5 h^T mu (which cancels two large terms), and log det J
// = 2 sum_i log L_ii from the Cholesky factor J = L L^T (never
// determinant(), which under/overflows beyond ~100-D).
//
// SE(2) graphs at small rotation noise. For SE(2) poses with priors and
// relative-pose factors, LaplaceGaussianPosterior finds the MAP x* by
// Gauss-Newton and returns (1) with J the Gauss-Newton Hessian sum_f
// G_f^T G_f of the whitened residuals r_f = U_f e_f (G_f = dr_f/dx by
// forward-mode AD, in the raw (x, y, theta) coordinates) and p~ the factors'
// exact log-likelihoods (log-map Jacobian term included), the same formula
// as map-laplace (solvers/map_laplace.h), implemented here without Ceres.
// Accuracy argument: with rotation std-dev s_theta -> 0 the headings are
// pinned to O(s_theta) and the translation residuals
//   R(-m_theta) (R(theta_i)^T (t_j - t_i) - m_t)
// are linear in t for fixed headings; the posterior departs from a Gaussian
// only through the heading-translation coupling, whose curvature terms are
// of relative order (d s_theta / s_t)^2 (d: a measured distance, s_t: the
// translation std-dev), and through the log-map Jacobian term
// log J(xi_theta) = O(xi_theta^2) = O(s_theta^2). At the generator's defaults
// (s_theta = 1e-4, s_t = 1, d <= 85) these are below 1e-4 per factor, so the
// Laplace value is the truth to far better than any sampler's error
// (tests/problems/linear_gaussian_test.cc checks it against the R2 analogue
// of the same graph).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

#include "problems/factor_graph.h"
#include "problems/values.h"

namespace nsfg {

// A Gaussian posterior with its evidence, in the coordinates of `layout`
// (graph order; SE(2) variables as (x, y, theta), theta the wrapped heading
// of the mean).
struct GaussianTruth {
  Layout layout;
  double log_evidence = 0.0;        // log integral of prod_f f(x) dx, Eq. (1)
  Eigen::VectorXd mean;             // posterior mean (= MAP)
  Eigen::MatrixXd covariance;       // posterior covariance J^-1
  double log_det_covariance = 0.0;  // log det J^-1 (from the Cholesky factor)
  std::string method;               // "exact" or "laplace"
  int iterations = 0;               // Gauss-Newton iterations (laplace; 0 for exact)
};

// Whether ExactLinearGaussianPosterior applies to `graph`: every variable is
// R2 and every factor an R2PriorFactor or R2BetweenFactor. If not and
// `reason` is given, it names the first offending variable or factor. Does
// not check that the posterior is proper (that needs the factorisation).
bool IsLinearGaussian(const FactorGraph& graph, std::string* reason = nullptr);

// Exact evidence, mean and covariance of a linear-Gaussian graph (file
// comment, Eq. (1)). Cost: O(D^2) to assemble, O(D^3 / 3) for the dense
// Cholesky factorisation (300-D: well under a millisecond).
// Throws InputError
//  * "linear-gaussian: factor #i <Class> on <keys> is not linear-Gaussian in
//    R^2 ..." or "... variable <key> is SE2, not R2" for an unsupported graph;
//  * "linear-gaussian: improper posterior: ..." naming the unanchored
//    variables (no prior in their component) or, failing that, the first
//    variable whose pivot of J is not positive, when J is not positive
//    definite.
GaussianTruth ExactLinearGaussianPosterior(const FactorGraph& graph);

struct LaplaceTruthOptions {
  int max_iterations = 100;  // Gauss-Newton iterations, >= 1
  // Converged when max |step| <= step_tolerance * (1 + max |x|).
  double step_tolerance = 1e-12;
};

// Laplace approximation (file comment) for graphs of R2 and SE2 variables
// whose factors are R2PriorFactor, R2BetweenFactor, SE2PriorFactor and
// SE2BetweenFactor, by Gauss-Newton from `initial` (every variable of the
// graph; e.g. a generated problem's ground truth). For a linear-Gaussian
// graph it equals ExactLinearGaussianPosterior (to rounding). Throws
// InputError naming the factor class for any other factor, a missing initial
// value, or a Hessian that is not positive definite; std::runtime_error if
// Gauss-Newton does not converge within max_iterations (a truth helper must
// not return an unconverged value).
GaussianTruth LaplaceGaussianPosterior(const FactorGraph& graph, const Values& initial,
                                       const LaplaceTruthOptions& options = {});

// --- The `linear-gaussian` generator ----------------------------------------
// The pose-graph generator's geometry and factor structure (problems/
// generators.h §1: a grid walk from (0, 0) heading 0, a prior on X0, odometry
// X_{k-1} X_k, and at every pose k >= 2 with probability `loop_fraction` one
// loop closure X_k X_j with j uniform in {0, ..., k-2}, i.e. a non-adjacent
// earlier pose), with the same seed giving the same walk and the same loop
// pairs, but with
//  * space kR2: variables X0..X{n-1} are R2 points (kind Pose, the grid
//    vertices); factors UnaryR2GaussianPriorFactor (mean t_0 + e) and
//    R2RelativeGaussianLikelihoodFactor (m = t_j - t_i + e), e ~ N(0,
//    s_t^2 I). Linear-Gaussian: ExactLinearGaussianPosterior is exact.
//  * space kSE2: SE(2) poses (heading = direction of travel) with priors
//    P = X0 Exp(e) and relative poses M = (Xi^-1 Xj) Exp(e), e ~ N(0,
//    diag(s_t^2, s_t^2, s_theta^2)); LaplaceGaussianPosterior from the ground
//    truth is the truth to the accuracy argued in the file comment.
// Measurement noise is drawn from the model (stream 1, in file order), so
// the ground truth is a draw from the posterior's generative model. Sizes:
// 2 N dimensions for R2 (N = 15, 45, 75, 150 -> 30, 90, 150, 300-D), 3 N for
// SE2 (N = 10, 30, 50, 100). Metadata: {"generator": "linear-gaussian",
// "parameters": {every field, space as "r2" | "se2"}, "seed",
// "schema_version"}.
struct LinearGaussianOptions {
  int num_poses = 15;            // >= 1 (default: 30-D in R2)
  Space space = Space::kR2;      // kR2 or kSE2
  int grid_size = 4;             // grid vertices per side, >= 2
  double cell_scale = 20.0;      // vertex spacing, > 0
  double loop_fraction = 1.0;    // per pose k >= 2, probability of a loop closure, in [0, 1]
  double prior_sigma = 1.0;      // translation std-dev (x and y) of the prior on X0, > 0
  double odometry_sigma = 1.0;   // translation std-dev of odometry and loop closures, > 0
  double rotation_sigma = 1e-4;  // SE2 only: heading std-dev of every factor (radians), > 0
  bool noise_free = false;       // measurements equal the truth
  void Validate() const;         // throws std::invalid_argument naming the field
  // As the generators' ToJson / FromJson (problems/generators.h); `space`
  // as "r2" | "se2".
  nlohmann::json ToJson() const;
  static LinearGaussianOptions FromJson(const nlohmann::json& params, const std::string& where);
};
Problem GenerateLinearGaussian(const LinearGaussianOptions& options, std::uint64_t seed);

inline constexpr const char* kLinearGaussianKind = "linear-gaussian";

// "r2" / "se2" <-> Space::kR2 / kSE2 (the generator's `space` parameter);
// the parser throws std::invalid_argument for anything else.
const char* LinearGaussianSpaceName(Space space);
Space ParseLinearGaussianSpace(const std::string& name);

}  // namespace nsfg
