#include "bench/problem_export.h"

#include <cmath>
#include <cstdlib>
#include <map>
#include <sstream>
#include <stdexcept>

#include "problems/factors.h"
#include "problems/factors/point_observation.h"
#include "problems/fg_io.h"
#include "problems/g2o_io.h"
#include "problems/internal/text_parse.h"
#include "problems/random.h"
#include "solvers/tree_split.h"

namespace nsfg {
using nlohmann::json;

const char* ExportFormatName(ExportFormat format) {
  switch (format) {
    case ExportFormat::kFg:
      return "fg";
    case ExportFormat::kG2o:
      return "g2o";
    case ExportFormat::kToro:
      return "toro";
    case ExportFormat::kJson:
      return "json";
  }
  return "?";
}

ExportFormat ParseExportFormat(const std::string& name) {
  for (ExportFormat f :
       {ExportFormat::kFg, ExportFormat::kG2o, ExportFormat::kToro, ExportFormat::kJson})
    if (name == ExportFormatName(f)) return f;
  throw std::invalid_argument("expected fg, g2o, toro or json, got \"" + name + "\"");
}

const char* ExportFormatSuffix(ExportFormat format) {
  switch (format) {
    case ExportFormat::kFg:
      return ".fg";
    case ExportFormat::kG2o:
      return ".g2o";
    case ExportFormat::kToro:
      return ".graph";
    case ExportFormat::kJson:
      return ".json";
  }
  return "";
}

Values InitialValues(const FactorGraph& graph, std::uint64_t seed) {
  const Layout layout(graph.variables());
  Eigen::VectorXd x = Eigen::VectorXd::Zero(layout.dimension());
  try {
    UnreachedPrior unreached;
    unreached.kind = UnreachedPrior::Kind::kBox;
    const NsfgModel model(graph, NsfgTarget::kExact, unreached);
    Rng rng(seed);
    const std::vector<double> v = DeadReckoningPoint(model, graph, &rng);
    NSFG_CHECK(static_cast<int>(v.size()) == layout.dimension()) << "dead-reckoning point size";
    x = Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<long>(v.size()));
  } catch (const std::exception&) {
    // No prior roots the tree: no solver-independent start; zeros.
  }
  return layout.Unflatten(x);
}

namespace {

std::string KeysText(const Factor& f) {
  std::string keys;
  for (const Key& k : f.keys()) keys += (keys.empty() ? "" : ", ") + k;
  return keys;
}

// A .fg token as JSON: a number when it is one, else the string.
json Token(const std::string& t) {
  char* end = nullptr;
  const double v = std::strtod(t.c_str(), &end);
  if (end != t.c_str() && *end == '\0' && std::isfinite(v)) return v;
  return t;
}

json Numbers(const std::vector<std::string>& t, std::size_t from, std::size_t n) {
  json a = json::array();
  for (std::size_t i = from; i < from + n && i < t.size(); ++i) a.push_back(Token(t[i]));
  return a;
}

// n x n row-major numbers as rows.
json Matrix(const std::vector<std::string>& t, std::size_t from, int n) {
  json m = json::array();
  for (int r = 0; r < n; ++r) m.push_back(Numbers(t, from + static_cast<std::size_t>(r * n), n));
  return m;
}

// The named parameters of the classes of docs/FORMATS.md §7.1 (from the .fg
// fields, so exactly the numbers the .fg file holds); null for the others,
// which keep only "fg_fields".
json NamedParams(const std::string& cls, const std::vector<std::string>& t) {
  auto size_is = [&](std::size_t n) { return t.size() == n; };
  if (cls == "UnarySE2ApproximateGaussianPriorFactor" && size_is(14))
    return {{"mean", Numbers(t, 1, 3)}, {t[4], Matrix(t, 5, 3)}};
  if (cls == "SE2RelativeGaussianLikelihoodFactor" && size_is(15))
    return {{"measurement", Numbers(t, 2, 3)}, {t[5], Matrix(t, 6, 3)}};
  if ((cls == "SE2R2RangeGaussianLikelihoodFactor" ||
       cls == "SE2SE2RangeGaussianLikelihoodFactor" || cls == "R2RangeGaussianLikelihoodFactor") &&
      size_is(4))
    return {{"range", Token(t[2])}, {"sigma", Token(t[3])}};
  if ((cls == "R2RelativeGaussianLikelihoodFactor" ||
       cls == "SE2R2RelativeGaussianLikelihoodFactor") &&
      size_is(9))
    return {{"measurement", Numbers(t, 2, 2)}, {t[4], Matrix(t, 5, 2)}};
  if (cls == "UnaryR2GaussianPriorFactor" && size_is(8))
    return {{"mean", Numbers(t, 1, 2)}, {t[3], Matrix(t, 4, 2)}};
  if (cls == "UnaryR2RangeGaussianPriorFactor" && size_is(5))
    return {{"center", Numbers(t, 1, 2)}, {"range", Token(t[3])}, {"sigma", Token(t[4])}};
  if (cls == "SE2BearingLikelihoodFactor" && t.size() >= 4 && t.size() <= 6) {
    json p = {
        {"bearing", Token(t[2])}, {"sigma", Token(t[3])}, {"min_range", 0.1}, {"max_range", 1.0}};
    if (t.size() >= 5) p["min_range"] = Token(t[4]);
    if (t.size() >= 6) p["max_range"] = Token(t[5]);
    return p;
  }
  return nullptr;
}

const char* RoleName(FactorRole role) {
  switch (role) {
    case FactorRole::kUnary:
      return "unary";
    case FactorRole::kBinary:
      return "binary";
    case FactorRole::kNullHypo:
      return "null-hypothesis";
    case FactorRole::kMixture:
      return "mixture";
  }
  return "?";
}

// Refuses (InputError) when any factor fails `holds`, naming every class
// that cannot be written with its count and first factor, and what the
// format holds.
template <typename Holds>
void RequireFactors(const FactorGraph& graph, const std::string& format,
                    const std::string& holds_text, Holds holds) {
  std::vector<std::string> classes;
  std::map<std::string, std::pair<int, std::string>> seen;  // class -> count, first keys
  for (const FactorPtr& f : graph.factors()) {
    if (holds(*f)) continue;
    auto [it, inserted] = seen.emplace(f->TypeName(), std::make_pair(0, KeysText(*f)));
    if (inserted) classes.push_back(f->TypeName());
    ++it->second.first;
  }
  if (classes.empty()) return;
  std::string text;
  for (const std::string& c : classes) {
    const auto& [count, keys] = seen.at(c);
    text += (text.empty() ? "" : "; ") + std::string("factor ") + c + " (" + keys + ")" +
            (count > 1 ? " and " + std::to_string(count - 1) + " more of that class" : "");
  }
  throw InputError(text + " cannot be written to " + format + " (" + holds_text +
                   "); use fg or json, which hold every class");
}

bool G2oHolds(const Factor& f) {
  return dynamic_cast<const SE2BetweenFactor*>(&f) ||
         dynamic_cast<const SE2PointObservationFactor*>(&f) ||
         dynamic_cast<const SE2PriorFactor*>(&f) || dynamic_cast<const R2PriorFactor*>(&f);
}

// TORO holds SE2 poses, EDGE2 and (read back) one anchoring prior.
void CheckToro(const Problem& problem) {
  const FactorGraph& graph = problem.graph;
  const Variable* first_pose = nullptr;
  for (const Variable& v : graph.variables())
    if (!first_pose && v.space == Space::kSE2) first_pose = &v;
  int priors = 0;
  RequireFactors(graph, "TORO",
                 "TORO holds VERTEX2 poses and EDGE2 relative-pose edges; the only prior it can "
                 "carry is the one its readers add: on the first pose, at its value, covariance "
                 "0.1 I",
                 [&](const Factor& f) {
                   if (dynamic_cast<const SE2BetweenFactor*>(&f)) return true;
                   const auto* p = dynamic_cast<const SE2PriorFactor*>(&f);
                   if (!p || !first_pose || p->keys()[0] != first_pose->key ||
                       !problem.ground_truth.Has(first_pose->key))
                     return false;
                   const Eigen::VectorXd value = problem.ground_truth.At(first_pose->key);
                   const Pose2& m = p->mean();
                   const Eigen::Matrix3d c = p->noise().covariance();
                   const bool anchor =
                       value.size() == 3 && value[0] == m.x() && value[1] == m.y() &&
                       WrapAngle(value[2]) == WrapAngle(m.theta()) &&
                       (c - 0.1 * Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() <= 1e-12;
                   return anchor && ++priors == 1;
                 });
  for (const Variable& v : graph.variables())
    if (v.space != Space::kSE2)
      throw InputError("variable " + v.key + " (" + SpaceName(v.space) +
                       ") cannot be written to TORO (TORO holds SE2 poses only; use g2o or json)");
}

// WriteG2o's text in TORO records.
std::string ToroFromG2o(const std::string& g2o) {
  std::istringstream in(g2o);
  std::ostringstream out;
  std::string line;
  while (std::getline(in, line)) {
    const std::vector<std::string> t = internal::Tokenize(line);
    if (t.empty()) continue;
    if (t[0] == "VERTEX_SE2") {
      out << "VERTEX2 " << t[1] << " " << t[2] << " " << t[3] << " " << t[4] << "\n";
    } else if (t[0] == "EDGE_SE2") {
      // g2o: I11 I12 I13 I22 I23 I33 (t[6..11]); TORO: I11 I12 I22 I33 I13 I23.
      out << "EDGE2 " << t[1] << " " << t[2] << " " << t[3] << " " << t[4] << " " << t[5] << " "
          << t[6] << " " << t[7] << " " << t[9] << " " << t[11] << " " << t[8] << " " << t[10]
          << "\n";
    }
    // EDGE_PRIOR_SE2: the checked anchor, which the TORO reader adds back.
  }
  return out.str();
}

}  // namespace

json ProblemJson(const Problem& problem, ExportValues values, int step) {
  const FactorGraph& graph = problem.graph;
  const Layout layout(graph.variables());
  json variables = json::array();
  for (const Variable& v : graph.variables()) {
    json jv = {{"name", v.key},
               {"kind", VariableKindName(v.kind)},
               {"space", SpaceName(v.space)},
               {"dimension", v.dimension()},
               {"value", nullptr}};
    if (problem.ground_truth.Has(v.key)) {
      const Eigen::VectorXd& x = problem.ground_truth.At(v.key);
      jv["value"] = std::vector<double>(x.data(), x.data() + x.size());
    }
    variables.push_back(jv);
  }
  json factors = json::array();
  for (const FactorPtr& f : graph.factors()) {
    const std::string fields = f->FgFields();
    const std::vector<std::string> t = internal::Tokenize(fields);
    json jf = {{"class", f->TypeName()},
               {"variables", f->keys()},
               {"role", RoleName(f->Role())},
               {"normalized", f->IsNormalized()},
               {"params", NamedParams(f->TypeName(), t)},
               {"fg", std::string("Factor ") + f->TypeName() + " " + fields}};
    json raw = json::array();
    for (const std::string& s : t) raw.push_back(Token(s));
    jf["fg_fields"] = raw;
    factors.push_back(jf);
  }
  json meta = problem.metadata;
  return {{"schema", "nsfg.problem/1"},
          {"step", step < 0 ? json(nullptr) : json(step)},
          {"values", values == ExportValues::kTruth ? "truth" : "initial"},
          {"dimension", layout.dimension()},
          {"columns", layout.ColumnNames()},
          {"variables", variables},
          {"factors", factors},
          {"metadata", meta}};
}

std::string ExportProblemText(const Problem& problem, ExportFormat format, ExportValues values,
                              int step) {
  std::ostringstream out;
  switch (format) {
    case ExportFormat::kFg:
      WriteFg(problem, out);
      return out.str();
    case ExportFormat::kG2o:
      RequireFactors(
          problem.graph, "g2o",
          "g2o holds SE2RelativeGaussianLikelihoodFactor, "
          "SE2R2RelativeGaussianLikelihoodFactor, UnarySE2ApproximateGaussianPriorFactor "
          "and UnaryR2GaussianPriorFactor",
          G2oHolds);
      WriteG2o(problem, out);
      return out.str();
    case ExportFormat::kToro:
      CheckToro(problem);
      WriteG2o(problem, out);
      return ToroFromG2o(out.str());
    case ExportFormat::kJson:
      return ProblemJson(problem, values, step).dump(1) + "\n";
  }
  return "";
}

void WriteProblemExport(const Problem& problem, ExportFormat format, ExportValues values, int step,
                        const std::string& path) {
  WriteFileAtomically(path, ExportProblemText(problem, format, values, step));
}

}  // namespace nsfg
