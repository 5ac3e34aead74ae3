// A benchmark suite for `nsfg bench`: problems x solvers x repetitions,
// expanded into an ordered list of jobs with stable ids and seeds
// (bench/RECORDS.md is the output layout and record schema).
//
// Suite JSON (a file, or a built-in: `paper`, `plaza1`, `smoke`):
//
//   {
//     "schema": "nsfg.bench.suite/1",          optional
//     "name": "my-suite",                      [A-Za-z0-9._-]+
//     "description": "...",                    optional
//     "seed": 2024,                            suite seed (default 0)
//     "repetitions": 1,                        default per problem (>= 1)
//     "time_limit_seconds": 600,               default per problem (> 0)
//     "solvers": {                             labels -> solver + options
//       "nsfg": {"name": "nsfg", "options": {"nlive": 500}},
//       "smc":  {"options": {"smc": {"num_particles": 1000}}}   name = label
//     },
//     "problems": [
//       {"id": "range-only-s03",               optional: default <class>-s<seed, 2 digits>
//        "class": "range-only",                default: the generator kind
//        "generator": {"kind": "range-only", "seed": 3, "params": {"num_poses": 4}},
//        "steps": "final",                     "final" (default), "all", or [0, 1, -1]
//                                              (negative = from the end)
//        "solvers": ["nsfg", "smc"],           labels; default all of the suite's
//        "options": {"smc": {"box": [-1, 2, -1, 2]}},   per-label overrides (merged)
//        "reference": "nsfg",                  label whose r0 job is the reference
//                                              ("" or null: none; default "nsfg"
//                                              if that label is solved, else none)
//        "repetitions": 2, "time_limit_seconds": 60},
//       {"id": "my-graph", "class": "file", "file": "graphs/my.g2o"}   relative to the suite file
//     ]
//   }
//
// Generator params are the fields of the generators' Options structs
// (problems/generators.h, problems/plaza1.h) by their C++ names, e.g.
// "num_poses", "prior_sigmas": [1, 1, 0.05], "landmarks": [[0, 14.1], ...],
// "selection": "first" | "random", "observed_order": "landmark" | "true-first";
// plaza1's raw_dir comes from `--data`, not from the suite. Solver options:
// SolverOptionsFromJson below. Unknown keys are errors naming the field.
//
// Expansion (ExpandJobs). For each problem in suite order, each of its steps
// (ascending), the reference label first and then the other labels in the
// problem's order, repetitions 0..R-1:
//   job_id = <problem_id>.<step>.<label>.r<repetition>
// job_index = position in that list. A job's reference is
// <problem_id>.<step>.<reference>.r0 (none for that job itself), so the
// reference always runs before the jobs compared with it.
// Seeds: JobSeed(suite seed, job_id) only (not the order or the shard).
//
// Sharding (ShardOf). Problems are dealt round-robin: problem p (0-based, in
// suite order) belongs to shard (p mod N) + 1 of N. All jobs of a problem,
// hence each reference and the jobs compared with it, run in one shard.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "problems/factor_graph.h"
#include "solvers/solver.h"

namespace nsfg {

struct SuiteSolver {
  std::string label;
  std::string name;          // the solver (SolverOptions::solver)
  nlohmann::json options;    // JSON options (SolverOptionsFromJson)
};

struct SuiteProblem {
  std::string id;
  std::string problem_class;
  std::string source;          // "generated" or "file"
  std::string kind;            // generator kind (generated)
  std::uint64_t generator_seed = 0;
  nlohmann::json params = nlohmann::json::object();
  std::string file;            // as written in the suite (file problems)
  std::string resolved_file;   // relative to the suite file's folder
  bool all_steps = false;
  std::vector<int> steps{-1};  // negative = from the end
  std::vector<std::string> solvers;            // labels, in order
  std::map<std::string, nlohmann::json> options;  // per-label overrides
  std::string reference;       // label, or "" for none
  int repetitions = 1;
  double time_limit_seconds = 600.0;
};

struct Suite {
  std::string name;
  std::string description;
  std::uint64_t seed = 0;
  std::vector<SuiteSolver> solvers;  // in definition order
  std::vector<SuiteProblem> problems;
  nlohmann::json definition;         // the suite JSON as given

  const SuiteSolver& solver(const std::string& label) const;
};

// Facts of one (problem, step) graph, known after building the problem.
struct StepFacts {
  int dimension = 0;
  int num_variables = 0;
  int num_factors = 0;
};
struct ProblemFacts {
  int num_steps = 0;
  std::vector<StepFacts> steps;  // per step
};

struct Job {
  int index = 0;
  std::string id;
  int problem = 0;               // index into Suite::problems
  int step = 0;
  std::string label;             // solver label
  int repetition = 0;
  std::uint64_t seed = 0;
  double time_limit_seconds = 600.0;
  std::string reference_job;     // "" if none
  nlohmann::json options;        // merged JSON options of the label for this problem
};

// Parses a suite; `origin` names it in errors ("suite.json: problems[2].steps:
// ...") and its folder anchors relative problem files. Throws InputError.
Suite ParseSuite(const nlohmann::json& j, const std::string& origin);
// Reads a suite file (ParseSuite of its JSON).
Suite ReadSuiteFile(const std::string& path);
// The built-in suites; throws InputError naming the known ones.
std::vector<std::string> BuiltinSuiteNames();
nlohmann::json BuiltinSuiteJson(const std::string& name);
// A built-in name, or else a path to a suite file.
Suite LoadSuite(const std::string& name_or_path);

// Builds a problem (generated or read). `data_dir` is the data root for
// plaza1 (its raw files are <data_dir>/Plaza1/raw/Plaza1_*.txt); a missing
// file throws InputError naming it.
Problem BuildSuiteProblem(const SuiteProblem& p, const std::string& data_dir);
ProblemFacts FactsOf(const Problem& problem);

// The ordered job list (see the file comment). `facts` per problem.
std::vector<Job> ExpandJobs(const Suite& suite, const std::vector<ProblemFacts>& facts);

// seed = SplitMix64 of (suite seed XOR FNV-1a 64 of job_id), masked to 53
// bits so every JSON reader holds it exactly.
std::uint64_t JobSeed(std::uint64_t suite_seed, const std::string& job_id);

// Shard (1-based) of problem index p among n shards.
inline int ShardOf(int problem_index, int num_shards) { return problem_index % num_shards + 1; }

// Parses "I/N" (1 <= I <= N); throws InputError otherwise.
std::pair<int, int> ParseShard(const std::string& text);

// The expanded suite written as DIR/suite.json (identical for every shard
// and machine: no paths other than the suite's own strings, no dates).
nlohmann::json ExpandedSuiteJson(const Suite& suite, const std::vector<ProblemFacts>& facts,
                                 const std::vector<Job>& jobs);

// The one mapping of suite JSON options onto SolverOptions. Keys:
//  nested sampling (nsfg, ns-uniform): nlive, dlogz, max_iterations,
//    max_calls, sampler, walks, slices, enlarge, queue_size, add_live;
//  nsfg: target ("exact"|"authors"), association ("mixture"|"evidence"),
//    direct_samples, max_association_combinations;
//  ns-uniform, smc: box [x_min, x_max, y_min, y_max];
//  "map_laplace": {init, num_starts, num_samples, max_iterations};
//  "smc": {num_particles, ess_fraction, min_steps, max_steps,
//    correlation_threshold, target_acceptance, max_stages};
//  "nuts": {chains, tune, draws, target_accept}.
// Seed and threads are set by the runner. Throws InputError naming
// `where`.field for an unknown key or a value of the wrong type.
SolverOptions SolverOptionsFromJson(const std::string& name, const nlohmann::json& options,
                                    const std::string& where);

}  // namespace nsfg
