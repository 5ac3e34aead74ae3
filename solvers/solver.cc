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
  const Eigen::VectorXd w = points.NormalizedWeights();
  for (int i = 0; i < graph.num_factors(); ++i) {
    const auto* da = dynamic_cast<const DataAssociationFactor*>(graph.factors()[i].get());
    if (!da) continue;
    const int k = da->num_components();
    std::vector<int> offsets;
    for (const Key& key : da->keys()) offsets.push_back(points.layout.OffsetOf(key));
    std::vector<double> a(k), posterior(k, 0.0);
    std::vector<const double*> ptrs(offsets.size());
    for (int n = 0; n < points.size(); ++n) {
      if (w[n] == 0.0) continue;
      const Eigen::VectorXd row = points.samples.row(n);
      for (std::size_t j = 0; j < offsets.size(); ++j) ptrs[j] = row.data() + offsets[j];
      da->ComponentLogLikelihoods(ptrs.data(), a.data());
      const double norm = LogSumExp(a);
      if (!std::isfinite(norm)) {
        for (int c = 0; c < k; ++c) posterior[c] += w[n] / k;  // 1/K, docs/MODEL.md §14.2
        continue;
      }
      for (int c = 0; c < k; ++c) posterior[c] += w[n] * std::exp(a[c] - norm);
    }
    std::vector<double> prior;
    for (int c = 0; c < k; ++c) prior.push_back(da->weight(c));
    out.push_back({{"factor", i},
                   {"observer", da->keys()[0]},
                   {"observed", da->observed()},
                   {"prior", prior},
                   {"posterior", posterior}});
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
