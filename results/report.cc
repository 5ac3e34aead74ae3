#include "results/report.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <tuple>

#include "problems/core.h"
#include "results/record.h"

namespace nsfg {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The distances to the reference, in TableMetrics order.
const std::vector<std::string>& DistanceKeys() {
  static const std::vector<std::string> keys = {
      "mmd2", "energy", "sliced_w2", "ks_max", "c2st", "ksd2", "association_weight_error"};
  return keys;
}
bool IsDistance(const std::string& key) {
  const auto& d = DistanceKeys();
  return std::find(d.begin(), d.end(), key) != d.end();
}

json ReadJsonOrNull(const fs::path& path) {
  if (!fs::is_regular_file(path)) return nullptr;
  return ReadJsonFile(path.string());
}

double NumberAt(const json& j, const std::string& pointer) {
  if (!j.is_object() && !j.is_array()) return kNaN;
  const json::json_pointer p(pointer);
  if (!j.contains(p)) return kNaN;
  const json& v = j.at(p);
  return v.is_number() ? v.get<double>() : kNaN;
}

std::string StringAt(const json& j, const std::string& pointer) {
  if (!j.is_object()) return "";
  const json::json_pointer p(pointer);
  if (!j.contains(p) || !j.at(p).is_string()) return "";
  return j.at(p).get<std::string>();
}

// Element ids: [A-Za-z0-9_-], anything else '-'.
std::string IdOf(const std::string& s) {
  std::string out;
  for (char c : s)
    out += (std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-') ? c : '-';
  return out;
}

std::string StepText(int step) { return step < 0 ? "whole graph" : "step " + std::to_string(step); }

std::string Num(double v, int digits = 3) {
  return std::isfinite(v) ? FormatSignificant(v, digits) : "–";
}

// Counts (runs, samples, calls) as integers.
std::string Int(double v) {
  if (!std::isfinite(v)) return "–";
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.0f", v);
  return buffer;
}

// data-v attribute for sorting: the number, or empty for text sorting.
std::string SortValue(double v) {
  if (!std::isfinite(v)) return " data-v=\"\"";
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.17g", v);
  return std::string(" data-v=\"") + buffer + "\"";
}

std::string Title(const std::string& key) {
  const TableMetric* m = FindTableMetric(key);
  return m ? m->markdown : key;
}

// One line of explanation per column, shown as the header's tooltip and
// in the legend.
std::string MetricHelp(const std::string& key) {
  if (key == "rmse")
    return "RMSE of the sample mean (map-laplace: of the MAP) against the ground truth";
  if (key == "heading_error") return "heading RMSE against the ground truth (radians)";
  if (key == "solve_seconds") return "the solver's own time";
  if (key == "wall_seconds") return "the job process's wall time (solve, metrics, I/O)";
  if (key == "log_evidence") return "log evidence reported by the solver";
  if (key == "mmd2")
    return "unbiased MMD² to the reference (Gaussian kernel); a U-statistic, so values around 0, "
           "negative ones included, mean no detectable difference";
  if (key == "energy") return "energy distance to the reference (no floor recorded)";
  if (key == "sliced_w2")
    return "sliced Wasserstein-2 distance to the reference, in length units (no floor recorded)";
  if (key == "ks_max") return "largest marginal two-sample KS statistic (no floor recorded)";
  if (key == "c2st")
    return "classifier two-sample test accuracy: 0.5 = indistinguishable, 1 = disjoint";
  if (key == "ksd2")
    return "kernel Stein discrepancy² against the problem's own score (U-statistic: negative "
           "values are noise around 0); its floor is the reference's own KSD²";
  if (key == "association_weight_error")
    return "largest total variation of data-association hypothesis weights against the reference";
  return "";
}

struct Floor {
  double value = kNaN;
  double sd = kNaN;
};

// A record's floor of `metric` (and its sd from the reference's floors.json).
Floor FloorOf(const BenchRecord& r, const std::string& metric,
              const std::map<std::string, const ReportReference*>& refs) {
  Floor f;
  const std::string field = FloorField(metric);
  if (field.empty()) return f;
  f.value = NumberAt(r.json, "/metrics/reference/" + field);
  const std::string address = StringAt(r.json, "/metrics/reference/address");
  const auto it = refs.find(address);
  if (it != refs.end()) {
    if (metric == "c2st") f.sd = NumberAt(it->second->floors, "/c2st_floor_binomial_sd");
    if (metric == "ksd2") f.sd = NumberAt(it->second->floors, "/ksd_reference_null_standard_error");
  }
  return f;
}

std::string Badge(bool good, const std::string& yes, const std::string& no) {
  return std::string("<span class=\"badge ") + (good ? "pass\">" : "fail\">") +
         HtmlEscape(good ? yes : no) + "</span>";
}

// A distance cell: the value coloured against the floor.
std::string DistanceCell(const std::string& metric, double value, const Floor& floor,
                         const std::string& text) {
  const Closeness c = CompareWithFloor(metric, value, floor.value, floor.sd);
  std::string title = ClosenessName(c);
  if (std::isfinite(floor.value)) title += " (floor " + Num(floor.value) + ")";
  return "<td class=\"num " + std::string(std::isfinite(value) ? ClosenessName(c) : "") + "\"" +
         SortValue(value) + " title=\"" + HtmlEscape(title) + "\">" + HtmlEscape(text) + "</td>";
}

std::string NumCell(double v, const std::string& text) {
  return "<td class=\"num\"" + SortValue(v) + ">" + HtmlEscape(text) + "</td>";
}

std::string Th(const std::string& text, const std::string& help = "", bool numeric = false) {
  return std::string("<th") + (numeric ? " class=\"num\"" : "") +
         (help.empty() ? "" : " title=\"" + HtmlEscape(help) + "\"") + ">" + HtmlEscape(text) +
         "</th>";
}

std::string ProblemAnchor(const std::string& problem_id) { return "problem-" + IdOf(problem_id); }
std::string StepAnchor(const std::string& problem_id, int step) {
  return ProblemAnchor(problem_id) + "-s" + (step < 0 ? std::string("all") : std::to_string(step));
}
std::string ReferenceAnchor(const std::string& address) { return "ref-" + IdOf(address); }

std::string ReferenceStatusOf(const ReportReference& r) {
  if (r.certificate.is_object())
    return r.certificate.value("certified", false) ? "certified" : "not certified";
  if (r.failure.is_object()) return r.failure.value("status", std::string("failed"));
  return "incomplete";
}

const char* kStyle = R"CSS(
:root { --ok: #d8f0d8; --close: #fbe7b5; --far: #f6c6c0; --na: #eeeeee; --line: #d0d0d0; }
body { font: 14px/1.45 system-ui, -apple-system, "Segoe UI", "DejaVu Sans", sans-serif; margin: 0; color: #1b1b1b; }
header, main { max-width: 1500px; margin: 0 auto; padding: 0 20px; }
header { border-bottom: 1px solid var(--line); padding-bottom: 8px; }
nav a { margin-right: 14px; }
h1 { font-size: 24px; margin: 16px 0 4px; } h2 { font-size: 20px; margin-top: 32px; border-bottom: 1px solid var(--line); }
h3 { font-size: 16px; margin: 22px 0 6px; } h4 { font-size: 14px; margin: 14px 0 4px; }
table { border-collapse: collapse; margin: 6px 0 12px; font-size: 13px; }
th, td { border: 1px solid var(--line); padding: 3px 7px; vertical-align: top; }
th { background: #f3f3f3; text-align: left; }
table.sortable th { cursor: pointer; user-select: none; }
table.results, table.jobs { display: block; overflow-x: auto; max-width: 100%; }
table.sortable th.sorted-asc::after { content: " \25B2"; font-size: 10px; }
table.sortable th.sorted-desc::after { content: " \25BC"; font-size: 10px; }
td.num, th.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
td.floor { color: #666; }
td.indistinguishable, span.indistinguishable { background: var(--ok); }
td.close, span.close { background: var(--close); }
td.far, span.far { background: var(--far); }
td.no-floor, span.no-floor { background: var(--na); }
span.legend { padding: 1px 8px; border: 1px solid var(--line); margin-right: 8px; }
.badge { padding: 1px 7px; border-radius: 8px; font-size: 12px; font-weight: 600; }
.badge.pass { background: var(--ok); color: #17521b; } .badge.fail { background: var(--far); color: #7a1a10; }
td.status-ok { } td.status-failed, td.status-timeout { background: var(--far); } td.status-unconverged { background: var(--close); }
figure { margin: 10px 0 18px; } figure img { max-width: 100%; height: auto; border: 1px solid var(--line); }
figcaption { font-size: 13px; color: #444; max-width: 1100px; }
.figures { display: flex; flex-wrap: wrap; gap: 14px; } .figures figure { flex: 1 1 640px; max-width: 1200px; }
article.certificate { border: 1px solid var(--line); border-radius: 6px; padding: 4px 14px 8px; margin: 12px 0; }
code, .mono { font-family: "DejaVu Sans Mono", monospace; font-size: 12px; }
p.note { color: #555; max-width: 1100px; }
details summary { cursor: pointer; }
)CSS";

// Sorting (click a header; ?sort=TABLE_ID:COLUMN[:desc]) and the load check
// (every <img> decoded, every resource error listed).
const char* kScript = R"JS(
(function () {
  var failed = [];
  window.addEventListener('error', function (e) {
    var t = e.target;
    if (t && t !== window && (t.src || t.href)) failed.push(t.src || t.href);
    else failed.push('script error: ' + (e.message || e));
  }, true);
  function key(cell) {
    var v = cell.getAttribute('data-v');
    if (v !== null) return v === '' ? [1, 0] : [0, parseFloat(v)];
    return [0, cell.textContent.trim().toLowerCase()];
  }
  function sortTable(table, col, desc) {
    var body = table.tBodies[0];
    var rows = Array.prototype.slice.call(body.rows);
    rows.sort(function (a, b) {
      var x = key(a.cells[col]), y = key(b.cells[col]);
      if (x[0] !== y[0]) return x[0] - y[0];  // empty cells last
      var c = x[1] < y[1] ? -1 : x[1] > y[1] ? 1 : 0;
      return desc ? -c : c;
    });
    rows.forEach(function (r) { body.appendChild(r); });
    var ths = table.tHead.rows[0].cells;
    for (var i = 0; i < ths.length; i++) ths[i].classList.remove('sorted-asc', 'sorted-desc');
    ths[col].classList.add(desc ? 'sorted-desc' : 'sorted-asc');
    table.setAttribute('data-sorted', col + (desc ? ':desc' : ':asc'));
  }
  document.querySelectorAll('table.sortable').forEach(function (table) {
    var ths = table.tHead.rows[0].cells;
    Array.prototype.forEach.call(ths, function (th, col) {
      th.addEventListener('click', function () {
        sortTable(table, col, th.classList.contains('sorted-asc'));
      });
    });
  });
  var m = /[?&]sort=([^&]+)/.exec(window.location.search);
  if (m) {
    var parts = decodeURIComponent(m[1]).split(':');
    var t = document.getElementById(parts[0]);
    if (t) sortTable(t, parseInt(parts[1], 10), parts[2] === 'desc');
  }
  window.addEventListener('load', function () {
    var imgs = document.images, ok = 0;
    for (var i = 0; i < imgs.length; i++) {
      if (imgs[i].complete && imgs[i].naturalWidth > 0) ok++;
      else if (failed.indexOf(imgs[i].src) < 0) failed.push(imgs[i].src);
    }
    var list = document.getElementById('load-errors');
    failed.forEach(function (f) {
      var li = document.createElement('li'); li.textContent = f; list.appendChild(li);
    });
    document.body.setAttribute('data-images-loaded', ok);
    document.body.setAttribute('data-images-failed', imgs.length - ok);
    document.body.setAttribute('data-script', 'ran');
  });
})();
)JS";

class Page {
 public:
  explicit Page(const ReportInput& in) : in_(in), table_(Summarize(in.records)) {
    for (const ReportReference& r : in_.references) refs_[r.address] = &r;
    labels_ = ParamsLabels(in_.records);
  }

  std::string Render() {
    const std::string suite = table_.suite;
    out_ << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
         << "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
         << "<meta name=\"generator\" content=\"nsfg report\">\n"
         << "<title>nsfg report: " << HtmlEscape(suite) << "</title>\n<style>" << kStyle
         << "</style>\n</head>\n<body data-report=\"nsfg.report/1\">\n<header>\n"
         << "<h1>Benchmark report: suite <code>" << HtmlEscape(suite) << "</code></h1>\n<nav>"
         << "<a href=\"#summary\">Summary</a><a href=\"#classes\">Results by class</a>"
         << "<a href=\"#not-ok\">Failed &amp; unconverged</a><a href=\"#references\">References</a>"
         << "<a href=\"#suite-figures\">Suite figures</a><a href=\"#problems\">Problems</a>"
         << "<a href=\"#context\">Run context</a></nav>\n</header>\n<main>\n";
    Summary();
    Classes();
    NotOk();
    References();
    SuiteFigures();
    Problems();
    Context();
    out_ << "<ul id=\"load-errors\"></ul>\n</main>\n<script>" << kScript
         << "</script>\n</body>\n</html>\n";
    return out_.str();
  }

 private:
  void Summary() {
    int ok = 0, failed = 0, timeout = 0, unconverged = 0;
    for (const BenchRecord& r : in_.records) {
      if (r.status == "ok")
        ++ok;
      else if (r.status == "failed")
        ++failed;
      else if (r.status == "timeout")
        ++timeout;
      else
        ++unconverged;
    }
    std::vector<std::string> problems, solvers;
    for (const BenchRecord& r : in_.records) {
      if (std::find(problems.begin(), problems.end(), r.problem_id) == problems.end())
        problems.push_back(r.problem_id);
      if (std::find(solvers.begin(), solvers.end(), r.solver) == solvers.end())
        solvers.push_back(r.solver);
    }
    int certified = 0, not_certified = 0, broken = 0;
    for (const ReportReference& r : in_.references) {
      const std::string s = ReferenceStatusOf(r);
      (s == "certified" ? certified : s == "not certified" ? not_certified : broken) += 1;
    }
    out_ << "<section id=\"summary\">\n<h2>Summary</h2>\n";
    const std::string description = StringAt(in_.suite, "/definition/description");
    if (!description.empty()) out_ << "<p>" << HtmlEscape(description) << "</p>\n";
    out_ << "<table id=\"summary-table\">\n<tbody>\n"
         << "<tr><th>records</th><td class=\"num\">" << in_.records.size() << "</td></tr>\n"
         << "<tr><th>ok</th><td class=\"num\">" << ok << "</td></tr>\n"
         << "<tr><th>failed</th><td class=\"num" << (failed ? " far" : "") << "\">" << failed
         << "</td></tr>\n"
         << "<tr><th>timeout</th><td class=\"num" << (timeout ? " far" : "") << "\">" << timeout
         << "</td></tr>\n"
         << "<tr><th>unconverged</th><td class=\"num" << (unconverged ? " close" : "") << "\">"
         << unconverged << "</td></tr>\n"
         << "<tr><th>problems</th><td>" << problems.size() << ": ";
    for (std::size_t i = 0; i < problems.size(); ++i)
      out_ << (i ? ", " : "") << "<a href=\"#" << ProblemAnchor(problems[i]) << "\">"
           << HtmlEscape(problems[i]) << "</a>";
    out_ << "</td></tr>\n<tr><th>solvers</th><td>";
    for (std::size_t i = 0; i < solvers.size(); ++i)
      out_ << (i ? ", " : "") << HtmlEscape(solvers[i]);
    out_ << "</td></tr>\n<tr><th>references</th><td>" << in_.references.size() << ": " << certified
         << " certified, " << not_certified << " not certified, " << broken
         << " failed or incomplete</td></tr>\n</tbody>\n</table>\n";
    out_ << "<p class=\"note\">Colours of the distances to the reference, each compared with its "
            "noise floor (the same metric between two halves of the reference, what a correct "
            "sampler scores): <span class=\"legend indistinguishable\">indistinguishable</span>"
            "<span class=\"legend close\">close</span><span class=\"legend far\">far</span>"
            "<span class=\"legend no-floor\">no floor recorded</span>. C2ST: indistinguishable "
            "up to max(0.5, floor) + 3 binomial sd, close up to three times that excess over 0.5. "
            "MMD² and KSD² are unbiased U-statistics: negative values are noise around zero, not "
            "errors; indistinguishable up to max(floor, 0) + 3 s, close up to + 30 s (s: the "
            "floor's null standard error where recorded, else |floor|, at least 1e-4). "
            "Association weights: indistinguishable up to 3 floor + 0.01, close up to 10 floor + "
            "0.05. Energy, sliced W2 and max KS have no recorded floor. Table cells: mean ± 95 % "
            "confidence half-width over a row's ok jobs; click a column header to sort.</p>\n"
         << "</section>\n";
  }

  // Records of a table row (same class, parameters, step, solver), ok only.
  std::vector<const BenchRecord*> RowRecords(const TableRow& row) const {
    std::vector<const BenchRecord*> out;
    for (std::size_t i = 0; i < in_.records.size(); ++i) {
      const BenchRecord& r = in_.records[i];
      if (r.status == "ok" && r.problem_class == row.problem_class && labels_[i] == row.params &&
          r.step == row.step && r.solver == row.solver)
        out.push_back(&r);
    }
    return out;
  }

  void Classes() {
    out_ << "<section id=\"classes\">\n<h2>Results by class</h2>\n";
    std::vector<std::string> other, distances;
    for (const std::string& k : table_.metric_keys)
      (IsDistance(k) ? distances : other).push_back(k);
    int index = 0;
    for (std::size_t i = 0; i < table_.rows.size();) {
      std::size_t j = i;
      const TableRow& first = table_.rows[i];
      while (j < table_.rows.size() && table_.rows[j].problem_class == first.problem_class &&
             table_.rows[j].params == first.params && table_.rows[j].step == first.step)
        ++j;
      const std::string id = "class-table-" + std::to_string(index++);
      out_ << "<h3>" << HtmlEscape(first.problem_class)
           << (first.params.empty() ? "" : " (" + HtmlEscape(first.params) + ")") << ", "
           << StepText(first.step)
           << (first.dimension.empty() ? "" : " (" + first.dimension + "-D)")
           << "</h3>\n<table class=\"sortable results\" id=\"" << id << "\" data-class=\""
           << HtmlEscape(first.problem_class) << "\">\n<thead><tr>" << Th("solver")
           << Th("ok", "", true) << Th("failed", "", true) << Th("timeout", "", true)
           << Th("unconv.", "unconverged: stopped by a budget", true);
      for (const std::string& k : other) out_ << Th(Title(k), MetricHelp(k), true);
      for (const std::string& k : distances) {
        out_ << Th(Title(k), MetricHelp(k), true);
        if (!FloorField(k).empty())
          out_ << Th(k == "ksd2" ? "KSD² ref." : "floor", "the noise floor of " + Title(k), true);
      }
      out_ << "</tr></thead>\n<tbody>\n";
      for (std::size_t r = i; r < j; ++r) {
        const TableRow& row = table_.rows[r];
        const std::vector<const BenchRecord*> recs = RowRecords(row);
        out_ << "<tr><td>" << HtmlEscape(row.solver) << "</td>"
             << NumCell(row.num_ok, std::to_string(row.num_ok))
             << NumCell(row.num_failed, std::to_string(row.num_failed))
             << NumCell(row.num_timeout, std::to_string(row.num_timeout))
             << NumCell(row.num_unconverged, std::to_string(row.num_unconverged));
        for (const std::string& k : other) out_ << MeanCell(row, k);
        for (const std::string& k : distances) {
          const auto it = row.metrics.find(k);
          Floor floor;  // the mean floor over the jobs that have the metric
          if (!FloorField(k).empty()) {
            double sum = 0, sd_sum = 0;
            int n = 0, n_sd = 0;
            for (const BenchRecord* rec : recs) {
              if (!rec->values.count(k)) continue;
              const Floor f = FloorOf(*rec, k, refs_);
              if (std::isfinite(f.value)) sum += f.value, ++n;
              if (std::isfinite(f.sd)) sd_sum += f.sd, ++n_sd;
            }
            if (n) floor.value = sum / n;
            if (n_sd) floor.sd = sd_sum / n_sd;
          }
          if (it == row.metrics.end()) {
            out_ << "<td class=\"num\" data-v=\"\">–</td>";
          } else {
            out_ << DistanceCell(k, it->second.mean, floor, CellText(row, it->second));
          }
          if (!FloorField(k).empty())
            out_ << "<td class=\"num floor\"" << SortValue(floor.value) << ">" << Num(floor.value)
                 << "</td>";
        }
        out_ << "</tr>\n";
      }
      out_ << "</tbody>\n</table>\n";
      i = j;
    }
    if (!table_.missing_references.empty()) {
      out_ << "<p class=\"note\">Reference metrics are missing for problems whose reference is not "
              "certified: see <a href=\"#not-ok\">below</a>.</p>\n";
    }
    out_ << "</section>\n";
  }

  static std::string CellText(const TableRow& row, const MetricSummary& s) {
    std::string text = FormatMeanCi(s.mean, s.ci95, " ± ");
    if (s.n != row.num_ok) text += " [" + std::to_string(s.n) + "]";
    return text;
  }

  std::string MeanCell(const TableRow& row, const std::string& key) const {
    const auto it = row.metrics.find(key);
    if (it == row.metrics.end()) return "<td class=\"num\" data-v=\"\">–</td>";
    return NumCell(it->second.mean, CellText(row, it->second));
  }

  void NotOk() {
    out_ << "<section id=\"not-ok\">\n<h2>Failed, timed-out and unconverged jobs</h2>\n";
    if (table_.not_ok.empty()) {
      out_ << "<p>None: every job is ok.</p>\n";
    } else {
      out_ << "<table class=\"sortable\" id=\"not-ok-table\">\n<thead><tr>" << Th("job")
           << Th("status") << Th("reason") << "</tr></thead>\n<tbody>\n";
      for (const SummaryTable::NotOk& r : table_.not_ok)
        out_ << "<tr><td><code>" << HtmlEscape(r.job_id) << "</code></td><td class=\"status-"
             << IdOf(r.status) << "\">" << HtmlEscape(r.status) << "</td><td>"
             << HtmlEscape(r.error.empty() ? "-" : r.error) << "</td></tr>\n";
      out_ << "</tbody>\n</table>\n";
    }
    if (!table_.missing_references.empty()) {
      out_ << "<h3>Reference metrics missing</h3>\n<ul id=\"missing-references\">\n";
      for (const SummaryTable::MissingReference& m : table_.missing_references)
        out_ << "<li>" << HtmlEscape(m.problem_id) << ", " << StepText(m.step) << ": "
             << HtmlEscape(m.reason)
             << (m.address.empty()
                     ? ""
                     : " (<a href=\"#" + ReferenceAnchor(m.address) + "\">reference</a>)")
             << "</li>\n";
      out_ << "</ul>\n";
    }
    out_ << "</section>\n";
  }

  void References() {
    out_ << "<section id=\"references\">\n<h2>Reference certificates</h2>\n";
    if (in_.references.empty())
      out_ << "<p>No references in this suite directory.</p>\n";
    else
      out_ << "<p class=\"note\">Each reference pools independent nested-sampling runs and checks "
              "them against each other; a check passes when <i>statistic comparison threshold</i> "
              "holds, and the reference is certified when every applicable check passed.</p>\n";
    for (const ReportReference& ref : in_.references) {
      const std::string status = ReferenceStatusOf(ref);
      out_ << "<article class=\"certificate\" id=\"" << ReferenceAnchor(ref.address)
           << "\" data-address=\"" << HtmlEscape(ref.address) << "\" data-status=\""
           << HtmlEscape(status) << "\">\n<h3>"
           << (ref.problem_id.empty() ? "(unknown problem)"
                                      : "<a href=\"#" + StepAnchor(ref.problem_id, ref.step) +
                                            "\">" + HtmlEscape(ref.problem_id) + "</a>")
           << ", " << StepText(ref.step) << " " << Badge(status == "certified", "certified", status)
           << "</h3>\n<p class=\"mono\">references/" << HtmlEscape(ref.address) << "</p>\n";
      const json& c = ref.certificate;
      if (c.is_object()) {
        std::vector<std::string> failed_checks;
        if (c.contains("failed_checks") && c["failed_checks"].is_array())
          for (const json& f : c["failed_checks"])
            if (f.is_string()) failed_checks.push_back(f.get<std::string>());
        out_ << "<p>log Z = " << Num(NumberAt(c, "/log_evidence"), 5) << " ± "
             << Num(NumberAt(c, "/log_evidence_error"), 2) << "; " << Int(NumberAt(c, "/num_runs"))
             << " runs, " << Int(NumberAt(c, "/num_samples")) << " samples, "
             << Int(NumberAt(c, "/num_calls")) << " likelihood calls, "
             << Num(NumberAt(c, "/wall_seconds")) << " s";
        if (!failed_checks.empty()) {
          out_ << "; failed checks: ";
          for (std::size_t i = 0; i < failed_checks.size(); ++i)
            out_ << (i ? ", " : "") << "<code>" << HtmlEscape(failed_checks[i]) << "</code>";
        }
        out_ << "</p>\n<table class=\"checks\">\n<thead><tr>" << Th("check") << Th("result")
             << Th("statistic", "", true) << Th("passes when") << Th("description")
             << "</tr></thead>\n<tbody>\n";
        if (c.contains("checks") && c["checks"].is_array())
          for (const json& check : c["checks"]) {
            const std::string name = check.value("name", std::string("?"));
            const bool applicable = check.value("applicable", false);
            const bool passed = check.value("passed", false);
            out_ << "<tr class=\"check\" data-check=\"" << HtmlEscape(name) << "\"><td><code>"
                 << HtmlEscape(name) << "</code></td><td>"
                 << (applicable ? Badge(passed, "passed", "failed")
                                : std::string("<span class=\"badge\">not applicable</span>"))
                 << "</td><td class=\"num\">" << Num(NumberAt(check, "/statistic"), 4)
                 << "</td><td>"
                 << (applicable ? HtmlEscape(check.value("comparison", std::string()) + " " +
                                             Num(NumberAt(check, "/threshold"), 4))
                                : std::string("–"))
                 << "</td><td>" << HtmlEscape(check.value("description", std::string()))
                 << "</td></tr>\n";
          }
        out_ << "</tbody>\n</table>\n";
        if (c.contains("runs") && c["runs"].is_array() && !c["runs"].empty()) {
          out_ << "<details><summary>" << c["runs"].size()
               << " runs</summary>\n<table>\n<thead><tr>" << Th("seed") << Th("sampler")
               << Th("status") << Th("log Z", "", true) << Th("error", "", true)
               << Th("calls", "", true) << Th("seconds", "", true) << Th("insertion p", "", true)
               << "</tr></thead>\n<tbody>\n";
          for (const json& run : c["runs"]) {
            out_ << "<tr><td class=\"mono\">"
                 << HtmlEscape(run.contains("seed") ? run["seed"].dump() : "") << "</td><td>"
                 << HtmlEscape(run.value("sampler", std::string())) << "</td><td>"
                 << HtmlEscape(run.value("status", std::string())) << "</td><td class=\"num\">"
                 << Num(NumberAt(run, "/log_evidence"), 5) << "</td><td class=\"num\">"
                 << Num(NumberAt(run, "/log_evidence_error_bootstrap"), 2)
                 << "</td><td class=\"num\">" << Int(NumberAt(run, "/num_calls"))
                 << "</td><td class=\"num\">" << Num(NumberAt(run, "/wall_seconds"))
                 << "</td><td class=\"num\">" << Num(NumberAt(run, "/insertion_p_value"))
                 << "</td></tr>\n";
          }
          out_ << "</tbody>\n</table>\n</details>\n";
        }
      } else if (ref.failure.is_object()) {
        out_ << "<p>The build did not finish ("
             << HtmlEscape(ref.failure.value("status", std::string("failed")))
             << "): " << HtmlEscape(ref.failure.value("error", std::string())) << "</p>\n";
      } else {
        out_ << "<p>No certificate.json: the build has not finished.</p>\n";
      }
      if (ref.floors.is_object()) {
        out_ << "<p class=\"note\">Noise floors (floors.json): MMD² "
             << Num(NumberAt(ref.floors, "/mmd2_floor")) << ", C2ST "
             << Num(NumberAt(ref.floors, "/c2st_floor")) << " (binomial sd "
             << Num(NumberAt(ref.floors, "/c2st_floor_binomial_sd"), 2)
             << "), KSD² of the reference " << Num(NumberAt(ref.floors, "/ksd2_reference"))
             << " (null s.e. " << Num(NumberAt(ref.floors, "/ksd_reference_null_standard_error"), 2)
             << ")";
        const double a = NumberAt(ref.floors, "/association_weight_error_floor");
        if (std::isfinite(a)) out_ << ", association weights " << Num(a);
        out_ << ".</p>\n";
      }
      out_ << "</article>\n";
    }
    out_ << "</section>\n";
  }

  void Figure(const ReportFigure& f) {
    out_ << "<figure class=\"figure\" data-kind=\"" << HtmlEscape(f.kind) << "\"><a href=\""
         << HtmlEscape(f.file) << "\"><img src=\"" << HtmlEscape(f.file) << "\" alt=\""
         << HtmlEscape(f.caption) << "\" loading=\"eager\"></a><figcaption>"
         << HtmlEscape(f.caption) << "</figcaption></figure>\n";
  }

  void SuiteFigures() {
    out_ << "<section id=\"suite-figures\">\n<h2>Suite figures</h2>\n<div class=\"figures\">\n";
    int n = 0;
    for (const ReportFigure& f : in_.figures)
      if (f.problem_id.empty()) Figure(f), ++n;
    out_ << "</div>\n";
    if (n == 0) out_ << "<p>No suite-wide figures.</p>\n";
    out_ << "</section>\n";
  }

  void Problems() {
    out_ << "<section id=\"problems\">\n<h2>Problems</h2>\n";
    std::vector<std::string> problems;
    std::map<std::string, std::vector<int>> steps;
    for (const BenchRecord& r : in_.records) {
      if (!steps.count(r.problem_id)) problems.push_back(r.problem_id);
      auto& s = steps[r.problem_id];
      if (std::find(s.begin(), s.end(), r.step) == s.end()) s.push_back(r.step);
    }
    for (const std::string& pid : problems) {
      std::sort(steps[pid].begin(), steps[pid].end());
      const BenchRecord* any = nullptr;
      for (const BenchRecord& r : in_.records)
        if (r.problem_id == pid) {
          any = &r;
          break;
        }
      out_ << "<section class=\"problem\" id=\"" << ProblemAnchor(pid) << "\">\n<h3>Problem "
           << HtmlEscape(pid) << "</h3>\n<p>class " << HtmlEscape(any->problem_class);
      if (!any->problem_file.empty())
        out_ << ", file <code>" << HtmlEscape(any->problem_file) << "</code>";
      const std::string kind = StringAt(any->json, "/problem/generator/kind");
      if (!kind.empty())
        out_ << ", generated by <code>" << HtmlEscape(kind) << "</code> (seed "
             << HtmlEscape(any->json.at(json::json_pointer("/problem/generator/seed")).dump())
             << ")";
      out_ << "</p>\n";
      for (int step : steps[pid]) ProblemStep(pid, step);
      out_ << "</section>\n";
    }
    out_ << "</section>\n";
  }

  void ProblemStep(const std::string& pid, int step) {
    std::vector<const BenchRecord*> jobs;
    for (const BenchRecord& r : in_.records)
      if (r.problem_id == pid && r.step == step) jobs.push_back(&r);
    std::string address;
    for (const BenchRecord* r : jobs) {
      const std::string a = StringAt(r->json, "/metrics/reference_status/address");
      if (!a.empty()) address = a;
    }
    std::vector<std::string> distances;
    for (const std::string& k : DistanceKeys())
      for (const BenchRecord* r : jobs)
        if (r->values.count(k)) {
          distances.push_back(k);
          break;
        }
    const std::string id = StepAnchor(pid, step);
    out_ << "<section class=\"problem-step\" id=\"" << id << "\">\n<h4>" << HtmlEscape(pid) << ", "
         << StepText(step);
    if (!jobs.empty() && jobs.front()->dimension >= 0)
      out_ << " (" << jobs.front()->dimension << "-D)";
    out_ << "</h4>\n";
    if (!address.empty()) {
      const auto it = refs_.find(address);
      const std::string status = it == refs_.end() ? "missing" : ReferenceStatusOf(*it->second);
      out_ << "<p>Reference: <a href=\"#" << ReferenceAnchor(address) << "\">"
           << HtmlEscape(address.substr(0, 12)) << "…</a> "
           << Badge(status == "certified", "certified", status) << "</p>\n";
    }
    out_ << "<table class=\"sortable jobs\" id=\"jobs-" << id << "\">\n<thead><tr>" << Th("job")
         << Th("solver") << Th("status") << Th("RMSE", MetricHelp("rmse"), true)
         << Th("solve (s)", MetricHelp("solve_seconds"), true)
         << Th("log Z", MetricHelp("log_evidence"), true);
    for (const std::string& k : distances) {
      out_ << Th(Title(k), MetricHelp(k), true);
      if (!FloorField(k).empty()) out_ << Th(k == "ksd2" ? "KSD² ref." : "floor", "", true);
    }
    out_ << Th("note") << "</tr></thead>\n<tbody>\n";
    for (const BenchRecord* r : jobs) {
      auto value = [&](const std::string& k) {
        const auto it = r->values.find(k);
        return it == r->values.end() ? kNaN : it->second;
      };
      const double log_z = value("log_evidence");
      const double log_z_error = NumberAt(r->json, "/statistics/log_evidence_error");
      out_ << "<tr><td><code>" << HtmlEscape(r->job_id) << "</code></td><td>"
           << HtmlEscape(r->solver) << "</td><td class=\"status-" << IdOf(r->status) << "\">"
           << HtmlEscape(r->status) << "</td>" << NumCell(value("rmse"), Num(value("rmse")))
           << NumCell(value("solve_seconds"), Num(value("solve_seconds")))
           << NumCell(log_z,
                      std::isfinite(log_z)
                          ? Num(log_z, 5) +
                                (std::isfinite(log_z_error) ? " ± " + Num(log_z_error, 2) : "")
                          : "–");
      for (const std::string& k : distances) {
        const Floor f = FloorOf(*r, k, refs_);
        out_ << DistanceCell(k, value(k), f, Num(value(k)));
        if (!FloorField(k).empty())
          out_ << "<td class=\"num floor\"" << SortValue(f.value) << ">" << Num(f.value) << "</td>";
      }
      std::string note = r->error;
      if (note.empty()) note = StringAt(r->json, "/statistics/message");
      if (note.size() > 300) note = note.substr(0, 297) + "...";
      out_ << "<td>" << HtmlEscape(note) << "</td></tr>\n";
    }
    out_ << "</tbody>\n</table>\n<div class=\"figures\">\n";
    for (const ReportFigure& f : in_.figures)
      if (f.problem_id == pid && f.step == step) Figure(f);
    out_ << "</div>\n</section>\n";
  }

  void ContextTable(const json& c, const std::string& id) {
    out_ << "<table id=\"" << id << "\">\n<tbody>\n";
    for (const char* k : {"program", "version", "git_commit", "build_type", "compiler", "host",
                          "num_cpus", "date", "schema_version"})
      if (c.is_object() && c.contains(k))
        out_ << "<tr><th>" << k << "</th><td class=\"mono\">"
             << HtmlEscape(c[k].is_string() ? c[k].get<std::string>() : c[k].dump())
             << "</td></tr>\n";
    if (c.is_object() && c.contains("dependencies") && c["dependencies"].is_object())
      for (const auto& [k, v] : c["dependencies"].items())
        out_ << "<tr><th>" << HtmlEscape(k) << "</th><td class=\"mono\">"
             << HtmlEscape(v.is_string() ? v.get<std::string>() : v.dump()) << "</td></tr>\n";
    out_ << "</tbody>\n</table>\n";
  }

  void Context() {
    out_ << "<section id=\"context\">\n<h2>Run context</h2>\n";
    // Distinct context blocks of the records (a resumed or sharded run may
    // have several), without the date: one table each, with its job count.
    std::vector<std::pair<json, int>> blocks;
    std::vector<std::string> dates;
    for (const BenchRecord& r : in_.records) {
      json c = r.json.contains("context") ? r.json["context"] : json::object();
      if (c.is_object() && c.contains("date") && c["date"].is_string()) dates.push_back(c["date"]);
      json key = c;
      if (key.is_object()) key.erase("date");
      bool found = false;
      for (auto& [b, n] : blocks)
        if (b == key) ++n, found = true;
      if (!found) blocks.push_back({key, 1});
    }
    std::sort(dates.begin(), dates.end());
    if (!dates.empty())
      out_ << "<p>Jobs ran from " << HtmlEscape(dates.front()) << " to " << HtmlEscape(dates.back())
           << ".</p>\n";
    for (std::size_t i = 0; i < blocks.size(); ++i) {
      out_ << "<h3>Records" << (blocks.size() > 1 ? " (context " + std::to_string(i + 1) + ")" : "")
           << ": " << blocks[i].second << " jobs</h3>\n";
      ContextTable(blocks[i].first, "context-records-" + std::to_string(i));
    }
    out_ << "<h3>This report</h3>\n<p>Written by <code>nsfg report</code> from <code>"
         << HtmlEscape(in_.suite_dir) << "</code>.</p>\n";
    ContextTable(in_.report_context, "context-report");
    out_ << "</section>\n";
  }

  const ReportInput& in_;
  SummaryTable table_;
  std::vector<std::string> labels_;
  std::map<std::string, const ReportReference*> refs_;
  std::ostringstream out_;
};

}  // namespace

std::string HtmlEscape(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

const char* ClosenessName(Closeness c) {
  switch (c) {
    case Closeness::kIndistinguishable:
      return "indistinguishable";
    case Closeness::kClose:
      return "close";
    case Closeness::kFar:
      return "far";
    case Closeness::kNoFloor:
      return "no-floor";
  }
  return "no-floor";
}

std::string FloorField(const std::string& metric) {
  if (metric == "mmd2") return "mmd2_floor";
  if (metric == "c2st") return "c2st_floor";
  if (metric == "ksd2") return "ksd2_reference";
  if (metric == "association_weight_error") return "association_weight_error_floor";
  return "";
}

Closeness CompareWithFloor(const std::string& metric, double value, double floor, double floor_sd) {
  if (!std::isfinite(value) || !std::isfinite(floor) || FloorField(metric).empty())
    return Closeness::kNoFloor;
  const bool sd_known = std::isfinite(floor_sd) && floor_sd > 0;
  double indistinguishable = 0, close = 0;
  if (metric == "c2st") {
    const double sd = sd_known ? floor_sd : std::sqrt(0.25 / 2000.0);
    indistinguishable = std::max(0.5, floor) + 3 * sd;
    close = 0.5 + 3 * (indistinguishable - 0.5);
  } else if (metric == "association_weight_error") {
    indistinguishable = 3 * floor + 0.01;
    close = 10 * floor + 0.05;
  } else {  // mmd2, ksd2
    const double s = metric == "ksd2" && sd_known ? floor_sd : std::max(std::fabs(floor), 1e-4);
    indistinguishable = std::max(floor, 0.0) + 3 * s;
    close = std::max(floor, 0.0) + 30 * s;
  }
  if (value <= indistinguishable) return Closeness::kIndistinguishable;
  if (value <= close) return Closeness::kClose;
  return Closeness::kFar;
}

ReportInput ReadReportInput(const std::string& suite_dir) {
  ReportInput in;
  in.suite_dir = suite_dir;
  in.records = ReadBenchRecords({suite_dir});
  in.suite = ReadJsonOrNull(fs::path(suite_dir) / "suite.json");
  // Which problem and step each address belongs to: suite.json, else the
  // records' reference_status.
  std::map<std::string, std::pair<std::string, int>> owner;
  if (in.suite.is_object() && in.suite.contains("references") && in.suite["references"].is_array())
    for (const json& r : in.suite["references"])
      if (r.is_object() && r.contains("address") && r["address"].is_string() &&
          r.contains("problem") && r["problem"].is_string())
        owner[r["address"]] = {r["problem"], r.value("step", -1)};
  std::map<std::string, long long> problem_rank;
  for (const BenchRecord& r : in.records) {
    problem_rank.emplace(r.problem_id, r.job_index);
    const std::string a = StringAt(r.json, "/metrics/reference_status/address");
    if (!a.empty() && !owner.count(a)) owner[a] = {r.problem_id, r.step};
  }
  const fs::path refs = fs::path(suite_dir) / "references";
  if (fs::is_directory(refs)) {
    std::vector<fs::path> dirs;
    for (const auto& e : fs::directory_iterator(refs))
      if (e.is_directory() && e.path().filename().string()[0] != '.') dirs.push_back(e.path());
    std::sort(dirs.begin(), dirs.end());
    for (const fs::path& d : dirs) {
      ReportReference r;
      r.address = d.filename().string();
      const auto it = owner.find(r.address);
      if (it != owner.end()) std::tie(r.problem_id, r.step) = it->second;
      r.certificate = ReadJsonOrNull(d / "certificate.json");
      r.floors = ReadJsonOrNull(d / "floors.json");
      r.failure = ReadJsonOrNull(d / "failure.json");
      in.references.push_back(std::move(r));
    }
  }
  auto rank = [&](const ReportReference& r) {
    const auto it = problem_rank.find(r.problem_id);
    return std::make_tuple(
        it == problem_rank.end() ? std::numeric_limits<long long>::max() : it->second, r.problem_id,
        r.step, r.address);
  };
  std::stable_sort(
      in.references.begin(), in.references.end(),
      [&](const ReportReference& a, const ReportReference& b) { return rank(a) < rank(b); });
  return in;
}

std::string RenderReportHtml(const ReportInput& input) {
  NSFG_CHECK(!input.records.empty()) << "a report needs records";
  return Page(input).Render();
}

}  // namespace nsfg
