// The factor interface (GTSAM's NonlinearFactor, reduced to what nsfg needs).
//
// A factor f_i(Theta_i) over the variables `keys()` contributes
// l_i = log f_i to the log posterior of the graph (paper Eq. 1):
//   log p(Theta | z) = sum_i l_i(Theta_i) - log Z.
// Coordinates reach a factor as an array of pointers, one per key, each
// pointing at that variable's coordinates (x, y[, theta]); this is the Ceres
// CostFunction convention and lets samplers evaluate factors on a flat vector
// without copies.
//
// Five capabilities:
//  * LogLikelihood: finite or -inf outside the support, never NaN.
//  * LogLikelihoodAndGradient: the same value and its exact gradient by
//    forward-mode automatic differentiation (ceres::Jet over each factor's
//    templated Evaluate<T>, implemented once in FactorImpl,
//    problems/factors/factor_impl.h), or in closed form for the classes
//    on the hot paths (SE(2) prior and between, the range factors:
//    AnalyticLogLikelihoodAndGradient, tested against the Jets).
//    TypedLogLikelihood exposes that templated Evaluate<T> at the scalar
//    types FactorImpl differentiates with (for the closed-form classes, the
//    chain rule through their gradient), so that a factor built from others
//    (the mixtures' components) evaluates them through this interface,
//    whatever their class.
//  * Residual: for factors that are Gaussian in some error e, a whitened
//    residual r with l = -0.5 |r|^2 + LogNormalizer() + extra, where `extra`
//    is 0 except for SE(2) Gaussians, whose density in (x, y, theta)
//    coordinates carries log J(theta) of the log map (docs/MODEL.md §1.3).
//    Factors without a least-squares form (mixtures, the sensor-network
//    "unobserved" term) have ResidualDimension() == 0.
//  * MapResidual: the cost a MAP solver minimises, 0.5 |r|^2 = -l + const
//    (near the mode for mixtures), with its Jacobian by the same forward AD,
//    in the calling convention of ceres::CostFunction::Evaluate; every class
//    the .fg reader knows has one (tests/solvers/factor_cost_test.cc). The
//    Gaussian factors derive it from their error (GaussianFactor,
//    problems/factors/gaussian_factor.h); solvers/internal/factor_cost.h
//    wraps it as a Ceres cost. See docs/ARCHITECTURE.md "The factor seam".
//  * The ancestral-sampling rule for spanning-tree factors (docs/MODEL.md §3):
//    Generate maps unit-hypercube coordinates u (one per coordinate of the
//    child variable) and the already-sampled other variables to the child.
//    LogTreeCorrection returns log f - log q, where q is the density the rule
//    induces on the child given the parents; it is 0 for Gaussian rules and
//    log(2 pi rho) for a range ring (docs/MODEL.md §14.1). NSFG adds it to the
//    likelihood to target the exact factor-graph posterior.
#pragma once

#include <ceres/jet.h>  // header-only forward-mode AD type (no Ceres library link)

#include <memory>
#include <string>
#include <vector>

#include "problems/values.h"

namespace nsfg {

// Classification used by the spanning-tree split (docs/MODEL.md §4.2).
enum class FactorRole {
  kUnary,     // priors: roots of the tree
  kBinary,    // ordinary binary factors: tree edges or likelihood
  kNullHypo,  // BinaryFactorWithNullHypo: tree edges only after kBinary
  kMixture,   // ambiguous data association: always likelihood
};

// The most keys one factor may have: evaluators pass a factor's coordinate
// pointers in fixed stack arrays of this size (FactorImpl's gradient,
// FlatEvaluator, the NSFG model). Readers refuse larger factors (a
// data-association factor observing more than kMaxFactorKeys - 1 variables).
inline constexpr int kMaxFactorKeys = 32;

class Factor {
 public:
  explicit Factor(std::vector<Key> keys) : keys_(std::move(keys)) {}
  virtual ~Factor() = default;
  Factor(const Factor&) = delete;
  Factor& operator=(const Factor&) = delete;

  const std::vector<Key>& keys() const { return keys_; }
  int num_keys() const { return static_cast<int>(keys_.size()); }

  // The .fg class name, e.g. "SE2R2RangeGaussianLikelihoodFactor".
  virtual const char* TypeName() const = 0;
  virtual FactorRole Role() const = 0;
  // Spaces the factor expects for each key, in key order.
  virtual std::vector<Space> KeySpaces() const = 0;

  // l(x); x[i] points at the coordinates of keys()[i].
  virtual double LogLikelihood(const double* const* x) const = 0;
  double LogLikelihood(const Values& values) const;

  // l(x) and dl/dx: gradient[i] receives SpaceDimension(KeySpaces()[i])
  // partial derivatives with respect to x[i]'s coordinates. Exact (forward
  // AD, no finite differences); the value equals LogLikelihood(x) up to
  // rounding (headings are wrapped with floor for AD types, with remainder
  // for doubles). Never NaN:
  //  * where l = -inf (outside the support, or overflow) the gradient is 0;
  //  * where l is finite but not differentiable (a range factor at distance
  //    exactly 0, a heading exactly at the +-pi seam of a wrap) the
  //    non-finite partial derivatives are set to 0.
  // Heading coordinates are differentiated as unconstrained reals: l is
  // 2 pi-periodic in them, and so is the gradient.
  virtual double LogLikelihoodAndGradient(const double* const* x,
                                          double* const* gradient) const = 0;

  // The factor's templated log-likelihood at the scalar types of FactorImpl's
  // gradient (double and the Jets of 3, 6 and 8 derivative directions), for
  // factors composed of others. Unlike LogLikelihood, a NaN from overflow is
  // returned as is (callers decide: the mixtures treat it as -inf).
  using Jet3 = ceres::Jet<double, 3>;
  using Jet6 = ceres::Jet<double, 6>;
  using Jet8 = ceres::Jet<double, 8>;
  virtual double TypedLogLikelihood(const double* const* x) const = 0;
  virtual Jet3 TypedLogLikelihood(const Jet3* const* x) const = 0;
  virtual Jet6 TypedLogLikelihood(const Jet6* const* x) const = 0;
  virtual Jet8 TypedLogLikelihood(const Jet8* const* x) const = 0;

  // Whether exp(l) integrates to 1 over its measurement (false for the
  // sensor-network factors, which drop constants: docs/MODEL.md §14.8).
  virtual bool IsNormalized() const { return true; }

  // Least-squares form (see the file comment). Residual writes
  // ResidualDimension() numbers.
  virtual int ResidualDimension() const { return 0; }
  virtual void Residual(const double* const* x, double* r) const;
  virtual double LogNormalizer() const { return 0.0; }

  // MAP cost (see the file comment): MapResidualDimension() residuals, 0 if
  // the factor has none (then MapResidual NSFG_CHECK-fails). The contract of
  // ceres::CostFunction::Evaluate: x[i] points at keys()[i]'s coordinates;
  // `jacobians` is null (residuals only) or holds one row-major
  // MapResidualDimension() x SpaceDimension(KeySpaces()[i]) block per key,
  // null blocks are skipped; returns false where the cost cannot be
  // evaluated.
  virtual int MapResidualDimension() const { return 0; }
  virtual bool MapResidual(const double* const* x, double* r, double* const* jacobians) const;

  // Ancestral sampling. `child` is a key index. For unary factors child 0.
  virtual bool CanGenerate(int /*child*/) const { return false; }
  // Writes the child's coordinates. u has the child's dimension, entries in
  // (0, 1); x[j] for j != child are the parents (x[child] is not read).
  virtual void Generate(int child, const double* u, const double* const* x,
                        double* child_out) const;
  // Whether Generate maps every coordinate of u through the standard normal
  // quantile before anything else (the Gaussian priors and betweens). Then
  // GenerateFromNormals(child, z, ...) is Generate(child, Phi(z), ...)
  // without the round trip through u: the nested sampler's Gaussian space
  // (NestedSamplerProblem::normal_coords) hands it z directly.
  virtual bool NormalGenerate() const { return false; }
  virtual void GenerateFromNormals(int child, const double* z, const double* const* x,
                                   double* child_out) const;
  virtual double LogTreeCorrection(int /*child*/, const double* const* /*x*/) const { return 0.0; }
  // Whether LogTreeCorrection can be non-zero (false for Gaussian rules).
  virtual bool HasTreeCorrection() const { return false; }
  // The entries of the child's u that Generate turns into an angle
  // 2 pi (u - 1/2) (a ring's bearing, an SE(2) child's uniform heading), so
  // that the child is a periodic function of them with period 1: the nested
  // sampler wraps them (NestedSamplerProblem::periodic) instead of cutting a
  // mode at the bearing +-pi in two. Sorted; empty for Gaussian rules.
  virtual std::vector<int> PeriodicGenerateCoordinates(int /*child*/) const { return {}; }

  // The fields after "Factor <TypeName>" on an .fg line, with numbers in
  // shortest round-trip form so that write -> read is lossless.
  virtual std::string FgFields() const = 0;

 private:
  std::vector<Key> keys_;
};

using FactorPtr = std::shared_ptr<const Factor>;

}  // namespace nsfg
