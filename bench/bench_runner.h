// `nsfg bench`: runs a suite (bench/suite.h) into a suite directory laid
// out as bench/RECORDS.md describes, one child process per job.
//
// Isolation. Every job runs as `nsfg bench-job DIR JOB_ID` (the program
// re-executes itself, /proc/self/exe): a crash, an abort or a time-limit
// kill (SIGKILL of the job's process group after its time_limit_seconds)
// is recorded as `failed` or `timeout` and the suite goes on. Children die
// with the runner (PR_SET_PDEATHSIG), so a killed runner leaves no orphans.
// The child writes jobs/<id>/ (the `nsfg solve --out` files) and its part of
// the record to jobs/<id>/job_record.json; the runner adds the wall time
// and writes records/<id>.json, always last and atomically. A job's stdout
// and stderr go to jobs/<id>/log.txt.
//
// References. Each (problem, step) of a problem with a reference label
// (bench/suite.h ExpandReferences) gets a certified reference
// (bench/reference.h BuildReference), built in its own child process
// `nsfg bench-reference DIR ADDRESS` (isolated like a job: killed after
// 1.2 x its time limit + 60 s) into DIR/references/<address>/
// (bench/reference_store.h layout, plus floors.json: the reference's noise
// floors, sample_metrics.h ReferenceFloors, computed once; and log.txt).
// A build that throws, crashes or is killed leaves failure.json
// {"status": "failed" | "timeout", "error"} there instead of a certificate.
// The jobs of that (problem, step) start once it is done and read the
// samples and floors from there; only a certified reference gives them
// reference metrics (metrics.reference), every one of them records
// metrics.reference_status (RECORDS.md).
//
// Scheduling. `threads` cores are used as threads / job_threads concurrent
// jobs (or reference builds) of job_threads solver threads each (results do
// not depend on the solver thread count).
//
// Resume. Without --resume, a DIR that already holds records of the
// selected jobs is refused (nothing is overwritten). With --resume, jobs
// whose record says `ok` are skipped and the others (failed, timeout,
// unconverged, missing) re-run (their old job folder is removed first,
// stale temporary files included). A complete reference (its certificate
// reads back, certified or not) is never rebuilt, with or without --resume
// (it is content-addressed); an incomplete or failed one is rebuilt, and
// then every job of its (problem, step) re-runs. A DIR whose suite.json
// differs from the suite's expansion is refused either way.
//
// Sharding: --shard I/N, or SLURM_ARRAY_TASK_ID / SLURM_ARRAY_TASK_COUNT
// (I = TASK_ID - SLURM_ARRAY_TASK_MIN + 1) when --shard is not given; see
// bench/suite.h for the deterministic split by problem.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "solvers/solver.h"

namespace nsfg {

struct BenchOptions {
  std::string suite = "paper";  // built-in name or suite JSON file
  std::string out;              // the suite directory
  int threads = 1;              // cores to use (>= 1)
  int job_threads = 1;          // solver threads per job (>= 1)
  bool resume = false;
  // 0 = not given (then Slurm's array variables, else 1/1).
  int shard = 0, num_shards = 0;
  std::string data_dir = "../shared/data";  // plaza1's data root
  bool quiet = false;
  bool list = false;       // print the shard's job ids, run nothing
  std::string executable;  // the nsfg program; "" = /proc/self/exe
};

// The {suite_dir} of external labels: the absolute folder of a suite file,
// the absolute current folder for a built-in suite name.
std::string SuiteDirectory(const std::string& suite);

// Runs the suite; returns the exit status (0 when every selected job has a
// record, even a failed or unconverged one; 130 when interrupted). Bad input (suite,
// shard, DIR) throws InputError before anything is written.
int RunBench(const BenchOptions& options);

// The child side: runs one job of DIR/suite.json and writes
// DIR/jobs/<job_id>/ and its job_record.json. Returns 0 if the record was
// written (whatever the job's status). An external label's job
// (bench/external_solver.h) writes its input problem to
// jobs/<job_id>/input/, runs the command (its {suite_dir} is `suite_dir`)
// and scores its output from jobs/<job_id>/output/ with the built-in jobs'
// truth and reference metrics; jobs/<job_id>/result.json and samples.npy
// then hold the estimate as `nsfg solve` would write it (for the plots).
int RunBenchJob(const std::string& dir, const std::string& job_id, int threads,
                const std::string& suite_dir = ".");

// The record's `statistics` block from a result (RECORDS.md; nulls where a
// number does not apply).
nlohmann::json RecordStatistics(const SolverResult& result);

// The child side of a reference build: builds the reference `address` of
// DIR/suite.json ("references") with `threads` threads and writes
// DIR/references/<address>/ (floors.json, then the reference directory,
// certificate.json last), or failure.json when the build throws. Returns 0
// in both cases.
int RunBenchReference(const std::string& dir, const std::string& address, int threads);

// The record's `metrics.reference` block: the candidate's equal-weight
// samples against the certified reference's, both over `layout`, with the
// reference's noise floors `floors` (floors.json) copied beside them. The
// metrics are the reference metrics of TableMetrics() (results/table.h),
// each computed by its entry in bench_runner.cc's ReferenceMetricComputations.
nlohmann::json ReferenceMetrics(const FactorGraph& graph, const Eigen::MatrixXd& candidate,
                                const Eigen::MatrixXd& reference, const nlohmann::json& floors,
                                const Layout& layout, std::uint64_t seed,
                                const std::string& address);

}  // namespace nsfg
