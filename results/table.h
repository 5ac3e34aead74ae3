// Summary tables of a benchmark suite directory (`nsfg table DIR`).
//
// Reads the job records that `nsfg bench` writes (bench/RECORDS.md, schema
// "nsfg.bench.record/1") from one or several suite directories (shards of
// one run may have written into the same DIR/records/ or into different
// DIRs), groups them and summarises every metric by its mean and 95 %
// confidence interval.
//
// Groups. A row is one (problem group, step, solver label):
//  * the problem group is `problem.class`, refined by those generator
//    parameters (`problem.generator.params`, e.g. Plaza1's
//    ambiguous_fraction) whose values differ between the problems of the
//    class, shown as "ambiguous_fraction=0.2"; problems that differ only in
//    their seed (`generator.seed`, or a "seed" parameter) are repetitions
//    of the same class;
//  * the step is `problem.step` ("-" for a whole-graph solve, `step` null);
//    a class solved at several steps (Plaza1 at every time step) gets one
//    row per step, a class solved at one step one row;
//  * rows are ordered as the suite lists them: by the smallest `job_index`
//    of the class, then the group's parameters, then the step, then by the
//    smallest job_index of the solver label.
//
// Statistics. Jobs whose status is `failed`, `timeout` or `unconverged` (a
// budget stopped the solver: its numbers are in the record but describe no
// converged answer) are counted, each status in its own column, and
// listed with their message, never averaged. Over the `ok` jobs of a row, every metric's
// non-null values x_1..x_n give the mean and, for n >= 2, the half-width
// t_{0.975, n-1} s / sqrt(n) of the Student-t 95 % confidence interval (s
// the sample standard deviation); n = 1 gives the mean without interval.
// A metric column appears only when some record has a value for it.
//
// Formatting is deterministic (fixed row order, fixed rounding), so tables
// of fixed records can be compared byte for byte with golden files: the CI
// half-width is rounded to 2 significant digits and the mean to the same
// decimal place; a lone mean gets 4 significant digits.
#pragma once

#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "results/record.h"

namespace nsfg {

// The metrics of a record, in table column order: the one list of metric
// descriptors. A metric under /metrics/reference/ (a candidate against a
// certified reference) is computed by the bench runner from this list
// (bench/bench_runner.cc `ReferenceMetrics`: one computation per key, and a
// null field until computed) and summarised by the tables from it, so a
// new metric is its function in metrics/ plus one entry here and its
// computation.
struct TableMetric {
  std::string key;       // short name: the record field's name, CSV column names
  std::string pointer;   // JSON pointer into the record, e.g. "/metrics/truth/rmse"
  std::string markdown;  // Markdown column title
  std::string latex;     // LaTeX column title
  // Reference metrics: the field beside it that holds its noise floor
  // (copied from the reference's floors.json), "" for none. The Markdown and
  // LaTeX tables show the row's mean floor beside the metric, "0.574 (floor
  // 0.52)"; the CSV has it as <key>_floor_mean.
  std::string floor;
  // An unbiased U-statistic of a non-negative quantity (MMD², energy, KSD²): a
  // negative estimate is noise around 0, so the Markdown and LaTeX tables
  // mark it with a dagger explained in a footnote instead of showing it bare.
  bool unbiased = false;
  // In the Markdown and LaTeX tables (the CSV has every metric). KSD² is
  // not: its scale depends on the problem (README "nsfg table").
  bool in_default_table = true;
};
const std::vector<TableMetric>& TableMetrics();
// The metric with this key, or nullptr.
const TableMetric* FindTableMetric(const std::string& key);
// "/metrics/reference/": the prefix of the reference metrics' pointers.
inline constexpr const char* kReferenceMetricsPointer = "/metrics/reference/";
bool IsReferenceMetric(const TableMetric& metric);

// The fields of one record that tables and plots use.
struct BenchRecord {
  std::string path;  // the file it was read from (for messages)
  nlohmann::json json;
  std::string suite;
  std::string job_id;
  long long job_index = -1;  // -1 when the record has none
  std::string problem_id;
  std::string problem_class;
  nlohmann::json params = nlohmann::json::object();  // problem.generator.params
  int step = -1;                                     // -1: whole graph (null)
  int dimension = -1;
  std::string problem_file;  // relative to the suite directory
  std::string solver;        // solver.label
  int repetition = 0;
  std::string status;  // ok | failed | timeout | unconverged
  std::string error;
  std::string job_dir;           // artifacts.job_dir, relative to the suite directory
  std::string suite_dir;         // the directory the record was read from
  std::string reference_job_id;  // metrics.reference.job_id or ""
  // metrics.reference_status (present when the problem's reference is not
  // certified and the record therefore has no reference metrics), or null.
  nlohmann::json reference_status;
  // Metric key (TableMetrics) -> value; absent when null or not applicable.
  std::map<std::string, double> values;
  // Metric key -> its noise floor in this record (TableMetric::floor).
  std::map<std::string, double> floors;
};

// Reads every DIR/records/*.json of every directory (files ending in .tmp,
// and anything not ending in .json, are ignored), sorted by job_index then
// job_id. Throws InputError, naming the file, for: a directory that does
// not exist or has no records/ folder, no records at all, a file that is not
// valid JSON, a schema other than kRecordSchema (results/record.h), a missing or mistyped
// required field, records of different suites, and two records of the same
// job_id (e.g. the same shard copied twice).
std::vector<BenchRecord> ReadBenchRecords(const std::vector<std::string>& dirs);
// One record from its JSON; `path` and `suite_dir` for messages and paths.
BenchRecord ParseBenchRecord(const nlohmann::json& json, const std::string& path,
                             const std::string& suite_dir);

// Mean and 95 % Student-t half-width of a metric over a row's ok jobs.
struct MetricSummary {
  int n = 0;
  double mean = 0.0;
  std::optional<double> ci95;  // absent for n < 2
};

struct TableRow {
  std::string problem_class;
  std::string params;  // "ambiguous_fraction=0.2" or "" (see the file comment)
  int step = -1;
  std::string dimension;  // "14", or "8-14" when the row spans several
  std::string solver;
  int num_ok = 0, num_failed = 0, num_timeout = 0, num_unconverged = 0;
  std::map<std::string, MetricSummary> metrics;  // only metrics with n >= 1
  std::map<std::string, MetricSummary> floors;   // metric key -> its floors' summary
};

struct SummaryTable {
  std::string suite;
  int num_records = 0;
  std::vector<TableRow> rows;
  std::vector<std::string> metric_keys;  // columns present, in TableMetrics order
  // Failed, timed-out and unconverged jobs, in record order.
  struct NotOk {
    std::string job_id, status, error;
  };
  std::vector<NotOk> not_ok;
  // One footnote per (problem, step) whose reference is not certified (its
  // candidates' records carry metrics.reference_status instead of
  // reference metrics), in record order: why the reference metrics are
  // missing.
  struct MissingReference {
    std::string problem_id;
    int step = -1;
    std::string address;
    std::string reason;  // e.g. "not certified: failed checks converged, insertion_index"
  };
  std::vector<MissingReference> missing_references;
  // One footnote per (problem, step, solver label) whose records used the
  // hybrid NSFG prior (statistics.hybrid_prior): which variables the
  // spanning tree could not reach and the prior they got.
  struct HybridPrior {
    std::string problem_id;
    int step = -1;
    std::string solver;
    std::string description;  // e.g. "1 variable(s) (1) on the box [-1.2, 1.8] x [-1.2, 1.8]"
  };
  std::vector<HybridPrior> hybrid_priors;
};

// Per record (same order): its problem group's parameter label, as the
// table shows it: "key=value, ..." of the parameters that differ within its
// class ("" when none does).
std::vector<std::string> ParamsLabels(const std::vector<BenchRecord>& records);

// Mean and Student-t 95 % half-width of values (n >= 1).
MetricSummary SummarizeValues(const std::vector<double>& values);

// Groups and summarises.
SummaryTable Summarize(const std::vector<BenchRecord>& records);

std::string FormatMarkdown(const SummaryTable& table);
std::string FormatCsv(const SummaryTable& table);
std::string FormatLatex(const SummaryTable& table);

// The 0.975 quantile of Student's t distribution with `dof` >= 1 degrees
// of freedom (12.706 for 1, 1.960 in the limit).
double StudentT975(int dof);

// "0.085 ± 0.012"-style rounding (see the file comment), with `pm` between
// mean and half-width; a lone mean without interval when ci95 is absent.
std::string FormatMeanCi(double mean, std::optional<double> ci95, const std::string& pm);
// `value` to `digits` significant digits, fixed notation between 1e-3 and
// 1e6, else scientific ("1.23e-05").
std::string FormatSignificant(double value, int digits);

}  // namespace nsfg
