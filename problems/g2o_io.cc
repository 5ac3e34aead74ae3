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
#include "problems/factors/point_observation.h"
#include "problems/fg_io.h"
#include "problems/internal/format.h"
#include "problems/internal/text_parse.h"
#include "problems/math.h"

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
  *inverse = SpdInverse<N>(m);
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
// A TORO `EQUIV id1 id2` record.
struct Equiv {
  long id1;
  long id2;
  int line;
};

struct ParsedFile {
  std::vector<Vertex> vertices;
  std::unordered_map<long, int> vertex_index;
  std::vector<Edge> edges;
  std::vector<Fix> fixes;
  std::vector<Equiv> equivs;  // TORO only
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
  // VERTEX and EDGE: TORO's older spellings, which its reader accepts too.
  if (tag == "VERTEX2" || tag == "VERTEX") return AddVertex(r, file, VertexType::kPose);
  if (tag == "EQUIV") {
    r.ExpectFields(2, "id1 id2");
    file->equivs.push_back({r.Id(1, "id1"), r.Id(2, "id2"), r.line()});
    return;
  }
  if (tag == "EDGE2" || tag == "EDGE") {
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
  r.Fail("unknown TORO record type \"" + tag +
         "\" (supported: VERTEX2, EDGE2, EQUIV; VERTEX, EDGE)");
}

[[noreturn]] void FailAt(const std::string& path, int line, const std::string& message) {
  throw InputError(path + ":" + std::to_string(line) + ": " + message);
}

// --- TORO EQUIV ---------------------------------------------------------------
// TORO (Grisetti et al., posegraph2.cpp TreePoseGraph2::loadEquivalences)
// reads `EQUIV id1 id2` as "vertices id1 and id2 are the same place" and
// collapses the edge between them: the vertex with the larger id, v2, is
// removed; every other edge of v2 is re-expressed from v1 by composing it
// with the collapsed edge, T_1x = T_12 T_2x with covariance C_12 + C_2x
// (TORO's first-order rule, no rotation of the covariances); an edge that
// then duplicates an edge v1 -> x is merged with it (information added,
// information-weighted mean, headings by weighted sin/cos). Before that,
// edges are turned to leave v2 (and, where they merge, v1; an edge
// reversed gets T^-1 and covariance R^T C R, R the rotation of T). This is TORO's definition, so
// nsfg applies it exactly so, in file order after reading every record
// (docs/FORMATS.md §2.4). Where TORO would silently skip a line (no edge
// between the two vertices, or its edge already removed by an earlier
// EQUIV) nsfg refuses the file naming the line, as it does for an EQUIV
// whose two vertices are joined by more than one edge (TORO would keep a
// self-loop).

Eigen::Vector3d ComposeXyt(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const double c = std::cos(a[2]), s = std::sin(a[2]);
  return {a[0] + c * b[0] - s * b[1], a[1] + s * b[0] + c * b[1], WrapAngle(a[2] + b[2])};
}

Eigen::Vector3d InverseXyt(const Eigen::Vector3d& a) {
  const double c = std::cos(a[2]), s = std::sin(a[2]);
  return {-(c * a[0] + s * a[1]), -(-s * a[0] + c * a[1]), WrapAngle(-a[2])};
}

// TORO's revertEdge: the edge id2 -> id1.
void RevertEdge(Edge* e) {
  Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
  const double c = std::cos(e->measured[2]), s = std::sin(e->measured[2]);
  r << c, -s, 0, s, c, 0, 0, 0, 1;
  const Eigen::Matrix3d cov = e->covariance;
  const Eigen::Matrix3d turned = r.transpose() * cov * r;
  e->covariance = 0.5 * (turned + turned.transpose());
  e->measured = InverseXyt(Eigen::Vector3d(e->measured));
  std::swap(e->id1, e->id2);
}

bool Joins(const Edge& e, long a, long b) {
  return (e.id1 == a && e.id2 == b) || (e.id1 == b && e.id2 == a);
}

void ApplyToroEquivalences(ParsedFile* file, const std::string& path) {
  if (file->equivs.empty()) return;
  std::vector<bool> alive(file->edges.size(), true);
  // As TORO: each EQUIV names an edge of the file as read.
  std::vector<int> named(file->equivs.size(), -1);
  for (std::size_t q = 0; q < file->equivs.size(); ++q) {
    const Equiv& eq = file->equivs[q];
    for (long id : {eq.id1, eq.id2})
      if (!file->vertex_index.count(id))
        FailAt(path, eq.line, "EQUIV refers to unknown vertex " + std::to_string(id));
    if (eq.id1 == eq.id2)
      FailAt(path, eq.line, "EQUIV names vertex " + std::to_string(eq.id1) + " twice");
    int count = 0;
    for (std::size_t k = 0; k < file->edges.size(); ++k)
      if (Joins(file->edges[k], eq.id1, eq.id2)) {
        if (named[q] < 0) named[q] = static_cast<int>(k);
        ++count;
      }
    if (count == 0)
      FailAt(path, eq.line,
             "EQUIV " + std::to_string(eq.id1) + " " + std::to_string(eq.id2) +
                 " names no EDGE2 between these vertices (TORO collapses that edge, and would "
                 "ignore this line; nsfg refuses it rather than ignore it)");
    if (count > 1)
      FailAt(path, eq.line,
             "EQUIV " + std::to_string(eq.id1) + " " + std::to_string(eq.id2) + ": " +
                 std::to_string(count) +
                 " edges join these vertices; TORO collapses one and keeps the others as "
                 "self-loops, which nsfg cannot honour");
  }
  std::unordered_map<long, int> removed_by;  // vertex id -> the EQUIV line that removed it
  std::vector<Edge>& edges = file->edges;
  for (std::size_t q = 0; q < file->equivs.size(); ++q) {
    const Equiv& eq = file->equivs[q];
    const int k = named[q];
    if (!alive[k]) {
      const long gone = removed_by.count(edges[k].id1) ? edges[k].id1 : edges[k].id2;
      FailAt(path, eq.line,
             "EQUIV " + std::to_string(eq.id1) + " " + std::to_string(eq.id2) +
                 ": its edge was removed when the EQUIV on line " +
                 std::to_string(removed_by.count(gone) ? removed_by[gone] : 0) + " merged vertex " +
                 std::to_string(gone) + " (TORO skips such a line; nsfg refuses it)");
    }
    Edge& e = edges[k];
    if (e.id1 > e.id2) RevertEdge(&e);
    const long v1 = e.id1, v2 = e.id2;
    for (std::size_t j = 0; j < edges.size(); ++j) {
      if (!alive[j] || static_cast<int>(j) == k) continue;
      if (Joins(edges[j], v1, v2))
        FailAt(path, eq.line,
               "EQUIV " + std::to_string(eq.id1) + " " + std::to_string(eq.id2) +
                   ": another edge (line " + std::to_string(edges[j].line) +
                   ") joins these vertices; collapsing would leave a self-loop");
      if (edges[j].id2 == v2) RevertEdge(&edges[j]);
    }
    // Edges into v1 from a vertex v2 also reaches are turned to leave v1 so
    // that they merge (TORO turns all of v1's edges; the others keep their
    // direction here, which changes nothing they mean).
    std::unordered_map<long, bool> reached;
    for (std::size_t j = 0; j < edges.size(); ++j)
      if (alive[j] && static_cast<int>(j) != k && edges[j].id1 == v2) reached[edges[j].id2] = true;
    for (std::size_t j = 0; j < edges.size(); ++j)
      if (alive[j] && static_cast<int>(j) != k && edges[j].id2 == v1 && reached.count(edges[j].id1))
        RevertEdge(&edges[j]);
    const Eigen::Vector3d t12 = e.measured;
    const Eigen::Matrix3d c12 = e.covariance;
    for (std::size_t j = 0; j < edges.size(); ++j) {
      if (!alive[j] || static_cast<int>(j) == k || edges[j].id1 != v2) continue;
      Edge& e2 = edges[j];
      const Eigen::Vector3d t1x = ComposeXyt(t12, Eigen::Vector3d(e2.measured));
      const Eigen::Matrix3d sum = c12 + Eigen::Matrix3d(e2.covariance);
      const Eigen::Matrix3d c1x = 0.5 * (sum + sum.transpose());
      int parallel = -1;
      for (std::size_t i = 0; i < edges.size(); ++i)
        if (alive[i] && edges[i].id1 == v1 && edges[i].id2 == e2.id2)
          parallel = static_cast<int>(i);
      if (parallel < 0) {
        e2.id1 = v1;
        e2.measured = t1x;
        e2.covariance = c1x;
        continue;
      }
      // TORO's merge of two edges v1 -> x.
      Edge& e1 = edges[parallel];
      const Eigen::Matrix3d i1 = SpdInverse<3>(Eigen::Matrix3d(e1.covariance));
      const Eigen::Matrix3d i2 = SpdInverse<3>(c1x);
      const Eigen::Matrix3d cm = SpdInverse<3>(Eigen::Matrix3d(i1 + i2));
      const Eigen::Matrix3d s1 = cm * i1, s2 = cm * i2;
      const Eigen::Vector3d p1x = e1.measured;
      const Eigen::Vector3d p = s1 * p1x + s2 * t1x;
      const double sn = s1(2, 2) * std::sin(p1x[2]) + s2(2, 2) * std::sin(t1x[2]);
      const double cs = s1(2, 2) * std::cos(p1x[2]) + s2(2, 2) * std::cos(t1x[2]);
      e1.measured = Eigen::Vector3d(p[0], p[1], std::atan2(sn, cs));
      e1.covariance = 0.5 * (cm + cm.transpose());
      alive[j] = false;
    }
    alive[k] = false;
    removed_by[v2] = eq.line;
    for (std::size_t j = 0; j < edges.size(); ++j)
      if (alive[j] && (edges[j].id1 == v2 || edges[j].id2 == v2)) alive[j] = false;
  }
  std::vector<Edge> kept;
  for (std::size_t j = 0; j < edges.size(); ++j)
    if (alive[j]) kept.push_back(std::move(edges[j]));
  edges = std::move(kept);
  std::vector<Vertex> vertices;
  for (Vertex& v : file->vertices)
    if (!removed_by.count(v.id)) vertices.push_back(std::move(v));
  file->vertices = std::move(vertices);
  file->vertex_index.clear();
  for (std::size_t i = 0; i < file->vertices.size(); ++i)
    file->vertex_index[file->vertices[i].id] = static_cast<int>(i);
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

std::string FactorLabel(const Factor& f) {
  std::string keys;
  for (const Key& k : f.keys()) keys += (keys.empty() ? "" : ", ") + k;
  return std::string("factor ") + f.TypeName() + " (" + keys + ")";
}

// The information matrix I = Sigma^-1 as g2o's upper triangle, after the
// reader's own checks on I (InvertSpd, then the covariance check of
// GaussianNoise), so that what is written reads back; the written numbers
// are I's exact bits (FormatDouble). A covariance so ill-conditioned that
// its rounded inverse is no longer positive definite is an InputError
// naming the factor.
template <int N>
std::string UpperTriangle(const Eigen::Matrix<double, N, N>& covariance, const Factor& f) {
  Eigen::Matrix<double, N, N> info, back;
  bool readable = InvertSpd<N>(covariance, &info) && InvertSpd<N>(info, &back);
  if (readable) {
    try {
      GaussianNoise<N>::FromCovariance(back, "covariance");
    } catch (const InputError&) {
      readable = false;
    }
  }
  if (!readable) {
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, N, N>> eig(covariance);
    const auto magnitude = eig.eigenvalues().cwiseAbs();
    throw InputError(FactorLabel(f) +
                     " cannot be written to g2o: its covariance is too ill-conditioned "
                     "(condition number " +
                     FormatDouble(magnitude.maxCoeff() / magnitude.minCoeff()) +
                     ") for its inverse, the information matrix g2o stores, to read back as "
                     "positive definite");
  }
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
  ApplyToroEquivalences(&file, path);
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
           << UpperTriangle<3>(b->noise().covariance(), *b) << "\n";
    } else if (const auto* o = dynamic_cast<const SE2PointObservationFactor*>(raw)) {
      text << "EDGE_SE2_XY " << ids.at(o->keys()[0]) << " " << ids.at(o->keys()[1]) << " "
           << FormatDouble(o->measured()[0]) << " " << FormatDouble(o->measured()[1])
           << UpperTriangle<2>(o->noise().covariance(), *o) << "\n";
    } else if (const auto* p = dynamic_cast<const SE2PriorFactor*>(raw)) {
      const Pose2& m = p->mean();
      text << "EDGE_PRIOR_SE2 " << ids.at(p->keys()[0]) << " " << FormatDouble(m.x()) << " "
           << FormatDouble(m.y()) << " " << FormatDouble(m.theta())
           << UpperTriangle<3>(p->noise().covariance(), *p) << "\n";
    } else if (const auto* q = dynamic_cast<const R2PriorFactor*>(raw)) {
      text << "EDGE_PRIOR_XY " << ids.at(q->keys()[0]) << " " << FormatDouble(q->mean()[0]) << " "
           << FormatDouble(q->mean()[1]) << UpperTriangle<2>(q->noise().covariance(), *q) << "\n";
    } else {
      throw InputError(FactorLabel(*f) +
                       " cannot be written to g2o (supported: "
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
