// Bounding ellipsoids and the multi-ellipsoid decomposition of a point set,
// as used by nested sampling to learn the shape of the likelihood-constrained
// prior (Mukherjee, Parkinson & Liddle 2006; Feroz, Hobson & Bridges 2009,
// MultiNest; Speagle 2020, dynesty `bounding.py`, version 1.1).
//
// An ellipsoid is E = {x : (x - c)^T C^-1 (x - c) <= 1} with a symmetric
// positive-definite shape matrix C = A A^T. `A` ("axes", the lower Cholesky
// factor of C, as dynesty's `Ellipsoid.axes`) maps the unit ball onto E:
// x = c + A z, |z| <= 1.
//
// Robustness: shape matrices are symmetrised; if the Cholesky factor fails
// or has a pivot A_ii^2 below 1e-12 of the largest diagonal entry of C (a
// near-singular shape), the eigenvalues are clamped from below (relative
// floor 1e-12 of the largest, absolute floor 1e-200) before factoring. So
// degenerate input (points on a line, identical points, fewer points than
// dimensions) gives a thin but valid ellipsoid, never NaN. Non-finite input
// is a bug (NSFG_CHECK).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "problems/math.h"

namespace nsfg::internal {

// log of the volume of the unit ball in `dim` dimensions,
// log(pi^(d/2) / Gamma(d/2 + 1)), computed by the recursion
// V_d = V_(d-2) * 2 pi / d (exact, and thread-safe unlike lgamma).
double LogUnitBallVolume(int dim);

class Ellipsoid {
 public:
  Ellipsoid() = default;

  // The ellipsoid {x : (x - center)^T shape^-1 (x - center) <= 1}. `shape`
  // is symmetrised and regularised (see the file comment).
  Ellipsoid(const Eigen::VectorXd& center, const Eigen::MatrixXd& shape);

  int dim() const { return static_cast<int>(center_.size()); }
  const Eigen::VectorXd& center() const { return center_; }
  // Lower-triangular A with C = A A^T; column-major, dim x dim. The unit
  // ball maps onto the ellipsoid by x = center + A z.
  const Eigen::MatrixXd& axes() const { return axes_; }
  // The shape matrix C = A A^T.
  Eigen::MatrixXd Shape() const;
  // log of the volume: log V_d + sum_i log A_ii.
  double log_volume() const { return log_volume_; }

  // Squared Mahalanobis distance (x - c)^T C^-1 (x - c) of the point x
  // (dim doubles). Allocation-free. 1 on the boundary.
  double Distance2(const double* x) const;
  bool Contains(const double* x) const { return Distance2(x) <= 1.0; }
  // z = A^-1 (x - c) (dim doubles each); Distance2(x) = |z|^2.
  void Whiten(const double* x, double* z) const;
  // Distance2 of every column of `points` (dim x n), vectorised.
  Eigen::VectorXd Distances2(const Eigen::Ref<const Eigen::MatrixXd>& points) const;
  // max_j Distance2 over the columns `indices` of `points`.
  double MaxDistance2(const Eigen::Ref<const Eigen::MatrixXd>& points,
                      const std::vector<int>& indices) const;

  // Multiplies the volume by exp(delta_log_volume), scaling every axis by
  // exp(delta_log_volume / dim) (shape and orientation unchanged).
  void ScaleLogVolume(double delta_log_volume);

  // The two endpoints c -/+ s_max v_max of the major axis (dynesty's k-means
  // initialisation); s_max^2 is the largest eigenvalue of C.
  void MajorAxisEndpoints(Eigen::VectorXd* lo, Eigen::VectorXd* hi) const;

 private:
  Eigen::VectorXd center_;
  Eigen::MatrixXd axes_;        // A, lower triangular
  Eigen::MatrixXd inv_axes_t_;  // (A^-1)^T: column i = row i of A^-1
  double log_volume_ = kNegInf;
};

// The bounding ellipsoid of the columns of `points` (dim x n, n >= 1), as
// dynesty 1.1 `bounding_ellipsoid`: centre = mean, shape = (dim + 2) *
// sample covariance (the covariance of a uniform ball is 1/(d+2) of its
// shape), expanded if needed so that every point is inside (with a relative
// margin sqrt(machine epsilon)), then expanded isotropically to at least
// exp(log_min_volume).
//
// With `shrink_correlations` (not in dynesty) the sample correlations are
// shrunk towards zero with the Ledoit-Wolf intensity (target diag(S),
// Schaefer & Strimmer 2005) before the expansion. With n ~ 10-20 d points
// the plain sample covariance of an isotropic cloud has axis ratios of
// 1.3-1.7 (Marchenko-Pastur); random walks and slices in that spuriously
// anisotropic metric mix slowly enough to bias nested sampling (measured:
// +1.5 sigma in log Z for a 14-D Gaussian with nlive 300, rwalk 25 walks;
// +0.15 sigma with shrinkage). The target keeps each coordinate's own
// variance, so very different scales in u-space are preserved.
Ellipsoid BoundingEllipsoid(const Eigen::Ref<const Eigen::MatrixXd>& points,
                            double log_min_volume = kNegInf, bool shrink_correlations = false);

struct MultiEllipsoidOptions {
  // Accept a split when the children's total volume is below vol_dec times
  // the parent's (dynesty default 0.5).
  double vol_dec = 0.5;
  // Even if a single split does not reduce the volume enough, try splitting
  // the children further when the parent is larger than vol_check times the
  // expected volume of its points, n * exp(log_point_volume) (dynesty).
  double vol_check = 2.0;
  // log of the prior volume expected per point (dynesty's `pointvol`,
  // X / nlive); every ellipsoid has at least n times this volume.
  // -inf disables the minimum.
  double log_point_volume = kNegInf;
  // Minimum number of points per ellipsoid; 0 means 2 * dim (dynesty).
  int min_points = 0;
  // Lloyd iterations of the 2-means split (scipy kmeans2 default in dynesty).
  int kmeans_iterations = 10;
  // Shrink the sample correlations of every ellipsoid (BoundingEllipsoid).
  bool shrink_correlations = false;
};

// Multi-ellipsoid decomposition of the columns of `points` (dim x n):
// dynesty 1.1 `_bounding_ellipsoids`. The bounding ellipsoid of all points is
// split recursively by 2-means clustering (initialised at its major-axis
// endpoints) while the split reduces the total volume by vol_dec (see
// MultiEllipsoidOptions). Returns at least one ellipsoid; every input point
// is inside the ellipsoid of its own cluster. No enlargement is applied.
std::vector<Ellipsoid> BoundingEllipsoids(const Eigen::Ref<const Eigen::MatrixXd>& points,
                                          const MultiEllipsoidOptions& options = {});

}  // namespace nsfg::internal
