// Kernel Stein discrepancy (KSD) of a sample set against a target density p
// known through its score s(x) = grad log p(x) (unnormalised p suffices), as
// in Gorham & Mackey, "Measuring Sample Quality with Kernels", ICML 2017
// (IMQ kernel, their Theorem 8), and Liu, Lee & Jordan, "A Kernelized Stein
// Discrepancy for Goodness-of-fit Tests", ICML 2016 (U-statistic, Eq. 14).
// The caller supplies the score at every sample (for a factor graph: the
// gradient of FlatEvaluator's log posterior); this file computes no
// gradients.
//
// Kernel. Inverse multiquadric k(x, y) = (c^2 + D(x, y) / l^2)^beta with
// beta = -1/2 and c = 1 by default (G&M: beta in (-1, 0) makes KSD
// convergence-determining), l the length scale (SteinOptions), and
//   D(x, y) = sum_lin (x_i - y_i)^2 + sum_circ 2 s^2 (1 - cos(x_i - y_i)),
// i.e. the squared Euclidean distance with every circular coordinate
// embedded as s (cos, sin) (the chord metric of distances.h's
// EmbedCircular, s = circular_scale). This kernel is smooth and
// 2 pi-periodic in every angle, so the Stein identity E_p[u_p(x, .)] = 0
// holds for densities on R^a x T^b with the heading taken as a plain
// coordinate of its score ds/dtheta.
//
// Stein kernel (Langevin operator), with g_i = dD/dx_i, h_i =
// d^2 D / dx_i dy_i, q = c^2 + D / l^2:
//   u(x, y) = k s(x).s(y) + beta q^(beta-1) / l^2 (s(y) - s(x)).g
//             - beta (beta - 1) q^(beta-2) |g|^2 / l^4
//             + beta q^(beta-1) sum_i h_i / l^2
// (linear: g_i = 2 (x_i - y_i), h_i = -2; circular: g_i = 2 s^2 sin(x_i -
// y_i), h_i = -2 s^2 cos(x_i - y_i)).
//   KSD^2_U = 1/(n(n-1)) sum_{i != j} u(x_i, x_j)  (unbiased, can be < 0)
//   KSD^2_V = 1/n^2 sum_{i, j} u(x_i, x_j)          (>= 0)
// Both are 0 in expectation (U) or O(1/n) (V) for samples from p, and
// positive for other distributions.
//
// Noise floor. For samples from p the U-statistic is degenerate: its
// standard deviation is sqrt(2 E[u^2] / (n (n-1))), estimated from the
// same pairs (`null_standard_error`). For a candidate, compare with
// KernelSteinDiscrepancy of the reference samples under the same score and
// length scale, and with that sd. Unlike two-sample distances the KSD needs
// no reference at all, only the score, but it is known to be insensitive to
// the relative weights of well-separated modes (Wenliang & Kanagawa 2020),
// so read it together with the two-sample metrics on multimodal problems.
//
// Cost: O(n^2 d) time, O(n d) memory; inputs are subsampled (same rows of
// samples and scores) to at most max_points rows. Measured: 0.24 s CPU for
// n = 2000 rows of the 14-D range-only layout (Release, one thread).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>

#include "problems/values.h"

namespace nsfg {

struct SteinOptions {
  // IMQ parameters (G&M: c = 1, beta = -1/2). beta must be in (-1, 0).
  double beta = -0.5;
  double c = 1.0;
  // Length scale l of the kernel in coordinate units; <= 0 selects the
  // median heuristic (median pairwise sqrt(D) of the subsampled rows), which
  // makes the statistic comparable across problems of different scale. The
  // default 1 is G&M's unscaled kernel.
  double length_scale = 1.0;
  // Radius s of the circle embedding of angles (length units per radian).
  double circular_scale = 1.0;
  // At most this many rows are used (subsampled without replacement).
  int max_points = 2000;
  // Seed of the subsampling.
  std::uint64_t seed = 0;

  // Throws std::invalid_argument naming the field.
  void Validate() const;
};

struct KsdResult {
  double ksd2_u = 0.0;  // unbiased U-statistic
  double ksd2_v = 0.0;  // V-statistic (includes the diagonal)
  // sqrt(2 mean_{i != j} u_ij^2 / (n (n-1))): sd of ksd2_u if the samples
  // come from p. Under the alternative the sd is larger (O(1/sqrt(n))).
  double null_standard_error = 0.0;
  double length_scale = 0.0;  // l actually used
  int num_points = 0;         // rows used
};

// The Stein kernel u(x, y) above for one pair (exposed for tests).
double SteinKernel(const Eigen::VectorXd& x, const Eigen::VectorXd& score_x,
                   const Eigen::VectorXd& y, const Eigen::VectorXd& score_y, const Layout& layout,
                   double length_scale, const SteinOptions& options = {});

// KSD of `samples` (N x layout.dimension(), equal weights) whose score
// grad log p at row i is `scores` row i. Needs >= 2 rows; throws InputError
// on mismatched shapes, NSFG_CHECK on non-finite entries.
KsdResult KernelSteinDiscrepancy(const Eigen::MatrixXd& samples, const Eigen::MatrixXd& scores,
                                 const Layout& layout, const SteinOptions& options = {});

// KernelSteinDiscrepancy with the score computed by the caller's `score(x, gradient)`
// (x and gradient of length layout.dimension(), e.g. a FlatEvaluator's log
// posterior gradient), called once per row actually used (after
// subsampling), so a large sample set costs max_points gradient calls.
// NSFG_CHECK fails if a gradient is not finite (e.g. a sample outside the
// support), naming the row.
using ScoreFunction = std::function<void(const double* x, double* gradient)>;
KsdResult KernelSteinDiscrepancyOfScore(const Eigen::MatrixXd& samples, const ScoreFunction& score,
                                        const Layout& layout, const SteinOptions& options = {});

}  // namespace nsfg
