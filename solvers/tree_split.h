// Algorithm 1 of the paper as the authors implemented it (docs/MODEL.md §4):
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

#include <Eigen/Core>
#include <string>
#include <vector>

#include "problems/factor_graph.h"
#include "problems/random.h"
#include "solvers/types.h"

namespace nsfg {

struct TreeEdge {
  int factor = -1;  // index into graph.factors()
  int child = -1;   // key slot of the generated variable
};

struct TreeSplit {
  std::vector<int> roots;       // unary factors generating their variable
  std::vector<TreeEdge> edges;  // in acceptance (topological) order
  std::vector<int> likelihood;  // factor indices, in summation order (§4.8)
  // Hybrid NSFG only (SplitSpanningTree with allow_unreached): the variables
  // the tree cannot reach, in graph order. Every factor on them is in
  // `likelihood`; NsfgModel gives them the UnreachedPrior.
  std::vector<Key> unreached;
  int num_tree_factors() const { return static_cast<int>(roots.size() + edges.size()); }
};

// Which spanning tree (docs/MODEL.md §4):
//  * kAuthors: Algorithm 1 exactly as above (one FIFO queue in graph order).
//  * kInformative: the same FIFO over the edges whose generation rule is the
//    factor's own conditional density (Gaussian between / observation
//    factors: !HasTreeCorrection()), and an edge that draws its child on a
//    ring (range factors: a uniform bearing, and a uniform heading for an
//    SE(2) child) only when no such edge can extend the tree; then the first
//    ring edge in graph order that can, and back to the FIFO. On the
//    multi-robot range graphs the authors' queue hangs every B_t and C_t off
//    A_t by a range (20 uniform angles, their own odometry in the
//    likelihood); this tree chains them by odometry from B_0 and C_0 (4
//    uniform angles): measured on the 54-D generator at nlive 600, 3.4x fewer
//    calls for -45.20 +- 0.19 against -44.44 +- 0.38 (README "Spanning tree").
//    Where both rules pick the same edges the authors' split is returned as
//    is (same edge and likelihood order, so the same bits). The likelihood
//    is otherwise the unused factors in graph order.
// Any tree gives the same exact-target posterior and evidence (the ring
// densities are corrected in the likelihood); the authors' target depends on
// the tree, so it keeps the authors' tree by default (TreeRuleFor).
enum class TreeRule { kAuthors, kInformative };
const char* TreeRuleName(TreeRule rule);  // "authors", "informative"
// "authors" or "informative"; std::invalid_argument naming the choices.
TreeRule ParseTreeRule(const std::string& name);

// Throws InputError("cannot build the NSFG spanning tree: <reason>") when the
// graph has no prior factor, or some variables cannot be reached from one
// (disconnected, or only through factors that cannot generate them).
// With allow_unreached it throws nothing: such variables (all of them when
// no prior roots the tree) are listed in TreeSplit::unreached instead.
TreeSplit SplitSpanningTree(const FactorGraph& graph, bool allow_unreached = false,
                            TreeRule rule = TreeRule::kAuthors);

// The uniform-box prior of NS(UnifPr) (docs/MODEL.md §5): every x and y
// coordinate uniform on [lo, hi], every heading on [-pi, pi).
struct UniformBox {
  double x_min = -100.0, x_max = 250.0;
  double y_min = -100.0, y_max = 250.0;
  // log of the box volume for a layout.
  double LogVolume(const Layout& layout) const;
};

// Hybrid NSFG: the proper prior of the variables the spanning tree cannot
// reach (TreeSplit::unreached; e.g. a sensor whose only relations are
// "unobserved" w = 0 factors, which cannot generate it, docs/MODEL.md §3.8).
// The reached variables keep the tree prior, the unreached ones get this
// prior independently, and every factor not in the tree is in the
// likelihood. The evidence is then
//   Z = integral of prod_f f(x) * p(x_U) dx   (exact target),
// the graph's evidence under this prior on the unreached variables x_U.
// For the box, log Z + LogVolume(unreached) = log of the integral of
// prod_f f over x_U in the box, which is NS(UnifPr)'s log Z + its
// box_log_volume on the same box when the reached variables' posterior lies
// inside the box; evidences under different unreached priors (boxes,
// Gaussians) are evidences of different models and differ by that choice.
struct UnreachedPrior {
  enum class Kind {
    kNone,      // refuse graphs with unreached variables (plain Algorithm 1)
    kBox,       // uniform on `box` (NS(UnifPr)'s prior, docs/MODEL.md §5)
    kGaussian,  // x ~ N(mean_x, sigma^2), y ~ N(mean_y, sigma^2)
  };
  // Headings (SE2 theta, bearings) are uniform on [-pi, pi) for both kinds;
  // an R1 variable uses the x bounds / mean.
  Kind kind = Kind::kNone;
  UniformBox box;
  double mean_x = 0.0, mean_y = 0.0;
  double sigma = 1.0;  // > 0
  // A graph with no prior that roots the tree at all is solved with every
  // variable on this prior (NS(UnifPr) for the box) only when this is set:
  // when the user chose the prior (gave the box or the Gaussian). Otherwise
  // it is refused with the reason.
  bool allow_no_tree = false;

  // Throws std::invalid_argument naming the field (an empty or non-finite
  // box, a non-positive sigma).
  void Validate() const;
};
// "none", "box", "gaussian" (both ways; Parse throws std::invalid_argument).
const char* UnreachedPriorKindName(UnreachedPrior::Kind kind);
UnreachedPrior::Kind ParseUnreachedPriorKind(const std::string& name);

// NsfgTarget (exact or the authors') and its names: solvers/types.h.

// The hypercube transform and log-likelihood of NSFG over a fixed layout
// (the graph's variable order). Both are const and thread-safe.
class NsfgModel {
 public:
  // The default UnreachedPrior (kNone) refuses variables the tree cannot
  // reach, as Algorithm 1 does; see UnreachedPrior for the hybrid prior.
  NsfgModel(const FactorGraph& graph, NsfgTarget target,
            const UnreachedPrior& unreached = UnreachedPrior(),
            TreeRule rule = TreeRule::kInformative);

  int dimension() const { return layout_.dimension(); }
  const Layout& layout() const { return layout_; }
  const TreeSplit& split() const { return split_; }
  NsfgTarget target() const { return target_; }
  TreeRule tree_rule() const { return tree_rule_; }

  const UnreachedPrior& unreached_prior() const { return unreached_prior_; }
  bool IsHybrid() const { return !split_.unreached.empty(); }

  // x = T(u): roots, then edges in order (ptform, docs/MODEL.md §4.7), then
  // the unreached variables from their own prior.
  void PriorTransform(const double* u, double* x) const;
  // The coordinates whose transform starts with the standard normal
  // quantile (the children of tree factors with Factor::NormalGenerate and,
  // for the Gaussian unreached prior, the unreached positions), sorted; and
  // the transform that takes z = Phi^-1(u) at those coordinates and u
  // elsewhere: PriorTransformFromNormals(v, x) = PriorTransform(u, x) with
  // u = Phi(v) at NormalCoordinates(), without the round trip (the nested
  // sampler's Gaussian space, NestedSamplerProblem::normal_coords).
  std::vector<int> NormalCoordinates() const;
  void PriorTransformFromNormals(const double* v, double* x) const;
  // log p(x_U) of the unreached prior (0 without unreached variables; -inf
  // outside the box). The log density of the exact target's posterior is
  // the graph's log posterior plus this (bench/reference.cc's bridge check).
  double LogUnreachedPrior(const double* x) const;
  // The box's log volume over the unreached variables (0 without them or
  // for the Gaussian).
  double UnreachedLogVolume() const;
  // Sum of the likelihood factors (+ tree corrections for kExact).
  double LogLikelihood(const double* x) const;
  // False when the likelihood is identically zero (no likelihood factors and,
  // for the exact target, no tree factor with a density correction): then
  // the tree prior is the posterior and is sampled directly (docs/MODEL.md
  // §4.9), with log Z = 0.
  bool HasLikelihood() const;
  // Hypercube coordinates that wrap around, sorted: the angles of the tree's
  // ring edges (Factor::PeriodicGenerateCoordinates: a range child's
  // bearing, an SE(2) child's uniform heading; the transform is periodic in
  // them with period 1) and the headings of unreached variables (uniform on
  // [-pi, pi)). Without the wrap a posterior at the bearing +-pi is two
  // pieces of the cube, u near 0 and near 1, whose shares of the live points
  // drift apart: on the 54-D multi-robot graph (B0's heading at 3.10) that
  // failed marginal_ks on B0.theta in every run of a reference.
  std::vector<int> PeriodicCoordinates() const;

 private:
  struct Step {
    FactorPtr factor;
    int child = 0;
    std::vector<int> offsets;  // per key
  };
  double Evaluate(const Step& s, const double* x) const;
  // PriorTransform (normals false) or PriorTransformFromNormals.
  void Transform(const double* v, bool normals, double* x) const;

  const FactorGraph* graph_;
  NsfgTarget target_;
  TreeRule tree_rule_;
  Layout layout_;
  TreeSplit split_;
  std::vector<Step> tree_;  // roots then edges
  std::vector<Step> likelihood_;
  UnreachedPrior unreached_prior_;
  // Per coordinate of the unreached variables: offset and kind (0 = x-like,
  // 1 = y, 2 = heading).
  std::vector<std::pair<int, int>> unreached_coords_;
};

// Starting points from the spanning tree, shared by map-laplace and nuts
// (flat vectors in model.layout() order).
//  * TreePriorPoint: one draw of the tree prior, u uniform on (0, 1)^d.
//  * DeadReckoningPoint: u = 0.5 everywhere (roots at their prior means,
//    children composed along the tree edges' measurements), except the
//    rules with a ring (range edges, HasTreeCorrection): their angle (and an
//    SE2 child's heading) coordinates are uniform, so a new landmark lands on
//    a random point of its first range circle (the paper's GTSAM init,
//    docs/MODEL.md §13.1, around the dead-reckoned pose).
std::vector<double> TreePriorPoint(const NsfgModel& model, Rng* rng);
std::vector<double> DeadReckoningPoint(const NsfgModel& model, const FactorGraph& graph, Rng* rng);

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
