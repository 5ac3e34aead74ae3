// The solver registry (solvers/registry.h) and the enumerations' names
// (solvers/types.h).
#include "solvers/registry.h"

#include <gtest/gtest.h>

#include <set>
#include <stdexcept>
#include <string>

#include "solvers/types.h"

namespace nsfg {
namespace {

TEST(SolverRegistry, EveryEntryIsCompleteAndNamedOnce) {
  std::set<std::string> names;
  for (const SolverEntry* e : SolverRegistry()) {
    EXPECT_TRUE(names.insert(e->name).second) << e->name;
    EXPECT_NE(std::string(e->summary), "") << e->name;
    EXPECT_NE(e->to_json, nullptr) << e->name;
    EXPECT_NE(e->validate, nullptr) << e->name;
    EXPECT_NE(e->solve, nullptr) << e->name;
    EXPECT_EQ(FindSolverEntry(e->name), e);
    // The record of default options names the solver and validates.
    SolverOptions o;
    o.solver = e->name;
    EXPECT_NO_THROW(o.Validate()) << e->name;
    EXPECT_EQ(o.ToJson()["solver"], e->name);
  }
  EXPECT_EQ(names, (std::set<std::string>{"nsfg", "ns-uniform", "map-laplace", "smc", "nuts"}));
  EXPECT_EQ(SolverNamesText(), "nsfg, ns-uniform, map-laplace, smc or nuts");
}

TEST(SolverRegistry, UnknownNamesAreRefusedWithTheList) {
  EXPECT_EQ(FindSolverEntry("magic"), nullptr);
  try {
    SolverEntryOrThrow("magic");
    ADD_FAILURE() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()),
              "solver: unknown solver \"magic\" (expected nsfg, ns-uniform, map-laplace, smc or "
              "nuts)");
  }
}

TEST(SolverRegistry, SuiteOptionsReachTheEntriesFields) {
  const SolverOptions o = SolverOptionsFromJson("smc",
                                                {{"nlive", 50},
                                                 {"target", "authors"},
                                                 {"box", {0, 1, 2, 3}},
                                                 {"smc", {{"num_particles", 123}}},
                                                 {"nuts", {{"chains", 2}}},
                                                 {"map_laplace", {{"num_starts", 3}}}},
                                                "where");
  EXPECT_EQ(o.solver, "smc");
  EXPECT_EQ(o.nested.nlive, 50);
  EXPECT_EQ(o.target, NsfgTarget::kAuthors);
  EXPECT_TRUE(o.box_given);
  EXPECT_EQ(o.box.y_max, 3.0);
  EXPECT_EQ(o.smc.num_particles, 123);
  EXPECT_EQ(o.nuts.chains, 2);
  EXPECT_EQ(o.map_laplace.num_starts, 3);
  try {
    SolverOptionsFromJson("nsfg", {{"smc", {{"particles", 1}}}}, "where");
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "where.smc.particles: unknown field");
  }
  try {
    SolverOptionsFromJson("nsfg", {{"association", "maybe"}}, "where");
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              "where.association: expected mixture or evidence, got \"maybe\"");
  }
}

TEST(SolverTypes, NamesConvertBothWays) {
  for (NsfgTarget t : {NsfgTarget::kExact, NsfgTarget::kAuthors})
    EXPECT_EQ(ParseNsfgTarget(NsfgTargetName(t)), t);
  for (AssociationMode m : {AssociationMode::kMixture, AssociationMode::kEvidence})
    EXPECT_EQ(ParseAssociationMode(AssociationModeName(m)), m);
  for (SamplerChoice s : {SamplerChoice::kAuto, SamplerChoice::kRwalk, SamplerChoice::kSlice})
    EXPECT_EQ(ParseSamplerChoice(SamplerChoiceName(s)), s);
  for (InitMethod i :
       {InitMethod::kDeadReckoning, InitMethod::kTreePrior, InitMethod::kBox, InitMethod::kValues})
    EXPECT_EQ(ParseInitMethod(InitMethodName(i)), i);
  try {
    ParseInitMethod("zeros");
    ADD_FAILURE() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()),
              "expected dead-reckoning, tree-prior, box or values, got \"zeros\"");
  }
}

}  // namespace
}  // namespace nsfg
