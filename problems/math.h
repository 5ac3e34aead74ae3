// Small numerical helpers used throughout nsfg: angle wrapping, the standard
// normal quantile, log-sum-exp. Angle conventions follow docs/MODEL.md §1.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <type_traits>
#include <vector>

namespace nsfg {

inline constexpr double kPi = std::numbers::pi;
inline constexpr double kTwoPi = 2.0 * std::numbers::pi;
inline constexpr double kLogTwoPi = 1.8378770664093454836;  // log(2 pi)
inline constexpr double kNegInf = -std::numeric_limits<double>::infinity();

// Wraps an angle to [-pi, pi) with floor modulo: Wrap(pi) = -pi.
// Templated so that it also works on automatic-differentiation types that
// provide floor (the derivative of the wrap is 1 almost everywhere).
template <typename T>
T WrapAngle(const T& angle) {
  if constexpr (std::is_floating_point_v<T>) {
    if (angle >= -kPi && angle < kPi) return angle;  // identity on the range
    // std::remainder is exact: r in [-pi, pi].
    const T r = std::remainder(angle, T(kTwoPi));
    return r >= T(kPi) ? r - T(kTwoPi) : r;
  } else if constexpr (requires(T t) { t.a = 0.0; }) {
    // A forward-mode AD type with a value part `a` (ceres::Jet): wrap the
    // value, keep the derivatives (the wrap has slope 1).
    T wrapped = angle;
    wrapped.a = WrapAngle(angle.a);
    return wrapped;
  } else {
    using std::floor;
    const T shifted = angle + kPi;
    T wrapped = shifted - kTwoPi * floor(shifted / kTwoPi) - kPi;
    // Guard against rounding producing exactly +pi or just below -pi.
    if (wrapped >= T(kPi)) wrapped -= kTwoPi;
    if (wrapped < T(-kPi)) wrapped += kTwoPi;
    return wrapped;
  }
}

// Standard normal quantile Phi^-1(p) for p in (0, 1), by Wichura's algorithm
// AS 241 (PPND16), relative accuracy about 1e-16. Returns -inf at 0 and +inf
// at 1; NaN input gives NaN.
double NormalQuantile(double p);

// Regularised incomplete gamma functions P(a, x) = gamma(a, x) / Gamma(a)
// and Q(a, x) = 1 - P for a > 0, x >= 0 (series for x < a + 1, where P is
// accurate; Lentz continued fraction otherwise, where Q is; Numerical
// Recipes §6.2), relative accuracy ~1e-14 for the accurate one.
void RegularizedGamma(double a, double x, double* p, double* q);
inline double RegularizedGammaQ(double a, double x) {
  double p, q;
  RegularizedGamma(a, x, &p, &q);
  return q;
}

// P(chi^2_k > x): the chi-square survival function, Q(k / 2, x / 2).
inline double ChiSquareSurvival(double x, double k) {
  return x <= 0.0 ? 1.0 : RegularizedGammaQ(0.5 * k, 0.5 * x);
}

// Standard normal CDF Phi(x).
inline double NormalCdf(double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }

// log(exp(a) + exp(b)), exact and overflow-free; -inf + -inf = -inf.
inline double LogAddExp(double a, double b) {
  if (a == kNegInf) return b;
  if (b == kNegInf) return a;
  const double m = std::max(a, b);
  return m + std::log1p(std::exp(-std::abs(a - b)));
}

// log(sum_i exp(a_i)), max-shifted; -inf for an empty or all -inf input.
inline double LogSumExp(const double* a, int n) {
  double m = kNegInf;
  for (int i = 0; i < n; ++i) m = std::max(m, a[i]);
  if (m == kNegInf) return kNegInf;
  double s = 0.0;
  for (int i = 0; i < n; ++i) s += std::exp(a[i] - m);
  return m + std::log(s);
}
inline double LogSumExp(const std::vector<double>& a) {
  return LogSumExp(a.data(), static_cast<int>(a.size()));
}

// Normalised 1-D Gaussian log density of an error e with std sigma:
// N1(e; s) = -0.5 e^2/s^2 - 0.5 log(2 pi) - log s (docs/MODEL.md §3).
template <typename T>
T LogNormal1(const T& e, double sigma) {
  return T(-0.5) * e * e / (sigma * sigma) - 0.5 * kLogTwoPi - std::log(sigma);
}

}  // namespace nsfg
