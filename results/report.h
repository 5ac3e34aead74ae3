// The HTML report of a benchmark suite directory (`nsfg report DIR`).
//
// One page, DIR/report/index.html, that works offline: no external scripts,
// fonts or style sheets (the CSS and the small sorting script are inline),
// and the figures are PNG files in the report's own `figures/` folder,
// referenced by relative paths. Its sections (each an element with a fixed
// id, so tests and readers can find them):
//  * #summary: suite name and description, job counts by status, problems,
//    solvers, references certified / not, and the colour legend;
//  * #classes: one sortable table per (problem class, parameter set, step)
//    (results/table.h's rows): per solver the job counts, RMSE, heading
//    error, solve time, log Z, and every distance to the reference beside
//    its noise floor, the distance coloured by CompareWithFloor;
//  * #not-ok: failed, timed-out and unconverged jobs with their reasons,
//    and the references whose metrics are missing, with why;
//  * #references: every DIR/references/<address>/ with its certificate
//    (certified or not, log Z, runs, and each check with its statistic,
//    comparison, threshold and whether it passed), or its failure.json;
//  * #suite-figures: the suite-wide figures (runtime, bars);
//  * #problems: one section per problem (id problem-<problem_id>) and step:
//    its jobs (one sortable row each, distances coloured against that
//    reference's floors), a link to its reference, and its figures;
//  * #context: the run context of the records (version, git commit, build,
//    dependencies, host, date) and of the report itself.
// The script marks the page when it has run: <body data-script="ran">, with
// data-images-loaded / data-images-failed counts and a list #load-errors of
// every resource that failed to load (the browser test reads them), and it
// sorts a table when the page is opened as index.html?sort=TABLE_ID:COLUMN
// (0-based) or ?sort=TABLE_ID:COLUMN:desc, as a click on a header does.
//
// Deterministic: the same records, certificates and figures give the same
// bytes, except the report's own context block (its date and host).
#pragma once

#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "results/table.h"

namespace nsfg {

// A figure written into the report's folder.
struct ReportFigure {
  std::string file;        // path relative to the report folder, e.g. "figures/bars.png"
  std::string caption;     // one line
  std::string kind;        // "samples", "corner", "association", "nsrun", "runtime", "bars", ...
  std::string problem_id;  // "" for a suite-wide figure
  int step = -1;           // the problem's step (-1: whole graph or suite-wide)
};

// One DIR/references/<address>/ folder.
struct ReportReference {
  std::string address;
  std::string problem_id;  // from DIR/suite.json or the records ("" if unknown)
  int step = -1;
  nlohmann::json certificate;  // certificate.json, or null
  nlohmann::json floors;       // floors.json, or null
  nlohmann::json failure;      // failure.json, or null
};

struct ReportInput {
  std::string suite_dir;
  std::vector<BenchRecord> records;         // ReadBenchRecords order
  nlohmann::json suite;                     // DIR/suite.json, or null
  std::vector<ReportReference> references;  // sorted by (problem order, step, address)
  std::vector<ReportFigure> figures;        // in drawing order
  nlohmann::json report_context;            // the context of the `nsfg report` run
};

// Reads DIR/records (ReadBenchRecords), DIR/suite.json if present and every
// DIR/references/*/ folder. Throws InputError naming the file for records
// ReadBenchRecords refuses and for a certificate, floors or failure file
// that is not valid JSON.
ReportInput ReadReportInput(const std::string& suite_dir);

// How a distance to the reference compares with its noise floor (the same
// metric between two halves of the reference, i.e. what a correct sampler
// scores):
//  * c2st: t = max(0.5, floor) + 3 sd (sd the floor's binomial sd, else
//    sqrt(0.25 / 2000)); indistinguishable if c <= t, close if
//    c - 0.5 <= 3 (t - 0.5), else far;
//  * mmd2 (an unbiased U-statistic: negative values are noise around 0):
//    with s = max(|floor|, 1e-4) as the noise scale, indistinguishable if
//    v <= max(floor, 0) + 3 s, close if v <= max(floor, 0) + 30 s;
//  * ksd2 (U-statistic, likewise; floor = the reference's own KSD²): with
//    s = the reference's null standard error if known, else
//    max(|floor|, 1e-4), indistinguishable if v <= max(floor, 0) + 3 s,
//    close if v <= max(floor, 0) + 30 s;
//  * association_weight_error: indistinguishable if v <= 3 floor + 0.01 (the
//    certificate's association_weight check), close if v <= 10 floor + 0.05;
//  * any other metric, or a missing floor: kNoFloor.
enum class Closeness { kIndistinguishable, kClose, kFar, kNoFloor };
const char* ClosenessName(Closeness c);  // "indistinguishable", "close", "far", "no-floor"
Closeness CompareWithFloor(const std::string& metric, double value, double floor,
                           double floor_sd);  // floor_sd <= 0 or NaN: unknown

// The record field holding a reference metric's floor ("mmd2" ->
// "mmd2_floor", "ksd2" -> "ksd2_reference", ...), "" if it has none.
std::string FloorField(const std::string& metric);

// The page (UTF-8 HTML5).
std::string RenderReportHtml(const ReportInput& input);

// `s` with &, <, >, " and ' escaped for HTML text and attribute values.
std::string HtmlEscape(const std::string& s);

}  // namespace nsfg
