#include "solvers/tree_split.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <stdexcept>
#include <unordered_set>

#include "problems/math.h"

namespace nsfg {

namespace {

// Whether factor i can extend the tree now: exactly one end sampled, and its
// rule generates the other end (never a higher-dimensional variable from a
// lower-dimensional one). Sets *child.
bool CanExtend(const FactorGraph& graph, int i, const std::unordered_set<Key>& sampled,
               int* child) {
  const Factor& f = *graph.factors()[i];
  const bool s0 = sampled.count(f.keys()[0]) > 0, s1 = sampled.count(f.keys()[1]) > 0;
  if (s0 == s1) return false;
  *child = s0 ? 1 : 0;
  const int parent_dim = graph.variable(f.keys()[1 - *child]).dimension();
  const int child_dim = graph.variable(f.keys()[*child]).dimension();
  return parent_dim >= child_dim && f.CanGenerate(*child);
}

bool BothSampled(const FactorGraph& graph, int i, const std::unordered_set<Key>& sampled) {
  const Factor& f = *graph.factors()[i];
  return sampled.count(f.keys()[0]) > 0 && sampled.count(f.keys()[1]) > 0;
}

struct Factors {
  std::vector<int> unary, null_hypo, mixture, binary;
};

// Algorithm 1's FIFO over `queue` (authors' order): pop the front; both ends
// sampled -> `likelihood`, one end and a rule -> tree edge, else push it
// back; returns when the queue is empty or a full pass made no progress.
void RunFifo(const FactorGraph& graph, std::deque<int>* queue, std::unordered_set<Key>* sampled,
             TreeSplit* split, std::vector<int>* likelihood) {
  std::size_t stalled = 0;  // consecutive pops without progress
  while (!queue->empty() && stalled < queue->size()) {
    const int i = queue->front();
    queue->pop_front();
    int child = -1;
    if (BothSampled(graph, i, *sampled)) {
      likelihood->push_back(i);
      stalled = 0;
    } else if (CanExtend(graph, i, *sampled, &child)) {
      split->edges.push_back({i, child});
      sampled->insert(graph.factors()[i]->keys()[child]);
      stalled = 0;
    } else {
      queue->push_back(i);  // deferred: maybe the child is reached otherwise
      ++stalled;
    }
  }
}

// The authors' edges: one FIFO of the binary factors in graph order, then
// the null-hypothesis mixtures once it first empties or stalls.
void AuthorsEdges(const FactorGraph& graph, const Factors& c, std::unordered_set<Key>* sampled,
                  TreeSplit* split) {
  std::deque<int> queue(c.binary.begin(), c.binary.end());
  RunFifo(graph, &queue, sampled, split, &split->likelihood);
  queue.insert(queue.end(), c.null_hypo.begin(), c.null_hypo.end());
  RunFifo(graph, &queue, sampled, split, &split->likelihood);
  split->likelihood.insert(split->likelihood.end(), queue.begin(), queue.end());
}

// TreeRule::kInformative (tree_split.h): the FIFO over the edges without a
// ring, one ring edge whenever it stalls. The likelihood: every binary and
// null-hypothesis factor not in the tree, in graph order.
void InformativeEdges(const FactorGraph& graph, const Factors& c, std::unordered_set<Key>* sampled,
                      TreeSplit* split) {
  std::deque<int> queue;
  std::vector<int> ring;
  auto add = [&](const std::vector<int>& factors) {
    for (int i : factors)
      (graph.factors()[i]->HasTreeCorrection() ? ring.push_back(i) : queue.push_back(i));
  };
  add(c.binary);
  bool null_added = c.null_hypo.empty();
  std::vector<int> closed;  // both ends sampled: likelihood, in graph order below
  for (;;) {
    RunFifo(graph, &queue, sampled, split, &closed);
    bool extended = false;
    for (std::size_t k = 0; k < ring.size(); ++k) {
      int child = -1;
      if (!CanExtend(graph, ring[k], *sampled, &child)) continue;
      split->edges.push_back({ring[k], child});
      sampled->insert(graph.factors()[ring[k]]->keys()[child]);
      ring.erase(ring.begin() + static_cast<std::ptrdiff_t>(k));
      extended = true;
      break;
    }
    if (extended) continue;
    if (null_added) break;
    add(c.null_hypo);
    null_added = true;
  }
  std::vector<bool> in_tree(graph.num_factors(), false);
  for (const TreeEdge& e : split->edges) in_tree[e.factor] = true;
  for (int i = 0; i < graph.num_factors(); ++i) {
    const FactorRole role = graph.factors()[i]->Role();
    if ((role == FactorRole::kBinary || role == FactorRole::kNullHypo) && !in_tree[i])
      split->likelihood.push_back(i);
  }
}

bool SameEdges(const TreeSplit& a, const TreeSplit& b) {
  if (a.edges.size() != b.edges.size()) return false;
  std::vector<std::pair<int, int>> ea, eb;
  for (const TreeEdge& e : a.edges) ea.emplace_back(e.factor, e.child);
  for (const TreeEdge& e : b.edges) eb.emplace_back(e.factor, e.child);
  std::sort(ea.begin(), ea.end());
  std::sort(eb.begin(), eb.end());
  return ea == eb;
}

TreeSplit Split(const FactorGraph& graph, bool allow_unreached, TreeRule rule) {
  const std::string prefix = "cannot build the NSFG spanning tree: ";
  Factors c;
  for (int i = 0; i < graph.num_factors(); ++i) {
    switch (graph.factors()[i]->Role()) {
      case FactorRole::kUnary:
        c.unary.push_back(i);
        break;
      case FactorRole::kNullHypo:
        c.null_hypo.push_back(i);
        break;
      case FactorRole::kMixture:
        c.mixture.push_back(i);
        break;
      case FactorRole::kBinary:
        c.binary.push_back(i);
        break;
    }
  }
  TreeSplit split;
  std::unordered_set<Key> sampled;
  for (int i : c.unary) {
    const Factor& f = *graph.factors()[i];
    if (!sampled.count(f.keys()[0]) && f.CanGenerate(0)) {
      split.roots.push_back(i);
      sampled.insert(f.keys()[0]);
    } else {
      split.likelihood.push_back(i);
    }
  }
  if (split.roots.empty() && !allow_unreached)
    throw InputError(prefix + "the graph has no prior factor that can root it" +
                     (c.unary.empty() ? "" : " (its unary factors cannot generate a variable)"));
  if (rule == TreeRule::kAuthors) {
    AuthorsEdges(graph, c, &sampled, &split);
  } else {
    InformativeEdges(graph, c, &sampled, &split);
  }
  // Variables no factor could generate.
  std::vector<Key> unreached;
  for (const Variable& v : graph.variables())
    if (!sampled.count(v.key)) unreached.push_back(v.key);
  if (!unreached.empty() && allow_unreached) {
    split.unreached = unreached;
  } else if (!unreached.empty()) {
    std::string names;
    for (std::size_t k = 0; k < unreached.size() && k < 10; ++k)
      names += (k ? ", " : "") + unreached[k];
    if (unreached.size() > 10) names += ", ...";
    const Connectivity conn = graph.AnalyzeConnectivity();
    throw InputError(prefix + std::to_string(unreached.size()) +
                     " variable(s) cannot be reached from a prior through factors that can "
                     "generate them (" +
                     names + ")" +
                     (conn.connected ? ""
                                     : "; the graph is disconnected (" +
                                           std::to_string(conn.num_components) + " components)"));
  }
  split.likelihood.insert(split.likelihood.end(), c.mixture.begin(), c.mixture.end());
  return split;
}

}  // namespace

TreeSplit SplitSpanningTree(const FactorGraph& graph, bool allow_unreached, TreeRule rule) {
  TreeSplit authors = Split(graph, allow_unreached, TreeRule::kAuthors);
  if (rule == TreeRule::kAuthors) return authors;
  TreeSplit informative = Split(graph, allow_unreached, TreeRule::kInformative);
  return SameEdges(authors, informative) ? authors : informative;
}

const char* TreeRuleName(TreeRule rule) {
  return rule == TreeRule::kAuthors ? "authors" : "informative";
}

TreeRule ParseTreeRule(const std::string& name) {
  if (name == "authors") return TreeRule::kAuthors;
  if (name == "informative") return TreeRule::kInformative;
  throw std::invalid_argument("tree: expected informative or authors, got \"" + name + "\"");
}

const char* UnreachedPriorKindName(UnreachedPrior::Kind kind) {
  switch (kind) {
    case UnreachedPrior::Kind::kNone:
      return "none";
    case UnreachedPrior::Kind::kBox:
      return "box";
    case UnreachedPrior::Kind::kGaussian:
      return "gaussian";
  }
  return "?";
}

UnreachedPrior::Kind ParseUnreachedPriorKind(const std::string& name) {
  if (name == "none") return UnreachedPrior::Kind::kNone;
  if (name == "box") return UnreachedPrior::Kind::kBox;
  if (name == "gaussian") return UnreachedPrior::Kind::kGaussian;
  throw std::invalid_argument("unreached_prior: expected box, gaussian or none, got \"" + name +
                              "\"");
}

void UnreachedPrior::Validate() const {
  if (kind == Kind::kBox) {
    if (!(std::isfinite(box.x_min) && std::isfinite(box.x_max) && box.x_min < box.x_max))
      throw std::invalid_argument("box: need finite x bounds with x_min < x_max, got [" +
                                  std::to_string(box.x_min) + ", " + std::to_string(box.x_max) +
                                  "]");
    if (!(std::isfinite(box.y_min) && std::isfinite(box.y_max) && box.y_min < box.y_max))
      throw std::invalid_argument("box: need finite y bounds with y_min < y_max, got [" +
                                  std::to_string(box.y_min) + ", " + std::to_string(box.y_max) +
                                  "]");
  }
  if (kind == Kind::kGaussian) {
    if (!(std::isfinite(sigma) && sigma > 0.0))
      throw std::invalid_argument(
          "unreached_sigma: the Gaussian prior needs a finite sigma > 0, got " +
          std::to_string(sigma));
    if (!(std::isfinite(mean_x) && std::isfinite(mean_y)))
      throw std::invalid_argument("unreached_mean: the Gaussian prior needs a finite mean");
  }
}

NsfgModel::NsfgModel(const FactorGraph& graph, NsfgTarget target, const UnreachedPrior& unreached,
                     TreeRule rule)
    : graph_(&graph),
      target_(target),
      tree_rule_(rule),
      layout_(graph.MakeLayout()),
      split_(SplitSpanningTree(graph, unreached.kind != UnreachedPrior::Kind::kNone, rule)),
      unreached_prior_(unreached) {
  unreached.Validate();
  if (split_.roots.empty() && !unreached.allow_no_tree)
    throw InputError(
        "cannot build the NSFG spanning tree: the graph has no prior factor that can root it; give "
        "a box (--box xmin,xmax,ymin,ymax) or a Gaussian prior (--unreached-prior gaussian) to put "
        "every variable on that prior (with a box this is NS(UnifPr))");
  for (const Key& key : split_.unreached) {
    const Variable& v = graph.variable(key);
    const int offset = layout_.OffsetOf(key);
    const std::vector<std::string> coords = CoordinateNames(v.space);
    for (std::size_t j = 0; j < coords.size(); ++j) {
      const int kind = coords[j] == "theta" ? 2 : coords[j] == "y" ? 1 : 0;
      unreached_coords_.emplace_back(offset + static_cast<int>(j), kind);
    }
  }
  auto make = [&](int factor, int child) {
    Step s;
    s.factor = graph.factors()[factor];
    s.child = child;
    for (const Key& k : s.factor->keys()) s.offsets.push_back(layout_.OffsetOf(k));
    return s;
  };
  for (int i : split_.roots) tree_.push_back(make(i, 0));
  for (const TreeEdge& e : split_.edges) tree_.push_back(make(e.factor, e.child));
  for (int i : split_.likelihood) likelihood_.push_back(make(i, -1));
}

void NsfgModel::PriorTransform(const double* u, double* x) const { Transform(u, false, x); }

void NsfgModel::PriorTransformFromNormals(const double* v, double* x) const {
  Transform(v, true, x);
}

void NsfgModel::Transform(const double* v, bool normals, double* x) const {
  constexpr int kStack = 32;
  const double* pointers[kStack];
  for (const Step& s : tree_) {
    for (std::size_t j = 0; j < s.offsets.size(); ++j) pointers[j] = x + s.offsets[j];
    const int off = s.offsets[s.child];
    if (normals && s.factor->NormalGenerate()) {
      s.factor->GenerateFromNormals(s.child, v + off, pointers, x + off);
    } else {
      s.factor->Generate(s.child, v + off, pointers, x + off);
    }
  }
  const UnreachedPrior& p = unreached_prior_;
  for (const auto& [i, kind] : unreached_coords_) {
    if (kind == 2) {
      x[i] = -kPi + kTwoPi * v[i];
    } else if (p.kind == UnreachedPrior::Kind::kBox) {
      x[i] = kind == 1 ? p.box.y_min + (p.box.y_max - p.box.y_min) * v[i]
                       : p.box.x_min + (p.box.x_max - p.box.x_min) * v[i];
    } else {
      const double z = normals ? v[i] : NormalQuantile(v[i]);
      x[i] = (kind == 1 ? p.mean_y : p.mean_x) + p.sigma * z;
    }
  }
}

std::vector<int> NsfgModel::NormalCoordinates() const {
  std::vector<int> out;
  for (const Step& s : tree_) {
    if (!s.factor->NormalGenerate()) continue;
    const int off = s.offsets[s.child];
    const int n = layout_.variables()[layout_.IndexOf(s.factor->keys()[s.child])].dimension();
    for (int k = 0; k < n; ++k) out.push_back(off + k);
  }
  if (unreached_prior_.kind == UnreachedPrior::Kind::kGaussian) {
    for (const auto& [i, kind] : unreached_coords_)
      if (kind != 2) out.push_back(i);
  }
  std::sort(out.begin(), out.end());
  return out;
}

double NsfgModel::LogUnreachedPrior(const double* x) const {
  const UnreachedPrior& p = unreached_prior_;
  double sum = 0.0;
  for (const auto& [i, kind] : unreached_coords_) {
    if (kind == 2) {
      sum -= std::log(kTwoPi);
    } else if (p.kind == UnreachedPrior::Kind::kBox) {
      const double lo = kind == 1 ? p.box.y_min : p.box.x_min;
      const double hi = kind == 1 ? p.box.y_max : p.box.x_max;
      if (!(x[i] >= lo && x[i] <= hi)) return kNegInf;
      sum -= std::log(hi - lo);
    } else {
      // N1(x - mean; sigma) = -0.5 z^2 - 0.5 log(2 pi) - log sigma.
      const double z = (x[i] - (kind == 1 ? p.mean_y : p.mean_x)) / p.sigma;
      sum += -0.5 * z * z - 0.5 * std::log(kTwoPi) - std::log(p.sigma);
    }
  }
  return sum;
}

double NsfgModel::UnreachedLogVolume() const {
  if (unreached_prior_.kind != UnreachedPrior::Kind::kBox) return 0.0;
  const UniformBox& b = unreached_prior_.box;
  double log_volume = 0.0;
  for (const auto& [i, kind] : unreached_coords_)
    log_volume += kind == 2   ? std::log(kTwoPi)
                  : kind == 1 ? std::log(b.y_max - b.y_min)
                              : std::log(b.x_max - b.x_min);
  return log_volume;
}

std::vector<int> NsfgModel::PeriodicCoordinates() const {
  std::vector<int> periodic;
  for (const Step& s : tree_)
    for (int k : s.factor->PeriodicGenerateCoordinates(s.child))
      periodic.push_back(s.offsets[s.child] + k);
  for (const auto& [i, kind] : unreached_coords_)
    if (kind == 2) periodic.push_back(i);
  std::sort(periodic.begin(), periodic.end());
  return periodic;
}

double NsfgModel::Evaluate(const Step& s, const double* x) const {
  constexpr int kStack = 32;
  const double* pointers[kStack];
  for (std::size_t j = 0; j < s.offsets.size(); ++j) pointers[j] = x + s.offsets[j];
  return s.factor->LogLikelihood(pointers);
}

double NsfgModel::LogLikelihood(const double* x) const {
  double sum = 0.0;
  for (const Step& s : likelihood_) sum += Evaluate(s, x);
  if (target_ == NsfgTarget::kExact) {
    constexpr int kStack = 32;
    const double* pointers[kStack];
    for (const Step& s : tree_) {
      for (std::size_t j = 0; j < s.offsets.size(); ++j) pointers[j] = x + s.offsets[j];
      sum += s.factor->LogTreeCorrection(s.child, pointers);
    }
  }
  return sum;
}

bool NsfgModel::HasLikelihood() const {
  if (!likelihood_.empty()) return true;
  if (target_ == NsfgTarget::kAuthors) return false;
  for (const Step& s : tree_)
    if (s.factor->HasTreeCorrection()) return true;
  return false;
}

double UniformBox::LogVolume(const Layout& layout) const {
  double log_volume = 0.0;
  for (const Variable& v : layout.variables()) {
    if (v.space == Space::kR1) {
      log_volume += std::log(x_max - x_min);
      continue;
    }
    if (v.space == Space::kBearing2D) {
      log_volume += std::log(kTwoPi);
      continue;
    }
    log_volume += std::log(x_max - x_min) + std::log(y_max - y_min);
    if (v.space == Space::kSE2) log_volume += std::log(kTwoPi);
  }
  return log_volume;
}

UniformPriorModel::UniformPriorModel(const FactorGraph& graph, const UniformBox& box)
    : layout_(graph.MakeLayout()), evaluator_(graph, layout_) {
  if (!(box.x_max > box.x_min) || !(box.y_max > box.y_min) || !std::isfinite(box.x_min) ||
      !std::isfinite(box.x_max) || !std::isfinite(box.y_min) || !std::isfinite(box.y_max))
    throw std::invalid_argument("box: need finite bounds with x_min < x_max and y_min < y_max");
  for (const Variable& v : layout_.variables()) {
    const std::vector<std::string> coords = CoordinateNames(v.space);
    for (const std::string& c : coords) {
      if (c == "theta") {
        lo_.push_back(-kPi);
        width_.push_back(kTwoPi);
      } else if (c == "y") {
        lo_.push_back(box.y_min);
        width_.push_back(box.y_max - box.y_min);
      } else {
        lo_.push_back(box.x_min);
        width_.push_back(box.x_max - box.x_min);
      }
    }
  }
}

std::vector<int> UniformPriorModel::PeriodicCoordinates() const {
  std::vector<int> periodic;
  for (int i = 0; i < layout_.dimension(); ++i)
    if (layout_.IsCircularCoordinate(i)) periodic.push_back(i);
  return periodic;
}

void UniformPriorModel::PriorTransform(const double* u, double* x) const {
  for (std::size_t i = 0; i < lo_.size(); ++i) x[i] = lo_[i] + width_[i] * u[i];
}

std::vector<double> BoxPoint(const UniformPriorModel& model, Rng* rng) {
  const int dim = model.dimension();
  std::vector<double> u(dim), x(dim);
  for (double& v : u) v = rng->UniformOpen();
  model.PriorTransform(u.data(), x.data());
  return x;
}

std::vector<double> TreePriorPoint(const NsfgModel& model, Rng* rng) {
  const int dim = model.dimension();
  std::vector<double> u(dim), x(dim);
  for (double& v : u) v = rng->UniformOpen();
  model.PriorTransform(u.data(), x.data());
  return x;
}

std::vector<double> DeadReckoningPoint(const NsfgModel& model, const FactorGraph& graph, Rng* rng) {
  const int dim = model.dimension();
  const Layout& layout = model.layout();
  std::vector<double> u(dim, 0.5), x(dim);
  const TreeSplit& split = model.split();
  auto randomize_ring = [&](int factor, int child) {
    const Factor& f = *graph.factors()[factor];
    if (!f.HasTreeCorrection()) return;
    const Key& key = f.keys()[child];
    const int off = layout.OffsetOf(key);
    const int d = graph.variable(key).dimension();
    for (int j = 1; j < d; ++j) u[off + j] = rng->UniformOpen();
  };
  for (int i : split.roots) randomize_ring(i, 0);
  for (const TreeEdge& e : split.edges) randomize_ring(e.factor, e.child);
  model.PriorTransform(u.data(), x.data());
  return x;
}

}  // namespace nsfg
