// A factor graph: ordered variables and ordered factors (order matters: it
// fixes sample columns, time steps and the spanning tree, docs/FORMATS.md §2.1),
// and a `Problem` = graph + ground truth + metadata.
#pragma once

#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <unordered_map>
#include <vector>

#include "problems/core.h"
#include "problems/factor.h"
#include "problems/values.h"

namespace nsfg {

struct Connectivity {
  bool connected = true;  // one component (an empty graph is connected)
  int num_components = 0;
  bool has_prior = false;  // some unary factor exists
  // Variables of components that contain no unary factor (nothing anchors
  // them: NSFG cannot root a spanning tree there).
  std::vector<Key> unanchored;
};

class FactorGraph {
 public:
  // Throws InputError on a duplicate key.
  void AddVariable(const Variable& variable);
  // Throws InputError if a key is unknown or of the wrong space.
  void AddFactor(FactorPtr factor);

  const std::vector<Variable>& variables() const { return variables_; }
  const std::vector<FactorPtr>& factors() const { return factors_; }
  int num_variables() const { return static_cast<int>(variables_.size()); }
  int num_factors() const { return static_cast<int>(factors_.size()); }
  bool HasVariable(const Key& key) const { return index_.count(key) > 0; }
  const Variable& variable(const Key& key) const;  // throws std::out_of_range
  int dimension() const;

  // Variables in graph order.
  Layout MakeLayout() const { return Layout(variables_); }
  // Factor type name -> count.
  std::map<std::string, int> FactorCounts() const;
  Connectivity AnalyzeConnectivity() const;

  // sum_f l_f(values): the unnormalised log posterior (paper Eq. 1).
  double LogPosterior(const Values& values) const;

  // The subgraph with the given variables (in the given order) and factors
  // (indices into factors(), in the given order).
  FactorGraph Subgraph(const std::vector<Key>& keys, const std::vector<int>& factor_indices) const;

 private:
  std::vector<Variable> variables_;
  std::unordered_map<Key, int> index_;
  std::vector<FactorPtr> factors_;
};

// Evaluates the graph's factors on flat vectors of a fixed Layout without
// allocating: the hot path of every sampler.
class FlatEvaluator {
 public:
  FlatEvaluator(const FactorGraph& graph, const Layout& layout);
  // sum_f l_f(x) over all factors.
  double LogPosterior(const double* x) const;
  // sum_f l_f(x) and its gradient (layout dimension numbers written to
  // `gradient`), by each factor's Factor::LogLikelihoodAndGradient
  // (closed form or forward-mode AD). Where the sum is -inf the whole
  // gradient is 0; it is never NaN for finite x.
  double LogPosteriorAndGradient(const double* x, double* gradient) const;
  // l_f(x) of factor i.
  double FactorLogLikelihood(int i, const double* x) const;
  int dimension() const { return dimension_; }
  int num_factors() const { return static_cast<int>(factors_.size()); }
  // Offsets (into the flat vector) of factor i's keys.
  const std::vector<int>& offsets(int i) const { return offsets_[i]; }

 private:
  std::vector<FactorPtr> factors_;
  std::vector<std::vector<int>> offsets_;
  // Coordinates of each key of each factor (for the gradient).
  std::vector<std::vector<int>> dims_;
  int max_keys_ = 0;
  int dimension_ = 0;
};

inline constexpr int kProblemSchemaVersion = 1;

// A benchmark problem. Ground truth is for metrics and plots only: solvers
// never see it.
struct Problem {
  FactorGraph graph;
  Values ground_truth;
  // generator, parameters, seed, source file, schema_version.
  nlohmann::json metadata = nlohmann::json::object();
};

}  // namespace nsfg
