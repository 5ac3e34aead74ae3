#include "results/table.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <tuple>

#include "problems/core.h"
#include "results/record.h"

namespace nsfg {

const std::vector<TableMetric>& TableMetrics() {
  static const std::vector<TableMetric> metrics = {
      {"rmse", "/metrics/truth/rmse", "RMSE", "RMSE", ""},
      {"heading_error", "/metrics/truth/heading_error", "heading err. (rad)", "heading (rad)", ""},
      {"solve_seconds", "/statistics/solve_seconds", "solve (s)", "solve (s)", ""},
      {"wall_seconds", "/wall_seconds", "wall (s)", "wall (s)", ""},
      {"log_evidence", "/statistics/log_evidence", "log Z", "$\\log Z$", ""},
      {"mmd2", "/metrics/reference/mmd2", "MMD²", "MMD$^2$", "mmd2_floor", true},
      {"energy", "/metrics/reference/energy", "energy", "energy", "energy_floor", true},
      {"sliced_w2", "/metrics/reference/sliced_w2", "sliced W2", "SW$_2$", "sliced_w2_floor"},
      {"ks_max", "/metrics/reference/ks_max", "max KS", "KS$_{\\max}$", "ks_max_floor"},
      {"c2st", "/metrics/reference/c2st", "C2ST", "C2ST", "c2st_floor"},
      {"ksd2", "/metrics/reference/ksd2", "KSD²", "KSD$^2$", "ksd2_reference", true, false},
      {"association_weight_error", "/metrics/reference/association_weight_error",
       "assoc. weight TV", "assoc. TV", "association_weight_error_floor"},
  };
  return metrics;
}

bool IsReferenceMetric(const TableMetric& metric) {
  return metric.pointer.rfind(kReferenceMetricsPointer, 0) == 0;
}

namespace {

std::string TypeOf(const nlohmann::json& j) { return j.type_name(); }

const nlohmann::json* Find(const nlohmann::json& j, const std::string& pointer) {
  const nlohmann::json::json_pointer p(pointer);
  if (!j.contains(p)) return nullptr;
  return &j.at(p);
}

std::string RequiredString(const nlohmann::json& j, const std::string& pointer,
                           const std::string& path) {
  const nlohmann::json* v = Find(j, pointer);
  if (!v) throw InputError(path + ": missing field " + pointer);
  if (!v->is_string() || v->get<std::string>().empty())
    throw InputError(path + ": field " + pointer + ": expected a non-empty string, got " +
                     v->dump());
  return v->get<std::string>();
}

std::string OptionalString(const nlohmann::json& j, const std::string& pointer,
                           const std::string& path) {
  const nlohmann::json* v = Find(j, pointer);
  if (!v || v->is_null()) return "";
  if (!v->is_string())
    throw InputError(path + ": field " + pointer + ": expected a string, got " + TypeOf(*v));
  return v->get<std::string>();
}

// An integer field; `fallback` when absent or null.
long long OptionalInteger(const nlohmann::json& j, const std::string& pointer,
                          const std::string& path, long long fallback) {
  const nlohmann::json* v = Find(j, pointer);
  if (!v || v->is_null()) return fallback;
  if (!v->is_number_integer())
    throw InputError(path + ": field " + pointer + ": expected an integer or null, got " +
                     v->dump());
  return v->get<long long>();
}

std::optional<double> OptionalNumber(const nlohmann::json& j, const std::string& pointer,
                                     const std::string& path) {
  const nlohmann::json* v = Find(j, pointer);
  if (!v || v->is_null()) return std::nullopt;
  if (!v->is_number())
    throw InputError(path + ": field " + pointer + ": expected a number or null, got " + v->dump());
  const double x = v->get<double>();
  if (!std::isfinite(x)) throw InputError(path + ": field " + pointer + ": not a finite number");
  return x;
}

// Regularized incomplete beta function I_x(a, b) by its continued fraction
// (modified Lentz; Abramowitz & Stegun 26.5.8), using the symmetry
// I_x(a, b) = 1 - I_{1-x}(b, a) where the fraction converges slowly.
double IncompleteBeta(double a, double b, double x) {
  if (x <= 0.0) return 0.0;
  if (x >= 1.0) return 1.0;
  if (x > (a + 1.0) / (a + b + 2.0)) return 1.0 - IncompleteBeta(b, a, 1.0 - x);
  const double log_front =
      std::lgamma(a + b) - std::lgamma(a) - std::lgamma(b) + a * std::log(x) + b * std::log1p(-x);
  const double tiny = 1e-300;
  double c = 1.0, d = 1.0 - (a + b) * x / (a + 1.0);
  if (std::fabs(d) < tiny) d = tiny;
  d = 1.0 / d;
  double f = d;
  for (int m = 1; m <= 1000; ++m) {
    // Even step d_{2m}, then odd step d_{2m+1}.
    for (int odd = 0; odd < 2; ++odd) {
      const double num = odd ? -(a + m) * (a + b + m) * x / ((a + 2 * m) * (a + 2 * m + 1))
                             : m * (b - m) * x / ((a + 2 * m - 1) * (a + 2 * m));
      d = 1.0 + num * d;
      if (std::fabs(d) < tiny) d = tiny;
      c = 1.0 + num / c;
      if (std::fabs(c) < tiny) c = tiny;
      d = 1.0 / d;
      f *= c * d;
      if (odd && std::fabs(c * d - 1.0) < 1e-15) return std::exp(log_front) * f / a;
    }
  }
  return std::exp(log_front) * f / a;
}

// Removes the sign of a printed zero ("-0.00" -> "0.00").
std::string Unsign(std::string s) {
  if (!s.empty() && s[0] == '-' && s.find_first_not_of("-0.") == std::string::npos) s.erase(0, 1);
  return s;
}

std::string Fixed(double value, int decimals) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.*f", decimals, value);
  return Unsign(buffer);
}

std::string ParamsLabel(const nlohmann::json& params) {
  std::string out;
  for (const auto& [key, value] : params.items()) {  // nlohmann sorts object keys
    if (!out.empty()) out += ", ";
    out += key + "=" + (value.is_string() ? value.get<std::string>() : value.dump());
  }
  return out;
}

std::string OneLine(std::string s, std::size_t max_chars) {
  for (char& c : s)
    if (c == '\n' || c == '\r' || c == '\t') c = ' ';
  if (s.size() > max_chars) s = s.substr(0, max_chars - 3) + "...";
  return s;
}

std::string MarkdownCell(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '|') out += '\\';
    out += c;
  }
  return out;
}

std::string LatexEscape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '\\':
        out += "\\textbackslash{}";
        break;
      case '&':
      case '%':
      case '$':
      case '#':
      case '_':
      case '{':
      case '}':
        out += '\\';
        out += c;
        break;
      case '~':
        out += "\\textasciitilde{}";
        break;
      case '^':
        out += "\\textasciicircum{}";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

std::string CsvNumber(double v) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.6g", v);
  return Unsign(buffer);
}

std::string StepLabel(int step) { return step < 0 ? "-" : std::to_string(step); }

std::string ClassLabel(const TableRow& row) {
  return row.params.empty() ? row.problem_class : row.problem_class + " (" + row.params + ")";
}

std::string StatusCounts(const SummaryTable& t) {
  int ok = 0, failed = 0, timeout = 0, unconverged = 0;
  for (const TableRow& r : t.rows) {
    ok += r.num_ok;
    failed += r.num_failed;
    timeout += r.num_timeout;
    unconverged += r.num_unconverged;
  }
  return std::to_string(t.num_records) + " records: " + std::to_string(ok) + " ok, " +
         std::to_string(failed) + " failed, " + std::to_string(timeout) + " timeout, " +
         std::to_string(unconverged) + " unconverged";
}

// "pose-graph-s00 step 9" / "my-graph" (whole graph).
std::string ProblemStepLabel(const std::string& problem_id, int step) {
  return step < 0 ? problem_id : problem_id + " step " + std::to_string(step);
}

// Why a reference has no metrics, from a record's metrics.reference_status.
std::string MissingReferenceReason(const nlohmann::json& s) {
  const std::string status = s.value("status", std::string("not-certified"));
  std::string failed;
  if (s.contains("failed_checks") && s["failed_checks"].is_array())
    for (const nlohmann::json& c : s["failed_checks"])
      if (c.is_string()) failed += (failed.empty() ? "" : ", ") + c.get<std::string>();
  std::string reason = "the reference is " + (status == "not-certified" ? "not certified" : status);
  if (!failed.empty()) reason += " (failed checks: " + failed + ")";
  const std::string error = s.value("error", std::string());
  if (!error.empty()) reason += ": " + error;
  return reason;
}

// "1 variable(s) (1) on the box [-1.2, 1.8] x [-1.2, 1.8]" from a record's
// statistics.hybrid_prior.
std::string HybridPriorDescription(const nlohmann::json& h) {
  std::string names;
  std::size_t n = 0;
  if (h.contains("unreached_variables") && h["unreached_variables"].is_array()) {
    n = h["unreached_variables"].size();
    for (std::size_t k = 0; k < n && k < 10; ++k)
      if (h["unreached_variables"][k].is_string())
        names += (k ? ", " : "") + h["unreached_variables"][k].get<std::string>();
    if (n > 10) names += ", ...";
  }
  std::string prior = "their prior";
  const nlohmann::json p = h.value("unreached_prior", nlohmann::json::object());
  auto num = [](const nlohmann::json& v) {
    std::ostringstream o;
    o << (v.is_number() ? v.get<double>() : std::nan(""));
    return o.str();
  };
  if (p.value("kind", std::string()) == "box" && p.contains("box")) {
    const nlohmann::json& b = p["box"];
    prior = "the uniform box [" + num(b.value("x_min", nlohmann::json())) + ", " +
            num(b.value("x_max", nlohmann::json())) + "] x [" +
            num(b.value("y_min", nlohmann::json())) + ", " +
            num(b.value("y_max", nlohmann::json())) + "]";
  } else if (p.value("kind", std::string()) == "gaussian") {
    prior = "the Gaussian with mean " + p.value("mean", nlohmann::json()).dump() + " and sigma " +
            num(p.value("sigma", nlohmann::json()));
  }
  return std::to_string(n) + " variable(s) the spanning tree cannot reach (" + names + ") on " +
         prior;
}

}  // namespace

BenchRecord ParseBenchRecord(const nlohmann::json& j, const std::string& path,
                             const std::string& suite_dir) {
  if (!j.is_object()) throw InputError(path + ": expected a JSON object, got " + TypeOf(j));
  BenchRecord r;
  r.path = path;
  r.suite_dir = suite_dir;
  const std::string schema = RequiredString(j, "/schema", path);
  if (schema != kRecordSchema)
    throw InputError(path + ": field /schema: expected \"" + std::string(kRecordSchema) +
                     "\", got \"" + schema + "\" (a record of another nsfg version?)");
  r.suite = RequiredString(j, "/suite", path);
  r.job_id = RequiredString(j, "/job_id", path);
  r.job_index = OptionalInteger(j, "/job_index", path, -1);
  r.problem_id = RequiredString(j, "/problem/id", path);
  r.problem_class = RequiredString(j, "/problem/class", path);
  if (const nlohmann::json* p = Find(j, "/problem/generator/params"); p && !p->is_null()) {
    if (!p->is_object())
      throw InputError(path + ": field /problem/generator/params: expected an object, got " +
                       TypeOf(*p));
    r.params = *p;
  }
  r.step = static_cast<int>(OptionalInteger(j, "/problem/step", path, -1));
  r.dimension = static_cast<int>(OptionalInteger(j, "/problem/dimension", path, -1));
  r.problem_file = OptionalString(j, "/problem/file", path);
  r.solver = RequiredString(j, "/solver/label", path);
  r.repetition = static_cast<int>(OptionalInteger(j, "/repetition", path, 0));
  r.status = RequiredString(j, "/status", path);
  if (r.status != "ok" && r.status != "failed" && r.status != "timeout" &&
      r.status != "unconverged")
    throw InputError(path + ": field /status: expected ok, failed, timeout or unconverged, got \"" +
                     r.status + "\"");
  r.error = OptionalString(j, "/error", path);
  r.job_dir = OptionalString(j, "/artifacts/job_dir", path);
  if (const nlohmann::json* ref = Find(j, "/metrics/reference"); ref && ref->is_object())
    r.reference_job_id = OptionalString(j, "/metrics/reference/job_id", path);
  if (const nlohmann::json* s = Find(j, "/metrics/reference_status"); s && !s->is_null()) {
    if (!s->is_object())
      throw InputError(path + ": field /metrics/reference_status: expected an object, got " +
                       TypeOf(*s));
    r.reference_status = *s;
  }
  for (const TableMetric& m : TableMetrics()) {
    if (const auto v = OptionalNumber(j, m.pointer, path)) r.values[m.key] = *v;
    if (!m.floor.empty())
      if (const auto f = OptionalNumber(j, kReferenceMetricsPointer + m.floor, path))
        r.floors[m.key] = *f;
  }
  r.json = j;
  return r;
}

std::vector<BenchRecord> ReadBenchRecords(const std::vector<std::string>& dirs) {
  namespace fs = std::filesystem;
  if (dirs.empty()) throw InputError("no suite directory given");
  std::vector<BenchRecord> records;
  std::map<std::string, std::string> job_files;  // job_id -> file
  for (const std::string& dir : dirs) {
    if (!fs::is_directory(dir)) throw InputError(dir + ": no such directory");
    const fs::path records_dir = fs::path(dir) / "records";
    if (!fs::is_directory(records_dir))
      throw InputError(dir + ": no records/ folder (not an `nsfg bench --out` directory?)");
    std::vector<fs::path> files;
    for (const auto& entry : fs::directory_iterator(records_dir))
      if (entry.is_regular_file() && entry.path().extension() == ".json")
        files.push_back(entry.path());
    std::sort(files.begin(), files.end());
    for (const fs::path& file : files) {
      const std::string path = file.string();
      BenchRecord r = ParseBenchRecord(ReadJsonFile(path), path, dir);
      if (!records.empty() && r.suite != records.front().suite)
        throw InputError(path + ": suite \"" + r.suite + "\" differs from suite \"" +
                         records.front().suite + "\" of " + records.front().path +
                         " (records of different suites cannot share a table)");
      const auto [it, inserted] = job_files.emplace(r.job_id, path);
      if (!inserted)
        throw InputError(path + ": job_id \"" + r.job_id + "\" is also recorded in " + it->second +
                         " (the same shard merged twice?)");
      records.push_back(std::move(r));
    }
  }
  if (records.empty()) {
    std::string where;
    for (const std::string& dir : dirs) where += (where.empty() ? "" : ", ") + dir + "/records";
    throw InputError(where + ": no records (*.json); has `nsfg bench` finished any job?");
  }
  std::stable_sort(records.begin(), records.end(), [](const BenchRecord& a, const BenchRecord& b) {
    return std::tie(a.job_index, a.job_id) < std::tie(b.job_index, b.job_id);
  });
  return records;
}

double StudentT975(int dof) {
  NSFG_CHECK(dof >= 1) << "degrees of freedom " << dof;
  // P(T <= t) = 1 - I_{dof/(dof+t^2)}(dof/2, 1/2) / 2 for t >= 0; solve
  // I = 0.05 by bisection (I decreases in t).
  const double a = 0.5 * dof;
  double lo = 0.0, hi = 100.0;
  for (int i = 0; i < 200 && hi - lo > 1e-13; ++i) {
    const double t = 0.5 * (lo + hi);
    if (IncompleteBeta(a, 0.5, dof / (dof + t * t)) > 0.05)
      lo = t;
    else
      hi = t;
  }
  return 0.5 * (lo + hi);
}

std::string FormatSignificant(double value, int digits) {
  if (value == 0.0) return "0";
  const double a = std::fabs(value);
  if (a >= 1e-3 && a < 1e6) {
    const int exponent = static_cast<int>(std::floor(std::log10(a)));
    return Fixed(value, std::max(0, digits - 1 - exponent));
  }
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.*e", digits - 1, value);
  return buffer;
}

std::string FormatMeanCi(double mean, std::optional<double> ci95, const std::string& pm) {
  if (!ci95) return FormatSignificant(mean, 4);
  const double h = *ci95;
  if (h == 0.0) return FormatSignificant(mean, 4) + pm + "0";
  const int exponent = static_cast<int>(std::floor(std::log10(h)));
  const int decimals = 1 - exponent;  // 2 significant digits of h
  if (decimals > 9 || std::fabs(mean) >= 1e9) {
    char m[64], c[64];
    std::snprintf(m, sizeof(m), "%.3e", mean);
    std::snprintf(c, sizeof(c), "%.1e", h);
    return std::string(m) + pm + c;
  }
  if (decimals >= 0) return Fixed(mean, decimals) + pm + Fixed(h, decimals);
  const double unit = std::pow(10.0, -decimals);
  return Fixed(std::round(mean / unit) * unit, 0) + pm + Fixed(std::round(h / unit) * unit, 0);
}

std::vector<std::string> ParamsLabels(const std::vector<BenchRecord>& records) {
  // Per class, the parameter names whose values (or presence) differ
  // between its problems; only those name a group.
  std::map<std::string, std::map<std::string, std::set<std::string>>> values;  // class, key
  std::map<std::string, int> count;
  std::map<std::pair<std::string, std::string>, int> with_key;
  for (const BenchRecord& r : records) {
    ++count[r.problem_class];
    for (const auto& [key, value] : r.params.items()) {
      if (key == "seed") continue;  // a seed makes repetitions, never a group
      values[r.problem_class][key].insert(value.dump());
      ++with_key[{r.problem_class, key}];
    }
  }
  std::map<std::string, std::set<std::string>> varying;
  for (const auto& [cls, keys] : values)
    for (const auto& [key, distinct] : keys)
      if (distinct.size() > 1 || with_key[{cls, key}] != count[cls]) varying[cls].insert(key);
  std::vector<std::string> labels;
  for (const BenchRecord& r : records) {
    nlohmann::json shown = nlohmann::json::object();
    for (const std::string& key : varying[r.problem_class])
      if (r.params.contains(key)) shown[key] = r.params[key];
    labels.push_back(ParamsLabel(shown));
  }
  return labels;
}

MetricSummary SummarizeValues(const std::vector<double>& xs) {
  NSFG_CHECK(!xs.empty()) << "no values";
  MetricSummary s;
  s.n = static_cast<int>(xs.size());
  double sum = 0.0;
  for (double x : xs) sum += x;
  s.mean = sum / s.n;
  if (s.n >= 2) {
    double ss = 0.0;
    for (double x : xs) ss += (x - s.mean) * (x - s.mean);
    s.ci95 = StudentT975(s.n - 1) * std::sqrt(ss / (s.n - 1)) / std::sqrt(double(s.n));
  }
  return s;
}

SummaryTable Summarize(const std::vector<BenchRecord>& records) {
  SummaryTable table;
  table.num_records = static_cast<int>(records.size());
  if (!records.empty()) table.suite = records.front().suite;

  // Ranks that reproduce the suite's order (smallest job_index first).
  std::map<std::string, long long> class_rank, solver_rank;
  std::map<std::pair<std::string, std::string>, long long> params_rank;
  auto lower = [](std::map<std::string, long long>& m, const std::string& k, long long v) {
    auto [it, inserted] = m.emplace(k, v);
    if (!inserted) it->second = std::min(it->second, v);
  };
  const std::vector<std::string> labels = ParamsLabels(records);

  struct Group {
    TableRow row;
    std::set<int> dimensions;
    std::map<std::string, std::vector<double>> values;
    std::map<std::string, std::vector<double>> floors;
  };
  using GroupKey = std::tuple<std::string, std::string, int, std::string>;
  std::map<GroupKey, Group> groups;
  for (std::size_t i = 0; i < records.size(); ++i) {
    const BenchRecord& r = records[i];
    const std::string& params = labels[i];
    lower(class_rank, r.problem_class, r.job_index);
    lower(solver_rank, r.solver, r.job_index);
    auto [pit, pinserted] =
        params_rank.emplace(std::make_pair(r.problem_class, params), r.job_index);
    if (!pinserted) pit->second = std::min(pit->second, r.job_index);

    Group& g = groups[{r.problem_class, params, r.step, r.solver}];
    g.row.problem_class = r.problem_class;
    g.row.params = params;
    g.row.step = r.step;
    g.row.solver = r.solver;
    if (r.dimension >= 0) g.dimensions.insert(r.dimension);
    if (r.status == "ok") {
      ++g.row.num_ok;
      for (const auto& [key, v] : r.values) g.values[key].push_back(v);
      for (const auto& [key, v] : r.floors) g.floors[key].push_back(v);
    } else {
      (r.status == "failed"    ? g.row.num_failed
       : r.status == "timeout" ? g.row.num_timeout
                               : g.row.num_unconverged) += 1;
      table.not_ok.push_back({r.job_id, r.status, r.error});
    }
    if (const nlohmann::json* h = Find(r.json, "/statistics/hybrid_prior"); h && h->is_object()) {
      bool seen = false;
      for (const SummaryTable::HybridPrior& m : table.hybrid_priors)
        seen |= m.problem_id == r.problem_id && m.step == r.step && m.solver == r.solver;
      if (!seen)
        table.hybrid_priors.push_back({r.problem_id, r.step, r.solver, HybridPriorDescription(*h)});
    }
    if (r.reference_status.is_object() && !r.reference_status.value("certified", false)) {
      const std::string address = r.reference_status.value("address", std::string());
      bool seen = false;
      for (const SummaryTable::MissingReference& m : table.missing_references)
        seen |= m.problem_id == r.problem_id && m.step == r.step && m.address == address;
      if (!seen)
        table.missing_references.push_back(
            {r.problem_id, r.step, address, MissingReferenceReason(r.reference_status)});
    }
  }

  std::set<std::string> present;
  for (auto& [key, g] : groups) {
    if (!g.dimensions.empty()) {
      g.row.dimension = std::to_string(*g.dimensions.begin());
      if (g.dimensions.size() > 1) {
        // Appended piecewise: `"-" + std::to_string(...)` trips GCC 12's
        // false -Wrestrict positive.
        g.row.dimension += '-';
        g.row.dimension += std::to_string(*g.dimensions.rbegin());
      }
    }
    for (const auto& [metric, xs] : g.values) {
      g.row.metrics[metric] = SummarizeValues(xs);
      present.insert(metric);
    }
    for (const auto& [metric, xs] : g.floors) g.row.floors[metric] = SummarizeValues(xs);
    table.rows.push_back(g.row);
  }
  for (const TableMetric& m : TableMetrics())
    if (present.count(m.key)) table.metric_keys.push_back(m.key);

  auto order = [&](const TableRow& r) {
    return std::make_tuple(class_rank[r.problem_class], r.problem_class,
                           params_rank[{r.problem_class, r.params}], r.params, r.step,
                           solver_rank[r.solver], r.solver);
  };
  std::sort(table.rows.begin(), table.rows.end(),
            [&](const TableRow& a, const TableRow& b) { return order(a) < order(b); });
  return table;
}

const TableMetric* FindTableMetric(const std::string& key) {
  for (const TableMetric& m : TableMetrics())
    if (m.key == key) return &m;
  return nullptr;
}

namespace {

const TableMetric& MetricByKey(const std::string& key) {
  const TableMetric* m = FindTableMetric(key);
  NSFG_CHECK(m != nullptr) << "unknown metric " << key;
  return *m;
}

// The dagger of a negative unbiased estimate (the tables' footnote).
const char* NegativeMark(bool latex) { return latex ? "^{\\dagger}" : "†"; }

// A cell: the summary, with "[k]" when only k of the row's ok jobs have the
// metric, and the row's mean noise floor beside it (2 significant digits);
// a negative unbiased estimate (mean or floor) carries NegativeMark, and
// `*negative` is set. `empty` when no job has the metric.
std::string Cell(const TableRow& row, const std::string& key, const std::string& pm,
                 const std::string& empty, bool latex, bool* negative) {
  const auto it = row.metrics.find(key);
  if (it == row.metrics.end()) return empty;
  const TableMetric& m = MetricByKey(key);
  const MetricSummary& s = it->second;
  std::string text = FormatMeanCi(s.mean, s.ci95, pm);
  if (m.unbiased && s.mean < 0) {
    text += NegativeMark(latex);
    *negative = true;
  }
  if (latex) text = "$" + text + "$";
  const auto f = row.floors.find(key);
  if (f != row.floors.end()) {
    std::string floor = FormatSignificant(f->second.mean, 2);
    if (m.unbiased && f->second.mean < 0) {
      floor += NegativeMark(latex);
      *negative = true;
    }
    text += latex ? " (floor $" + floor + "$)" : " (floor " + floor + ")";
  }
  if (s.n != row.num_ok) text += " [" + std::to_string(s.n) + "]";
  return text;
}

// The metric columns of the Markdown and LaTeX tables.
std::vector<std::string> DefaultColumns(const SummaryTable& t) {
  std::vector<std::string> keys;
  for (const std::string& k : t.metric_keys)
    if (MetricByKey(k).in_default_table) keys.push_back(k);
  return keys;
}

constexpr const char* kNegativeNote =
    "negative: an unbiased estimate (MMD², energy distance) of a quantity that is never negative; "
    "below zero it is noise around 0, i.e. the sets are indistinguishable at this sample size";
constexpr const char* kFloorNote =
    "(floor x): the metric between two halves of the reference (its noise floor, averaged over "
    "the row's jobs): a value near its floor is indistinguishable from the reference";

}  // namespace

std::string FormatMarkdown(const SummaryTable& t) {
  std::ostringstream out;
  out << "# Benchmark summary: suite `" << t.suite << "`\n\n"
      << StatusCounts(t) << ". Each cell is the mean ± the 95 % confidence half-width "
      << "(Student t) over a row's ok jobs; a number without ± comes from one job; "
      << "[k]: only k of the ok jobs have the metric; failed, timed-out and unconverged jobs are "
      << "counted, never averaged.\n\n";
  const std::vector<std::string> columns = DefaultColumns(t);
  out << "| class | step | solver | dim | ok | failed | timeout | unconverged |";
  for (const std::string& k : columns) out << " " << MetricByKey(k).markdown << " |";
  out << "\n|---|---|---|---|---|---|---|---|";
  for (std::size_t i = 0; i < columns.size(); ++i) out << "---|";
  out << "\n";
  bool negative = false, floors = false;
  for (const TableRow& r : t.rows) {
    out << "| " << MarkdownCell(ClassLabel(r)) << " | " << StepLabel(r.step) << " | "
        << MarkdownCell(r.solver) << " | " << (r.dimension.empty() ? "-" : r.dimension) << " | "
        << r.num_ok << " | " << r.num_failed << " | " << r.num_timeout << " | " << r.num_unconverged
        << " |";
    for (const std::string& k : columns)
      out << " " << Cell(r, k, " ± ", "-", false, &negative) << " |";
    floors |= !r.floors.empty();
    out << "\n";
  }
  if (floors) out << "\n" << kFloorNote << ".\n";
  if (negative) out << "\n† " << kNegativeNote << ".\n";
  if (columns.size() != t.metric_keys.size())
    out << "\nKSD² (kernel Stein discrepancy, whose scale depends on the problem) is in the CSV "
           "table (`--format csv`) and the records, not here.\n";
  if (!t.missing_references.empty()) {
    out << "\nReference metrics missing:\n\n";
    for (std::size_t i = 0; i < t.missing_references.size(); ++i) {
      const SummaryTable::MissingReference& m = t.missing_references[i];
      out << "[" << i + 1 << "] " << MarkdownCell(ProblemStepLabel(m.problem_id, m.step)) << ": "
          << MarkdownCell(OneLine(m.reason, 240))
          << (m.address.empty() ? "" : " (references/" + m.address.substr(0, 12) + "...)") << "\n";
    }
  }
  if (!t.hybrid_priors.empty()) {
    out << "\nHybrid NSFG prior (log Z includes it; a reference built with the label uses the "
           "same prior):\n\n";
    for (const SummaryTable::HybridPrior& h : t.hybrid_priors)
      out << "- " << MarkdownCell(ProblemStepLabel(h.problem_id, h.step)) << ", "
          << MarkdownCell(h.solver) << ": " << MarkdownCell(h.description) << "\n";
  }
  if (!t.not_ok.empty()) {
    out << "\n## Failed, timed-out and unconverged jobs (" << t.not_ok.size() << ")\n\n"
        << "| job | status | error |\n|---|---|---|\n";
    for (const SummaryTable::NotOk& r : t.not_ok)
      out << "| `" << r.job_id << "` | " << r.status << " | "
          << MarkdownCell(OneLine(r.error.empty() ? "-" : r.error, 160)) << " |\n";
  }
  return out.str();
}

std::string FormatCsv(const SummaryTable& t) {
  std::ostringstream out;
  out << "suite,class,params,step,solver,dimension,num_ok,num_failed,num_timeout,num_unconverged";
  for (const std::string& k : t.metric_keys) {
    out << "," << k << "_n," << k << "_mean," << k << "_ci95";
    if (!MetricByKey(k).floor.empty()) out << "," << k << "_floor_mean";
  }
  out << "\n";
  for (const TableRow& r : t.rows) {
    out << CsvField(t.suite) << "," << CsvField(r.problem_class) << "," << CsvField(r.params) << ","
        << (r.step < 0 ? "" : std::to_string(r.step)) << "," << CsvField(r.solver) << ","
        << r.dimension << "," << r.num_ok << "," << r.num_failed << "," << r.num_timeout << ","
        << r.num_unconverged;
    for (const std::string& k : t.metric_keys) {
      const auto it = r.metrics.find(k);
      const bool has_floor = !MetricByKey(k).floor.empty();
      const auto f = r.floors.find(k);
      const std::string floor =
          !has_floor ? "" : "," + (f == r.floors.end() ? std::string() : CsvNumber(f->second.mean));
      if (it == r.metrics.end()) {
        out << ",0,," << floor;
        continue;
      }
      out << "," << it->second.n << "," << CsvNumber(it->second.mean) << ","
          << (it->second.ci95 ? CsvNumber(*it->second.ci95) : "") << floor;
    }
    out << "\n";
  }
  return out.str();
}

std::string FormatLatex(const SummaryTable& t) {
  std::ostringstream out;
  out << "% Generated by `nsfg table` from suite \"" << t.suite << "\" (" << StatusCounts(t)
      << "); do not edit.\n"
      << "% Needs \\usepackage{booktabs}. Cells: mean $\\pm$ 95 % confidence half-width\n"
      << "% (Student t) over the ok jobs; n = ok jobs / all jobs of the row.\n";
  const std::vector<std::string> columns = DefaultColumns(t);
  out << "\\begin{tabular}{lrlrr";
  for (std::size_t i = 0; i < columns.size(); ++i) out << "r";
  out << "}\n\\toprule\nClass & Step & Solver & Dim. & $n$";
  for (const std::string& k : columns) out << " & " << MetricByKey(k).latex;
  out << " \\\\\n\\midrule\n";
  bool negative = false;
  for (const TableRow& r : t.rows) {
    out << LatexEscape(ClassLabel(r)) << " & " << StepLabel(r.step) << " & "
        << LatexEscape(r.solver) << " & " << (r.dimension.empty() ? "--" : r.dimension) << " & "
        << r.num_ok << "/" << (r.num_ok + r.num_failed + r.num_timeout + r.num_unconverged);
    for (const std::string& k : columns)
      out << " & " << Cell(r, k, " \\pm ", "--", true, &negative);
    out << " \\\\\n";
  }
  out << "\\bottomrule\n\\end{tabular}\n";
  bool floors = false;
  for (const TableRow& r : t.rows) floors |= !r.floors.empty();
  if (floors) out << "% " << kFloorNote << ".\n";
  if (negative) out << "% $^\\dagger$ " << kNegativeNote << ".\n";
  if (columns.size() != t.metric_keys.size())
    out << "% KSD^2 (problem-dependent scale) is in the CSV table and the records.\n";
  for (const SummaryTable::NotOk& r : t.not_ok)
    out << "% " << r.status << ": " << r.job_id << ": " << OneLine(r.error, 160) << "\n";
  for (const SummaryTable::MissingReference& m : t.missing_references)
    out << "% reference metrics missing: " << ProblemStepLabel(m.problem_id, m.step) << ": "
        << OneLine(m.reason, 240) << "\n";
  return out.str();
}

}  // namespace nsfg
