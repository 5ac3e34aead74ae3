// Metrics for a Gaussian estimate N(mu, Sigma) over a Layout (e.g. MAP +
// Laplace covariance): NEES consistency of the ground truth, the mean
// log-density of reference samples, and a moment-matched KL divergence.
//
// Angles. Every error involving a circular coordinate is wrapped:
// e_i = wrap(x_i - mu_i) in [-pi, pi); the Gaussian is read as a density on
// the tangent space at mu (the wrapped-normal mass beyond +-pi is ignored,
// which is accurate when heading standard deviations are well below pi).
//
// Failure: a covariance that is not symmetric positive definite (Cholesky
// fails) or of the wrong size throws InputError; missing truth keys throw
// InputError naming the key.
//
// References: Bar-Shalom, Li & Kirubarajan, "Estimation with Applications
// to Tracking and Navigation" (2001), §5.4.2 (NEES and its chi^2 test);
// Wilson & Hilferty, PNAS 17 (1931) (chi^2 approximation); Numerical
// Recipes 3rd ed. §6.2 (incomplete gamma function).
#pragma once

#include <Eigen/Core>

#include "problems/sample_set.h"
#include "problems/values.h"

namespace nsfg {

// Regularised lower incomplete gamma P(a, x) = gamma(a, x) / Gamma(a), a > 0,
// x >= 0: series for x < a + 1, Lentz continued fraction for Q otherwise.
// Relative accuracy ~1e-14.
double RegularizedGammaP(double a, double x);

// CDF of chi^2 with `dof` > 0 degrees of freedom: P(dof/2, x/2).
double ChiSquaredCdf(double x, double dof);

// Quantile of chi^2_dof, p in (0, 1): Wilson-Hilferty start, then
// safeguarded Newton (bisection fallback) on ChiSquaredCdf(x) - p, to a
// relative tolerance of 1e-12. E.g. ChiSquaredQuantile(0.975, 10) =
// 20.483177. Throws std::invalid_argument outside the domain.
double ChiSquaredQuantile(double p, double dof);

struct NeesReport {
  // eps = e^T Sigma^-1 e with e = truth - mu (angles wrapped).
  double nees = 0.0;
  int dof = 0;  // D = layout dimension
  // Two-sided chi^2_D bounds at the requested confidence (default 95 %:
  // quantiles 0.025 and 0.975).
  double lower = 0.0;
  double upper = 0.0;
  bool consistent = false;  // lower <= eps <= upper
};

// NEES of the ground truth. Cost O(D^3) (Cholesky).
NeesReport Nees(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance,
                const Layout& layout, const Values& truth, double confidence = 0.95);

// Weighted mean over the reference samples of log N(x_i; mu, Sigma)
// (normalised density, angles wrapped): a cross-entropy, higher is better;
// equals -(H(p_ref) + KL(p_ref || N)). Cost O(D^3 + N D^2).
double MeanLogDensity(const SampleSet& reference, const Eigen::VectorXd& mean,
                      const Eigen::MatrixXd& covariance);

struct GaussianMoments {
  Eigen::VectorXd mean;
  Eigen::MatrixXd covariance;
};

// Weighted moments of a sample set: arithmetic mean for linear coordinates,
// circular mean atan2(sum w sin, sum w cos) for angles; covariance
// sum_i w_i d_i d_i^T of the (wrapped) deviations, normalised weights
// (the maximum-likelihood, 1/N, estimate). Cost O(N D^2).
GaussianMoments MomentMatch(const SampleSet& samples);

// Closed-form KL(N0 || N1) =
//   1/2 [ tr(S1^-1 S0) + d^T S1^-1 d - D + log det S1 - log det S0 ],
// d = mu1 - mu0 (angles wrapped per layout). Cost O(D^3).
double GaussianKl(const Eigen::VectorXd& mean0, const Eigen::MatrixXd& covariance0,
                  const Eigen::VectorXd& mean1, const Eigen::MatrixXd& covariance1,
                  const Layout& layout);

// KL(N_ref || N(mu, Sigma)) with N_ref the Gaussian moment-matched to the
// reference samples (MomentMatch). This is NOT KL(p_ref || N) of the
// non-Gaussian reference itself: it measures how well the estimate captures
// the reference's first two moments, and is 0 iff they agree. Needs a
// reference with at least D + 1 distinct samples (else its covariance is
// singular and InputError is thrown). Cost O(N D^2 + D^3).
double MomentMatchedKl(const SampleSet& reference, const Eigen::VectorXd& mean,
                       const Eigen::MatrixXd& covariance);

}  // namespace nsfg
