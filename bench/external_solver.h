// External estimators as suite solvers: a label whose definition has a
// "command" runs that program instead of a built-in solver (README
// "Benchmark your estimator"; bench/RECORDS.md for its records).
//
//   "my-ekf": {"command": ["python3", "{suite_dir}/my_ekf.py", "{problem}", "{out}"],
//              "input": "json",          json (default) | fg | g2o | toro
//              "output": "samples",      samples | gaussian | tum | g2o
//              "time_limit_seconds": 60} optional: replaces the problem's
//
// Placeholders, replaced in every argument (an unknown {name} is an error):
//   {problem}    absolute path of the step's graph in the "input" format
//                (bench/problem_export.h), its variable values the
//                solver-independent InitialValues, never the ground truth
//   {step}       the time step (the file holds that step's graph only)
//   {out}        absolute path of an empty folder for the output (below)
//   {seed}       the job's seed (bench/suite.h JobSeed)
//   {threads}    the job's thread count (also in OMP_NUM_THREADS)
//   {job_id}     the job id
//   {suite_dir}  absolute path of the folder of the suite file (for
//                scripts next to it; the current folder for built-in suites)
//
// The command runs in the job's folder DIR/jobs/<job_id>/ (stdin
// /dev/null, stdout to command_stdout.txt, stderr to command_stderr.txt
// there), as a child of the job process, so it is isolated, timed, killed
// with its process group at the time limit, resumed, locked and sharded
// like any job (bench/bench_runner.h). Its output, in {out}:
//   samples   samples.csv (header of column names X0.x,X0.y,X0.theta,...),
//             or samples.npy (float64, columns in the input's "columns"
//             order), or the authors' samples.sample + samples_ordering
//   gaussian  gaussian.json {"variables", "mean", "covariance"} in
//             (x, y, theta) coordinates (bench/estimate_io.h)
//   tum       trajectory.tum (+ landmarks.csv name,x,y when the step has
//             R2 variables)
//   g2o       estimate.g2o: the optimised vertices (a point), or with a
//             COVARIANCE_* record per vertex a Gaussian (bench/estimate_io.h)
// Optionally also timing.json {"solve_seconds": S}: the estimator's own
// measure of its solve (e.g. without an interpreter's start-up, or the
// recorded time of a replayed run). The record's statistics.solve_seconds
// is then S (solve_seconds_source "reported"), else the command's wall time
// ("command"); command_wall_seconds is always the measured wall time.
// A non-zero exit, a signal, a missing or malformed output (timing.json
// included) is a `failed` record whose error carries the command's last
// stderr lines.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "bench/estimate_io.h"
#include "bench/problem_export.h"

namespace nsfg {

// SuiteSolver::name of an external label (no built-in solver has it).
inline constexpr const char* kExternalSolverName = "external";

struct ExternalSolverSpec {
  std::vector<std::string> command;  // argv, with placeholders
  ExportFormat input = ExportFormat::kJson;
  std::string output;               // "samples", "gaussian", "tum", "g2o"
  double time_limit_seconds = 0.0;  // 0: the problem's time limit

  // Reads a definition; throws InputError naming `where` and the field: no
  // or an empty command, a non-string argument, an unknown placeholder, an
  // unknown input or output, a time limit <= 0, an unknown key.
  static ExternalSolverSpec FromJson(const nlohmann::json& j, const std::string& where);
};

// The placeholder values of one job.
struct ExternalJobPaths {
  std::string problem, out, suite_dir, job_id;
  int step = 0;
  std::uint64_t seed = 0;
  int threads = 1;
};

// The command with every placeholder replaced. Throws InputError for an
// unknown placeholder (as FromJson does).
std::vector<std::string> ExpandCommand(const std::vector<std::string>& command,
                                       const ExternalJobPaths& paths, const std::string& where);

struct CommandOutcome {
  bool started = false;  // exec succeeded
  int exit_status = -1;  // when it exited
  int signal = 0;        // when a signal killed it
  double wall_seconds = 0.0;
  std::string stderr_tail;  // its last stderr lines (LastLines)
};

// Runs argv[0] (searched in PATH) with `cwd` as its working folder, stdin
// from /dev/null, stdout and stderr to the given files, OMP_NUM_THREADS =
// threads, and waits for it. The child dies with the caller
// (PR_SET_PDEATHSIG) and stays in the caller's process group, so the bench
// runner's time-limit kill of the job's group kills it and its children.
CommandOutcome RunExternalCommand(const std::vector<std::string>& argv, const std::string& cwd,
                                  const std::string& stdout_path, const std::string& stderr_path,
                                  int threads);

// The last `max_lines` non-empty lines of a text file, joined by " | ",
// each cut to 200 characters ("" if there is none).
std::string LastLines(const std::string& path, int max_lines = 5);

// Reads the command's output folder for `output` (see the file comment),
// aligned to `layout` by name. Throws InputError naming the file.
cli::Estimate ReadExternalOutput(const std::string& out_dir, const std::string& output,
                                 const Layout& layout);

// The solve time the command reported in out_dir/timing.json, or nullopt
// when it wrote none. Throws InputError naming the file for malformed JSON,
// another key, or a value that is not a finite number >= 0.
std::optional<double> ReadReportedSolveSeconds(const std::string& out_dir);

}  // namespace nsfg
