// Mixture factors (docs/MODEL.md §3.9, §3.10): data association over
// several candidates and a binary factor with a null hypothesis. Their
// components are ordinary binary factors built through the factor-class
// table (FactorClass::make_component, the "Binary" field), evaluated through
// Factor::TypedLogLikelihood and costed through Factor::MapResidual, so any
// class with a make_component can be a component.
#pragma once

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "problems/factors/factor_class.h"
#include "problems/factors/factor_impl.h"

namespace nsfg {

// The classes of this header. Their bases' members are instantiated once,
// in mixtures.cc, not in every file that includes this header
// (problems/factors/factor_impl.h, "Compile time").
class DataAssociationFactor;
class NullHypothesisFactor;
extern template class FactorImpl<DataAssociationFactor>;
extern template class FactorImpl<NullHypothesisFactor>;

namespace internal {

// The MAP cost of a mixture as a max-mixture (Olson and Agarwal 2013; what
// map-laplace minimises, solvers/map_laplace.h):
//   k* = argmin_k 0.5 |r_k|^2 - c_k,   r = [r_k*; 0 pad; sqrt(2 (c_max - c_k*))]
// with c_k = log w_k + LogNormalizer_k. The component is re-chosen at every
// evaluation; the Jacobian is that of the chosen component (the offset row
// is constant). Zero-weight components are left out (they never win).
class MaxMixtureCost {
 public:
  struct Component {
    const Factor* factor;
    std::vector<int> blocks;       // the mixture's key index of each component key
    double log_weight_normalizer;  // c_k
  };
  MaxMixtureCost() = default;
  MaxMixtureCost(std::vector<Component> components, std::vector<int> block_sizes);

  // 0 if a component has no MAP cost.
  int dimension() const { return dimension_; }
  bool Evaluate(const double* const* x, double* r, double* const* jacobians) const;

 private:
  std::vector<Component> components_;
  std::vector<int> block_sizes_;
  double c_max_ = 0.0;
  int offset_row_ = 0;
  int dimension_ = 0;
};

}  // namespace internal

// 3.9 AmbiguousDataAssociationFactor (observer O; observed V_1..V_K; weights)
//   a_k = l_{C_k}(O, V_k) + log w_k,  l = logsumexp_k a_k  (exact, shifted).
// Keys are O followed by the distinct V_k in first-seen order; one component
// per listed V_k. Always in the likelihood (never a tree edge).
// .fg: Observer O Observed V_1 .. V_K Weights w_1 .. w_K Binary <class>
//      Observation z.. Sigma s..
class DataAssociationFactor : public FactorImpl<DataAssociationFactor> {
 public:
  DataAssociationFactor(Key observer, std::vector<Key> observed, std::vector<double> weights,
                        std::string binary_type, std::vector<double> z, std::vector<double> sigma);
  static std::vector<FactorClass> FgClasses();

  const char* TypeName() const override { return "AmbiguousDataAssociationFactor"; }
  FactorRole Role() const override { return FactorRole::kMixture; }
  std::vector<Space> KeySpaces() const override;

  template <typename T>
  T Evaluate(const T* const* x) const {
    constexpr int kStack = 16;
    T stack[kStack];
    std::vector<T> heap;
    T* a = stack;
    if (num_components() > kStack) {
      heap.resize(num_components());
      a = heap.data();
    }
    for (int k = 0; k < num_components(); ++k) {
      const T* pair[2] = {x[0], x[slots_[k]]};
      a[k] = components_[k]->TypedLogLikelihood(pair);
      internal::SanitizeComponent(&a[k]);
      a[k] += log_weights_[k];
    }
    return internal::LogSumExpT(a, num_components());
  }
  // a_k for each component (length num_components()).
  void ComponentLogLikelihoods(const double* const* x, double* a) const;

  int MapResidualDimension() const override { return map_cost_.dimension(); }
  bool MapResidual(const double* const* x, double* r, double* const* jacobians) const override;

  int num_components() const { return static_cast<int>(components_.size()); }
  const Factor& component(int k) const { return *components_[k]; }
  // Component k as a stand-alone factor over (observer, V_k).
  const FactorPtr& component_ptr(int k) const { return components_[k]; }
  // Key index (into keys()) of component k's observed variable.
  int component_slot(int k) const { return slots_[k]; }
  double weight(int k) const { return weights_[k]; }
  const std::vector<Key>& observed() const { return observed_; }
  std::string FgFields() const override;

 private:
  std::vector<Key> observed_;
  std::vector<double> weights_raw_, weights_, log_weights_;
  std::string binary_type_;
  std::vector<double> z_, sigma_;
  std::vector<FactorPtr> components_;
  std::vector<int> slots_;
  internal::MaxMixtureCost map_cost_;
};

// 3.10 BinaryFactorWithNullHypo (V1, V2; weights w1, w2; z; sigma; scale k):
// the mixture of the binary factor with noise sigma (weight w1) and with
// noise k sigma (weight w2). May be a tree edge: u0 picks the component
// (u0 < w1), is rescaled, and that component's rule runs.
// .fg: Observer V1 Observed V2 Weights w1 w2 Binary <class> Observation z..
//      Sigma s.. NullSigmaScale k
class NullHypothesisFactor : public FactorImpl<NullHypothesisFactor> {
 public:
  NullHypothesisFactor(Key key1, Key key2, double w1, double w2, std::string binary_type,
                       std::vector<double> z, std::vector<double> sigma, double null_scale);
  static std::vector<FactorClass> FgClasses();

  const char* TypeName() const override { return "BinaryFactorWithNullHypo"; }
  FactorRole Role() const override { return FactorRole::kNullHypo; }
  std::vector<Space> KeySpaces() const override { return components_[0]->KeySpaces(); }

  // l = log(w1 f1 + w2 f2) (exact log-sum-exp).
  template <typename T>
  T Evaluate(const T* const* x) const {
    T a[2];
    for (int k = 0; k < 2; ++k) {
      if (!(weights_[k] > 0.0)) {
        a[k] = T(kNegInf);
        continue;
      }
      a[k] = components_[k]->TypedLogLikelihood(x);
      internal::SanitizeComponent(&a[k]);
      a[k] += std::log(weights_[k]);
    }
    return internal::LogSumExpT(a, 2);
  }
  int MapResidualDimension() const override { return map_cost_.dimension(); }
  bool MapResidual(const double* const* x, double* r, double* const* jacobians) const override;

  bool CanGenerate(int child) const override { return components_[0]->CanGenerate(child); }
  void Generate(int child, const double* u, const double* const* x, double* out) const override;
  double LogTreeCorrection(int child, const double* const* x) const override;
  bool HasTreeCorrection() const override { return components_[0]->HasTreeCorrection(); }
  // u[0] picks the component; the others pass to it unchanged.
  std::vector<int> PeriodicGenerateCoordinates(int child) const override {
    std::vector<int> periodic = components_[0]->PeriodicGenerateCoordinates(child);
    periodic.erase(std::remove(periodic.begin(), periodic.end(), 0), periodic.end());
    return periodic;
  }
  std::string FgFields() const override;
  const Factor& component(int k) const { return *components_[k]; }
  double weight(int k) const { return weights_[k]; }

 private:
  double weights_raw_[2];
  double weights_[2];
  std::string binary_type_;
  std::vector<double> z_, sigma_;
  double null_scale_;
  FactorPtr components_[2];
  internal::MaxMixtureCost map_cost_;
};

}  // namespace nsfg
