#include "bench/estimate_io.h"

#include <Eigen/Cholesky>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "problems/core.h"
#include "problems/internal/format.h"
#include "problems/internal/text_parse.h"
#include "problems/math.h"
#include "problems/random.h"
#include "results/npy.h"

namespace nsfg::cli {
namespace {

namespace fs = std::filesystem;

// For each layout column, the index of the same-named column in `names`.
// Throws if the sets differ.
std::vector<int> AlignColumns(const std::vector<std::string>& names, const Layout& layout,
                              const std::string& path) {
  const std::vector<std::string> want = layout.ColumnNames();
  std::map<std::string, int> index;
  for (int i = 0; i < static_cast<int>(names.size()); ++i) {
    if (!index.emplace(names[i], i).second)
      throw InputError(path + ": column " + names[i] + " appears twice");
  }
  std::string missing, extra;
  std::vector<int> map;
  for (const std::string& w : want) {
    auto it = index.find(w);
    if (it == index.end()) {
      missing += (missing.empty() ? "" : " ") + w;
    } else {
      map.push_back(it->second);
      index.erase(it);
    }
  }
  for (const auto& [name, i] : index) extra += (extra.empty() ? "" : " ") + name;
  if (!missing.empty() || !extra.empty())
    throw InputError(path + ": its variables do not match the problem's" +
                     (missing.empty() ? "" : "; missing: " + missing) +
                     (extra.empty() ? "" : "; not in the problem: " + extra));
  return map;
}

SampleSet Reorder(const Eigen::MatrixXd& raw, const std::vector<int>& map, const Layout& layout) {
  SampleSet s;
  s.layout = layout;
  s.samples.resize(raw.rows(), layout.dimension());
  for (int j = 0; j < layout.dimension(); ++j) s.samples.col(j) = raw.col(map[j]);
  return s;
}

std::vector<std::string> ColumnsOfVariables(const std::vector<std::string>& variables,
                                            const Layout& layout, const std::string& path) {
  std::vector<std::string> columns;
  for (const std::string& v : variables) {
    const int i = layout.IndexOf(v);
    if (i < 0) throw InputError(path + ": variable " + v + " is not in the problem");
    for (const std::string& c : CoordinateNames(layout.variables()[i].space))
      columns.push_back(v + "." + c);
  }
  return columns;
}

// Samples must be finite (a NaN would reach every metric).
void ExpectFinite(const Eigen::MatrixXd& m, const std::string& path) {
  for (Eigen::Index r = 0; r < m.rows(); ++r)
    for (Eigen::Index c = 0; c < m.cols(); ++c)
      if (!std::isfinite(m(r, c)))
        throw InputError(path + ": row " + std::to_string(r) + ", column " + std::to_string(c) +
                         " is not finite");
}

Eigen::MatrixXd ReadWhitespaceMatrix(const std::string& path, char separator = ' ') {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open the file");
  std::vector<std::vector<double>> rows;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (separator != ' ')
      for (char& c : line)
        if (c == separator) c = ' ';
    const std::vector<std::string> tokens = internal::Tokenize(line);
    if (tokens.empty()) continue;
    std::vector<double> row;
    for (std::size_t k = 0; k < tokens.size(); ++k) {
      double v;
      const std::string err =
          internal::ParseFiniteDouble(tokens[k], "column " + std::to_string(k + 1), &v);
      if (!err.empty()) throw InputError(path + ":" + std::to_string(number) + ": " + err);
      row.push_back(v);
    }
    if (!rows.empty() && row.size() != rows[0].size())
      throw InputError(path + ":" + std::to_string(number) + ": expected " +
                       std::to_string(rows[0].size()) + " numbers, got " +
                       std::to_string(row.size()));
    rows.push_back(std::move(row));
  }
  if (rows.empty()) throw InputError(path + ": no samples");
  Eigen::MatrixXd m(rows.size(), rows[0].size());
  for (std::size_t r = 0; r < rows.size(); ++r)
    for (std::size_t c = 0; c < rows[r].size(); ++c) m(r, c) = rows[r][c];
  return m;
}

Estimate ReadCsv(const std::string& path, const Layout& layout) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open the file");
  std::string header;
  std::getline(in, header);
  for (char& c : header)
    if (c == ',') c = ' ';
  const std::vector<std::string> names = internal::Tokenize(header);
  const std::vector<int> map = AlignColumns(names, layout, path);
  std::vector<std::vector<double>> rows;
  std::string line;
  int number = 1;
  while (std::getline(in, line)) {
    ++number;
    for (char& c : line)
      if (c == ',') c = ' ';
    const std::vector<std::string> tokens = internal::Tokenize(line);
    if (tokens.empty()) continue;
    if (tokens.size() != names.size())
      throw InputError(path + ":" + std::to_string(number) + ": expected " +
                       std::to_string(names.size()) + " numbers, got " +
                       std::to_string(tokens.size()));
    std::vector<double> row(tokens.size());
    for (std::size_t k = 0; k < tokens.size(); ++k) {
      const std::string err = internal::ParseFiniteDouble(tokens[k], names[k], &row[k]);
      if (!err.empty()) throw InputError(path + ":" + std::to_string(number) + ": " + err);
    }
    rows.push_back(std::move(row));
  }
  if (rows.empty()) throw InputError(path + ": no samples");
  Eigen::MatrixXd raw(rows.size(), names.size());
  for (std::size_t r = 0; r < rows.size(); ++r)
    for (std::size_t c = 0; c < names.size(); ++c) raw(r, c) = rows[r][c];
  Estimate e{path, "samples", Reorder(raw, map, layout), std::nullopt, std::nullopt};
  return e;
}

Estimate ReadAuthors(const std::string& path, const std::string& ordering_path,
                     const Layout& layout) {
  std::ifstream order(ordering_path);
  if (!order) throw InputError(ordering_path + ": cannot open the ordering file");
  std::vector<std::string> variables;
  std::string name;
  while (order >> name) variables.push_back(name);
  if (variables.empty()) throw InputError(ordering_path + ": names no variables");
  const std::vector<std::string> columns = ColumnsOfVariables(variables, layout, ordering_path);
  const Eigen::MatrixXd raw = ReadWhitespaceMatrix(path);
  if (raw.cols() != static_cast<long>(columns.size()))
    throw InputError(path + ": has " + std::to_string(raw.cols()) + " columns, but " +
                     ordering_path + " implies " + std::to_string(columns.size()));
  return Estimate{path, "samples", Reorder(raw, AlignColumns(columns, layout, path), layout),
                  std::nullopt, std::nullopt};
}

// A Gaussian whose mean and flat row-major covariance follow `columns`.
GaussianEstimate GaussianFromColumns(const std::vector<std::string>& columns,
                                     const std::vector<double>& mean,
                                     const std::vector<double>& cov, const Layout& layout,
                                     const std::string& path) {
  const std::vector<int> map = AlignColumns(columns, layout, path);
  const int d = static_cast<int>(columns.size());
  if (static_cast<int>(mean.size()) != d || static_cast<int>(cov.size()) != d * d)
    throw InputError(path + ": mean has " + std::to_string(mean.size()) + " and covariance " +
                     std::to_string(cov.size()) + " entries, expected " + std::to_string(d) +
                     " and " + std::to_string(d * d));
  GaussianEstimate g;
  g.mean.resize(d);
  g.covariance.resize(d, d);
  for (int a = 0; a < d; ++a) {
    g.mean[a] = mean[map[a]];
    for (int b = 0; b < d; ++b) g.covariance(a, b) = cov[map[a] * d + map[b]];
  }
  if (!g.mean.allFinite() || !g.covariance.allFinite())
    throw InputError(path + ": mean or covariance has a non-finite entry");
  return g;
}

GaussianEstimate GaussianFromJson(const nlohmann::json& j, const Layout& layout,
                                  const std::string& path) {
  if (!j.contains("variables") || !j.contains("mean") || !j.contains("covariance"))
    throw InputError(path + ": a Gaussian needs \"variables\", \"mean\" and \"covariance\"");
  const std::vector<std::string> columns =
      ColumnsOfVariables(j["variables"].get<std::vector<std::string>>(), layout, path);
  std::vector<double> cov;
  if (!j["covariance"].empty() && j["covariance"][0].is_array()) {
    for (const auto& row : j["covariance"])
      for (double v : row.get<std::vector<double>>()) cov.push_back(v);
  } else {
    cov = j["covariance"].get<std::vector<double>>();
  }
  return GaussianFromColumns(columns, j["mean"].get<std::vector<double>>(), cov, layout, path);
}

Estimate ReadResultDirJson(const std::string& dir, const Layout& layout, const nlohmann::json& j,
                           const std::string& json_path) {
  Estimate e{dir, "samples", std::nullopt, std::nullopt, std::nullopt};
  const std::vector<std::string> columns = j.at("columns").get<std::vector<std::string>>();
  const std::string npy = dir + "/samples.npy";
  if (fs::exists(npy)) {
    const Eigen::MatrixXd raw = ReadNpy(npy);
    ExpectFinite(raw, npy);
    if (raw.cols() != static_cast<long>(columns.size()))
      throw InputError(npy + ": has " + std::to_string(raw.cols()) +
                       " columns, result.json names " + std::to_string(columns.size()));
    if (raw.rows() > 0) e.samples = Reorder(raw, AlignColumns(columns, layout, npy), layout);
  }
  const nlohmann::json& diag = j.value("diagnostics", nlohmann::json::object());
  if (diag.contains("gaussian")) {
    e.gaussian = GaussianFromJson(diag["gaussian"], layout, json_path);
    e.kind = "gaussian";
  } else if (diag.contains("map") && diag.contains("covariance_xyt")) {
    // A map-laplace result: the MAP and its Laplace covariance in (x, y,
    // theta) coordinates over the result's columns.
    e.gaussian =
        GaussianFromColumns(columns, diag["map"].get<std::vector<double>>(),
                            diag["covariance_xyt"].get<std::vector<double>>(), layout, json_path);
    e.kind = "gaussian";
  }
  if (!e.samples && !e.gaussian) throw InputError(dir + ": the result holds no samples");
  return e;
}

Estimate ReadResultDir(const std::string& dir, const Layout& layout) {
  const std::string json_path = dir + "/result.json";
  std::ifstream in(json_path);
  if (!in) throw InputError(dir + ": not a result directory (no result.json)");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(json_path + ": not valid JSON: " + e.what());
  }
  // A field of the wrong type or a missing one ("columns") is bad input,
  // named by the file, not a nlohmann exception.
  try {
    return ReadResultDirJson(dir, layout, j, json_path);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(json_path + ": unexpected content: " + e.what());
  }
}

std::string Join(const std::vector<std::string>& names) {
  std::string s;
  for (const std::string& n : names) s += (s.empty() ? "" : " ") + n;
  return s;
}

// Splits "X12" into ("X", "12"); false if the name has no digit suffix or
// no prefix.
bool SplitIndexedName(const std::string& name, std::string* prefix, std::string* digits) {
  std::size_t i = name.size();
  while (i > 0 && std::isdigit(static_cast<unsigned char>(name[i - 1]))) --i;
  if (i == name.size() || i == 0) return false;
  *prefix = name.substr(0, i);
  *digits = name.substr(i);
  return true;
}

std::string Location(const std::string& path, int line) {
  return path + ":" + std::to_string(line) + ": ";
}

}  // namespace

Estimate ReadTumEstimate(const std::string& path, const std::string& landmarks_path,
                         const Layout& layout, const std::string& prefix_option) {
  std::vector<std::string> poses, landmarks, others;
  for (const Variable& v : layout.variables()) {
    if (v.space == Space::kSE2) {
      poses.push_back(v.key);
    } else if (v.space == Space::kR2) {
      landmarks.push_back(v.key);
    } else {
      others.push_back(v.key);
    }
  }
  if (!others.empty())
    throw InputError(path +
                     ": a TUM trajectory covers SE2 and R2 variables only; the step also "
                     "has " +
                     Join(others));
  std::string prefix = prefix_option;
  if (prefix.empty()) {
    std::set<std::string> prefixes;
    for (const std::string& p : poses) {
      std::string pre, digits;
      if (SplitIndexedName(p, &pre, &digits)) prefixes.insert(pre);
    }
    if (prefixes.size() > 1) {
      std::vector<std::string> list(prefixes.begin(), prefixes.end());
      throw InputError(path + ": the step's poses have several name prefixes (" + Join(list) +
                       "); pass --tum-prefix (one trajectory per file)");
    }
    if (!prefixes.empty()) prefix = *prefixes.begin();
  }

  Eigen::VectorXd point = Eigen::VectorXd::Constant(layout.dimension(), std::nan(""));
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open the file");
  static const char* const kFields[] = {"timestamp", "tx", "ty", "tz", "qx", "qy", "qz", "qw"};
  std::map<long long, int> seen;  // timestamp -> line
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    const std::vector<std::string> tokens = internal::Tokenize(line);
    if (tokens.empty() || tokens[0][0] == '#') continue;
    const std::string at = Location(path, number);
    if (tokens.size() != 8)
      throw InputError(at + "expected 8 fields (timestamp tx ty tz qx qy qz qw), got " +
                       std::to_string(tokens.size()));
    double f[8];
    for (int k = 0; k < 8; ++k) {
      const std::string err = internal::ParseFiniteDouble(tokens[k], kFields[k], &f[k]);
      if (!err.empty()) throw InputError(at + err);
    }
    const double rounded = std::round(f[0]);
    if (f[0] < 0.0 || std::abs(f[0] - rounded) > 1e-6 || rounded > 1e15)
      throw InputError(at + "timestamp " + tokens[0] +
                       " is not a pose index (expected an integer k for pose " + prefix + "k)");
    const long long stamp = static_cast<long long>(rounded);
    if (auto [it, fresh] = seen.emplace(stamp, number); !fresh)
      throw InputError(at + "duplicate timestamp " + std::to_string(stamp) + " (first on line " +
                       std::to_string(it->second) + ")");
    if (std::abs(f[3]) > kTumTolerance || std::abs(f[4]) > kTumTolerance ||
        std::abs(f[5]) > kTumTolerance)
      throw InputError(at + "not planar: tz, qx and qy must be 0 (tolerance 1e-4), got " +
                       tokens[3] + " " + tokens[4] + " " + tokens[5]);
    const double norm = std::sqrt(f[4] * f[4] + f[5] * f[5] + f[6] * f[6] + f[7] * f[7]);
    if (std::abs(norm - 1.0) > kTumTolerance)
      throw InputError(at + "the quaternion's norm is " + internal::FormatDouble(norm) +
                       ", not 1 (tolerance 1e-4)");
    const std::string key = prefix + std::to_string(stamp);
    const int index = layout.IndexOf(key);
    if (index < 0 || layout.variables()[index].space != Space::kSE2)
      throw InputError(at + "timestamp " + std::to_string(stamp) + ": the step has no pose " + key);
    const int o = layout.Offset(index);
    point[o] = f[1];
    point[o + 1] = f[2];
    // Yaw of a unit quaternion (ZYX Euler angles).
    point[o + 2] = WrapAngle(
        std::atan2(2.0 * (f[7] * f[6] + f[4] * f[5]), 1.0 - 2.0 * (f[5] * f[5] + f[6] * f[6])));
  }
  std::vector<std::string> missing;
  for (const std::string& p : poses)
    if (std::isnan(point[layout.OffsetOf(p)])) missing.push_back(p);
  if (!missing.empty())
    throw InputError(path + ": no line for the step's poses " + Join(missing) +
                     " (timestamp k is pose " + prefix + "k)");

  if (!landmarks.empty() && landmarks_path.empty())
    throw InputError(path + ": the step has R2 variables (" + Join(landmarks) +
                     "); pass their estimates with --landmarks FILE (CSV name,x,y)");
  if (!landmarks_path.empty()) {
    std::ifstream lm(landmarks_path);
    if (!lm) throw InputError(landmarks_path + ": cannot open the file");
    std::map<std::string, int> rows;
    number = 0;
    bool header = false;
    while (std::getline(lm, line)) {
      ++number;
      for (char& c : line)
        if (c == ',') c = ' ';
      const std::vector<std::string> tokens = internal::Tokenize(line);
      if (tokens.empty() || tokens[0][0] == '#') continue;
      const std::string at = Location(landmarks_path, number);
      if (!header) {
        if (tokens != std::vector<std::string>{"name", "x", "y"})
          throw InputError(at + "expected the header name,x,y, got " + Join(tokens));
        header = true;
        continue;
      }
      if (tokens.size() != 3)
        throw InputError(at + "expected 3 fields (name,x,y), got " + std::to_string(tokens.size()));
      const std::string& name = tokens[0];
      if (auto [it, fresh] = rows.emplace(name, number); !fresh)
        throw InputError(at + "duplicate landmark " + name + " (first on line " +
                         std::to_string(it->second) + ")");
      const int index = layout.IndexOf(name);
      if (index < 0 || layout.variables()[index].space != Space::kR2)
        throw InputError(at + name + " is not an R2 variable of the step");
      const int o = layout.Offset(index);
      for (int k = 0; k < 2; ++k) {
        const std::string err =
            internal::ParseFiniteDouble(tokens[k + 1], k == 0 ? "x" : "y", &point[o + k]);
        if (!err.empty()) throw InputError(at + err);
      }
    }
    if (!header) throw InputError(landmarks_path + ": empty file (expected the header name,x,y)");
    missing.clear();
    for (const std::string& l : landmarks)
      if (!rows.count(l)) missing.push_back(l);
    if (!missing.empty())
      throw InputError(landmarks_path + ": no row for the step's landmarks " + Join(missing));
  }
  return Estimate{path, "point", std::nullopt, std::nullopt, point};
}

Estimate ReadG2oEstimate(const std::string& path, const Layout& layout) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open the file");
  const int d = layout.dimension();
  Eigen::VectorXd point = Eigen::VectorXd::Zero(d);
  Eigen::MatrixXd cov = Eigen::MatrixXd::Zero(d, d);
  std::map<std::string, int> vertex_line, covariance_line;
  std::string text;
  int number = 0;
  while (std::getline(in, text)) {
    ++number;
    if (!text.empty() && text.back() == '\r') text.pop_back();
    const std::vector<std::string> t = internal::Tokenize(text);
    if (t.empty() || t[0][0] == '#') continue;
    const std::string at = path + ":" + std::to_string(number) + ": ";
    const std::string& tag = t[0];
    if (tag.rfind("EDGE", 0) == 0 && tag.find("SE3") == std::string::npos) continue;
    if (tag == "FIX" || tag == "EQUIV") continue;
    if (tag.find("SE3") != std::string::npos || tag.find("XYZ") != std::string::npos)
      throw InputError(at + "3-D record " + tag + " is not supported (nsfg is planar)");
    const bool pose = tag == "VERTEX_SE2" || tag == "VERTEX2" || tag == "COVARIANCE_SE2";
    const bool vertex = tag == "VERTEX_SE2" || tag == "VERTEX2" || tag == "VERTEX_XY";
    if (!pose && tag != "VERTEX_XY" && tag != "COVARIANCE_XY")
      throw InputError(at + "unknown record type \"" + tag +
                       "\" in a g2o estimate (expected VERTEX_SE2, VERTEX2, VERTEX_XY, "
                       "COVARIANCE_SE2, COVARIANCE_XY, or EDGE_*/EDGE2/FIX/EQUIV records, "
                       "which are skipped)");
    const int n = pose ? 3 : 2;
    const std::size_t fields = vertex ? 2 + n : 2 + n * (n + 1) / 2;
    if (t.size() != fields)
      throw InputError(at + tag + " needs " + std::to_string(fields - 1) + " fields, got " +
                       std::to_string(t.size() - 1));
    long id = -1;
    {
      char* end = nullptr;
      id = std::strtol(t[1].c_str(), &end, 10);
      if (*end != '\0' || end == t[1].c_str() || id < 0)
        throw InputError(at + "expected a vertex id >= 0, got \"" + t[1] + "\"");
    }
    const std::string key = std::string(pose ? "X" : "L") + std::to_string(id);
    if (!layout.Has(key))
      throw InputError(at + tag + " " + t[1] + " is " + key +
                       ", which is not a variable of the step");
    const int o = layout.OffsetOf(key);
    const Variable& var = layout.variables()[layout.IndexOf(key)];
    if (var.dimension() != n)
      throw InputError(at + tag + " " + t[1] + ": " + key + " is " + SpaceName(var.space));
    std::vector<double> v;
    for (std::size_t k = 2; k < t.size(); ++k) {
      double x = 0;
      const std::string err = internal::ParseFiniteDouble(t[k], "a value", &x);
      if (!err.empty()) throw InputError(at + err);
      v.push_back(x);
    }
    auto& lines = vertex ? vertex_line : covariance_line;
    auto [it, inserted] = lines.emplace(key, number);
    if (!inserted)
      throw InputError(at + "a second " + (vertex ? "vertex" : "covariance") + " for " + key +
                       " (first on line " + std::to_string(it->second) + ")");
    if (vertex) {
      for (int k = 0; k < n; ++k) point[o + k] = v[k];
      if (n == 3) point[o + 2] = WrapAngle(point[o + 2]);
    } else {
      Eigen::MatrixXd c(n, n);
      int k = 0;
      for (int r = 0; r < n; ++r)
        for (int s = r; s < n; ++s) c(r, s) = c(s, r) = v[k++];
      Eigen::LLT<Eigen::MatrixXd> llt(c);
      if (llt.info() != Eigen::Success)
        throw InputError(at + tag + " " + t[1] + ": the covariance is not positive definite");
      cov.block(o, o, n, n) = c;
    }
  }
  if (in.bad()) throw InputError(path + ": read error");
  std::vector<std::string> missing;
  for (const Variable& v : layout.variables())
    if (!vertex_line.count(v.key)) missing.push_back(v.key);
  if (!missing.empty())
    throw InputError(path + ": no vertex for the step's variables " + Join(missing) +
                     " (poses are VERTEX_SE2/VERTEX2 id -> X<id>, points VERTEX_XY id -> L<id>)");
  if (covariance_line.empty()) return Estimate{path, "point", std::nullopt, std::nullopt, point};
  missing.clear();
  for (const Variable& v : layout.variables())
    if (!covariance_line.count(v.key)) missing.push_back(v.key);
  if (!missing.empty())
    throw InputError(path + ": COVARIANCE_* records for some vertices but not for " +
                     Join(missing) + " (give one for every vertex, or none for a point estimate)");
  return Estimate{path, "gaussian", std::nullopt, GaussianEstimate{point, cov}, std::nullopt};
}

Eigen::MatrixXd DrawGaussian(const GaussianEstimate& g, const Layout& layout, int n,
                             std::uint64_t seed) {
  Rng rng(seed, 11);
  const int d = layout.dimension();
  Eigen::LLT<Eigen::MatrixXd> llt(g.covariance);
  if (llt.info() != Eigen::Success)
    throw InputError("the candidate covariance is not positive definite");
  const Eigen::MatrixXd l = llt.matrixL();
  Eigen::MatrixXd out(n, d);
  Eigen::VectorXd z(d);
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < d; ++k) z[k] = rng.Normal();
    Eigen::VectorXd x = g.mean + l * z;
    for (int k = 0; k < d; ++k)
      if (layout.IsCircularCoordinate(k)) x[k] = WrapAngle(x[k]);
    out.row(i) = x;
  }
  return out;
}

Estimate ReadEstimate(const std::string& path, const Layout& layout) {
  if (fs::is_directory(path)) return ReadResultDir(path, layout);
  const std::string ext = fs::path(path).extension().string();
  if (ext == ".csv") return ReadCsv(path, layout);
  if (ext == ".g2o") return ReadG2oEstimate(path, layout);
  if (ext == ".json") {
    std::ifstream in(path);
    if (!in) throw InputError(path + ": cannot open the file");
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(in);
    } catch (const nlohmann::json::exception& e) {
      throw InputError(path + ": not valid JSON: " + e.what());
    }
    try {
      return Estimate{path, "gaussian", std::nullopt, GaussianFromJson(j, layout, path),
                      std::nullopt};
    } catch (const nlohmann::json::exception& e) {
      throw InputError(path + ": unexpected content: " + e.what());
    }
  }
  if (ext == ".npy") {
    const std::string dir = fs::path(path).parent_path().string();
    if (!fs::exists((dir.empty() ? "." : dir) + "/result.json"))
      throw InputError(path +
                       ": a .npy file has no column names; pass its result directory "
                       "(with result.json) or a CSV with a header");
    return ReadResultDir(dir.empty() ? "." : dir, layout);
  }
  // The authors' pair: FILE[.sample] + FILE_ordering.
  std::string stem = path;
  if (ext == ".sample") stem = path.substr(0, path.size() - ext.size());
  if (fs::exists(stem + "_ordering")) return ReadAuthors(path, stem + "_ordering", layout);
  if (!fs::exists(path)) throw InputError(path + ": no such file or directory");
  // By content: a g2o file with another suffix (many back ends write .txt).
  {
    std::ifstream in(path);
    std::string text;
    while (std::getline(in, text)) {
      const std::vector<std::string> t = internal::Tokenize(text);
      if (t.empty() || t[0][0] == '#') continue;
      if (t[0].rfind("VERTEX", 0) == 0 || t[0].rfind("EDGE", 0) == 0)
        return ReadG2oEstimate(path, layout);
      break;
    }
  }
  throw InputError(path +
                   ": unknown estimate format (expected a result directory, .csv, "
                   ".npy, .json, .g2o (or a file of VERTEX_* records), or the authors' "
                   "FILE + FILE_ordering pair)");
}

}  // namespace nsfg::cli
