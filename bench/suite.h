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
//       "smc":  {"options": {"smc": {"num_particles": 1000}}},  name = label
//       "my-ekf": {"command": ["python3", "{suite_dir}/my_ekf.py", "{problem}", "{out}"],
//                  "input": "json", "output": "samples",         an external estimator
//                  "time_limit_seconds": 60}                     (bench/external_solver.h)
//     },
//     "reference_options": {"nlive": 500},     default per problem: solver options merged
//                                              over the reference label's for the
//                                              references only (not its jobs)
//     "problems": [
//       {"id": "range-only-s03",               optional: default <class>-s<seed, 2 digits>
//        "class": "range-only",                default: the generator kind
//        "generator": {"kind": "range-only", "seed": 3, "params": {"num_poses": 4}},
//        "steps": "final",                     "final" (default), "all", or [0, 1, -1]
//                                              (negative = from the end)
//        "solvers": ["nsfg", "smc"],           labels; default all of the suite's
//        "options": {"smc": {"box": [-1, 2, -1, 2]}},   per-label overrides (merged)
//        "reference": "nsfg",                  label whose solver options build the
//                                              certified reference (bench/reference.h)
//                                              of each step ("" or null: none; default
//                                              "nsfg" if that label is solved, else none)
//        "reference_options": {"max_calls": 100},   merged over the suite's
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
// SolverOptionsFromJson (solvers/registry.h). Unknown keys are errors naming
// the field.
//
// Expansion (ExpandJobs). For each problem in suite order, each of its steps
// (ascending), the reference label first and then the other labels in the
// problem's order, repetitions 0..R-1:
//   job_id = <problem_id>.<step>.<label>.r<repetition>
// job_index = position in that list. The reference label's jobs are
// ordinary jobs (rows of the table).
// Seeds: JobSeed(suite seed, job_id) only (not the order or the shard).
//
// References (ExpandReferences). Every (problem, step) of a problem with a
// reference label has one certified reference, built by BuildReference
// with default ReferenceOptions except: `solver` = the label's merged
// options for that problem with the problem's reference_options merged
// over them (SolverOptionsFromJson), `seed` =
// JobSeed(suite seed, "<problem_id>.<step>.reference"), `time_limit_seconds`
// = runs x the problem's time_limit_seconds; `threads` is the runner's job
// thread count and is not part of the address (results do not depend on
// it). Its content address is ReferenceAddress(graph_sha256 of the step
// graph, the options' ToJson() without "threads"); every job of that
// (problem, step), the reference label's included, is compared with it.
//
// Sharding (ShardOf). Problems are dealt round-robin: problem p (0-based, in
// suite order) belongs to shard (p mod N) + 1 of N. All jobs of a problem,
// hence each reference and the jobs compared with it, run in one shard.
#pragma once

#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "bench/reference.h"
#include "problems/factor_graph.h"
#include "solvers/registry.h"
#include "solvers/solver.h"

namespace nsfg {

struct SuiteSolver {
  std::string label;
  std::string name;  // the solver (SolverOptions::solver), or "external"
  // JSON options (SolverOptionsFromJson); for an external label its
  // definition (command, input, output, time_limit_seconds;
  // bench/external_solver.h ExternalSolverSpec).
  nlohmann::json options;
  bool external() const;
};

struct SuiteProblem {
  std::string id;
  std::string where;  // its place in the suite, for errors: "<origin>.problems[i]"
  std::string problem_class;
  std::string source;  // "generated" or "file"
  std::string kind;    // generator kind (generated)
  std::uint64_t generator_seed = 0;
  nlohmann::json params = nlohmann::json::object();
  std::string file;           // as written in the suite (file problems)
  std::string resolved_file;  // relative to the suite file's folder
  bool all_steps = false;
  std::vector<int> steps{-1};                     // negative = from the end
  std::vector<std::string> solvers;               // labels, in order
  std::map<std::string, nlohmann::json> options;  // per-label overrides
  std::string reference;                          // label, or "" for none
  // Solver options merged over the reference label's for the references
  // (suite-level "reference_options", then the problem's).
  nlohmann::json reference_options = nlohmann::json::object();
  int repetitions = 1;
  double time_limit_seconds = 600.0;
};

struct Suite {
  std::string name;
  std::string description;
  std::uint64_t seed = 0;
  std::vector<SuiteSolver> solvers;  // in definition order
  std::vector<SuiteProblem> problems;
  nlohmann::json definition;  // the suite JSON as given

  const SuiteSolver& solver(const std::string& label) const;
};

// Facts of one (problem, step) graph, known after building the problem.
struct StepFacts {
  int dimension = 0;
  int num_variables = 0;
  int num_factors = 0;
  std::string graph_sha256;  // GraphSha256 of the step graph (bench/reference_store.h)
};
struct ProblemFacts {
  int num_steps = 0;
  std::vector<StepFacts> steps;  // per step
};

struct Job {
  int index = 0;
  std::string id;
  int problem = 0;  // index into Suite::problems
  int step = 0;
  std::string label;  // solver label
  int repetition = 0;
  std::uint64_t seed = 0;
  double time_limit_seconds = 600.0;
  std::string reference_address;  // the (problem, step)'s reference; "" if none
  nlohmann::json options;         // merged JSON options of the label for this problem
};

// The certified reference of one (problem, step); see the file comment.
struct SuiteReference {
  int problem = 0;  // index into Suite::problems
  int step = 0;
  std::string label;              // the reference label
  std::string solver_name;        // its solver
  nlohmann::json solver_options;  // its merged JSON options for the problem
  std::uint64_t seed = 0;
  double time_limit_seconds = 0.0;  // ReferenceOptions::time_limit_seconds
  std::string graph_sha256;
  nlohmann::json options;  // ReferenceAddressOptions of the options
  std::string address;     // ReferenceAddress(graph_sha256, options)
};

// Names that become paths below a suite directory (the suite name, problem
// ids, solver labels, hence job ids "<id>.<step>.<label>.r<rep>") must each
// be one safe path component, so that no suite writes outside --out: 1 to
// kMaxNameLength characters of [A-Za-z0-9._-], not starting with '.' (which
// also rules out "." and ".." and hidden files, which the record readers
// skip). '/', '\\', control characters and any non-ASCII byte are refused.
// ParseSuite enforces it (InputError naming the field); the runner checks
// job ids again before using one as a path.
inline constexpr std::size_t kMaxNameLength =
    100;  // job ids (two names + step + rep) stay below NAME_MAX 255
inline constexpr const char* kSafeNameRule =
    "1 to 100 characters of [A-Za-z0-9._-], not starting with '.'";
// Job ids are checked with max_length kMaxJobIdLength.
inline constexpr std::size_t kMaxJobIdLength = 230;
bool IsSafePathComponent(const std::string& name, std::size_t max_length = kMaxNameLength);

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

// The references of the suite, one per (problem, step) of problems with a
// reference label, in job order (each before the first job of its step).
// Throws InputError if a reference label's options do not parse.
std::vector<SuiteReference> ExpandReferences(const Suite& suite,
                                             const std::vector<ProblemFacts>& facts);
// The ReferenceOptions of a suite reference (threads = 1; the runner sets
// its job thread count). `where` names it in errors.
ReferenceOptions SuiteReferenceOptions(const std::string& solver_name,
                                       const nlohmann::json& solver_options, std::uint64_t seed,
                                       double time_limit_seconds, const std::string& where);
// options.ToJson() without "threads": what a suite reference's address
// hashes.
nlohmann::json ReferenceAddressOptions(const ReferenceOptions& options);

// seed = SplitMix64 of (suite seed XOR FNV-1a 64 of job_id), masked to 53
// bits so every JSON reader holds it exactly.
std::uint64_t JobSeed(std::uint64_t suite_seed, const std::string& job_id);

// Shard (1-based) of problem index p among n shards.
inline int ShardOf(int problem_index, int num_shards) { return problem_index % num_shards + 1; }

// Parses "I/N" (1 <= I <= N); throws InputError otherwise.
std::pair<int, int> ParseShard(const std::string& text);

// The expanded suite written as DIR/suite.json (identical for every shard
// and machine: no paths other than the suite's own strings, no dates).
// "references" lists `references` (problem, step, label, solver,
// solver_options, seed, time_limit_seconds, graph_sha256, options, address).
nlohmann::json ExpandedSuiteJson(const Suite& suite, const std::vector<ProblemFacts>& facts,
                                 const std::vector<Job>& jobs,
                                 const std::vector<SuiteReference>& references);

// Solver options are read by SolverOptionsFromJson (solvers/registry.h):
// the fields of every registered solver, listed there.

}  // namespace nsfg
