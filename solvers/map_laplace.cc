#include "solvers/map_laplace.h"

#include <ceres/autodiff_manifold.h>
#include <ceres/ceres.h>
#include <ceres/covariance.h>

#include <CLI/CLI.hpp>
#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>
#include <vector>

#include "problems/core.h"
#include "problems/math.h"
#include "problems/pose2.h"
#include "problems/random.h"
#include "solvers/internal/factor_cost.h"
#include "solvers/registry.h"
#include "solvers/solver.h"
#include "solvers/tree_split.h"

namespace nsfg {
namespace {

// Stream ids of this solver's generators.
constexpr std::uint64_t kInitStream = (1ULL << 63) + 101;  // per start: + start index
constexpr std::uint64_t kSampleStream = (1ULL << 63) + 100;

// SE(2) right-plus manifold: Plus(x, d) = x * Exp(d), Minus(y, x) = Log(x^-1
// y).
struct Se2RightPlus {
  template <typename T>
  bool Plus(const T* x, const T* delta, T* x_plus_delta) const {
    const Eigen::Matrix<T, 3, 1> d(delta[0], delta[1], delta[2]);
    Pose2T<T>::FromArray(x).Plus(d).ToArray(x_plus_delta);
    return true;
  }
  template <typename T>
  bool Minus(const T* y, const T* x, T* y_minus_x) const {
    const Eigen::Matrix<T, 3, 1> d = Pose2T<T>::FromArray(y).Minus(Pose2T<T>::FromArray(x));
    for (int i = 0; i < 3; ++i) y_minus_x[i] = d[i];
    return true;
  }
};

// The Ceres cost of one factor (parameter blocks in key order): the factor's
// own MAP cost (solvers/internal/factor_cost.h); throws InputError for a
// class without one.
std::unique_ptr<ceres::CostFunction> MakeCost(const Factor& factor) {
  return internal::MakeFactorCost(factor);
}

SolverStatus FromTermination(ceres::TerminationType t) {
  switch (t) {
    case ceres::CONVERGENCE:
    case ceres::USER_SUCCESS:
      return SolverStatus::kConverged;
    case ceres::NO_CONVERGENCE:
      return SolverStatus::kMaxIterations;
    default:
      return SolverStatus::kFailed;
  }
}

double Seconds(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

void MapLaplaceOptions::Validate() const {
  try {
    ParseInitMethod(init);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("map_laplace.init: ") + e.what());
  }
  if (num_starts < 1)
    throw std::invalid_argument("map_laplace.num_starts: must be >= 1, got " +
                                std::to_string(num_starts));
  if (num_samples < 0)
    throw std::invalid_argument("map_laplace.num_samples: must be >= 0, got " +
                                std::to_string(num_samples));
  if (max_iterations < 1)
    throw std::invalid_argument("map_laplace.max_iterations: must be >= 1, got " +
                                std::to_string(max_iterations));
  if (!(function_tolerance >= 0.0) || !(gradient_tolerance >= 0.0) || !(parameter_tolerance >= 0.0))
    throw std::invalid_argument("map_laplace.*_tolerance: must be >= 0");
  if (init == "values" && initial_values.size() == 0)
    throw std::invalid_argument("map_laplace.initial_values: init \"values\" needs initial values");
}

nlohmann::json MapLaplaceOptions::ToJson() const {
  return {{"init", init},
          {"num_starts", num_starts},
          {"num_samples", num_samples},
          {"max_iterations", max_iterations},
          {"function_tolerance", function_tolerance},
          {"gradient_tolerance", gradient_tolerance},
          {"parameter_tolerance", parameter_tolerance}};
}

SolverResult SolveMapLaplace(const FactorGraph& graph, const SolverOptions& options) {
  const auto start_time = std::chrono::steady_clock::now();
  const MapLaplaceOptions& mo = options.map_laplace;
  mo.Validate();
  const Layout layout = graph.MakeLayout();
  const int dim = layout.dimension();

  // --- Ceres problem: one block per variable, layout order. ---
  std::vector<double> x(dim, 0.0);
  ceres::AutoDiffManifold<Se2RightPlus, 3, 3> se2_manifold(new Se2RightPlus);
  ceres::Problem::Options problem_options;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  std::vector<double*> blocks;
  for (int v = 0; v < layout.num_variables(); ++v) {
    double* block = x.data() + layout.Offset(v);
    const Variable& var = layout.variables()[v];
    problem.AddParameterBlock(block, var.dimension());
    if (var.space == Space::kSE2) problem.SetManifold(block, &se2_manifold);
    blocks.push_back(block);
  }
  for (const FactorPtr& f : graph.factors()) {
    std::vector<double*> ptrs;
    for (const Key& k : f->keys()) ptrs.push_back(x.data() + layout.OffsetOf(k));
    problem.AddResidualBlock(MakeCost(*f).release(), nullptr, ptrs);
  }

  // --- Initial values. ---
  std::unique_ptr<NsfgModel> model;
  auto tree_model = [&]() -> const NsfgModel& {
    if (!model) model = std::make_unique<NsfgModel>(graph, NsfgTarget::kExact);
    return *model;
  };
  auto initial = [&](int start, std::string* kind) {
    std::vector<double> x0(dim, 0.0);
    Rng rng(options.seed, kInitStream + static_cast<std::uint64_t>(start));
    // Extra starts: tree-prior draws, or box draws when the start is "box".
    const std::string how = start == 0 ? mo.init : (mo.init == "box" ? "box" : "tree-prior");
    *kind = how;
    if (how == "values") {
      const Eigen::VectorXd flat = layout.Flatten(mo.initial_values);
      for (int i = 0; i < dim; ++i) x0[i] = flat[i];
      return x0;
    }
    if (how == "box") return BoxPoint(UniformPriorModel(graph, options.box), &rng);
    const NsfgModel& m = tree_model();
    return how == "tree-prior" ? TreePriorPoint(m, &rng) : DeadReckoningPoint(m, graph, &rng);
  };

  ceres::Solver::Options solver_options;
  solver_options.minimizer_type = ceres::TRUST_REGION;
  solver_options.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  // Dense QR is the most robust for the benchmark's sizes; large graphs use
  // sparse Cholesky of the normal equations.
  const bool sparse =
      dim > 600 && ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE);
  solver_options.linear_solver_type = sparse ? ceres::SPARSE_NORMAL_CHOLESKY : ceres::DENSE_QR;
  solver_options.max_num_iterations = mo.max_iterations;
  solver_options.function_tolerance = mo.function_tolerance;
  solver_options.gradient_tolerance = mo.gradient_tolerance;
  solver_options.parameter_tolerance = mo.parameter_tolerance;
  solver_options.num_threads = options.threads;
  solver_options.logging_type = ceres::SILENT;
  solver_options.minimizer_progress_to_stdout = false;

  SolverResult r;
  r.seed = options.seed;
  nlohmann::json starts = nlohmann::json::array();
  std::vector<double> best_x;
  ceres::Solver::Summary best_summary;
  int best_start = -1;
  double best_cost = std::numeric_limits<double>::infinity();
  for (int s = 0; s < mo.num_starts; ++s) {
    std::string kind;
    // Copy into x: the parameter blocks point into its buffer.
    const std::vector<double> x0 = initial(s, &kind);
    std::copy(x0.begin(), x0.end(), x.begin());
    ceres::Solver::Summary summary;
    ceres::Solve(solver_options, &problem, &summary);
    r.num_iterations += static_cast<std::int64_t>(summary.iterations.size());
    r.num_calls += std::max(0, summary.num_residual_evaluations);
    starts.push_back({{"init", kind},
                      {"initial_cost", summary.initial_cost},
                      {"final_cost", summary.final_cost},
                      {"termination", ceres::TerminationTypeToString(summary.termination_type)}});
    if (summary.IsSolutionUsable() && std::isfinite(summary.final_cost) &&
        summary.final_cost < best_cost) {
      best_cost = summary.final_cost;
      best_x = x;
      best_summary = summary;
      best_start = s;
    }
  }
  r.diagnostics["starts"] = starts;
  r.diagnostics["init"] = mo.init;
  if (mo.init == "values") r.diagnostics["init_from_values"] = true;
  r.diagnostics["linear_solver"] = sparse ? "SPARSE_NORMAL_CHOLESKY" : "DENSE_QR";
  r.diagnostics["se2_manifold"] = "right-plus x*Exp(d)";
  if (best_start < 0) {
    r.status = SolverStatus::kFailed;
    r.message = "no start gave a usable solution";
    r.wall_seconds = Seconds(start_time);
    return r;
  }
  std::copy(best_x.begin(), best_x.end(), x.begin());
  r.status = FromTermination(best_summary.termination_type);
  r.message = best_summary.message;
  r.diagnostics["best_start"] = best_start;
  r.diagnostics["ceres_report"] = best_summary.BriefReport();
  r.diagnostics["initial_cost"] = best_summary.initial_cost;
  r.diagnostics["final_cost"] = best_summary.final_cost;
  r.diagnostics["map"] = x;

  // --- Laplace covariance in the tangent space. ---
  Eigen::MatrixXd sigma(dim, dim);
  std::string method;
  {
    ceres::Covariance::Options co;
    co.algorithm_type = ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE)
                            ? ceres::SPARSE_QR
                            : ceres::DENSE_SVD;
    co.num_threads = options.threads;
    ceres::Covariance covariance(co);
    const std::vector<const double*> const_blocks(blocks.begin(), blocks.end());
    if (dim > 0 && covariance.Compute(const_blocks, &problem)) {
      // Row-major output; sigma is symmetric, so the Eigen storage order
      // does not matter.
      if (covariance.GetCovarianceMatrixInTangentSpace(const_blocks, sigma.data()))
        method = "ceres";
    }
  }
  bool singular = false;
  if (method.empty()) {
    // Pseudo-inverse of J^T J (J in the tangent space: Problem::Evaluate
    // applies the manifolds' Plus Jacobians).
    ceres::Problem::EvaluateOptions eo;
    eo.parameter_blocks = blocks;
    ceres::CRSMatrix crs;
    double cost = 0.0;
    if (!problem.Evaluate(eo, &cost, nullptr, nullptr, &crs)) {
      r.status = SolverStatus::kFailed;
      r.message = "could not evaluate the Jacobian at the MAP";
      r.wall_seconds = Seconds(start_time);
      return r;
    }
    Eigen::MatrixXd jac = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
    for (int row = 0; row < crs.num_rows; ++row)
      for (int k = crs.rows[row]; k < crs.rows[row + 1]; ++k) jac(row, crs.cols[k]) = crs.values[k];
    const Eigen::MatrixXd h = jac.transpose() * jac;
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(h);
    const Eigen::VectorXd lambda = eig.eigenvalues();
    const double lambda_max = lambda.size() ? std::max(lambda.maxCoeff(), 0.0) : 0.0;
    const double tol = lambda_max * 1e-12 * std::max(1, dim);
    Eigen::VectorXd inv = Eigen::VectorXd::Zero(dim);
    int rank = 0;
    for (int i = 0; i < dim; ++i)
      if (lambda[i] > tol) {
        inv[i] = 1.0 / lambda[i];
        ++rank;
      }
    sigma = eig.eigenvectors() * inv.asDiagonal() * eig.eigenvectors().transpose();
    method = "svd-pseudo-inverse";
    singular = rank < dim;
    r.diagnostics["hessian_rank"] = rank;
    r.diagnostics["covariance_note"] =
        "ceres::Covariance failed (rank-deficient J^T J?); used the "
        "eigen-decomposition "
        "pseudo-inverse: zero variance along the null space";
  }
  r.diagnostics["covariance_method"] = method;
  if (!sigma.allFinite()) {
    r.status = SolverStatus::kFailed;
    r.message = "non-finite covariance at the MAP";
    r.wall_seconds = Seconds(start_time);
    return r;
  }
  {
    std::vector<double> flat(static_cast<std::size_t>(dim) * dim);
    for (int i = 0; i < dim; ++i)
      for (int j = 0; j < dim; ++j) flat[static_cast<std::size_t>(i) * dim + j] = sigma(i, j);
    r.diagnostics["covariance"] = flat;
  }
  {
    // The same covariance in (x, y, theta) coordinates, to first order: for
    // X (+) Exp(d), dt/dd_v = R(theta) and dtheta/dd_w = 1 at d = 0, so
    // Sigma_xyt = J Sigma J^T with J = blockdiag(R(theta_i), 1, I...).
    // This is what consumers comparing against (x, y, theta) samples use.
    Eigen::MatrixXd jac = Eigen::MatrixXd::Identity(dim, dim);
    for (int v = 0; v < layout.num_variables(); ++v) {
      if (layout.variables()[v].space != Space::kSE2) continue;
      const int o = layout.Offset(v);
      const double c = std::cos(x[o + 2]), s = std::sin(x[o + 2]);
      jac(o, o) = c;
      jac(o, o + 1) = -s;
      jac(o + 1, o) = s;
      jac(o + 1, o + 1) = c;
    }
    const Eigen::MatrixXd sigma_xyt = jac * sigma * jac.transpose();
    std::vector<double> flat(static_cast<std::size_t>(dim) * dim);
    for (int i = 0; i < dim; ++i)
      for (int j = 0; j < dim; ++j) flat[static_cast<std::size_t>(i) * dim + j] = sigma_xyt(i, j);
    r.diagnostics["covariance_xyt"] = flat;
  }

  // --- Evidence. ---
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(sigma);
  const Eigen::VectorXd lambda = eig.eigenvalues();
  const FlatEvaluator evaluator(graph, layout);
  const double log_p = evaluator.LogPosterior(x.data());
  r.diagnostics["log_posterior_at_map"] = log_p;
  if (!singular && dim > 0 && lambda.minCoeff() > 0.0 && std::isfinite(log_p)) {
    const double log_det = lambda.array().log().sum();
    r.has_evidence = true;
    r.log_evidence = log_p + 0.5 * dim * kLogTwoPi + 0.5 * log_det;
    r.log_evidence_error = 0.0;  // an approximation, not an estimate with a standard error
    r.diagnostics["log_det_covariance"] = log_det;
  } else {
    r.has_evidence = false;
    r.diagnostics["evidence_note"] = "Laplace evidence undefined (singular Hessian or -inf at MAP)";
  }

  // --- Samples: e ~ N(0, Sigma) with Sigma = U diag(lambda) U^T. ---
  const Eigen::MatrixXd root = eig.eigenvectors() * lambda.cwiseMax(0.0).cwiseSqrt().asDiagonal();
  Rng rng(options.seed, kSampleStream);
  r.samples.layout = layout;
  r.samples.samples.resize(mo.num_samples, dim);
  Eigen::VectorXd z(dim);
  for (int n = 0; n < mo.num_samples; ++n) {
    for (int i = 0; i < dim; ++i) z[i] = rng.Normal();
    const Eigen::VectorXd e = root * z;
    for (int v = 0; v < layout.num_variables(); ++v) {
      const int off = layout.Offset(v);
      const Variable& var = layout.variables()[v];
      if (var.space == Space::kSE2) {
        const Pose2 p = Pose2::FromArray(x.data() + off).Plus(e.segment<3>(off));
        r.samples.samples(n, off) = p.x();
        r.samples.samples(n, off + 1) = p.y();
        r.samples.samples(n, off + 2) = p.theta();
      } else {
        for (int j = 0; j < var.dimension(); ++j)
          r.samples.samples(n, off + j) = x[off + j] + e[off + j];
      }
    }
  }
  r.wall_seconds = Seconds(start_time);
  return r;
}

namespace {

void MapLaplaceFromJson(JsonFields* f, SolverOptions* o) {
  if (!f->Has("map_laplace")) return;
  JsonFields m(f->Raw("map_laplace"), f->Where("map_laplace"));
  m.String("init", &o->map_laplace.init);
  m.Int("num_starts", &o->map_laplace.num_starts);
  m.Int("num_samples", &o->map_laplace.num_samples);
  m.Int("max_iterations", &o->map_laplace.max_iterations);
  m.Done();
}

void MapLaplaceToJson(const SolverOptions& o, nlohmann::json* j) {
  (*j)["map_laplace"] = o.map_laplace.ToJson();
}

void MapLaplaceValidate(const SolverOptions& o) { o.map_laplace.Validate(); }

// --init is a shared flag (solvers/registry.cc): nuts reads it too.
void AddMapLaplaceFlags(SolverFlags* flags) {
  MapLaplaceOptions& m = flags->options->map_laplace;
  flags->app
      ->add_option("--num-starts", m.num_starts,
                   "map-laplace: LM starts (extra starts are seeded tree-prior draws)")
      ->capture_default_str();
  flags->app->add_option("--num-samples", m.num_samples, "map-laplace: Laplace samples drawn")
      ->capture_default_str();
}

}  // namespace

const SolverEntry& MapLaplaceSolverEntry() {
  static const SolverEntry entry{
      "map-laplace",
      "Ceres Levenberg-Marquardt MAP, Laplace covariance and samples (data association as "
      "max-mixture; the authors' GTSAM baseline)",
      &MapLaplaceFromJson,
      &MapLaplaceToJson,
      &MapLaplaceValidate,
      &AddMapLaplaceFlags,
      &SolveMapLaplace};
  return entry;
}

}  // namespace nsfg
