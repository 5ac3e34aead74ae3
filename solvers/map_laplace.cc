#include "solvers/map_laplace.h"

#include <CLI/CLI.hpp>
#include <ceres/autodiff_cost_function.h>
#include <ceres/autodiff_manifold.h>
#include <ceres/ceres.h>
#include <ceres/covariance.h>

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>
#include <vector>

#include "problems/core.h"
#include "problems/factors.h"
#include "problems/math.h"
#include "problems/point_observation_factor.h"
#include "problems/random.h"
#include "solvers/registry.h"
#include "solvers/solver.h"
#include "solvers/tree_split.h"

namespace nsfg {
namespace {

// Stream ids of this solver's generators.
constexpr std::uint64_t kInitStream =
    (1ULL << 63) + 101;  // per start: + start index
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
    const Eigen::Matrix<T, 3, 1> d =
        Pose2T<T>::FromArray(y).Minus(Pose2T<T>::FromArray(x));
    for (int i = 0; i < 3; ++i) y_minus_x[i] = d[i];
    return true;
  }
};

// Adapts a concrete factor's templated ResidualT.
template <typename F>
struct Whitened {
  const F* f;
  template <typename T>
  void ResidualT(const T* const* x, T* r) const {
    f->ResidualT(x, r);
  }
};

// Unobserved sensor-network term (w = 0): l = log(1 - exp(-d^2/2R^2)) <= 0,
//   r = sqrt(-2 l),  0.5 r^2 = -l  (exact value and gradient).
// Where -2 l underflows to 0 (far away: l -> 0) r = 0 with zero derivative
// (sqrt has an infinite slope at 0; the true gradient there is ~0).
struct UnobservedSensor {
  const SensorRangeFactor* f;
  template <typename T>
  void ResidualT(const T* const* x, T* r) const {
    using std::sqrt;
    const T minus_two_l = T(-2.0) * f->Evaluate(x);
    if (!(minus_two_l > T(1e-300))) {
      r[0] = T(0.0) * x[0][0];
      return;
    }
    r[0] = sqrt(minus_two_l);
  }
};

template <typename A>
struct UnaryFunctor {
  A a;
  template <typename T>
  bool operator()(const T* x0, T* r) const {
    // Two slots (the second unused) so that factors whose Distance reads
    // x[1] only in their binary form compile without array-bounds warnings.
    const T* x[2] = {x0, x0};
    a.ResidualT(x, r);
    return true;
  }
};
template <typename A>
struct BinaryFunctor {
  A a;
  template <typename T>
  bool operator()(const T* x0, const T* x1, T* r) const {
    const T* x[2] = {x0, x1};
    a.ResidualT(x, r);
    return true;
  }
};

template <int R, int D0, typename A>
ceres::CostFunction* Unary(A a) {
  return new ceres::AutoDiffCostFunction<UnaryFunctor<A>, R, D0>(
      new UnaryFunctor<A>{a});
}
template <int R, int D0, int D1, typename A>
ceres::CostFunction* Binary(A a) {
  return new ceres::AutoDiffCostFunction<BinaryFunctor<A>, R, D0, D1>(
      new BinaryFunctor<A>{a});
}

std::unique_ptr<ceres::CostFunction> MakeCost(const Factor& factor);

// Max-mixture over components (see map_laplace.h):
//   k* = argmin_k 0.5 |r_k|^2 - c_k,  r = [r_k*; 0 pad; sqrt(2 (c_max -
//   c_k*))].
// The component is re-chosen at every evaluation; the Jacobian is that of
// the chosen component (the offset row is constant).
class MaxMixtureCost : public ceres::CostFunction {
 public:
  struct Component {
    std::unique_ptr<ceres::CostFunction> cost;
    std::vector<int> blocks;             // factor block of each component block
    double log_weight_normalizer = 0.0;  // c_k = log w_k + LogNormalizer_k
  };

  MaxMixtureCost(std::vector<Component> components,
                 const std::vector<int>& block_sizes)
      : components_(std::move(components)) {
    int max_dim = 0;
    c_max_ = kNegInf;
    for (const Component& c : components_) {
      max_dim = std::max(max_dim, c.cost->num_residuals());
      c_max_ = std::max(c_max_, c.log_weight_normalizer);
    }
    offset_row_ = max_dim;
    set_num_residuals(max_dim + 1);
    for (int s : block_sizes) mutable_parameter_block_sizes()->push_back(s);
  }

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const int n = num_residuals();
    std::vector<double> r(n);
    int best = -1;
    double best_cost = std::numeric_limits<double>::infinity();
    std::vector<const double*> p;
    for (std::size_t k = 0; k < components_.size(); ++k) {
      const Component& c = components_[k];
      p.clear();
      for (int b : c.blocks) p.push_back(parameters[b]);
      if (!c.cost->Evaluate(p.data(), r.data(), nullptr)) continue;
      double sq = 0.0;
      for (int i = 0; i < c.cost->num_residuals(); ++i) sq += r[i] * r[i];
      const double cost = 0.5 * sq - c.log_weight_normalizer;
      if (best < 0 || cost < best_cost) {
        best = static_cast<int>(k);
        best_cost = cost;
      }
    }
    if (best < 0) return false;
    const Component& c = components_[best];
    p.clear();
    for (int b : c.blocks) p.push_back(parameters[b]);
    const int m = c.cost->num_residuals();
    std::vector<std::vector<double>> jac(c.blocks.size());
    std::vector<double*> jac_ptr(c.blocks.size(), nullptr);
    if (jacobians) {
      for (std::size_t j = 0; j < c.blocks.size(); ++j) {
        jac[j].resize(static_cast<std::size_t>(m) *
                      parameter_block_sizes()[c.blocks[j]]);
        jac_ptr[j] = jac[j].data();
      }
    }
    if (!c.cost->Evaluate(p.data(), residuals,
                          jacobians ? jac_ptr.data() : nullptr))
      return false;
    for (int i = m; i < n; ++i) residuals[i] = 0.0;
    residuals[offset_row_] =
        std::sqrt(2.0 * std::max(0.0, c_max_ - c.log_weight_normalizer));
    if (jacobians) {
      for (std::size_t b = 0; b < parameter_block_sizes().size(); ++b)
        if (jacobians[b])
          std::fill(jacobians[b], jacobians[b] + n * parameter_block_sizes()[b],
                    0.0);
      for (std::size_t j = 0; j < c.blocks.size(); ++j) {
        double* out = jacobians[c.blocks[j]];
        if (!out) continue;
        const int size = parameter_block_sizes()[c.blocks[j]];
        // Row-major: rows 0..m-1 of the component, then zeros.
        std::copy(jac[j].begin(), jac[j].end(), out);
        (void)size;
      }
    }
    return true;
  }

 private:
  std::vector<Component> components_;
  double c_max_ = 0.0;
  int offset_row_ = 0;
};

std::vector<int> BlockSizes(const Factor& f) {
  std::vector<int> sizes;
  for (Space s : f.KeySpaces()) sizes.push_back(SpaceDimension(s));
  return sizes;
}

// The Ceres cost of one factor (parameter blocks in key order); throws
// InputError for a class without a MAP form.
std::unique_ptr<ceres::CostFunction> MakeCost(const Factor& factor) {
  using P = std::unique_ptr<ceres::CostFunction>;
  if (const auto* f = dynamic_cast<const SE2PriorFactor*>(&factor))
    return P(Unary<3, 3>(Whitened<SE2PriorFactor>{f}));
  if (const auto* f = dynamic_cast<const R2PriorFactor*>(&factor))
    return P(Unary<2, 2>(Whitened<R2PriorFactor>{f}));
  if (const auto* f = dynamic_cast<const R2RangePriorFactor*>(&factor))
    return P(Unary<1, 2>(Whitened<R2RangePriorFactor>{f}));
  if (const auto* f = dynamic_cast<const SE2BetweenFactor*>(&factor))
    return P(Binary<3, 3, 3>(Whitened<SE2BetweenFactor>{f}));
  if (const auto* f = dynamic_cast<const R2BetweenFactor*>(&factor))
    return P(Binary<2, 2, 2>(Whitened<R2BetweenFactor>{f}));
  if (const auto* f = dynamic_cast<const SE2PointObservationFactor*>(&factor))
    return P(Binary<2, 3, 2>(Whitened<SE2PointObservationFactor>{f}));
  if (const auto* f = dynamic_cast<const SE2BearingFactor*>(&factor))
    return P(Binary<1, 3, 3>(Whitened<SE2BearingFactor>{f}));
  if (const auto* f = dynamic_cast<const RangeFactor*>(&factor)) {
    switch (f->kind()) {
      case RangeFactor::Kind::kSE2R2:
        return P(Binary<1, 3, 2>(Whitened<RangeFactor>{f}));
      case RangeFactor::Kind::kSE2SE2:
        return P(Binary<1, 3, 3>(Whitened<RangeFactor>{f}));
      case RangeFactor::Kind::kR2R2:
        return P(Binary<1, 2, 2>(Whitened<RangeFactor>{f}));
    }
  }
  if (const auto* f = dynamic_cast<const SensorRangeFactor*>(&factor)) {
    if (f->observed())
      return f->unary() ? P(Unary<1, 2>(Whitened<SensorRangeFactor>{f}))
                        : P(Binary<1, 2, 2>(Whitened<SensorRangeFactor>{f}));
    return f->unary() ? P(Unary<1, 2>(UnobservedSensor{f}))
                      : P(Binary<1, 2, 2>(UnobservedSensor{f}));
  }
  if (const auto* f = dynamic_cast<const DataAssociationFactor*>(&factor)) {
    std::vector<MaxMixtureCost::Component> components;
    for (int k = 0; k < f->num_components(); ++k) {
      if (!(f->weight(k) > 0.0))
        continue;  // a zero-weight hypothesis never wins
      MaxMixtureCost::Component c;
      c.cost = MakeCost(f->component(k));
      c.blocks = {0, f->component_slot(k)};
      c.log_weight_normalizer =
          std::log(f->weight(k)) + f->component(k).LogNormalizer();
      components.push_back(std::move(c));
    }
    return std::make_unique<MaxMixtureCost>(std::move(components),
                                            BlockSizes(factor));
  }
  if (const auto* f = dynamic_cast<const NullHypothesisFactor*>(&factor)) {
    std::vector<MaxMixtureCost::Component> components;
    for (int k = 0; k < 2; ++k) {
      if (!(f->weight(k) > 0.0)) continue;
      MaxMixtureCost::Component c;
      c.cost = MakeCost(f->component(k));
      for (int j = 0; j < f->num_keys(); ++j) c.blocks.push_back(j);
      c.log_weight_normalizer =
          std::log(f->weight(k)) + f->component(k).LogNormalizer();
      components.push_back(std::move(c));
    }
    return std::make_unique<MaxMixtureCost>(std::move(components),
                                            BlockSizes(factor));
  }
  throw InputError(std::string("map-laplace: factor class ") +
                   factor.TypeName() + " has no MAP cost");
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
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
      .count();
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
    throw std::invalid_argument(
        "map_laplace.max_iterations: must be >= 1, got " +
        std::to_string(max_iterations));
  if (!(function_tolerance >= 0.0) || !(gradient_tolerance >= 0.0) ||
      !(parameter_tolerance >= 0.0))
    throw std::invalid_argument("map_laplace.*_tolerance: must be >= 0");
  if (init == "values" && initial_values.size() == 0)
    throw std::invalid_argument(
        "map_laplace.initial_values: init \"values\" needs initial values");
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

SolverResult SolveMapLaplace(const FactorGraph& graph,
                             const SolverOptions& options) {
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
    for (const Key& k : f->keys())
      ptrs.push_back(x.data() + layout.OffsetOf(k));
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
      dim > 600 &&
      ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE);
  solver_options.linear_solver_type =
      sparse ? ceres::SPARSE_NORMAL_CHOLESKY : ceres::DENSE_QR;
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
                      {"termination", ceres::TerminationTypeToString(
                                          summary.termination_type)}});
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
  r.diagnostics["linear_solver"] =
      sparse ? "SPARSE_NORMAL_CHOLESKY" : "DENSE_QR";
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
    co.algorithm_type =
        ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE)
            ? ceres::SPARSE_QR
            : ceres::DENSE_SVD;
    co.num_threads = options.threads;
    ceres::Covariance covariance(co);
    const std::vector<const double*> const_blocks(blocks.begin(), blocks.end());
    if (dim > 0 && covariance.Compute(const_blocks, &problem)) {
      // Row-major output; sigma is symmetric, so the Eigen storage order
      // does not matter.
      if (covariance.GetCovarianceMatrixInTangentSpace(const_blocks,
                                                       sigma.data()))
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
      for (int k = crs.rows[row]; k < crs.rows[row + 1]; ++k)
        jac(row, crs.cols[k]) = crs.values[k];
    const Eigen::MatrixXd h = jac.transpose() * jac;
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(h);
    const Eigen::VectorXd lambda = eig.eigenvalues();
    const double lambda_max =
        lambda.size() ? std::max(lambda.maxCoeff(), 0.0) : 0.0;
    const double tol = lambda_max * 1e-12 * std::max(1, dim);
    Eigen::VectorXd inv = Eigen::VectorXd::Zero(dim);
    int rank = 0;
    for (int i = 0; i < dim; ++i)
      if (lambda[i] > tol) {
        inv[i] = 1.0 / lambda[i];
        ++rank;
      }
    sigma =
        eig.eigenvectors() * inv.asDiagonal() * eig.eigenvectors().transpose();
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
      for (int j = 0; j < dim; ++j)
        flat[static_cast<std::size_t>(i) * dim + j] = sigma(i, j);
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
    r.log_evidence_error =
        0.0;  // an approximation, not an estimate with a standard error
    r.diagnostics["log_det_covariance"] = log_det;
  } else {
    r.has_evidence = false;
    r.diagnostics["evidence_note"] =
        "Laplace evidence undefined (singular Hessian or -inf at MAP)";
  }

  // --- Samples: e ~ N(0, Sigma) with Sigma = U diag(lambda) U^T. ---
  const Eigen::MatrixXd root =
      eig.eigenvectors() * lambda.cwiseMax(0.0).cwiseSqrt().asDiagonal();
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
        const Pose2 p =
            Pose2::FromArray(x.data() + off).Plus(e.segment<3>(off));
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
      &MapLaplaceFromJson, &MapLaplaceToJson, &MapLaplaceValidate, &AddMapLaplaceFlags,
      &SolveMapLaplace};
  return entry;
}

}  // namespace nsfg
