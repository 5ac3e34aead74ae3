// `nsfg bench [SUITE] --out DIR [--threads T] [--resume] [--shard I/N]`
// (bench/bench_runner.h) and the hidden verbs `nsfg bench-job` and
// `nsfg bench-reference` that the runner starts for every job and reference.
#include "bench/cli/cli_bench.h"

#include <memory>

#include "bench/bench_runner.h"
#include "bench/suite.h"
#include "problems/core.h"

namespace nsfg::cli {

void AddBenchCommand(CLI::App& app) {
  auto o = std::make_shared<BenchOptions>();
  auto shard = std::make_shared<std::string>();
  CLI::App* bench = app.add_subcommand(
      "bench",
      "Run a benchmark suite (problems x solvers x repetitions) into a suite directory of "
      "job records (bench/RECORDS.md). SUITE: paper (default), plaza1, smoke or a suite JSON file");
  bench->add_option("suite", o->suite, "Built-in suite name or suite JSON file")
      ->capture_default_str();
  bench->add_option("--out", o->out, "Suite directory (created; required unless --list)");
  bench->add_option("--threads", o->threads, "Cores to use: threads / job-threads jobs run at once")
      ->capture_default_str();
  bench
      ->add_option("--job-threads", o->job_threads,
                   "Solver threads per job (nested sampling gives the same numbers for any value; "
                   "map-laplace and smc may not)")
      ->capture_default_str();
  bench->add_flag("--resume", o->resume,
                  "Skip jobs whose record is ok, re-run failed, timed-out and missing ones");
  bench->add_option("--shard", *shard,
                    "Run shard I of N (1-based; problems dealt round-robin). Default: "
                    "SLURM_ARRAY_TASK_ID/SLURM_ARRAY_TASK_COUNT when set, else 1/1");
  bench->add_option("--data", o->data_dir, "Data root for plaza1 (DIR/Plaza1/raw)")
      ->capture_default_str();
  bench->add_flag("--quiet", o->quiet, "No progress on stderr");
  bench->add_flag("--list", o->list, "Print the job ids of this shard and exit (writes nothing)");
  bench->callback([o, shard]() {
    BenchOptions run = *o;
    if (!shard->empty()) std::tie(run.shard, run.num_shards) = ParseShard(*shard);
    const int code = RunBench(run);
    if (code != 0) throw CLI::RuntimeError(code);
  });

  auto dir = std::make_shared<std::string>();
  auto job = std::make_shared<std::string>();
  auto threads = std::make_shared<int>(1);
  CLI::App* child = app.add_subcommand("bench-job", "Run one job of a suite directory (internal)");
  child->group("");  // hidden: started by `nsfg bench`
  child->add_option("dir", *dir, "Suite directory")->required();
  child->add_option("job", *job, "Job id")->required();
  child->add_option("--threads", *threads, "Solver threads");
  auto suite_dir = std::make_shared<std::string>(".");
  child->add_option("--suite-dir", *suite_dir, "{suite_dir} of external labels");
  child->callback([dir, job, threads, suite_dir]() {
    const int code = RunBenchJob(*dir, *job, *threads, *suite_dir);
    if (code != 0) throw CLI::RuntimeError(code);
  });

  auto address = std::make_shared<std::string>();
  CLI::App* ref =
      app.add_subcommand("bench-reference", "Build one reference of a suite directory (internal)");
  ref->group("");  // hidden: started by `nsfg bench`
  ref->add_option("dir", *dir, "Suite directory")->required();
  ref->add_option("address", *address, "Reference address (suite.json references)")->required();
  ref->add_option("--threads", *threads, "Worker threads");
  ref->callback([dir, address, threads]() {
    const int code = RunBenchReference(*dir, *address, *threads);
    if (code != 0) throw CLI::RuntimeError(code);
  });
}

}  // namespace nsfg::cli
