#include "problems/g2o_io.h"

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <system_error>
#include <unordered_map>
#include <vector>

#include "problems/factors.h"
#include "problems/fg_io.h"
#include "problems/internal/format.h"
#include "problems/internal/text_parse.h"
#include "problems/factors/point_observation.h"

namespace nsfg {
namespace {

using internal::FormatDouble;

// One tokenised record and the helpers that report errors against it.
class Record : public internal::TokenLine {
 public:
  using TokenLine::TokenLine;

  const std::string& tag() const { return (*this)[0]; }

  // Requires exactly n fields after the tag.
  void ExpectFields(int n, const std::string& usage) const {
    if (size() - 1 != n)
      Fail(tag() + " needs " + std::to_string(n) + " fields (" + usage + "), got " +
           std::to_string(size() - 1));
  }

  // A vertex id: a non-negative decimal integer.
  long Id(int i, const std::string& field) const {
    if (i >= size()) Fail("missing " + field);
    const std::string& t = (*this)[i];
    long value = -1;
    auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), value);
    if (ec != std::errc() || ptr != t.data() + t.size() || value < 0)
      Fail("expected a vertex id (a non-negative integer) for " + field + ", got \"" + t + "\"");
    return value;
  }

  // The symmetric N x N matrix whose upper triangle is listed from token
  // `first` on, entry k being (order[k][0], order[k][1]).
  template <int N>
  Eigen::Matrix<double, N, N> Information(int first, const int (*order)[2],
                                          const char* const* names) const {
    Eigen::Matrix<double, N, N> m;
    for (int k = 0; k < N * (N + 1) / 2; ++k) {
      const double v = Number(first + k, names[k]);
      m(order[k][0], order[k][1]) = v;
      m(order[k][1], order[k][0]) = v;
    }
    return m;
  }
};

// Upper-triangle orders: g2o lists row by row, TORO's EDGE2 lists
// I11 I12 I22 I33 I13 I23.
constexpr int kG2oOrder3[6][2] = {{0, 0}, {0, 1}, {0, 2}, {1, 1}, {1, 2}, {2, 2}};
constexpr const char* kG2oNames3[6] = {"I11", "I12", "I13", "I22", "I23", "I33"};
constexpr int kToroOrder3[6][2] = {{0, 0}, {0, 1}, {1, 1}, {2, 2}, {0, 2}, {1, 2}};
constexpr const char* kToroNames3[6] = {"I11", "I12", "I22", "I33", "I13", "I23"};
constexpr int kG2oOrder2[3][2] = {{0, 0}, {0, 1}, {1, 1}};
constexpr const char* kG2oNames2[3] = {"I11", "I12", "I22"};

// Sigma = I^-1 for a symmetric positive definite I; false otherwise.
template <int N>
bool InvertSpd(const Eigen::Matrix<double, N, N>& m, Eigen::Matrix<double, N, N>* inverse) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, N, N>> eig(m);
  if (eig.info() != Eigen::Success || !(eig.eigenvalues().minCoeff() > 0.0)) return false;
  const Eigen::Matrix<double, N, N> inv = m.inverse();
  *inverse = 0.5 * (inv + inv.transpose());
  return inverse->allFinite();
}

template <int N>
Eigen::Matrix<double, N, N> CovarianceFromInformation(const Record& r,
                                                      const Eigen::Matrix<double, N, N>& info) {
  Eigen::Matrix<double, N, N> cov;
  if (!InvertSpd<N>(info, &cov)) r.Fail("information matrix is not positive definite");
  return cov;
}

enum class VertexType { kPose, kPoint };

struct Vertex {
  long id;
  VertexType type;
  Eigen::VectorXd value;
  std::string tag;
  int line;
};

enum class EdgeType { kBetween, kPointObservation, kPosePrior, kPointPrior };

struct Edge {
  EdgeType type;
  std::string tag;
  int line;
  long id1;
  long id2;  // -1 for priors
  Eigen::VectorXd measured;
  Eigen::MatrixXd covariance;
};

struct Fix {
  long id;
  int line;
};

Key VertexKey(VertexType type, long id) {
  // (Appending instead of "X" + to_string(id) avoids GCC 12's false
  // -Wrestrict warning on literal + std::string.)
  Key key(1, type == VertexType::kPose ? 'X' : 'L');
  key += std::to_string(id);
  return key;
}

using internal::Tokenize;

bool Is3dTag(const std::string& tag) {
  return tag.find("SE3") != std::string::npos || tag.find("XYZ") != std::string::npos ||
         tag.find("QUAT") != std::string::npos || tag == "VERTEX3" || tag == "EDGE3";
}

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

bool EndsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// The parsed file, before it is turned into a graph.
struct ParsedFile {
  std::vector<Vertex> vertices;
  std::unordered_map<long, int> vertex_index;
  std::vector<Edge> edges;
  std::vector<Fix> fixes;
  int records = 0;
};

void AddVertex(const Record& r, ParsedFile* file, VertexType type) {
  Vertex v;
  v.type = type;
  v.tag = r.tag();
  v.line = r.line();
  if (type == VertexType::kPose) {
    r.ExpectFields(4, "id x y theta");
    v.id = r.Id(1, "id");
    v.value = Eigen::Vector3d(r.Number(2, "x"), r.Number(3, "y"), r.Number(4, "theta"));
  } else {
    r.ExpectFields(3, "id x y");
    v.id = r.Id(1, "id");
    v.value = Eigen::Vector2d(r.Number(2, "x"), r.Number(3, "y"));
  }
  auto [it, inserted] = file->vertex_index.emplace(v.id, static_cast<int>(file->vertices.size()));
  if (!inserted)
    r.Fail("duplicate vertex id " + std::to_string(v.id) + " (first defined on line " +
           std::to_string(file->vertices[it->second].line) + ")");
  file->vertices.push_back(std::move(v));
}

void ParseG2oRecord(const Record& r, ParsedFile* file) {
  const std::string& tag = r.tag();
  if (tag == "VERTEX_SE2") return AddVertex(r, file, VertexType::kPose);
  if (tag == "VERTEX_XY") return AddVertex(r, file, VertexType::kPoint);
  Edge e;
  e.tag = tag;
  e.line = r.line();
  e.id2 = -1;
  if (tag == "EDGE_SE2") {
    r.ExpectFields(11, "id1 id2 dx dy dtheta I11 I12 I13 I22 I23 I33");
    e.type = EdgeType::kBetween;
    e.id1 = r.Id(1, "id1");
    e.id2 = r.Id(2, "id2");
    e.measured = Eigen::Vector3d(r.Number(3, "dx"), r.Number(4, "dy"), r.Number(5, "dtheta"));
    e.covariance = CovarianceFromInformation<3>(r, r.Information<3>(6, kG2oOrder3, kG2oNames3));
  } else if (tag == "EDGE_SE2_XY") {
    r.ExpectFields(7, "id1 id2 dx dy I11 I12 I22");
    e.type = EdgeType::kPointObservation;
    e.id1 = r.Id(1, "id1");
    e.id2 = r.Id(2, "id2");
    e.measured = Eigen::Vector2d(r.Number(3, "dx"), r.Number(4, "dy"));
    e.covariance = CovarianceFromInformation<2>(r, r.Information<2>(5, kG2oOrder2, kG2oNames2));
  } else if (tag == "EDGE_PRIOR_SE2") {
    r.ExpectFields(10, "id x y theta I11 I12 I13 I22 I23 I33");
    e.type = EdgeType::kPosePrior;
    e.id1 = r.Id(1, "id");
    e.measured = Eigen::Vector3d(r.Number(2, "x"), r.Number(3, "y"), r.Number(4, "theta"));
    e.covariance = CovarianceFromInformation<3>(r, r.Information<3>(5, kG2oOrder3, kG2oNames3));
  } else if (tag == "EDGE_PRIOR_XY") {
    r.ExpectFields(6, "id x y I11 I12 I22");
    e.type = EdgeType::kPointPrior;
    e.id1 = r.Id(1, "id");
    e.measured = Eigen::Vector2d(r.Number(2, "x"), r.Number(3, "y"));
    e.covariance = CovarianceFromInformation<2>(r, r.Information<2>(4, kG2oOrder2, kG2oNames2));
  } else if (tag == "FIX") {
    if (r.size() < 2) r.Fail("FIX needs at least 1 vertex id");
    for (int i = 1; i < r.size(); ++i) file->fixes.push_back({r.Id(i, "id"), r.line()});
    return;
  } else if (Is3dTag(tag)) {
    r.Fail("3-D record " + tag + " is not supported (nsfg is planar)");
  } else if (tag == "VERTEX2" || tag == "EDGE2") {
    r.Fail("unknown g2o record type \"" + tag +
           "\" (a TORO record: read the file as TORO, suffix .graph)");
  } else {
    r.Fail("unknown g2o record type \"" + tag +
           "\" (supported: VERTEX_SE2, VERTEX_XY, EDGE_SE2, EDGE_SE2_XY, EDGE_PRIOR_SE2, "
           "EDGE_PRIOR_XY, FIX)");
  }
  file->edges.push_back(std::move(e));
}

void ParseToroRecord(const Record& r, ParsedFile* file) {
  const std::string& tag = r.tag();
  if (tag == "VERTEX2") return AddVertex(r, file, VertexType::kPose);
  if (tag == "EDGE2") {
    r.ExpectFields(11, "id1 id2 dx dy dtheta I11 I12 I22 I33 I13 I23");
    Edge e;
    e.tag = tag;
    e.line = r.line();
    e.type = EdgeType::kBetween;
    e.id1 = r.Id(1, "id1");
    e.id2 = r.Id(2, "id2");
    e.measured = Eigen::Vector3d(r.Number(3, "dx"), r.Number(4, "dy"), r.Number(5, "dtheta"));
    e.covariance = CovarianceFromInformation<3>(r, r.Information<3>(6, kToroOrder3, kToroNames3));
    file->edges.push_back(std::move(e));
    return;
  }
  if (Is3dTag(tag)) r.Fail("3-D record " + tag + " is not supported (nsfg is planar)");
  if (tag.rfind("VERTEX_", 0) == 0 || tag.rfind("EDGE_", 0) == 0 || tag == "FIX")
    r.Fail("unknown TORO record type \"" + tag +
           "\" (a g2o record: read the file as g2o, suffix .g2o)");
  r.Fail("unknown TORO record type \"" + tag + "\" (supported: VERTEX2, EDGE2)");
}

[[noreturn]] void FailAt(const std::string& path, int line, const std::string& message) {
  throw InputError(path + ":" + std::to_string(line) + ": " + message);
}

// Builds a factor, reporting construction errors against the record's line.
template <typename Make>
FactorPtr BuildAt(const std::string& path, int line, Make make) {
  try {
    return make();
  } catch (const InputError& e) {
    FailAt(path, line, e.what());
  }
}

const char* VertexTagFor(VertexType type, G2oFormat format) {
  if (format == G2oFormat::kToro) return "VERTEX2";
  return type == VertexType::kPose ? "VERTEX_SE2" : "VERTEX_XY";
}

Problem BuildProblem(const ParsedFile& file, const std::string& path, G2oFormat format,
                     const G2oOptions& options) {
  // The key of the vertex `id` that edge `e` references, which must exist and
  // be of `type`.
  auto key = [&](const Edge& e, long id, VertexType type) {
    auto it = file.vertex_index.find(id);
    if (it == file.vertex_index.end())
      FailAt(path, e.line, e.tag + " refers to unknown vertex " + std::to_string(id));
    const Vertex& v = file.vertices[it->second];
    if (v.type != type)
      FailAt(path, e.line,
             e.tag + " needs vertex " + std::to_string(id) + " to be a " +
                 VertexTagFor(type, format) + ", but it is a " + v.tag + " (line " +
                 std::to_string(v.line) + ")");
    return VertexKey(type, id);
  };

  Problem problem;
  for (const Vertex& v : file.vertices) {
    Variable var;
    var.key = VertexKey(v.type, v.id);
    var.kind = v.type == VertexType::kPose ? VariableKind::kPose : VariableKind::kLandmark;
    var.space = v.type == VertexType::kPose ? Space::kSE2 : Space::kR2;
    problem.graph.AddVariable(var);
    problem.ground_truth.Set(var.key, v.value);
  }

  // Anchoring priors.
  std::vector<const Vertex*> anchors;
  for (const Fix& f : file.fixes) {
    auto it = file.vertex_index.find(f.id);
    if (it == file.vertex_index.end())
      FailAt(path, f.line, "FIX refers to unknown vertex " + std::to_string(f.id));
    const Vertex* v = &file.vertices[it->second];
    if (std::find(anchors.begin(), anchors.end(), v) == anchors.end()) anchors.push_back(v);
  }
  const bool has_prior_edges = std::any_of(file.edges.begin(), file.edges.end(), [](const Edge& e) {
    return e.type == EdgeType::kPosePrior || e.type == EdgeType::kPointPrior;
  });
  if (anchors.empty() && !has_prior_edges && !file.vertices.empty()) {
    auto first_pose = std::find_if(file.vertices.begin(), file.vertices.end(),
                                   [](const Vertex& v) { return v.type == VertexType::kPose; });
    anchors.push_back(first_pose != file.vertices.end() ? &*first_pose : &file.vertices.front());
  }
  if (options.add_anchor_prior) {
    const double s = options.prior_cov_scale;
    for (const Vertex* v : anchors) {
      const Key key = VertexKey(v->type, v->id);
      if (v->type == VertexType::kPose) {
        problem.graph.AddFactor(std::make_shared<SE2PriorFactor>(
            key, Eigen::Vector3d(v->value), "covariance", s * Eigen::Matrix3d::Identity()));
      } else {
        problem.graph.AddFactor(std::make_shared<R2PriorFactor>(
            key, Eigen::Vector2d(v->value), "covariance", s * Eigen::Matrix2d::Identity()));
      }
    }
  }

  constexpr VertexType kPose = VertexType::kPose, kPoint = VertexType::kPoint;
  for (const Edge& e : file.edges) {
    if (e.id1 == e.id2)
      FailAt(path, e.line, e.tag + " connects vertex " + std::to_string(e.id1) + " to itself");
    FactorPtr factor;
    switch (e.type) {
      case EdgeType::kBetween: {
        const Key k1 = key(e, e.id1, kPose), k2 = key(e, e.id2, kPose);
        factor = BuildAt(path, e.line, [&] {
          return std::make_shared<SE2BetweenFactor>(k1, k2, Eigen::Vector3d(e.measured),
                                                    Eigen::Matrix3d(e.covariance));
        });
        break;
      }
      case EdgeType::kPointObservation: {
        const Key k1 = key(e, e.id1, kPose), k2 = key(e, e.id2, kPoint);
        factor = BuildAt(path, e.line, [&] {
          return std::make_shared<SE2PointObservationFactor>(k1, k2, Eigen::Vector2d(e.measured),
                                                             Eigen::Matrix2d(e.covariance));
        });
        break;
      }
      case EdgeType::kPosePrior: {
        const Key k = key(e, e.id1, kPose);
        factor = BuildAt(path, e.line, [&] {
          return std::make_shared<SE2PriorFactor>(k, Eigen::Vector3d(e.measured), "covariance",
                                                  Eigen::Matrix3d(e.covariance));
        });
        break;
      }
      case EdgeType::kPointPrior: {
        const Key k = key(e, e.id1, kPoint);
        factor = BuildAt(path, e.line, [&] {
          return std::make_shared<R2PriorFactor>(k, Eigen::Vector2d(e.measured), "covariance",
                                                 Eigen::Matrix2d(e.covariance));
        });
        break;
      }
    }
    problem.graph.AddFactor(std::move(factor));
  }

  problem.metadata = nlohmann::json::object();
  problem.metadata["source"] = path;
  problem.metadata["format"] = format == G2oFormat::kToro ? "toro" : "g2o";
  return problem;
}

// --- writer ------------------------------------------------------------------

// The id of key "<prefix><id>" in canonical decimal form, or -1.
long CanonicalId(const Key& key, char prefix) {
  if (key.size() < 2 || key[0] != prefix) return -1;
  long id = -1;
  auto [ptr, ec] = std::from_chars(key.data() + 1, key.data() + key.size(), id);
  if (ec != std::errc() || ptr != key.data() + key.size() || id < 0) return -1;
  if (key != std::string(1, prefix) + std::to_string(id)) return -1;
  return id;
}

template <int N>
std::string UpperTriangle(const Eigen::Matrix<double, N, N>& covariance) {
  Eigen::Matrix<double, N, N> info;
  NSFG_CHECK(InvertSpd<N>(covariance, &info)) << "a factor's covariance is not invertible";
  std::string out;
  for (int r = 0; r < N; ++r)
    for (int c = r; c < N; ++c) {
      out += ' ';
      out += FormatDouble(info(r, c));
    }
  return out;
}

}  // namespace

const char* G2oFormatName(G2oFormat format) {
  switch (format) {
    case G2oFormat::kAuto:
      return "auto";
    case G2oFormat::kG2o:
      return "g2o";
    case G2oFormat::kToro:
      return "toro";
  }
  return "?";
}

G2oFormat G2oFormatFromPath(const std::string& path) {
  const std::string p = Lower(path);
  if (EndsWith(p, ".g2o")) return G2oFormat::kG2o;
  if (EndsWith(p, ".graph")) return G2oFormat::kToro;
  return G2oFormat::kAuto;
}

void G2oOptions::Validate() const {
  if (!(std::isfinite(prior_cov_scale) && prior_cov_scale > 0.0))
    throw std::invalid_argument("G2oOptions::prior_cov_scale must be positive and finite, got " +
                                FormatDouble(prior_cov_scale));
  if (format != G2oFormat::kAuto && format != G2oFormat::kG2o && format != G2oFormat::kToro)
    throw std::invalid_argument("G2oOptions::format is not a G2oFormat value");
}

Problem ReadG2o(std::istream& in, const std::string& path, G2oFormat format,
                const G2oOptions& options) {
  options.Validate();
  if (format == G2oFormat::kAuto) format = options.format;
  if (format == G2oFormat::kAuto) format = G2oFormatFromPath(path);
  if (format == G2oFormat::kAuto)
    throw InputError(path +
                     ": cannot tell g2o from TORO by the file name (expected the suffix .g2o "
                     "or .graph); set the format explicitly");
  ParsedFile file;
  std::string text;
  int number = 0;
  while (std::getline(in, text)) {
    ++number;
    if (!text.empty() && text.back() == '\r') text.pop_back();
    std::vector<std::string> tokens = Tokenize(text);
    if (tokens.empty() || tokens[0][0] == '#') continue;
    const Record record(path, number, std::move(tokens));
    if (format == G2oFormat::kToro) {
      ParseToroRecord(record, &file);
    } else {
      ParseG2oRecord(record, &file);
    }
    ++file.records;
  }
  if (in.bad()) throw InputError(path + ": read error");
  if (file.records == 0) throw InputError(path + ": the file is empty (no vertex or edge records)");
  return BuildProblem(file, path, format, options);
}

Problem ReadG2oFile(const std::string& path, const G2oOptions& options) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open the file");
  return ReadG2o(in, path, options.format, options);
}

void WriteG2o(const Problem& problem, std::ostream& out) {
  const FactorGraph& graph = problem.graph;
  std::unordered_map<Key, long> ids;
  std::unordered_map<long, Key> owner;
  std::ostringstream text;
  for (const Variable& v : graph.variables()) {
    const char prefix = v.space == Space::kSE2 ? 'X' : 'L';
    const long id =
        (v.space == Space::kSE2 || v.space == Space::kR2) ? CanonicalId(v.key, prefix) : -1;
    if (id < 0)
      throw InputError("variable " + v.key + " (" + SpaceName(v.space) +
                       ") cannot be written to g2o: vertices must be SE2 poses named X<id> or "
                       "R2 points named L<id>, with a decimal id >= 0");
    auto [it, inserted] = owner.emplace(id, v.key);
    if (!inserted)
      throw InputError("variables " + it->second + " and " + v.key +
                       " would share the g2o vertex id " + std::to_string(id));
    ids[v.key] = id;
    if (!problem.ground_truth.Has(v.key))
      throw InputError("variable " + v.key + " has no ground-truth value (a g2o vertex needs one)");
    const Eigen::VectorXd& value = problem.ground_truth.At(v.key);
    if (value.size() != v.dimension())
      throw InputError("variable " + v.key + " has " + std::to_string(value.size()) +
                       " ground-truth coordinates, expected " + std::to_string(v.dimension()));
    text << (v.space == Space::kSE2 ? "VERTEX_SE2 " : "VERTEX_XY ") << id;
    for (int i = 0; i < value.size(); ++i) text << " " << FormatDouble(value[i]);
    text << "\n";
  }
  for (const FactorPtr& f : graph.factors()) {
    const Factor* raw = f.get();
    if (const auto* b = dynamic_cast<const SE2BetweenFactor*>(raw)) {
      const Pose2& m = b->measured();
      text << "EDGE_SE2 " << ids.at(b->keys()[0]) << " " << ids.at(b->keys()[1]) << " "
           << FormatDouble(m.x()) << " " << FormatDouble(m.y()) << " " << FormatDouble(m.theta())
           << UpperTriangle<3>(b->noise().covariance()) << "\n";
    } else if (const auto* o = dynamic_cast<const SE2PointObservationFactor*>(raw)) {
      text << "EDGE_SE2_XY " << ids.at(o->keys()[0]) << " " << ids.at(o->keys()[1]) << " "
           << FormatDouble(o->measured()[0]) << " " << FormatDouble(o->measured()[1])
           << UpperTriangle<2>(o->noise().covariance()) << "\n";
    } else if (const auto* p = dynamic_cast<const SE2PriorFactor*>(raw)) {
      const Pose2& m = p->mean();
      text << "EDGE_PRIOR_SE2 " << ids.at(p->keys()[0]) << " " << FormatDouble(m.x()) << " "
           << FormatDouble(m.y()) << " " << FormatDouble(m.theta())
           << UpperTriangle<3>(p->noise().covariance()) << "\n";
    } else if (const auto* q = dynamic_cast<const R2PriorFactor*>(raw)) {
      text << "EDGE_PRIOR_XY " << ids.at(q->keys()[0]) << " " << FormatDouble(q->mean()[0]) << " "
           << FormatDouble(q->mean()[1]) << UpperTriangle<2>(q->noise().covariance()) << "\n";
    } else {
      std::string keys;
      for (const Key& k : f->keys()) keys += (keys.empty() ? "" : ", ") + k;
      throw InputError(std::string("factor ") + f->TypeName() + " (" + keys +
                       ") cannot be written to g2o (supported: "
                       "SE2RelativeGaussianLikelihoodFactor, " +
                       SE2PointObservationFactor::kTypeName +
                       ", UnarySE2ApproximateGaussianPriorFactor, UnaryR2GaussianPriorFactor)");
    }
  }
  out << text.str();
}

void WriteG2oFile(const Problem& problem, const std::string& path) {
  std::ostringstream out;
  WriteG2o(problem, out);
  WriteFileAtomically(path, out.str());
}

}  // namespace nsfg
