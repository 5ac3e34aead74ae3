#include "metrics/stein.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <string>
#include <vector>

#include "metrics/distances.h"
#include "problems/core.h"
#include "problems/random.h"

namespace nsfg {
namespace {

// u(x, y) for raw row pointers (see the header for the formula).
double Stein(const double* x, const double* sx, const double* y, const double* sy,
             const std::vector<char>& circular, double inv_l2, const SteinOptions& o) {
  const int d = static_cast<int>(circular.size());
  const double s2 = o.circular_scale * o.circular_scale;
  double dist = 0.0, g2 = 0.0, h_sum = 0.0, score_dot = 0.0, score_g = 0.0;
  for (int i = 0; i < d; ++i) {
    const double r = x[i] - y[i];
    double g, h;
    if (circular[i]) {
      dist += 2.0 * s2 * (1.0 - std::cos(r));
      g = 2.0 * s2 * std::sin(r);
      h = -2.0 * s2 * std::cos(r);
    } else {
      dist += r * r;
      g = 2.0 * r;
      h = -2.0;
    }
    g2 += g * g;
    h_sum += h;
    score_dot += sx[i] * sy[i];
    score_g += (sy[i] - sx[i]) * g;
  }
  const double beta = o.beta;
  const double q = o.c * o.c + dist * inv_l2;
  const double k = std::pow(q, beta);
  const double k1 = k / q;   // q^(beta-1)
  const double k2 = k1 / q;  // q^(beta-2)
  return k * score_dot + beta * k1 * inv_l2 * score_g -
         beta * (beta - 1.0) * k2 * g2 * inv_l2 * inv_l2 + beta * k1 * h_sum * inv_l2;
}

std::vector<char> CircularMask(const Layout& layout) {
  std::vector<char> c(layout.dimension());
  for (int i = 0; i < layout.dimension(); ++i) c[i] = layout.IsCircularCoordinate(i);
  return c;
}

// Indices of at most options.max_points rows (partial Fisher-Yates from
// Rng(seed, 41)); all rows in order if there are few enough.
std::vector<int> SubsampleRows(const Eigen::MatrixXd& samples, const SteinOptions& options) {
  const int total = static_cast<int>(samples.rows());
  if (total < 2) throw InputError("KSD needs at least 2 samples");
  const int n = std::min(total, options.max_points);
  std::vector<int> index(total);
  std::iota(index.begin(), index.end(), 0);
  if (n < total) {
    Rng rng(options.seed, 41);
    for (int i = 0; i < n; ++i) {
      const int j = i + static_cast<int>(rng.UniformInt(static_cast<std::uint64_t>(total - i)));
      std::swap(index[i], index[j]);
    }
  }
  index.resize(n);
  return index;
}

// The statistics of samples x and scores s stored as columns (d x n).
KsdResult Ksd(const Eigen::MatrixXd& x, const Eigen::MatrixXd& s, const Layout& layout,
              const SteinOptions& options) {
  const int n = static_cast<int>(x.cols());
  KsdResult r;
  r.num_points = n;
  r.length_scale = options.length_scale;
  if (r.length_scale <= 0.0) {
    r.length_scale =
        MedianPairwiseDistance(EmbedCircular(x.transpose(), layout, options.circular_scale));
    if (!(r.length_scale > 0.0))
      throw InputError("KSD: median heuristic length scale is 0 (all samples identical)");
  }
  const double inv_l2 = 1.0 / (r.length_scale * r.length_scale);
  const std::vector<char> circular = CircularMask(layout);
  double off = 0.0, off2 = 0.0, diag = 0.0;
  for (int i = 0; i < n; ++i) {
    const double* xi = x.col(i).data();
    const double* si = s.col(i).data();
    diag += Stein(xi, si, xi, si, circular, inv_l2, options);
    for (int j = i + 1; j < n; ++j) {
      const double u = Stein(xi, si, x.col(j).data(), s.col(j).data(), circular, inv_l2, options);
      off += u;
      off2 += u * u;
    }
  }
  const double nn = static_cast<double>(n);
  const double pairs = nn * (nn - 1.0) / 2.0;
  r.ksd2_u = off / pairs;
  r.ksd2_v = (2.0 * off + diag) / (nn * nn);
  r.null_standard_error = std::sqrt(2.0 * (off2 / pairs) / (nn * (nn - 1.0)));
  NSFG_CHECK(std::isfinite(r.ksd2_u) && std::isfinite(r.ksd2_v)) << "KSD: non-finite statistic";
  return r;
}

}  // namespace

void SteinOptions::Validate() const {
  if (!(beta > -1.0 && beta < 0.0))
    throw std::invalid_argument("SteinOptions::beta must be in (-1, 0)");
  if (!(c > 0.0) || !std::isfinite(c))
    throw std::invalid_argument("SteinOptions::c must be finite and > 0");
  if (!std::isfinite(length_scale))
    throw std::invalid_argument("SteinOptions::length_scale must be finite");
  if (!(circular_scale > 0.0) || !std::isfinite(circular_scale))
    throw std::invalid_argument("SteinOptions::circular_scale must be finite and > 0");
  if (max_points < 2) throw std::invalid_argument("SteinOptions::max_points must be >= 2");
}

double SteinKernel(const Eigen::VectorXd& x, const Eigen::VectorXd& score_x,
                   const Eigen::VectorXd& y, const Eigen::VectorXd& score_y, const Layout& layout,
                   double length_scale, const SteinOptions& options) {
  options.Validate();
  const int d = layout.dimension();
  if (x.size() != d || y.size() != d || score_x.size() != d || score_y.size() != d)
    throw InputError("SteinKernel: vectors must have the layout's dimension " + std::to_string(d));
  if (!(length_scale > 0.0)) throw std::invalid_argument("SteinKernel: length_scale must be > 0");
  return Stein(x.data(), score_x.data(), y.data(), score_y.data(), CircularMask(layout),
               1.0 / (length_scale * length_scale), options);
}

KsdResult KernelSteinDiscrepancy(const Eigen::MatrixXd& samples, const Eigen::MatrixXd& scores,
                                 const Layout& layout, const SteinOptions& options) {
  options.Validate();
  const int d = layout.dimension();
  if (samples.cols() != d || scores.cols() != d || samples.rows() != scores.rows())
    throw InputError("KSD: samples are " + std::to_string(samples.rows()) + " x " +
                     std::to_string(samples.cols()) + ", scores " + std::to_string(scores.rows()) +
                     " x " + std::to_string(scores.cols()) + "; both must be N x " +
                     std::to_string(d));
  NSFG_CHECK(samples.allFinite()) << "KSD: samples contain non-finite values";
  NSFG_CHECK(scores.allFinite()) << "KSD: scores contain non-finite values";
  // Same subsample of rows for samples and scores; rows stored as columns
  // so each is contiguous.
  const std::vector<int> index = SubsampleRows(samples, options);
  const int n = static_cast<int>(index.size());
  Eigen::MatrixXd x(d, n), s(d, n);
  for (int i = 0; i < n; ++i) {
    x.col(i) = samples.row(index[i]).transpose();
    s.col(i) = scores.row(index[i]).transpose();
  }
  return Ksd(x, s, layout, options);
}

KsdResult KernelSteinDiscrepancyOfScore(const Eigen::MatrixXd& samples, const ScoreFunction& score,
                                        const Layout& layout, const SteinOptions& options) {
  options.Validate();
  const int d = layout.dimension();
  if (samples.cols() != d)
    throw InputError("KSD: samples have " + std::to_string(samples.cols()) +
                     " columns, the layout has " + std::to_string(d));
  NSFG_CHECK(samples.allFinite()) << "KSD: samples contain non-finite values";
  const std::vector<int> index = SubsampleRows(samples, options);
  const int n = static_cast<int>(index.size());
  Eigen::MatrixXd x(d, n), s(d, n);
  for (int i = 0; i < n; ++i) {
    x.col(i) = samples.row(index[i]).transpose();
    score(x.col(i).data(), s.col(i).data());
    NSFG_CHECK(s.col(i).allFinite())
        << "KSD: the score at sample row " << index[i] << " is not finite";
  }
  return Ksd(x, s, layout, options);
}

}  // namespace nsfg
