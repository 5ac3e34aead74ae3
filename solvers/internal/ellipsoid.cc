#include "solvers/internal/ellipsoid.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>

#include "problems/core.h"

namespace nsfg::internal {
namespace {

// Eigenvalue floors of a shape matrix: relative to the largest eigenvalue
// (axis ratio 1e-6, well above the eigen-solver's absolute accuracy of
// ~1e-16 of the largest) and absolute (identical points; keeps 1/s finite
// and (x - c)/s below overflow for |x - c| <= 1e100).
constexpr double kRelativeEigenFloor = 1e-12;
constexpr double kAbsoluteEigenFloor = 1e-200;
// Columns processed per block when fitting (bounded temporaries).
constexpr int kChunk = 256;

}  // namespace

double LogUnitBallVolume(int dim) {
  NSFG_CHECK(dim >= 0) << "dim = " << dim;
  // V_0 = 1, V_1 = 2, V_d = V_(d-2) 2 pi / d; summed in logs.
  double log_v = (dim % 2 == 0) ? 0.0 : std::log(2.0);
  for (int d = (dim % 2 == 0) ? 2 : 3; d <= dim; d += 2) {
    log_v += std::log(kTwoPi / d);
  }
  return log_v;
}

Ellipsoid::Ellipsoid(const Eigen::VectorXd& center, const Eigen::MatrixXd& shape)
    : center_(center) {
  const int d = static_cast<int>(center.size());
  NSFG_CHECK(d >= 1) << "empty ellipsoid";
  NSFG_CHECK(shape.rows() == d && shape.cols() == d)
      << "shape is " << shape.rows() << "x" << shape.cols() << ", dim " << d;
  NSFG_CHECK(center.allFinite()) << "non-finite ellipsoid centre";
  NSFG_CHECK(shape.allFinite()) << "non-finite ellipsoid shape matrix";
  const Eigen::MatrixXd sym = 0.5 * (shape + shape.transpose());
  const double diag_max = std::max(sym.diagonal().maxCoeff(), 0.0);

  // Fast path: a well-conditioned Cholesky factor. Its pivots L_ii^2 are
  // conditional variances, bounded below by the smallest eigenvalue, so a
  // tiny pivot flags a (near-)degenerate shape.
  Eigen::LLT<Eigen::MatrixXd> llt(sym);
  bool ok = llt.info() == Eigen::Success;
  if (ok) {
    axes_ = llt.matrixL();
    const double pivot_min = axes_.diagonal().cwiseAbs2().minCoeff();
    ok = axes_.allFinite() &&
         pivot_min >= std::max(kRelativeEigenFloor * diag_max, kAbsoluteEigenFloor);
  }
  if (!ok) {
    // Regularise: clamp the eigenvalues from below, rebuild, factor.
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(sym);
    Eigen::VectorXd lambda;
    Eigen::MatrixXd v;
    if (eig.info() == Eigen::Success) {
      lambda = eig.eigenvalues();
      v = eig.eigenvectors();
    } else {  // not expected for finite symmetric input
      lambda = Eigen::VectorXd::Constant(d, diag_max);
      v = Eigen::MatrixXd::Identity(d, d);
    }
    const double lambda_max = std::max(lambda.maxCoeff(), 0.0);
    double floor = std::max(kRelativeEigenFloor * lambda_max, kAbsoluteEigenFloor);
    for (int i = 0; i < d; ++i) lambda[i] = std::max(lambda[i], floor);
    Eigen::MatrixXd regular = v * lambda.asDiagonal() * v.transpose();
    regular = 0.5 * (regular + regular.transpose()).eval();
    for (int attempt = 0;; ++attempt) {
      Eigen::LLT<Eigen::MatrixXd> llt2(regular);
      if (llt2.info() == Eigen::Success) {
        axes_ = llt2.matrixL();
        if (axes_.allFinite() && axes_.diagonal().minCoeff() > 0.0) break;
      }
      if (attempt >= 20) {  // give up on the shape: a sphere
        axes_ =
            Eigen::MatrixXd::Identity(d, d) * std::sqrt(std::max(lambda_max, kAbsoluteEigenFloor));
        break;
      }
      // Rounding made the rebuilt matrix indefinite: add a growing ridge.
      regular.diagonal().array() += floor;
      floor *= 10.0;
    }
  }
  inv_axes_t_ =
      axes_.triangularView<Eigen::Lower>().solve(Eigen::MatrixXd::Identity(d, d)).transpose();
  log_volume_ = LogUnitBallVolume(d);
  for (int i = 0; i < d; ++i) log_volume_ += std::log(axes_(i, i));
  NSFG_CHECK(inv_axes_t_.allFinite() && std::isfinite(log_volume_))
      << "ellipsoid regularisation failed";
}

Eigen::MatrixXd Ellipsoid::Shape() const { return axes_ * axes_.transpose(); }

double Ellipsoid::Distance2(const double* x) const {
  const int d = dim();
  const double* c = center_.data();
  const double* w = inv_axes_t_.data();
  double r2 = 0.0;
  for (int i = 0; i < d; ++i) {
    // z_i = (L^-1 (x - c))_i; column i of (L^-1)^T is upper-triangular.
    const double* wi = w + static_cast<std::ptrdiff_t>(i) * d;
    double z = 0.0;
    for (int j = 0; j <= i; ++j) z += wi[j] * (x[j] - c[j]);
    r2 += z * z;
  }
  return r2;
}

void Ellipsoid::Whiten(const double* x, double* z) const {
  const int d = dim();
  const double* c = center_.data();
  const double* w = inv_axes_t_.data();
  for (int i = 0; i < d; ++i) {
    const double* wi = w + static_cast<std::ptrdiff_t>(i) * d;
    double zi = 0.0;
    for (int j = 0; j <= i; ++j) zi += wi[j] * (x[j] - c[j]);
    z[i] = zi;
  }
}

Eigen::VectorXd Ellipsoid::Distances2(const Eigen::Ref<const Eigen::MatrixXd>& points) const {
  NSFG_CHECK(points.rows() == dim()) << "points have " << points.rows() << " rows, dim " << dim();
  const int n = static_cast<int>(points.cols());
  Eigen::VectorXd out(n);
  Eigen::MatrixXd delta(dim(), kChunk), z(dim(), kChunk);
  for (int start = 0; start < n; start += kChunk) {
    const int m = std::min(kChunk, n - start);
    delta.leftCols(m) = points.middleCols(start, m).colwise() - center_;
    z.leftCols(m).noalias() = inv_axes_t_.transpose() * delta.leftCols(m);
    out.segment(start, m) = z.leftCols(m).colwise().squaredNorm().transpose();
  }
  return out;
}

double Ellipsoid::MaxDistance2(const Eigen::Ref<const Eigen::MatrixXd>& points,
                               const std::vector<int>& indices) const {
  const int n = static_cast<int>(indices.size());
  double f_max = 0.0;
  Eigen::MatrixXd delta(dim(), kChunk), z(dim(), kChunk);
  for (int start = 0; start < n; start += kChunk) {
    const int m = std::min(kChunk, n - start);
    for (int c = 0; c < m; ++c) {
      delta.col(c) = points.col(indices[start + c]) - center_;
    }
    z.leftCols(m).noalias() = inv_axes_t_.transpose() * delta.leftCols(m);
    f_max = std::max(f_max, z.leftCols(m).colwise().squaredNorm().maxCoeff());
  }
  return f_max;
}

void Ellipsoid::ScaleLogVolume(double delta_log_volume) {
  NSFG_CHECK(std::isfinite(delta_log_volume)) << "delta_log_volume = " << delta_log_volume;
  const double f = std::exp(delta_log_volume / dim());
  axes_ *= f;
  inv_axes_t_ /= f;
  log_volume_ += delta_log_volume;
}

void Ellipsoid::MajorAxisEndpoints(Eigen::VectorXd* lo, Eigen::VectorXd* hi) const {
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(Shape());
  Eigen::VectorXd v;
  if (eig.info() == Eigen::Success) {
    const int d = dim();
    // Eigenvalues ascending: the last is the largest.
    v = eig.eigenvectors().col(d - 1) * std::sqrt(std::max(eig.eigenvalues()[d - 1], 0.0));
  } else {
    v = axes_.col(0);
  }
  *lo = center_ - v;
  *hi = center_ + v;
}

namespace {

// Ledoit-Wolf intensity rho in [0, 1] for shrinking the correlations of
// the MLE covariance `s` of the columns `indices` of `points` (centre
// `center`) towards zero: the Ledoit & Wolf (2004, J. Multivariate Anal.
// 88, 365) formula applied to the standardised points z = D^-1/2 (x - c),
// D = diag(s), with target I; that is the "target D" estimator of Schaefer &
// Strimmer (2005). rho = min(b2, d2) / d2 with d2 = ||R - I||_F^2 (R the
// correlation matrix) and b2 = n^-2 sum_k ||z_k z_k^T - R||_F^2.
double CorrelationShrinkage(const Eigen::Ref<const Eigen::MatrixXd>& points,
                            const std::vector<int>& indices, const Eigen::VectorXd& center,
                            const Eigen::MatrixXd& s) {
  const int d = static_cast<int>(points.rows());
  const int n = static_cast<int>(indices.size());
  if (d < 2) return 0.0;
  Eigen::VectorXd inv_sd(d);
  for (int k = 0; k < d; ++k) {
    inv_sd[k] = s(k, k) > 0.0 ? 1.0 / std::sqrt(s(k, k)) : 0.0;
  }
  const Eigen::MatrixXd r = inv_sd.asDiagonal() * s * inv_sd.asDiagonal();
  Eigen::MatrixXd off = r;
  off.diagonal().setZero();
  const double d2 = off.squaredNorm();
  if (!(d2 > 0.0)) return 0.0;  // no correlations to shrink
  const double r_norm2 = r.squaredNorm();
  // ||z z^T - R||^2 = |z|^4 - 2 z^T R z + ||R||^2.
  double b2 = 0.0;
  Eigen::MatrixXd z(d, kChunk), rz(d, kChunk);
  for (int start = 0; start < n; start += kChunk) {
    const int m = std::min(kChunk, n - start);
    for (int c = 0; c < m; ++c) {
      z.col(c) = (points.col(indices[start + c]) - center).cwiseProduct(inv_sd);
    }
    rz.leftCols(m).noalias() = r * z.leftCols(m);
    for (int c = 0; c < m; ++c) {
      const double q = z.col(c).squaredNorm();
      b2 += q * q - 2.0 * z.col(c).dot(rz.col(c)) + r_norm2;
    }
  }
  b2 /= static_cast<double>(n) * n;
  const double rho = std::min(std::max(b2, 0.0), d2) / d2;
  return std::isfinite(rho) ? rho : 0.0;
}

// dynesty 1.1 `bounding_ellipsoid` of the columns `indices` of `points`,
// optionally with shrunk correlations. Works in chunks of kChunk columns: no
// n-sized temporaries.
Ellipsoid FitIndexed(const Eigen::Ref<const Eigen::MatrixXd>& points,
                     const std::vector<int>& indices, double log_min_volume,
                     bool shrink_correlations) {
  const int d = static_cast<int>(points.rows());
  const int n = static_cast<int>(indices.size());
  NSFG_CHECK(d >= 1 && n >= 1) << "need at least one point, got " << d << "x" << n;
  Eigen::VectorXd center = Eigen::VectorXd::Zero(d);
  for (int j : indices) center += points.col(j);
  center /= n;
  NSFG_CHECK(center.allFinite()) << "non-finite point";
  Eigen::MatrixXd shape = Eigen::MatrixXd::Zero(d, d);
  if (n > 1) {
    Eigen::MatrixXd delta(d, kChunk);
    for (int start = 0; start < n; start += kChunk) {
      const int m = std::min(kChunk, n - start);
      for (int c = 0; c < m; ++c) {
        delta.col(c) = points.col(indices[start + c]) - center;
      }
      shape.selfadjointView<Eigen::Lower>().rankUpdate(delta.leftCols(m));
    }
    shape = shape.selfadjointView<Eigen::Lower>();
    shape /= n;  // MLE covariance
    if (shrink_correlations) {
      const double rho = CorrelationShrinkage(points, indices, center, shape);
      const Eigen::VectorXd diag = shape.diagonal();
      shape *= 1.0 - rho;
      shape.diagonal() += rho * diag;
    }
    // (d + 2) * unbiased covariance.
    shape *= static_cast<double>(d + 2) * n / (n - 1);
  }
  Ellipsoid ell(center, shape);

  // Expand (never shrink) so the outermost point is just inside.
  const double f_max = ell.MaxDistance2(points, indices);
  NSFG_CHECK(std::isfinite(f_max)) << "non-finite point";
  const double one_minus_a_bit = 1.0 - std::sqrt(std::numeric_limits<double>::epsilon());
  if (f_max > one_minus_a_bit) {
    // Volume scales as (shape factor)^(d/2).
    ell.ScaleLogVolume(0.5 * d * std::log(f_max / one_minus_a_bit));
  }
  if (log_min_volume > ell.log_volume() && std::isfinite(log_min_volume)) {
    ell.ScaleLogVolume(log_min_volume - ell.log_volume());
  }
  return ell;
}

// Splits `indices` into two clusters by Lloyd's 2-means initialised at `c0`,
// `c1`. Returns false if a cluster became empty.
bool TwoMeans(const Eigen::Ref<const Eigen::MatrixXd>& points, const std::vector<int>& indices,
              Eigen::VectorXd c0, Eigen::VectorXd c1, int iterations, std::vector<int>* labels) {
  const int d = static_cast<int>(points.rows());
  const int n = static_cast<int>(indices.size());
  labels->assign(n, -1);
  for (int it = 0; it < std::max(iterations, 1); ++it) {
    bool changed = false;
    int n0 = 0;
    // |p - c1|^2 < |p - c0|^2  <=>  p . (c1 - c0) > (|c1|^2 - |c0|^2) / 2.
    const Eigen::VectorXd w = c1 - c0;
    const double threshold = 0.5 * (c1.squaredNorm() - c0.squaredNorm());
    for (int j = 0; j < n; ++j) {
      const double* p = points.col(indices[j]).data();
      double proj = 0.0;
      for (int k = 0; k < d; ++k) proj += p[k] * w[k];
      const int label = proj > threshold ? 1 : 0;
      changed |= label != (*labels)[j];
      (*labels)[j] = label;
      n0 += label == 0;
    }
    if (!changed) break;
    if (n0 == 0 || n0 == n) return false;
    c0.setZero();
    c1.setZero();
    for (int j = 0; j < n; ++j) {
      if ((*labels)[j] == 0) {
        c0 += points.col(indices[j]);
      } else {
        c1 += points.col(indices[j]);
      }
    }
    c0 /= n0;
    c1 /= (n - n0);
  }
  return true;
}

double LogTotalVolume(const std::vector<Ellipsoid>& ells) {
  double v = kNegInf;
  for (const Ellipsoid& e : ells) v = LogAddExp(v, e.log_volume());
  return v;
}

double LogMinVolume(const MultiEllipsoidOptions& options, std::size_t n) {
  return options.log_point_volume + std::log(static_cast<double>(n));
}

// dynesty 1.1 `_bounding_ellipsoids`: `ell` bounds the columns `indices`.
std::vector<Ellipsoid> Decompose(const Eigen::Ref<const Eigen::MatrixXd>& points,
                                 const std::vector<int>& indices, const Ellipsoid& ell,
                                 const MultiEllipsoidOptions& options, int min_points) {
  const int n = static_cast<int>(indices.size());
  if (n < 2 * min_points) return {ell};
  Eigen::VectorXd c0, c1;
  ell.MajorAxisEndpoints(&c0, &c1);
  std::vector<int> labels;
  if (!TwoMeans(points, indices, c0, c1, options.kmeans_iterations, &labels)) {
    return {ell};
  }
  std::vector<int> i0, i1;
  for (int j = 0; j < n; ++j) (labels[j] == 0 ? i0 : i1).push_back(indices[j]);
  if (static_cast<int>(i0.size()) < min_points || static_cast<int>(i1.size()) < min_points) {
    return {ell};
  }
  const Ellipsoid e0 =
      FitIndexed(points, i0, LogMinVolume(options, i0.size()), options.shrink_correlations);
  const Ellipsoid e1 =
      FitIndexed(points, i1, LogMinVolume(options, i1.size()), options.shrink_correlations);
  const double log_vol_dec = std::log(options.vol_dec);
  if (LogAddExp(e0.log_volume(), e1.log_volume()) < log_vol_dec + ell.log_volume()) {
    std::vector<Ellipsoid> out = Decompose(points, i0, e0, options, min_points);
    std::vector<Ellipsoid> out1 = Decompose(points, i1, e1, options, min_points);
    out.insert(out.end(), out1.begin(), out1.end());
    return out;
  }
  // The single split did not pay off, but the parent is much larger than
  // its points need: there may be more than two clusters.
  if (ell.log_volume() > std::log(options.vol_check) + LogMinVolume(options, n)) {
    std::vector<Ellipsoid> out = Decompose(points, i0, e0, options, min_points);
    std::vector<Ellipsoid> out1 = Decompose(points, i1, e1, options, min_points);
    out.insert(out.end(), out1.begin(), out1.end());
    if (LogTotalVolume(out) < log_vol_dec + ell.log_volume()) return out;
  }
  return {ell};
}

std::vector<int> AllIndices(int n) {
  std::vector<int> indices(n);
  for (int j = 0; j < n; ++j) indices[j] = j;
  return indices;
}

}  // namespace

Ellipsoid BoundingEllipsoid(const Eigen::Ref<const Eigen::MatrixXd>& points, double log_min_volume,
                            bool shrink_correlations) {
  return FitIndexed(points, AllIndices(static_cast<int>(points.cols())), log_min_volume,
                    shrink_correlations);
}

std::vector<Ellipsoid> BoundingEllipsoids(const Eigen::Ref<const Eigen::MatrixXd>& points,
                                          const MultiEllipsoidOptions& options) {
  const int d = static_cast<int>(points.rows());
  const int n = static_cast<int>(points.cols());
  NSFG_CHECK(options.vol_dec > 0.0 && options.vol_dec <= 1.0) << "vol_dec = " << options.vol_dec;
  NSFG_CHECK(options.vol_check >= 1.0) << "vol_check = " << options.vol_check;
  const int min_points = std::max(options.min_points > 0 ? options.min_points : 2 * d, 1);
  const std::vector<int> all = AllIndices(n);
  const Ellipsoid ell =
      FitIndexed(points, all, LogMinVolume(options, n), options.shrink_correlations);
  return Decompose(points, all, ell, options, min_points);
}

}  // namespace nsfg::internal
