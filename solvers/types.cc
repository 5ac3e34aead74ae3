#include "solvers/types.h"

#include <stdexcept>

namespace nsfg {
namespace {

[[noreturn]] void Unknown(const char* expected, const std::string& name) {
  throw std::invalid_argument(std::string("expected ") + expected + ", got \"" + name + "\"");
}

}  // namespace

const char* NsfgTargetName(NsfgTarget target) {
  return target == NsfgTarget::kExact ? "exact" : "authors";
}

NsfgTarget ParseNsfgTarget(const std::string& name) {
  if (name == "exact") return NsfgTarget::kExact;
  if (name == "authors") return NsfgTarget::kAuthors;
  Unknown("exact or authors", name);
}

const char* AssociationModeName(AssociationMode mode) {
  return mode == AssociationMode::kMixture ? "mixture" : "evidence";
}

AssociationMode ParseAssociationMode(const std::string& name) {
  if (name == "mixture") return AssociationMode::kMixture;
  if (name == "evidence") return AssociationMode::kEvidence;
  Unknown("mixture or evidence", name);
}

const char* SamplerChoiceName(SamplerChoice sampler) {
  switch (sampler) {
    case SamplerChoice::kAuto:
      return "auto";
    case SamplerChoice::kRwalk:
      return "rwalk";
    case SamplerChoice::kSlice:
      return "slice";
    case SamplerChoice::kUnif:
      return "unif";
  }
  return "?";
}

SamplerChoice ParseSamplerChoice(const std::string& name) {
  if (name == "auto") return SamplerChoice::kAuto;
  if (name == "rwalk") return SamplerChoice::kRwalk;
  if (name == "slice") return SamplerChoice::kSlice;
  if (name == "unif") return SamplerChoice::kUnif;
  Unknown("auto, unif, rwalk or slice", name);
}

const char* InitMethodName(InitMethod init) {
  switch (init) {
    case InitMethod::kDeadReckoning:
      return "dead-reckoning";
    case InitMethod::kTreePrior:
      return "tree-prior";
    case InitMethod::kBox:
      return "box";
    case InitMethod::kValues:
      return "values";
  }
  return "?";
}

const char* InitMethodNames() { return "dead-reckoning, tree-prior, box or values"; }

InitMethod ParseInitMethod(const std::string& name) {
  if (name == "dead-reckoning") return InitMethod::kDeadReckoning;
  if (name == "tree-prior") return InitMethod::kTreePrior;
  if (name == "box") return InitMethod::kBox;
  if (name == "values") return InitMethod::kValues;
  Unknown(InitMethodNames(), name);
}

}  // namespace nsfg
