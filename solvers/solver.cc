#include "solvers/solver.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "problems/factors.h"
#include "problems/math.h"
#include "solvers/nsfg_solver.h"
#include "solvers/registry.h"

namespace nsfg {

const char* ToString(SolverStatus status) {
  switch (status) {
    case SolverStatus::kConverged:
      return "converged";
    case SolverStatus::kMaxIterations:
      return "max_iterations";
    case SolverStatus::kMaxCalls:
      return "max_calls";
    case SolverStatus::kTimeLimit:
      return "time_limit";
    case SolverStatus::kFailed:
      return "failed";
  }
  return "?";
}

bool IsBudgetStop(SolverStatus status) {
  return status == SolverStatus::kMaxIterations || status == SolverStatus::kMaxCalls ||
         status == SolverStatus::kTimeLimit;
}

void SolverOptions::Validate() const {
  const SolverEntry& entry = SolverEntryOrThrow(solver);
  if (entry.validate) entry.validate(*this);
  try {
    ParseSamplerChoice(sampler);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("sampler: ") + e.what());
  }
  if (threads < 1)
    throw std::invalid_argument("threads: must be >= 1, got " + std::to_string(threads));
  if (direct_samples < 0)
    throw std::invalid_argument("direct_samples: must be >= 0, got " +
                                std::to_string(direct_samples));
  if (max_association_combinations < 1)
    throw std::invalid_argument("max_association_combinations: must be >= 1");
  if (association == AssociationMode::kEvidence && solver != "nsfg")
    throw std::invalid_argument("association: the evidence route needs solver nsfg");
  NestedOptionsOf(*this).Validate();
}

nlohmann::json SolverOptions::ToJson() const {
  nlohmann::json j = {{"solver", solver}, {"seed", seed}, {"threads", threads}};
  const SolverEntry& entry = SolverEntryOrThrow(solver);
  if (entry.to_json) entry.to_json(*this, &j);
  return j;
}

std::string SolverResult::BriefReport() const {
  std::ostringstream s;
  s << solver << ": " << ToString(status);
  if (has_evidence) s << ", log Z = " << log_evidence << " +- " << log_evidence_error;
  s << ", " << samples.size() << " samples, " << num_iterations << " iterations, " << num_calls
    << " calls, " << wall_seconds << " s";
  if (!message.empty()) s << " (" << message << ")";
  return s.str();
}

nlohmann::json AssociationWeights(const FactorGraph& graph, const SampleSet& points) {
  nlohmann::json out = nlohmann::json::array();
  if (points.size() == 0) return out;
  struct Hypotheses {
    int factor;
    const DataAssociationFactor* da;
    std::vector<int> offsets;
    std::vector<double> posterior;
  };
  std::vector<Hypotheses> factors;
  std::size_t max_keys = 0;
  int max_components = 0;
  for (int i = 0; i < graph.num_factors(); ++i) {
    const auto* da = dynamic_cast<const DataAssociationFactor*>(graph.factors()[i].get());
    if (!da) continue;
    Hypotheses h{i, da, {}, std::vector<double>(da->num_components(), 0.0)};
    for (const Key& key : da->keys()) h.offsets.push_back(points.layout.OffsetOf(key));
    max_keys = std::max(max_keys, h.offsets.size());
    max_components = std::max(max_components, da->num_components());
    factors.push_back(std::move(h));
  }
  if (factors.empty()) return out;
  const Eigen::VectorXd w = points.NormalizedWeights();
  // Points outer, factors inner: each row is copied once (the rows of the
  // column-major sample matrix are strided).
  Eigen::VectorXd row(points.samples.cols());
  std::vector<double> a(max_components);
  std::vector<const double*> ptrs(max_keys);
  for (int n = 0; n < points.size(); ++n) {
    if (w[n] == 0.0) continue;
    row = points.samples.row(n).transpose();
    for (Hypotheses& h : factors) {
      const int k = h.da->num_components();
      for (std::size_t j = 0; j < h.offsets.size(); ++j) ptrs[j] = row.data() + h.offsets[j];
      h.da->ComponentLogLikelihoods(ptrs.data(), a.data());
      const double norm = LogSumExp(a.data(), k);
      if (!std::isfinite(norm)) {
        for (int c = 0; c < k; ++c) h.posterior[c] += w[n] / k;  // 1/K, docs/MODEL.md §14.2
        continue;
      }
      for (int c = 0; c < k; ++c) h.posterior[c] += w[n] * std::exp(a[c] - norm);
    }
  }
  for (const Hypotheses& h : factors) {
    std::vector<double> prior;
    for (int c = 0; c < h.da->num_components(); ++c) prior.push_back(h.da->weight(c));
    out.push_back({{"factor", h.factor},
                   {"observer", h.da->keys()[0]},
                   {"observed", h.da->observed()},
                   {"prior", prior},
                   {"posterior", h.posterior}});
  }
  return out;
}

SolverResult Solve(const FactorGraph& graph, const SolverOptions& options) {
  options.Validate();
  if (graph.num_variables() == 0) throw InputError("the graph has no variables");
  SolverResult r = SolverEntryOrThrow(options.solver).solve(graph, options);
  r.solver = options.solver;
  const SampleSet& points = r.weighted.size() > 0 ? r.weighted : r.samples;
  nlohmann::json weights = AssociationWeights(graph, points);
  if (!weights.empty()) r.diagnostics["association_weights"] = weights;
  return r;
}

}  // namespace nsfg
