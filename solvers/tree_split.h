// Algorithm 1 of the paper as the authors implemented it (REFERENCE.md §4):
// split a factor graph into a spanning tree rooted at prior factors (the
// nested-sampling prior, sampled ancestrally through the factors' sampling
// rules) and the remaining factors (the likelihood).
//
// Order is the authors': priors in graph order become roots (every variable
// with a prior is a root; further priors on it are likelihood factors);
// binary factors enter a FIFO queue in graph order and become tree edges as
// soon as exactly one end is sampled and the rule can generate the other end
// (never a higher-dimensional variable from a lower-dimensional one:
// §14.18); null-hypothesis mixtures join the queue once it first empties;
// data-association mixtures always go to the likelihood.
//
// The authors' deferral bug (§14.3) is fixed: a deferred edge is only pushed
// back, and a full pass without progress ends the loop with a clear error
// instead of looping forever (a component with no prior, §4.5).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "problems/factor_graph.h"
#include "problems/random.h"

namespace nsfg {

struct TreeEdge {
  int factor = -1;  // index into graph.factors()
  int child = -1;   // key slot of the generated variable
};

struct TreeSplit {
  std::vector<int> roots;       // unary factors generating their variable
  std::vector<TreeEdge> edges;  // in acceptance (topological) order
  std::vector<int> likelihood;  // factor indices, in summation order (§4.8)
  int num_tree_factors() const { return static_cast<int>(roots.size() + edges.size()); }
};

// Throws InputError("cannot build the NSFG spanning tree: <reason>") when the
// graph has no prior factor, or some variables cannot be reached from one
// (disconnected, or only through factors that cannot generate them).
TreeSplit SplitSpanningTree(const FactorGraph& graph);

// What NSFG targets (REFERENCE.md §14.1).
enum class NsfgTarget {
  // The exact factor-graph posterior prod_f f: the likelihood carries
  // log f - log q for every tree factor whose sampling density q differs
  // from the factor (range rings: log(2 pi rho) ...). The default.
  kExact,
  // The authors' target: tree prior density times the likelihood factors,
  // uncorrected. Reproduces their published evidences.
  kAuthors,
};
const char* NsfgTargetName(NsfgTarget target);  // "exact", "authors"

// The hypercube transform and log-likelihood of NSFG over a fixed layout
// (the graph's variable order). Both are const and thread-safe.
class NsfgModel {
 public:
  NsfgModel(const FactorGraph& graph, NsfgTarget target);

  int dimension() const { return layout_.dimension(); }
  const Layout& layout() const { return layout_; }
  const TreeSplit& split() const { return split_; }
  NsfgTarget target() const { return target_; }

  // x = T(u): roots, then edges in order (ptform, REFERENCE.md §4.7).
  void PriorTransform(const double* u, double* x) const;
  // Sum of the likelihood factors (+ tree corrections for kExact).
  double LogLikelihood(const double* x) const;
  // False when the likelihood is identically zero (no likelihood factors and,
  // for the exact target, no tree factor with a density correction): then
  // the tree prior is the posterior and is sampled directly (REFERENCE.md
  // §4.9), with log Z = 0.
  bool HasLikelihood() const;
  // Hypercube coordinates that wrap around: none (the tree transform maps
  // the cube to R^n and wraps headings itself).
  std::vector<int> PeriodicCoordinates() const { return {}; }

 private:
  struct Step {
    FactorPtr factor;
    int child = 0;
    std::vector<int> offsets;  // per key
  };
  double Evaluate(const Step& s, const double* x) const;

  const FactorGraph* graph_;
  NsfgTarget target_;
  Layout layout_;
  TreeSplit split_;
  std::vector<Step> tree_;        // roots then edges
  std::vector<Step> likelihood_;
};

// Starting points from the spanning tree, shared by map-laplace and nuts
// (flat vectors in model.layout() order).
//  * TreePriorPoint: one draw of the tree prior, u uniform on (0, 1)^d.
//  * DeadReckoningPoint: u = 0.5 everywhere (roots at their prior means,
//    children composed along the tree edges' measurements), except the
//    rules with a ring (range edges, HasTreeCorrection): their angle (and an
//    SE2 child's heading) coordinates are uniform, so a new landmark lands on
//    a random point of its first range circle (the paper's GTSAM init,
//    REFERENCE.md §13.1, around the dead-reckoned pose).
std::vector<double> TreePriorPoint(const NsfgModel& model, Rng* rng);
std::vector<double> DeadReckoningPoint(const NsfgModel& model, const FactorGraph& graph, Rng* rng);

// The uniform-box prior of NS(UnifPr) (REFERENCE.md §5): every x and y
// coordinate uniform on [lo, hi], every heading on [-pi, pi).
struct UniformBox {
  double x_min = -100.0, x_max = 250.0;
  double y_min = -100.0, y_max = 250.0;
  // log of the box volume for a layout.
  double LogVolume(const Layout& layout) const;
};

class UniformPriorModel {
 public:
  UniformPriorModel(const FactorGraph& graph, const UniformBox& box);
  int dimension() const { return layout_.dimension(); }
  const Layout& layout() const { return layout_; }
  void PriorTransform(const double* u, double* x) const;
  double LogLikelihood(const double* x) const { return evaluator_.LogPosterior(x); }
  // Headings are uniform on [-pi, pi): their cube coordinates wrap around,
  // so a posterior straddling +-pi is one region, not two.
  std::vector<int> PeriodicCoordinates() const;

 private:
  Layout layout_;
  FlatEvaluator evaluator_;
  std::vector<double> lo_, width_;
};

// A uniform draw from the box prior (flat vector in model.layout() order):
// the starting point of map-laplace and nuts with init "box", for graphs
// without a prior that roots a spanning tree (e.g. sensor networks, whose
// anchors are not variables).
std::vector<double> BoxPoint(const UniformPriorModel& model, Rng* rng);

}  // namespace nsfg
