// The solvers' enumerations and their names, both ways, in one place
// (Ceres `types.h` style: LinearSolverTypeToString / StringToLinearSolverType).
//
// Every `...Name` returns the spelling used on the command line, in suite
// JSON and in result.json; every `Parse...` accepts exactly those spellings
// and otherwise throws std::invalid_argument with a message of the form
// `expected exact or authors, got "best"` (no field name: the caller puts
// its own in front, "--target: " on the command line, "suite.json.solvers.
// nsfg.options.target: " in a suite). The LRPS space keeps its pair beside
// the engine (solvers/nested_sampler.h LrpsSpaceName / ParseLrpsSpace), the
// hybrid prior's kind beside the prior (solvers/tree_split.h
// UnreachedPriorKindName / ParseUnreachedPriorKind).
#pragma once

#include <string>

namespace nsfg {

// What NSFG targets (docs/MODEL.md, "Exact and authors' targets").
enum class NsfgTarget {
  // The exact factor-graph posterior prod_f f: the likelihood carries
  // log f - log q for every tree factor whose sampling density q differs
  // from the factor (range rings: log(2 pi rho) ...). The default.
  kExact,
  // The authors' target: tree prior density times the likelihood factors,
  // uncorrected. Reproduces their published evidences.
  kAuthors,
};
const char* NsfgTargetName(NsfgTarget target);  // "exact", "authors"
NsfgTarget ParseNsfgTarget(const std::string& name);

// How NSFG treats data-association (sum-mixture) factors.
enum class AssociationMode {
  // The mixture factor stays in the likelihood (exact log-sum-exp); the
  // hypothesis weights are estimated from the posterior samples.
  kMixture,
  // The paper's evidence route (its Eq. 7): one NSFG run per combination of
  // hypotheses (each mixture replaced by one component), each weighted by
  // its evidence times the prior weight of the combination; the pooled
  // samples are resampled with these weights.
  kEvidence,
};
const char* AssociationModeName(AssociationMode mode);  // "mixture", "evidence"
AssociationMode ParseAssociationMode(const std::string& name);

// The likelihood-restricted prior sampler of nested sampling
// (SolverOptions::sampler holds the name).
enum class SamplerChoice {
  kAuto,   // rwalk up to kAutoSliceDimension dimensions, slice above
  kRwalk,  // random walk shaped by the multi-ellipsoid bound
  kSlice,  // whitened random-direction slice sampling
  kUnif,   // uniform draws from the multi-ellipsoid bound (rejection)
};
// The dimension above which kAuto switches from rwalk to slice (dynesty
// 1.1's rule, as the authors' Plaza1 runs used it).
inline constexpr int kAutoSliceDimension = 20;
const char* SamplerChoiceName(SamplerChoice sampler);  // "auto", "rwalk", "slice", "unif"
SamplerChoice ParseSamplerChoice(const std::string& name);

// The initialisation of map-laplace and nuts (MapLaplaceOptions::init,
// NutsOptions::init hold the name; solvers/map_laplace.h explains each).
enum class InitMethod {
  kDeadReckoning,  // "dead-reckoning": tree means, ring angles seeded
  kTreePrior,      // "tree-prior": a seeded draw of the NSFG tree prior
  kBox,            // "box": a uniform draw in SolverOptions::box
  kValues,         // "values": given initial values (tests and studies)
};
const char* InitMethodName(InitMethod init);
InitMethod ParseInitMethod(const std::string& name);
// "dead-reckoning, tree-prior, box or values": the accepted spellings, for
// help texts and messages.
const char* InitMethodNames();

}  // namespace nsfg
