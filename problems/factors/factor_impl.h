// FactorImpl: the CRTP base that turns a factor class's one templated
// log-likelihood, Derived::Evaluate<T>, into the virtual interface of
// problems/factor.h (double value, AD gradient, typed evaluation), and, when
// the class has a templated MAP residual Derived::MapResidualT<T>, into its
// MAP cost with the Jacobian by the same forward AD. Gaussian factors get
// Evaluate, residual and MAP residual from their error function through
// GaussianFactor (problems/factors/gaussian_factor.h).
//
// Derivatives use ceres::Jet, which is header-only: nsfg::problems includes
// ceres/jet.h but does not link the Ceres library (docs/ARCHITECTURE.md,
// "The factor seam").
//
// Compile time: clang instantiates every member of FactorImpl<Derived> (the
// Jet passes of every arity) in each file where Derived is defined, i.e.
// in every file that includes its header, which cost ~5 s per file for the
// classes of problems/factors.h. So each class header declares
// `extern template class FactorImpl<Derived>;` (and its GaussianFactor
// base) and its .cc instantiates them, once (all but the header-only
// SE2PointObservationFactor). A new class does the same.
#pragma once

#include <ceres/jet.h>

#include <cmath>
#include <limits>
#include <mutex>
#include <vector>

#include "problems/core.h"
#include "problems/factor.h"
#include "problems/math.h"

namespace nsfg {

namespace internal {

// The value part of a scalar: itself for double, .a for a Jet.
inline double ScalarPart(double v) { return v; }
template <int N>
double ScalarPart(const ceres::Jet<double, N>& v) {
  return v.a;
}

// log(sum_i exp(a_i)) in any scalar, shifted by the largest term (so its
// derivative is exact: sum_i softmax_i da_i); -inf terms are skipped, and an
// all -inf (or empty) input gives -inf.
template <typename T>
T LogSumExpT(const T* a, int n) {
  using std::exp;
  using std::log;
  int best = -1;
  double m = kNegInf;
  for (int i = 0; i < n; ++i)
    if (ScalarPart(a[i]) > m) {
      m = ScalarPart(a[i]);
      best = i;
    }
  if (best < 0) return T(kNegInf);
  T sum(0.0);
  for (int i = 0; i < n; ++i)
    if (ScalarPart(a[i]) > kNegInf) sum += exp(a[i] - a[best]);
  return a[best] + log(sum);
}

// A component's log-likelihood as its own LogLikelihood reports it: NaN from
// overflow at finite inputs is -inf (the component is outside its support),
// so one overflowing hypothesis does not poison a mixture.
template <typename T>
void SanitizeComponent(T* v) {
  if (std::isnan(ScalarPart(*v))) *v = T(kNegInf);
}

}  // namespace internal

// Implements the double LogLikelihood, the AD gradient
// (Factor::LogLikelihoodAndGradient) and TypedLogLikelihood through
// Derived::Evaluate<T>, and MapResidual through Derived::MapResidualT<T>
// (`template <typename T> bool MapResidualT(const T* const* x, T* r) const`,
// writing MapResidualDimension() entries) when Derived has one.
//
// Gradient: forward mode with ceres::Jet<double, N>, N = 3 for factors of at
// most 3 coordinates, 6 up to 6 coordinates (every binary factor), and
// chunks of 8 derivative directions otherwise (data-association mixtures
// over many landmarks: one pass per chunk); or, for a class that has one,
// its closed-form Derived::AnalyticLogLikelihoodAndGradient (the SE(2)
// prior and between factors and the range factors: with the Jets a
// whole-graph gradient cost 11.6-11.8x a value on the 30-D pose graph and
// Plaza1, with these 1.1-1.3x; bench/micro BM_GraphGradient_*).
//
// MAP Jacobian: one pass with ceres::Jet<double, D>, D the factor's total
// number of coordinates (at most kMaxMapCoordinates), seeded and read back
// exactly as ceres::AutoDiffCostFunction does, so a Ceres cost built on it
// (solvers/internal/factor_cost.h) gives the numbers an AutoDiffCostFunction
// over MapResidualT would. Without Jacobians, MapResidualT<double> runs.
template <typename Derived>
class FactorImpl : public Factor {
 public:
  // Most coordinates and residuals of a factor with a forward-AD MAP cost
  // (binary factors of two SE(2) poses: 6 and 3).
  static constexpr int kMaxMapCoordinates = 6;
  static constexpr int kMaxMapResiduals = 4;

  using Factor::Factor;
  using Factor::LogLikelihood;
  double LogLikelihood(const double* const* x) const override {
    const double l = derived().template Evaluate<double>(x);
    // Finite inputs whose error overflows (|x| ~ 1e308) give 0 * inf or
    // inf - inf: that is "outside the support", -inf, not NaN.
    if (std::isnan(l) && !HasNaNInput(x)) return kNegInf;
    return l;
  }

  double TypedLogLikelihood(const double* const* x) const override {
    return derived().template Evaluate<double>(x);
  }
  Jet3 TypedLogLikelihood(const Jet3* const* x) const override { return TypedJet(x); }
  Jet6 TypedLogLikelihood(const Jet6* const* x) const override { return TypedJet(x); }
  Jet8 TypedLogLikelihood(const Jet8* const* x) const override { return TypedJet(x); }

  // Classes with a closed-form gradient (the SE(2) prior and between
  // factors and the range factors) define
  //   double AnalyticLogLikelihoodAndGradient(const double* const* x,
  //                                           double* const* gradient) const
  // returning l and writing every partial derivative; the conventions of
  // FinishGradient (-inf and NaN, non-finite partials) are applied to it as
  // to the AD gradient, which every other class uses. (A function, not a
  // constant: Derived is incomplete where this base is instantiated.)
  static constexpr bool HasAnalyticGradient() {
    return requires(const Derived& d, const double* const* p, double* const* g) {
      d.AnalyticLogLikelihoodAndGradient(p, g);
    };
  }

  double LogLikelihoodAndGradient(const double* const* x, double* const* gradient) const override {
    InitDimensions();
    if constexpr (HasAnalyticGradient()) {
      return FinishGradient(x, derived().AnalyticLogLikelihoodAndGradient(x, gradient), gradient);
    } else {
      return AutoDiffLogLikelihoodAndGradient(x, gradient);
    }
  }

  // The forward-AD gradient whatever the class: what LogLikelihoodAndGradient
  // is without an analytic override, and the reference the analytic ones are
  // tested against (tests/problems/analytic_gradient_test.cc).
  double AutoDiffLogLikelihoodAndGradient(const double* const* x, double* const* gradient) const {
    InitDimensions();
    double l;
    if (total_dim_ <= 3) {
      l = Gradient<3>(x, gradient);
    } else if (total_dim_ <= 6) {
      l = Gradient<6>(x, gradient);
    } else {
      l = Gradient<8>(x, gradient);
    }
    return FinishGradient(x, l, gradient);
  }

  bool MapResidual(const double* const* x, double* r, double* const* jacobians) const override {
    if constexpr (requires(const Derived& d, const double* const* p, double* out) {
                    d.template MapResidualT<double>(p, out);
                  }) {
      // Unary factors see a second pointer slot equal to the first, so that
      // a class whose residual reads x[1] only in its binary form compiles
      // without array-bounds warnings.
      if (jacobians == nullptr) {
        const double* p[2] = {x[0], num_keys() > 1 ? x[1] : x[0]};
        return derived().template MapResidualT<double>(p, r);
      }
      InitDimensions();
      switch (total_dim_) {
        case 2:
          return MapJacobian<2>(x, r, jacobians);
        case 3:
          return MapJacobian<3>(x, r, jacobians);
        case 4:
          return MapJacobian<4>(x, r, jacobians);
        case 5:
          return MapJacobian<5>(x, r, jacobians);
        case 6:
          return MapJacobian<6>(x, r, jacobians);
      }
      NSFG_CHECK(false) << TypeName() << ": a forward-AD MAP cost over " << total_dim_
                        << " coordinates (at most " << kMaxMapCoordinates << ")";
      return false;
    } else {
      return Factor::MapResidual(x, r, jacobians);
    }
  }

 protected:
  // Residual entries that overflowed to NaN at finite inputs (inf - inf or
  // 0 * inf, |x| ~ 1e308) become +inf: the log-likelihood there is -inf,
  // and |r| = inf says the same. NaN inputs give NaN, as LogLikelihood.
  void FinishResidual(const double* const* x, double* r) const {
    const int n = this->ResidualDimension();
    for (int i = 0; i < n; ++i)
      if (std::isnan(r[i]) && !HasNaNInput(x)) r[i] = std::numeric_limits<double>::infinity();
  }

 private:
  const Derived& derived() const { return static_cast<const Derived&>(*this); }

  // The gradient conventions of Factor::LogLikelihoodAndGradient: NaN from
  // overflow at finite inputs is -inf, where the gradient is 0; non-finite
  // partial derivatives (non-differentiable points) are 0.
  double FinishGradient(const double* const* x, double l, double* const* gradient) const {
    if (std::isnan(l)) {
      if (HasNaNInput(x)) return l;
      l = kNegInf;
    }
    const int n = num_keys();
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < dims_[i]; ++j) {
        double& g = gradient[i][j];
        if (l == kNegInf || !std::isfinite(g)) g = 0.0;
      }
    return l;
  }

  // Evaluate<Jet> for the mixtures' components (problems/factors/mixtures.h);
  // for a class with an analytic gradient, the chain rule through it instead:
  // l(x.a) with derivative sum_k dl/dx_k x_k.v. NaN partials (a range at
  // d = 0) make every direction NaN, as the Jet pass does.
  template <typename J>
  J TypedJet(const J* const* x) const {
    if constexpr (HasAnalyticGradient()) {
      constexpr int kMaxKeys = 2, kMaxDim = 3;
      InitDimensions();
      const int n = num_keys();
      NSFG_CHECK(n <= kMaxKeys) << TypeName() << ": an analytic gradient over " << n << " keys";
      double values[kMaxKeys][kMaxDim], partials[kMaxKeys][kMaxDim];
      const double* p[kMaxKeys] = {values[0], values[1]};
      double* g[kMaxKeys] = {partials[0], partials[1]};
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < dims_[i]; ++j) values[i][j] = x[i][j].a;
      J out(derived().AnalyticLogLikelihoodAndGradient(p, g));
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < dims_[i]; ++j) out.v += partials[i][j] * x[i][j].v;
      return out;
    } else {
      return derived().template Evaluate<J>(x);
    }
  }

  // One forward pass per chunk of N derivative directions.
  template <int N>
  double Gradient(const double* const* x, double* const* gradient) const {
    using J = ceres::Jet<double, N>;
    constexpr int kStackJets = 8;
    const int n = num_keys();
    NSFG_CHECK(n <= kMaxFactorKeys) << TypeName() << " with " << n << " keys";
    J stack[kStackJets];
    std::vector<J> heap;
    J* jets = stack;
    if (total_dim_ > kStackJets) {
      heap.resize(total_dim_);
      jets = heap.data();
    }
    const J* pointers[kMaxFactorKeys];
    {
      int k = 0;
      for (int i = 0; i < n; ++i) {
        pointers[i] = jets + k;
        k += dims_[i];
      }
    }
    double value = kNegInf;
    for (int start = 0; start < total_dim_; start += N) {
      int k = 0;
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < dims_[i]; ++j, ++k) {
          jets[k] = J(x[i][j]);
          if (k >= start && k < start + N) jets[k].v[k - start] = 1.0;
        }
      const J l = derived().template Evaluate<J>(pointers);
      value = l.a;
      k = 0;
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < dims_[i]; ++j, ++k)
          if (k >= start && k < start + N) gradient[i][j] = l.v[k - start];
    }
    return value;
  }

  // The MAP residual and its Jacobian in one pass of Jet<double, D>, D =
  // total_dim_: coordinate k is seeded with derivative direction k
  // (ceres::internal::Make1stOrderPerturbations), residual i's value is its
  // .a and row i of key b's block its .v over b's directions
  // (Take0thOrderPart, Take1stOrderParts).
  template <int D>
  bool MapJacobian(const double* const* x, double* r, double* const* jacobians) const {
    using J = ceres::Jet<double, D>;
    const int n = num_keys();
    NSFG_CHECK(n <= 2) << TypeName() << ": a forward-AD MAP cost over " << n << " keys (at most 2)";
    J jets[D];
    const J* pointers[2];
    int k = 0;
    for (int i = 0; i < n; ++i) {
      pointers[i] = jets + k;
      for (int j = 0; j < dims_[i]; ++j, ++k) jets[k] = J(x[i][j], k);
    }
    if (n == 1) pointers[1] = pointers[0];
    const int m = this->MapResidualDimension();
    NSFG_CHECK(m <= kMaxMapResiduals) << TypeName() << ": " << m << " MAP residuals";
    J out[kMaxMapResiduals];
    if (!derived().template MapResidualT<J>(pointers, out)) return false;
    for (int i = 0; i < m; ++i) r[i] = out[i].a;
    k = 0;
    for (int b = 0; b < n; ++b) {
      if (jacobians[b] != nullptr)
        for (int i = 0; i < m; ++i)
          for (int j = 0; j < dims_[b]; ++j) jacobians[b][i * dims_[b] + j] = out[i].v[k + j];
      k += dims_[b];
    }
    return true;
  }

  bool HasNaNInput(const double* const* x) const {
    const std::vector<Space> spaces = this->KeySpaces();
    for (std::size_t i = 0; i < spaces.size(); ++i)
      for (int j = 0; j < SpaceDimension(spaces[i]); ++j)
        if (std::isnan(x[i][j])) return true;
    return false;
  }

  // Coordinates per key and their sum, computed on the first call that needs
  // them (KeySpaces is virtual, so not in the constructor).
  void InitDimensions() const {
    std::call_once(dims_once_, [this] {
      for (Space s : this->KeySpaces()) {
        dims_.push_back(SpaceDimension(s));
        total_dim_ += dims_.back();
      }
    });
  }

  mutable std::once_flag dims_once_;
  mutable std::vector<int> dims_;
  mutable int total_dim_ = 0;
};

}  // namespace nsfg
