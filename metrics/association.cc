#include "metrics/association.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>

#include "problems/core.h"

namespace nsfg {
namespace {

std::string Name(const HypothesisWeights& h) {
  return "factor " + std::to_string(h.factor) + " (observer " + h.observer + ")";
}

void CheckWeights(const HypothesisWeights& h, const char* which) {
  if (h.weights.size() != h.observed.size())
    throw InputError(std::string(which) + " " + Name(h) + ": " + std::to_string(h.weights.size()) +
                     " weights for " + std::to_string(h.observed.size()) + " hypotheses");
  double sum = 0.0;
  for (double w : h.weights) {
    if (!std::isfinite(w) || w < 0.0)
      throw InputError(std::string(which) + " " + Name(h) + ": weights must be finite and >= 0");
    sum += w;
  }
  if (std::abs(sum - 1.0) > 1e-6)
    throw InputError(std::string(which) + " " + Name(h) + ": weights sum to " +
                     std::to_string(sum) + ", not 1");
}

}  // namespace

AssociationWeightError CompareAssociationWeights(const std::vector<HypothesisWeights>& candidate,
                                                 const std::vector<HypothesisWeights>& reference) {
  std::map<int, const HypothesisWeights*> by_factor;
  for (const HypothesisWeights& c : candidate) {
    CheckWeights(c, "candidate");
    if (!by_factor.emplace(c.factor, &c).second)
      throw InputError("candidate " + Name(c) + " appears twice");
  }
  if (candidate.size() != reference.size())
    throw InputError("association weights: the candidate has " + std::to_string(candidate.size()) +
                     " data-association factors, the reference " +
                     std::to_string(reference.size()));
  AssociationWeightError out;
  for (const HypothesisWeights& r : reference) {
    CheckWeights(r, "reference");
    auto it = by_factor.find(r.factor);
    if (it == by_factor.end())
      throw InputError("association weights: reference " + Name(r) + " has no candidate weights");
    const HypothesisWeights& c = *it->second;
    if (c.observer != r.observer || c.observed != r.observed)
      throw InputError("association weights: " + Name(r) +
                       " has different observer or hypotheses in the candidate");
    FactorWeightError e;
    e.factor = r.factor;
    e.observer = r.observer;
    double l1 = 0.0;
    for (std::size_t k = 0; k < r.weights.size(); ++k) {
      const double d = std::abs(c.weights[k] - r.weights[k]);
      e.max_abs_difference = std::max(e.max_abs_difference, d);
      l1 += d;
    }
    e.total_variation = 0.5 * l1;
    out.max_abs_difference = std::max(out.max_abs_difference, e.max_abs_difference);
    out.max_total_variation = std::max(out.max_total_variation, e.total_variation);
    out.mean_total_variation += e.total_variation;
    out.factors.push_back(e);
  }
  if (!out.factors.empty()) out.mean_total_variation /= out.factors.size();
  return out;
}

}  // namespace nsfg
