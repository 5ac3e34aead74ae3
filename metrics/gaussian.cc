#include "metrics/gaussian.h"

#include <Eigen/Cholesky>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "problems/core.h"
#include "problems/math.h"

namespace nsfg {
namespace {

void CheckGaussian(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance, int dimension,
                   const char* what) {
  if (mean.size() != dimension || covariance.rows() != dimension ||
      covariance.cols() != dimension) {
    throw InputError(std::string(what) + ": mean/covariance sizes " + std::to_string(mean.size()) +
                     "/" + std::to_string(covariance.rows()) + "x" +
                     std::to_string(covariance.cols()) + " do not match dimension " +
                     std::to_string(dimension));
  }
  if (!mean.allFinite() || !covariance.allFinite()) {
    throw InputError(std::string(what) + ": non-finite mean or covariance");
  }
}

Eigen::LLT<Eigen::MatrixXd> Cholesky(const Eigen::MatrixXd& covariance, const char* what) {
  Eigen::LLT<Eigen::MatrixXd> llt(covariance);
  if (llt.info() != Eigen::Success) {
    throw InputError(std::string(what) + ": covariance is not positive definite");
  }
  return llt;
}

double LogDet(const Eigen::LLT<Eigen::MatrixXd>& llt) {
  return 2.0 * llt.matrixL().toDenseMatrix().diagonal().array().log().sum();
}

// x - mu with circular coordinates wrapped to [-pi, pi).
Eigen::VectorXd Difference(const Eigen::VectorXd& x, const Eigen::VectorXd& mu,
                           const Layout& layout) {
  Eigen::VectorXd e = x - mu;
  for (int i = 0; i < e.size(); ++i) {
    if (layout.IsCircularCoordinate(i)) e[i] = WrapAngle(e[i]);
  }
  return e;
}

double ChiSquaredPdf(double x, double dof) {
  if (x <= 0.0) return 0.0;
  const double k = 0.5 * dof;
  return std::exp((k - 1.0) * std::log(x) - 0.5 * x - k * std::log(2.0) - std::lgamma(k));
}

}  // namespace

double RegularizedGammaP(double a, double x) {
  if (!(a > 0.0) || !(x >= 0.0)) throw std::invalid_argument("RegularizedGammaP: a > 0, x >= 0");
  double p, q;
  RegularizedGamma(a, x, &p, &q);
  return p;
}

double ChiSquaredCdf(double x, double dof) {
  if (!(dof > 0.0)) throw std::invalid_argument("ChiSquaredCdf: dof must be > 0");
  if (x <= 0.0) return 0.0;
  return RegularizedGammaP(0.5 * dof, 0.5 * x);
}

double ChiSquaredQuantile(double p, double dof) {
  if (!(p > 0.0 && p < 1.0)) throw std::invalid_argument("ChiSquaredQuantile: p in (0, 1)");
  if (!(dof > 0.0) || !std::isfinite(dof)) {
    throw std::invalid_argument("ChiSquaredQuantile: dof must be finite and > 0");
  }
  // Wilson-Hilferty: (X/k)^(1/3) ~ N(1 - 2/(9k), 2/(9k)).
  const double z = NormalQuantile(p);
  const double v = 2.0 / (9.0 * dof);
  double x = dof * std::pow(std::max(1.0 - v + z * std::sqrt(v), 1e-3), 3.0);
  // Bracket [lo, hi] with cdf(lo) <= p <= cdf(hi).
  double lo = 0.0, hi = std::max(x, 1.0);
  while (ChiSquaredCdf(hi, dof) < p) hi *= 2.0;
  if (!(x > lo && x < hi)) x = 0.5 * (lo + hi);
  for (int iter = 0; iter < 200; ++iter) {
    const double f = ChiSquaredCdf(x, dof) - p;
    if (f < 0.0)
      lo = x;
    else
      hi = x;
    const double pdf = ChiSquaredPdf(x, dof);
    double next = pdf > 0.0 ? x - f / pdf : 0.5 * (lo + hi);
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);  // Newton left the bracket
    if (std::abs(next - x) <= 1e-12 * x || hi - lo <= 1e-14 * hi) return next;
    x = next;
  }
  return x;
}

NeesReport Nees(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance,
                const Layout& layout, const Values& truth, double confidence) {
  if (!(confidence > 0.0 && confidence < 1.0)) {
    throw std::invalid_argument("Nees: confidence must be in (0, 1)");
  }
  const int dim = layout.dimension();
  CheckGaussian(mean, covariance, dim, "Nees");
  Eigen::VectorXd flat_truth(dim);
  for (int v = 0; v < layout.num_variables(); ++v) {
    const Variable& variable = layout.variables()[v];
    if (!truth.Has(variable.key)) {
      throw InputError("ground truth has no value for variable '" + variable.key + "'");
    }
    const Eigen::VectorXd& t = truth.At(variable.key);
    if (t.size() < variable.dimension()) {
      throw InputError("ground truth for variable '" + variable.key + "' has " +
                       std::to_string(t.size()) + " coordinates, expected " +
                       std::to_string(variable.dimension()));
    }
    flat_truth.segment(layout.Offset(v), variable.dimension()) = t.head(variable.dimension());
  }
  const Eigen::VectorXd e = Difference(flat_truth, mean, layout);
  const auto llt = Cholesky(covariance, "Nees");
  NeesReport report;
  report.nees = e.dot(llt.solve(e));
  report.dof = dim;
  const double alpha = 1.0 - confidence;
  report.lower = ChiSquaredQuantile(0.5 * alpha, dim);
  report.upper = ChiSquaredQuantile(1.0 - 0.5 * alpha, dim);
  report.consistent = report.nees >= report.lower && report.nees <= report.upper;
  return report;
}

double MeanLogDensity(const SampleSet& reference, const Eigen::VectorXd& mean,
                      const Eigen::MatrixXd& covariance) {
  const int dim = reference.layout.dimension();
  CheckGaussian(mean, covariance, dim, "MeanLogDensity");
  if (reference.size() == 0 || reference.samples.cols() != dim) {
    throw InputError("MeanLogDensity: empty reference or column count != layout dimension");
  }
  const auto llt = Cholesky(covariance, "MeanLogDensity");
  const double log_norm = -0.5 * (dim * kLogTwoPi + LogDet(llt));
  const Eigen::VectorXd w = reference.NormalizedWeights();
  double sum = 0.0;
  for (int i = 0; i < reference.size(); ++i) {
    const Eigen::VectorXd e =
        Difference(reference.samples.row(i).transpose(), mean, reference.layout);
    // Mahalanobis term via the triangular factor: |L^-1 e|^2.
    const Eigen::VectorXd u = llt.matrixL().solve(e);
    sum += w[i] * (log_norm - 0.5 * u.squaredNorm());
  }
  NSFG_CHECK(std::isfinite(sum)) << "non-finite mean log-density";
  return sum;
}

GaussianMoments MomentMatch(const SampleSet& samples) {
  const int dim = samples.layout.dimension();
  if (samples.size() == 0 || samples.samples.cols() != dim) {
    throw InputError("MomentMatch: empty sample set or column count != layout dimension");
  }
  const Eigen::VectorXd w = samples.NormalizedWeights();
  const Eigen::MatrixXd& s = samples.samples;
  GaussianMoments m;
  m.mean.resize(dim);
  for (int c = 0; c < dim; ++c) {
    if (samples.layout.IsCircularCoordinate(c)) {
      m.mean[c] = std::atan2(w.dot(s.col(c).array().sin().matrix()),
                             w.dot(s.col(c).array().cos().matrix()));
    } else {
      m.mean[c] = w.dot(s.col(c));
    }
  }
  Eigen::MatrixXd deviations(samples.size(), dim);
  for (int i = 0; i < samples.size(); ++i) {
    deviations.row(i) = Difference(s.row(i).transpose(), m.mean, samples.layout).transpose();
  }
  m.covariance = deviations.transpose() * w.asDiagonal() * deviations;
  NSFG_CHECK(m.mean.allFinite() && m.covariance.allFinite()) << "non-finite sample moments";
  return m;
}

double GaussianKl(const Eigen::VectorXd& mean0, const Eigen::MatrixXd& covariance0,
                  const Eigen::VectorXd& mean1, const Eigen::MatrixXd& covariance1,
                  const Layout& layout) {
  const int dim = layout.dimension();
  CheckGaussian(mean0, covariance0, dim, "GaussianKl (first)");
  CheckGaussian(mean1, covariance1, dim, "GaussianKl (second)");
  const auto llt0 = Cholesky(covariance0, "GaussianKl (first)");
  const auto llt1 = Cholesky(covariance1, "GaussianKl (second)");
  const Eigen::VectorXd d = Difference(mean1, mean0, layout);
  const double trace = llt1.solve(covariance0).trace();
  const double mahalanobis = d.dot(llt1.solve(d));
  return 0.5 * (trace + mahalanobis - dim + LogDet(llt1) - LogDet(llt0));
}

double MomentMatchedKl(const SampleSet& reference, const Eigen::VectorXd& mean,
                       const Eigen::MatrixXd& covariance) {
  const GaussianMoments m = MomentMatch(reference);
  return GaussianKl(m.mean, m.covariance, mean, covariance, reference.layout);
}

}  // namespace nsfg
