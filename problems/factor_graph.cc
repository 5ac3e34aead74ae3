#include "problems/factor_graph.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

#include "problems/core.h"
#include "problems/math.h"

namespace nsfg {

void FactorGraph::AddVariable(const Variable& variable) {
  if (index_.count(variable.key)) throw InputError("duplicate variable name " + variable.key);
  index_.emplace(variable.key, num_variables());
  variables_.push_back(variable);
}

void FactorGraph::AddFactor(FactorPtr factor) {
  NSFG_CHECK(factor != nullptr) << "null factor";
  const std::vector<Space> spaces = factor->KeySpaces();
  for (int i = 0; i < factor->num_keys(); ++i) {
    const Key& key = factor->keys()[i];
    auto it = index_.find(key);
    if (it == index_.end())
      throw InputError(std::string(factor->TypeName()) + " names undeclared variable " + key);
    const Variable& v = variables_[it->second];
    if (v.space != spaces[i])
      throw InputError(std::string(factor->TypeName()) + " needs variable " + key + " to be " +
                       SpaceName(spaces[i]) + ", but it is " + SpaceName(v.space));
  }
  factors_.push_back(std::move(factor));
}

const Variable& FactorGraph::variable(const Key& key) const {
  auto it = index_.find(key);
  if (it == index_.end()) throw std::out_of_range("no variable " + key);
  return variables_[it->second];
}

int FactorGraph::dimension() const {
  int d = 0;
  for (const Variable& v : variables_) d += v.dimension();
  return d;
}

std::map<std::string, int> FactorGraph::FactorCounts() const {
  std::map<std::string, int> counts;
  for (const FactorPtr& f : factors_) ++counts[f->TypeName()];
  return counts;
}

Connectivity FactorGraph::AnalyzeConnectivity() const {
  // Union-find over variables, joined by every multi-variable factor.
  std::vector<int> parent(num_variables());
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int a) {
    while (parent[a] != a) a = parent[a] = parent[parent[a]];
    return a;
  };
  std::vector<bool> anchored(num_variables(), false);
  Connectivity c;
  for (const FactorPtr& f : factors_) {
    const int first = index_.at(f->keys()[0]);
    if (f->Role() == FactorRole::kUnary) {
      anchored[first] = true;
      c.has_prior = true;
    }
    for (const Key& k : f->keys()) parent[find(index_.at(k))] = find(first);
  }
  std::vector<bool> root_anchored(num_variables(), false);
  for (int i = 0; i < num_variables(); ++i)
    if (anchored[i]) root_anchored[find(i)] = true;
  for (int i = 0; i < num_variables(); ++i) {
    if (find(i) == i) ++c.num_components;
    if (!root_anchored[find(i)]) c.unanchored.push_back(variables_[i].key);
  }
  c.connected = c.num_components <= 1;
  return c;
}

double FactorGraph::LogPosterior(const Values& values) const {
  double sum = 0.0;
  for (const FactorPtr& f : factors_) sum += f->LogLikelihood(values);
  return sum;
}

FactorGraph FactorGraph::Subgraph(const std::vector<Key>& keys,
                                  const std::vector<int>& factor_indices) const {
  FactorGraph sub;
  for (const Key& k : keys) sub.AddVariable(variable(k));
  for (int i : factor_indices) {
    NSFG_CHECK(i >= 0 && i < num_factors()) << "factor index " << i;
    sub.AddFactor(factors_[i]);
  }
  return sub;
}

FlatEvaluator::FlatEvaluator(const FactorGraph& graph, const Layout& layout)
    : factors_(graph.factors()), dimension_(layout.dimension()) {
  for (const FactorPtr& f : factors_) {
    std::vector<int> offs, dims;
    for (const Key& k : f->keys()) offs.push_back(layout.OffsetOf(k));
    for (Space s : f->KeySpaces()) dims.push_back(SpaceDimension(s));
    max_keys_ = std::max(max_keys_, static_cast<int>(offs.size()));
    offsets_.push_back(std::move(offs));
    dims_.push_back(std::move(dims));
  }
}

double FlatEvaluator::LogPosteriorAndGradient(const double* x, double* gradient) const {
  constexpr int kStack = 32, kMaxDim = 3;
  std::fill(gradient, gradient + dimension_, 0.0);
  const double* pointers[kStack];
  double buffer[kStack * kMaxDim];
  double* grads[kStack];
  for (int j = 0; j < kStack; ++j) grads[j] = buffer + kMaxDim * j;
  double sum = 0.0;
  for (int i = 0; i < num_factors(); ++i) {
    const std::vector<int>& offs = offsets_[i];
    const std::vector<int>& dims = dims_[i];
    NSFG_CHECK(offs.size() <= kStack) << "factor with " << offs.size() << " keys";
    for (std::size_t j = 0; j < offs.size(); ++j) pointers[j] = x + offs[j];
    const double l = factors_[i]->LogLikelihoodAndGradient(pointers, grads);
    sum += l;
    if (sum == kNegInf) break;
    for (std::size_t j = 0; j < offs.size(); ++j)
      for (int c = 0; c < dims[j]; ++c) gradient[offs[j] + c] += grads[j][c];
  }
  if (!(sum > kNegInf)) {
    std::fill(gradient, gradient + dimension_, 0.0);
    return std::isnan(sum) ? sum : kNegInf;
  }
  return sum;
}

double FlatEvaluator::FactorLogLikelihood(int i, const double* x) const {
  constexpr int kStack = 32;
  const std::vector<int>& offs = offsets_[i];
  NSFG_CHECK(offs.size() <= kStack) << "factor with " << offs.size() << " keys";
  const double* pointers[kStack];
  for (std::size_t j = 0; j < offs.size(); ++j) pointers[j] = x + offs[j];
  return factors_[i]->LogLikelihood(pointers);
}

double FlatEvaluator::LogPosterior(const double* x) const {
  double sum = 0.0;
  for (int i = 0; i < num_factors(); ++i) sum += FactorLogLikelihood(i, x);
  return sum;
}

}  // namespace nsfg
