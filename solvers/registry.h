// The solver registry: one entry per solver, the only list of solvers.
//
// Everything that depends on which solvers exist reads this list: Solve()
// dispatches through it, SolverOptions::Validate/ToJson call the chosen
// entry, suites (bench/suite.cc) check names and read options with
// SolverOptionsFromJson, and `nsfg solve` registers every entry's flags and
// prints their names and summaries in --help and in error messages.
//
// To add a solver: write solvers/<name>.{h,cc} (its options struct, with
// in-class defaults and Validate/ToJson, its Solve function and, in the .cc,
// its `const SolverEntry& <Name>SolverEntry()`), list that function in
// solvers/registry.cc, add the options struct as a member of SolverOptions
// (solvers/solver.h) and the .cc to solvers/CMakeLists.txt
// (docs/ARCHITECTURE.md, "To add X").
//
// Options shared by several solvers stay in SolverOptions and are handled
// here once: seed, threads, box (ns-uniform, smc, `init` box, nsfg's
// unreached variables) and init (map-laplace and nuts). Nested sampling's
// options (nsfg and ns-uniform) belong to the nsfg entry
// (solvers/nsfg_solver.h).
#pragma once

#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "problems/factor_graph.h"
#include "problems/json_fields.h"
#include "solvers/solver.h"

namespace CLI {
class App;
}  // namespace CLI

namespace nsfg {

// What `nsfg solve` hands an entry to register its flags: the command, the
// options the flags write into, and conversions to run after parsing (for
// flags whose text becomes an enum or a list; each throws
// std::invalid_argument naming the flag, before any work).
struct SolverFlags {
  CLI::App* app = nullptr;
  SolverOptions* options = nullptr;
  std::vector<std::function<void()>> after_parse;
};

struct SolverEntry {
  // The name of `--solver`, of a suite's "name" and of result.json's
  // options.solver.
  const char* name = "";
  // One line for `nsfg solve --help` and for docs.
  const char* summary = "";
  // Reads this solver's own fields of a suite's options object into
  // *options (InputError naming the field). Every entry reads its fields
  // whichever solver is chosen, so one options object may serve several
  // labels; JsonFields::Done() then rejects keys no entry knows.
  void (*from_json)(JsonFields* fields, SolverOptions* options) = nullptr;
  // Adds the fields this solver reads to the record of its options (after
  // "solver", "seed" and "threads").
  void (*to_json)(const SolverOptions& options, nlohmann::json* out) = nullptr;
  // Throws std::invalid_argument naming the first invalid field this
  // solver reads.
  void (*validate)(const SolverOptions& options) = nullptr;
  // Registers this solver's own flags on `nsfg solve` (may be nullptr).
  void (*add_flags)(SolverFlags* flags) = nullptr;
  // The solver itself (options already validated).
  SolverResult (*solve)(const FactorGraph& graph, const SolverOptions& options) = nullptr;
};

// Every solver, in the order help texts list them.
const std::vector<const SolverEntry*>& SolverRegistry();
// nullptr when no solver has this name.
const SolverEntry* FindSolverEntry(const std::string& name);
// The entry, or std::invalid_argument "solver: unknown solver \"x\"
// (expected nsfg, ns-uniform, map-laplace, smc or nuts)".
const SolverEntry& SolverEntryOrThrow(const std::string& name);
// "nsfg, ns-uniform, map-laplace, smc or nuts".
std::string SolverNamesText();

// Suite JSON -> SolverOptions for solver `name` (not validated): the shared
// field and every entry's fields, whichever solver is named. Keys:
//  shared: box [x_min, x_max, y_min, y_max] (ns-uniform, smc, init "box",
//    nsfg's unreached variables; a graph with no root prior needs it given);
//  nested sampling (nsfg entry; nsfg and ns-uniform read them): nlive, dlogz,
//    max_iterations, max_calls, sampler, space, walks, slices,
//    adaptive_work, target_correlation, max_moves, work_factor, enlarge,
//    queue_size, add_live;
//  nsfg: target ("exact"|"authors"), tree ("auto"|"informative"|"authors"),
//    association ("mixture"|"evidence"),
//    direct_samples, max_association_combinations, unreached_prior
//    ("box"|"gaussian"|"none"), unreached_mean [x, y], unreached_sigma;
//  "map_laplace": {init, num_starts, num_samples, max_iterations};
//  "smc": {num_particles, ess_fraction, min_steps, max_steps,
//    correlation_threshold, target_acceptance, max_stages};
//  "nuts": {chains, tune, draws, target_accept, max_tree_depth, init}.
// Seed and threads are set by the caller. Throws InputError naming
// `where`.<key> for an unknown key or a value of the wrong type.
SolverOptions SolverOptionsFromJson(const std::string& name, const nlohmann::json& options,
                                    const std::string& where);

// Registers the shared flags (seed, threads, box, init) and every entry's
// own flags on `nsfg solve`.
void AddSolverFlags(SolverFlags* flags);

// Shared option helpers for entries that read the box.
// Throws std::invalid_argument "box: need finite x bounds with x_min < x_max".
void ValidateSolverBox(const UniformBox& box);
// {"x_min": .., "x_max": .., "y_min": .., "y_max": ..}.
nlohmann::json BoxToJson(const UniformBox& box);

}  // namespace nsfg
