#include "problems/linear_gaussian.h"

#include <ceres/jet.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "problems/factors.h"
#include "problems/generators.h"
#include "problems/internal/generator_checks.h"
#include "problems/internal/generator_params.h"
#include "problems/math.h"
#include "problems/pose2.h"
#include "problems/random.h"

namespace nsfg {
namespace {

std::string KeyList(const Factor& f) {
  std::string s;
  for (const Key& k : f.keys()) s += (s.empty() ? "" : " ") + k;
  return s;
}

std::string FactorName(const FactorGraph& graph, int i) {
  const Factor& f = *graph.factors()[i];
  return "factor #" + std::to_string(i) + " " + f.TypeName() + " on " + KeyList(f);
}

// The first index k at which an unpivoted Cholesky factorisation of j finds
// a pivot (Schur complement) that is not positive or below 1e-10 j(k, k):
// numerically singular from there on. -1 if none.
int FirstBadPivot(const Eigen::MatrixXd& j) {
  const int n = static_cast<int>(j.rows());
  Eigen::MatrixXd l = Eigen::MatrixXd::Zero(n, n);
  for (int k = 0; k < n; ++k) {
    const double s = j(k, k) - l.row(k).head(k).squaredNorm();
    if (!(s > 1e-10 * std::abs(j(k, k)))) return k;
    l(k, k) = std::sqrt(s);
    for (int i = k + 1; i < n; ++i)
      l(i, k) = (j(i, k) - l.row(i).head(k).dot(l.row(k).head(k))) / l(k, k);
  }
  return -1;
}

// Cholesky J = L L^T with a diagnosis of failure: the unanchored variables
// (Connectivity) if any, else the variable of the first bad pivot.
Eigen::LLT<Eigen::MatrixXd> FactorOrThrow(const Eigen::MatrixXd& j, const FactorGraph& graph,
                                          const Layout& layout, const std::string& who) {
  Eigen::LLT<Eigen::MatrixXd> llt(j);
  bool ok = j.allFinite() && llt.info() == Eigen::Success;
  if (ok) {
    // A tiny pivot relative to J's diagonal is a numerically singular J
    // (an unanchored component factors with pivots ~ 1e-16 J_ii).
    const Eigen::MatrixXd& l = llt.matrixLLT();
    for (int i = 0; i < j.rows() && ok; ++i) ok = l(i, i) * l(i, i) > 1e-10 * j(i, i);
  }
  if (ok) return llt;
  const Connectivity c = graph.AnalyzeConnectivity();
  std::string message =
      who + ": improper posterior: the information matrix is not positive definite";
  if (!c.unanchored.empty()) {
    message += "; no prior factor in the component of:";
    for (const Key& k : c.unanchored) message += " " + k;
  } else if (const int bad = j.allFinite() ? FirstBadPivot(j) : -1; bad >= 0) {
    int v = 0;
    while (v + 1 < layout.num_variables() && layout.Offset(v + 1) <= bad) ++v;
    message += "; first non-positive pivot at variable " + layout.variables()[v].key;
  }
  throw InputError(message);
}

// Fills mean, covariance and log det from J and the right-hand side h (one
// step of iterative refinement on J mu = h).
void SolveInformation(const Eigen::LLT<Eigen::MatrixXd>& llt, const Eigen::MatrixXd& j,
                      const Eigen::VectorXd& h, GaussianTruth* out) {
  const int d = static_cast<int>(j.rows());
  out->mean = llt.solve(h);
  out->mean += llt.solve(h - j * out->mean);
  out->covariance = llt.solve(Eigen::MatrixXd::Identity(d, d));
  out->covariance = 0.5 * (out->covariance + out->covariance.transpose());
  const Eigen::MatrixXd& l = llt.matrixLLT();
  double log_det_j = 0.0;
  for (int i = 0; i < d; ++i) log_det_j += 2.0 * std::log(l(i, i));
  out->log_det_covariance = -log_det_j;
}

// Whitened residual and its Jacobian (rows: residual, columns: the factor's
// coordinates in key order) by forward-mode AD of F::ResidualT.
template <int kDim, int kRes, typename F>
void Linearize(const F& f, const double* const* x, const int* dims, int num_keys,
               Eigen::Matrix<double, kRes, 1>* r, Eigen::Matrix<double, kRes, kDim>* jac) {
  using J = ceres::Jet<double, kDim>;
  J jets[kDim];
  const J* pointers[2];
  int k = 0;
  for (int i = 0; i < num_keys; ++i) {
    pointers[i] = jets + k;
    for (int c = 0; c < dims[i]; ++c, ++k) jets[k] = J(x[i][c], k);
  }
  J out[kRes];
  f.ResidualT(pointers, out);
  for (int row = 0; row < kRes; ++row) {
    (*r)[row] = out[row].a;
    for (int col = 0; col < kDim; ++col) (*jac)(row, col) = out[row].v[col];
  }
}

// Accumulates G^T G and G^T r of one factor into the dense system, G the
// factor's Jacobian with its columns scattered to the layout offsets.
template <int kDim, int kRes>
void Scatter(const Eigen::Matrix<double, kRes, 1>& r, const Eigen::Matrix<double, kRes, kDim>& g,
             const std::vector<int>& offsets, const int* dims, Eigen::MatrixXd* h,
             Eigen::VectorXd* grad, double* cost) {
  const Eigen::Matrix<double, kDim, kDim> gtg = g.transpose() * g;
  const Eigen::Matrix<double, kDim, 1> gtr = g.transpose() * r;
  int ci = 0;
  for (std::size_t a = 0; a < offsets.size(); ++a) {
    int cj = 0;
    for (std::size_t b = 0; b < offsets.size(); ++b) {
      h->block(offsets[a], offsets[b], dims[a], dims[b]) += gtg.block(ci, cj, dims[a], dims[b]);
      cj += dims[b];
    }
    grad->segment(offsets[a], dims[a]) += gtr.segment(ci, dims[a]);
    ci += dims[a];
  }
  *cost += 0.5 * r.squaredNorm();
}

// Gauss-Newton system sum_f G^T G, sum_f G^T r at x; returns 0.5 sum |r|^2.
double BuildSystem(const FactorGraph& graph, const Layout& layout, const Eigen::VectorXd& x,
                   Eigen::MatrixXd* h, Eigen::VectorXd* grad) {
  const int d = layout.dimension();
  h->setZero(d, d);
  grad->setZero(d);
  double cost = 0.0;
  for (int i = 0; i < graph.num_factors(); ++i) {
    const Factor& f = *graph.factors()[i];
    std::vector<int> offsets;
    int dims[2] = {0, 0};
    const double* px[2] = {nullptr, nullptr};
    for (int k = 0; k < f.num_keys() && k < 2; ++k) {
      offsets.push_back(layout.OffsetOf(f.keys()[k]));
      dims[k] = layout.variables()[layout.IndexOf(f.keys()[k])].dimension();
      px[k] = x.data() + offsets.back();
    }
    if (auto* p = dynamic_cast<const R2PriorFactor*>(&f)) {
      Eigen::Matrix<double, 2, 1> r;
      Eigen::Matrix<double, 2, 2> g;
      Linearize<2, 2>(*p, px, dims, 1, &r, &g);
      Scatter<2, 2>(r, g, offsets, dims, h, grad, &cost);
    } else if (auto* b = dynamic_cast<const R2BetweenFactor*>(&f)) {
      Eigen::Matrix<double, 2, 1> r;
      Eigen::Matrix<double, 2, 4> g;
      Linearize<4, 2>(*b, px, dims, 2, &r, &g);
      Scatter<4, 2>(r, g, offsets, dims, h, grad, &cost);
    } else if (auto* sp = dynamic_cast<const SE2PriorFactor*>(&f)) {
      Eigen::Matrix<double, 3, 1> r;
      Eigen::Matrix<double, 3, 3> g;
      Linearize<3, 3>(*sp, px, dims, 1, &r, &g);
      Scatter<3, 3>(r, g, offsets, dims, h, grad, &cost);
    } else if (auto* sb = dynamic_cast<const SE2BetweenFactor*>(&f)) {
      Eigen::Matrix<double, 3, 1> r;
      Eigen::Matrix<double, 3, 6> g;
      Linearize<6, 3>(*sb, px, dims, 2, &r, &g);
      Scatter<6, 3>(r, g, offsets, dims, h, grad, &cost);
    } else {
      throw InputError("laplace truth: " + FactorName(graph, i) +
                       " is not supported (only R2/SE2 Gaussian priors and "
                       "relative factors)");
    }
  }
  return cost;
}

using generator_checks::kNoiseStream;  // generator_checks.h

}  // namespace

bool IsLinearGaussian(const FactorGraph& graph, std::string* reason) {
  for (const Variable& v : graph.variables())
    if (v.space != Space::kR2) {
      if (reason) *reason = "variable " + v.key + " is " + SpaceName(v.space) + ", not R2";
      return false;
    }
  for (int i = 0; i < graph.num_factors(); ++i) {
    const Factor* f = graph.factors()[i].get();
    if (dynamic_cast<const R2PriorFactor*>(f) || dynamic_cast<const R2BetweenFactor*>(f)) continue;
    if (reason)
      *reason = FactorName(graph, i) +
                " is not linear-Gaussian in R^2 (only UnaryR2GaussianPriorFactor and "
                "R2RelativeGaussianLikelihoodFactor are)";
    return false;
  }
  return true;
}

GaussianTruth ExactLinearGaussianPosterior(const FactorGraph& graph) {
  std::string reason;
  if (!IsLinearGaussian(graph, &reason)) throw InputError("linear-gaussian: " + reason);
  GaussianTruth out;
  out.layout = graph.MakeLayout();
  out.method = "exact";
  const int d = out.layout.dimension();
  if (d == 0) throw InputError("linear-gaussian: the graph has no variables");

  // Per factor: U (2x2 upper-triangular whitening), the offsets of its keys
  // with their signs in A, and b.
  struct Row {
    Eigen::Matrix2d u;
    int offset[2];
    double sign[2];
    int num_keys;
    Eigen::Vector2d b;
    double log_normalizer;
  };
  std::vector<Row> rows;
  rows.reserve(graph.num_factors());
  for (const FactorPtr& fp : graph.factors()) {
    Row row;
    if (auto* p = dynamic_cast<const R2PriorFactor*>(fp.get())) {
      row.u = p->noise().sqrt_information();
      row.num_keys = 1;
      row.offset[0] = out.layout.OffsetOf(p->keys()[0]);
      row.sign[0] = 1.0;
      row.b = p->mean();
      row.log_normalizer = p->noise().log_normalizer();
    } else {
      auto* b = static_cast<const R2BetweenFactor*>(fp.get());
      row.u = b->noise().sqrt_information();
      row.num_keys = 2;
      row.offset[0] = out.layout.OffsetOf(b->keys()[0]);
      row.sign[0] = -1.0;
      row.offset[1] = out.layout.OffsetOf(b->keys()[1]);
      row.sign[1] = 1.0;
      row.b = b->measured();
      row.log_normalizer = b->noise().log_normalizer();
    }
    rows.push_back(row);
  }

  // J = sum A^T W A, h = sum A^T W b with W = U^T U.
  Eigen::MatrixXd j = Eigen::MatrixXd::Zero(d, d);
  Eigen::VectorXd h = Eigen::VectorXd::Zero(d);
  for (const Row& row : rows) {
    const Eigen::Matrix2d w = row.u.transpose() * row.u;
    const Eigen::Vector2d wb = w * row.b;
    for (int a = 0; a < row.num_keys; ++a) {
      h.segment<2>(row.offset[a]) += row.sign[a] * wb;
      for (int c = 0; c < row.num_keys; ++c)
        j.block<2, 2>(row.offset[a], row.offset[c]) += row.sign[a] * row.sign[c] * w;
    }
  }
  const Eigen::LLT<Eigen::MatrixXd> llt = FactorOrThrow(j, graph, out.layout, "linear-gaussian");
  SolveInformation(llt, j, h, &out);

  // Eq. (1): log p~(mu) from the residuals at the mean.
  double log_p = 0.0;
  for (const Row& row : rows) {
    Eigen::Vector2d e = -row.b;
    for (int a = 0; a < row.num_keys; ++a) e += row.sign[a] * out.mean.segment<2>(row.offset[a]);
    log_p += row.log_normalizer - 0.5 * (row.u * e).squaredNorm();
  }
  out.log_evidence = log_p + 0.5 * d * kLogTwoPi + 0.5 * out.log_det_covariance;
  if (!std::isfinite(out.log_evidence))
    throw InputError(
        "linear-gaussian: non-finite log evidence (log p~(mean) = " + generator_checks::Str(log_p) +
        ", log det covariance = " + generator_checks::Str(out.log_det_covariance) + ")");
  return out;
}

GaussianTruth LaplaceGaussianPosterior(const FactorGraph& graph, const Values& initial,
                                       const LaplaceTruthOptions& options) {
  if (options.max_iterations < 1)
    throw std::invalid_argument("max_iterations must be >= 1, got " +
                                std::to_string(options.max_iterations));
  GaussianTruth out;
  out.layout = graph.MakeLayout();
  out.method = "laplace";
  const Layout& layout = out.layout;
  const int d = layout.dimension();
  if (d == 0) throw InputError("laplace truth: the graph has no variables");
  for (const Variable& v : layout.variables())
    if (!initial.Has(v.key)) throw InputError("laplace truth: no initial value for " + v.key);
  Eigen::VectorXd x = layout.Flatten(initial);
  auto wrap = [&](Eigen::VectorXd* v) {
    for (int i = 0; i < d; ++i)
      if (layout.IsCircularCoordinate(i)) (*v)[i] = WrapAngle((*v)[i]);
  };
  wrap(&x);

  Eigen::MatrixXd h;
  Eigen::VectorXd grad;
  bool converged = false;
  for (int it = 0; it < options.max_iterations && !converged; ++it) {
    BuildSystem(graph, layout, x, &h, &grad);
    const Eigen::LLT<Eigen::MatrixXd> llt = FactorOrThrow(h, graph, layout, "laplace truth");
    const Eigen::VectorXd step = -llt.solve(grad);
    x += step;
    wrap(&x);
    out.iterations = it + 1;
    converged =
        step.cwiseAbs().maxCoeff() <= options.step_tolerance * (1.0 + x.cwiseAbs().maxCoeff());
  }
  if (!converged)
    throw std::runtime_error("laplace truth: Gauss-Newton did not converge in " +
                             std::to_string(options.max_iterations) + " iterations");
  BuildSystem(graph, layout, x, &h, &grad);
  const Eigen::LLT<Eigen::MatrixXd> llt = FactorOrThrow(h, graph, layout, "laplace truth");
  out.mean = x;
  out.covariance = llt.solve(Eigen::MatrixXd::Identity(d, d));
  out.covariance = 0.5 * (out.covariance + out.covariance.transpose());
  const Eigen::MatrixXd& l = llt.matrixLLT();
  double log_det_h = 0.0;
  for (int i = 0; i < d; ++i) log_det_h += 2.0 * std::log(l(i, i));
  out.log_det_covariance = -log_det_h;
  const FlatEvaluator evaluator(graph, layout);
  const double log_p = evaluator.LogPosterior(x.data());
  out.log_evidence = log_p + 0.5 * d * kLogTwoPi + 0.5 * out.log_det_covariance;
  if (!std::isfinite(out.log_evidence))
    throw InputError("laplace truth: non-finite log evidence (log p~(MAP) = " +
                     generator_checks::Str(log_p) + ")");
  return out;
}

// --- Generator
// ----------------------------------------------------------------------

const char* LinearGaussianSpaceName(Space space) { return space == Space::kSE2 ? "se2" : "r2"; }

Space ParseLinearGaussianSpace(const std::string& name) {
  if (name == "r2") return Space::kR2;
  if (name == "se2") return Space::kSE2;
  throw std::invalid_argument("space must be r2 or se2, got \"" + name + "\"");
}

void LinearGaussianOptions::Validate() const {
  generator_checks::RequireAtLeast(num_poses, 1, "num_poses");
  if (space != Space::kR2 && space != Space::kSE2)
    generator_checks::Invalid("space", std::string("must be r2 or se2, got ") + SpaceName(space));
  generator_checks::RequireAtLeast(grid_size, 2, "grid_size");
  generator_checks::RequirePositive(cell_scale, "cell_scale");
  generator_checks::RequireProbability(loop_fraction, "loop_fraction");
  generator_checks::RequirePositive(prior_sigma, "prior_sigma");
  generator_checks::RequirePositive(odometry_sigma, "odometry_sigma");
  generator_checks::RequirePositive(rotation_sigma, "rotation_sigma");
}

Problem GenerateLinearGaussian(const LinearGaussianOptions& o, std::uint64_t seed) {
  o.Validate();
  // The skeleton: the pose-graph generator's walk and loop pairs (its
  // geometry and existence streams), noise-free so that none of its noise
  // draws matter; our measurements are drawn below from stream 1.
  PoseGraphOptions pg;
  pg.num_poses = o.num_poses;
  pg.grid_size = o.grid_size;
  pg.cell_scale = o.cell_scale;
  pg.loop_closure_probability = o.loop_fraction;
  pg.noise_free = true;
  const Problem skeleton = GeneratePoseGraph(pg, seed);

  Rng noise(seed, kNoiseStream);
  auto draw = [&](double sigma) { return o.noise_free ? 0.0 : sigma * noise.Normal(); };
  Problem p;
  const bool se2 = o.space == Space::kSE2;
  for (const Variable& v : skeleton.graph.variables()) {
    const Pose2 truth = skeleton.ground_truth.PoseAt(v.key);
    p.graph.AddVariable(Variable{v.key, VariableKind::kPose, o.space});
    if (se2) {
      p.ground_truth.SetPose(v.key, truth);
    } else {
      p.ground_truth.SetPoint(v.key, truth.translation());
    }
  }
  const Eigen::Matrix2d c_prior = o.prior_sigma * o.prior_sigma * Eigen::Matrix2d::Identity();
  const Eigen::Matrix2d c_rel = o.odometry_sigma * o.odometry_sigma * Eigen::Matrix2d::Identity();
  for (const FactorPtr& f : skeleton.graph.factors()) {
    if (f->num_keys() == 1) {  // the prior on X0
      const Key& k = f->keys()[0];
      if (se2) {
        const Eigen::Vector3d e(draw(o.prior_sigma), draw(o.prior_sigma), draw(o.rotation_sigma));
        const Pose2 mean = skeleton.ground_truth.PoseAt(k).Compose(Pose2::Exp(e));
        const Eigen::Vector3d s(o.prior_sigma, o.prior_sigma, o.rotation_sigma);
        p.graph.AddFactor(
            FactorPtr(SE2PriorFactor::Create(k, mean, s.cwiseProduct(s).asDiagonal())));
      } else {
        const Eigen::Vector2d e(draw(o.prior_sigma), draw(o.prior_sigma));
        p.graph.AddFactor(std::make_shared<R2PriorFactor>(k, p.ground_truth.PointAt(k) + e,
                                                          "covariance", c_prior));
      }
    } else {
      const Key& ki = f->keys()[0];
      const Key& kj = f->keys()[1];
      if (se2) {
        const Eigen::Vector3d e(draw(o.odometry_sigma), draw(o.odometry_sigma),
                                draw(o.rotation_sigma));
        const Pose2 exact =
            skeleton.ground_truth.PoseAt(ki).Between(skeleton.ground_truth.PoseAt(kj));
        const Pose2 m = exact.Compose(Pose2::Exp(e));
        const Eigen::Vector3d s(o.odometry_sigma, o.odometry_sigma, o.rotation_sigma);
        p.graph.AddFactor(std::make_shared<SE2BetweenFactor>(
            ki, kj, Eigen::Vector3d(m.x(), m.y(), m.theta()), s.cwiseProduct(s).asDiagonal()));
      } else {
        const Eigen::Vector2d e(draw(o.odometry_sigma), draw(o.odometry_sigma));
        const Eigen::Vector2d m = p.ground_truth.PointAt(kj) - p.ground_truth.PointAt(ki) + e;
        p.graph.AddFactor(std::make_shared<R2BetweenFactor>(ki, kj, m, "covariance", c_rel));
      }
    }
  }
  p.metadata = nlohmann::json::object();
  p.metadata["generator"] = kLinearGaussianKind;
  p.metadata["parameters"] = o.ToJson();
  p.metadata["seed"] = seed;
  p.metadata["schema_version"] = kProblemSchemaVersion;
  return p;
}

namespace {

// The parameters of a linear-Gaussian problem but `space` (metadata and
// suite params).
template <typename O, typename V>
void LinearGaussianParams(O& o, V&& field) {
  field("num_poses", o.num_poses);
  field("grid_size", o.grid_size);
  field("cell_scale", o.cell_scale);
  field("loop_fraction", o.loop_fraction);
  field("prior_sigma", o.prior_sigma);
  field("odometry_sigma", o.odometry_sigma);
  field("rotation_sigma", o.rotation_sigma);
  field("noise_free", o.noise_free);
}

}  // namespace

nlohmann::json LinearGaussianOptions::ToJson() const {
  nlohmann::json j =
      internal::WriteParams(*this, [](auto& o, auto&& f) { LinearGaussianParams(o, f); });
  j["space"] = LinearGaussianSpaceName(space);
  return j;
}

LinearGaussianOptions LinearGaussianOptions::FromJson(const nlohmann::json& params,
                                                      const std::string& where) {
  std::string space = LinearGaussianSpaceName(LinearGaussianOptions().space);
  LinearGaussianOptions o = internal::ParamsFromJson<LinearGaussianOptions>(
      params, where, [](auto& x, auto&& f) { LinearGaussianParams(x, f); },
      [&](JsonFields& f, LinearGaussianOptions&) { f.String("space", &space); });
  if (space != "r2" && space != "se2")
    throw InputError(where + ".space: expected r2 or se2, got \"" + space + "\"");
  o.space = ParseLinearGaussianSpace(space);
  return o;
}

}  // namespace nsfg
