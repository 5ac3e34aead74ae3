#include "problems/generators.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

#include "problems/factors.h"
#include "problems/internal/generator_checks.h"
#include "problems/internal/generator_params.h"
#include "problems/random.h"

namespace nsfg {
namespace {

using generator_checks::kExistenceStream;  // generator_checks.h
using generator_checks::kGeometryStream;
using generator_checks::kNoiseStream;
using generator_checks::kOrderStream;
using generator_checks::kSelectionStream;

// --- Shared pieces --------------------------------------------------------------

nlohmann::json Metadata(const char* kind, nlohmann::json parameters, std::uint64_t seed) {
  nlohmann::json meta = nlohmann::json::object();
  meta["generator"] = kind;
  meta["parameters"] = std::move(parameters);
  meta["seed"] = seed;
  meta["schema_version"] = kProblemSchemaVersion;
  return meta;
}

Eigen::Matrix3d Covariance(const Eigen::Vector3d& sigmas) {
  return sigmas.cwiseProduct(sigmas).asDiagonal();
}

Eigen::Vector3d Xyt(const Pose2& p) { return Eigen::Vector3d(p.x(), p.y(), p.theta()); }

// Draws measurements from the factors' noise models, in the order asked for
// (which is file order), from one dedicated stream.
class MeasurementSampler {
 public:
  MeasurementSampler(std::uint64_t seed, bool noise_free)
      : rng_(seed, kNoiseStream), noise_free_(noise_free) {}

  // M = (Xi^-1 Xj) Exp(e), e ~ N(0, diag(sigma^2)).
  Pose2 Relative(const Pose2& xi, const Pose2& xj, const Eigen::Vector3d& sigmas) {
    const Pose2 exact = xi.Between(xj);
    if (noise_free_) return exact;
    return exact.Compose(Pose2::Exp(Draw(sigmas)));
  }
  // P = X Exp(e): the prior mean as a measurement of X.
  Pose2 PriorMean(const Pose2& x, const Eigen::Vector3d& sigmas) {
    if (noise_free_) return x;
    return x.Compose(Pose2::Exp(Draw(sigmas)));
  }
  // r = max(0, d + sigma n).
  double Range(double d, double sigma) {
    if (noise_free_) return d;
    return std::max(0.0, d + sigma * rng_.Normal());
  }

 private:
  Eigen::Vector3d Draw(const Eigen::Vector3d& sigmas) {
    Eigen::Vector3d e;
    for (int i = 0; i < 3; ++i) e[i] = sigmas[i] * rng_.Normal();
    return e;
  }
  Rng rng_;
  bool noise_free_;
};

// Grid robot: vertex (ix, iy) and an axis heading dir (0 +x, 1 +y, 2 -x, 3 -y).
struct GridPose {
  int ix = 0, iy = 0, dir = 0;
};
constexpr int kDx[4] = {1, 0, -1, 0};
constexpr int kDy[4] = {0, 1, 0, -1};
constexpr double kAxisHeading[4] = {0.0, kPi / 2.0, -kPi, -kPi / 2.0};
// Turns as heading offsets: forward, left (+pi/2), right (-pi/2), reverse.
constexpr int kForward = 0, kLeft = 1, kReverse = 2, kRight = 3;
constexpr int kTurnOrder[4] = {kForward, kLeft, kRight, kReverse};

GridPose Move(GridPose p, int turn) {
  NSFG_CHECK(turn >= 0 && turn < 4) << "no feasible grid move";
  p.dir = (p.dir + turn) % 4;
  p.ix += kDx[p.dir];
  p.iy += kDy[p.dir];
  return p;
}

Pose2 ToPose(const GridPose& g, double scale) {
  return Pose2(scale * g.ix, scale * g.iy, kAxisHeading[g.dir]);
}

// Axis-aligned box of vertex indices [lo, hi]^2.
struct VertexBox {
  int lo, hi;
  bool Contains(int ix, int iy) const { return ix >= lo && ix <= hi && iy >= lo && iy <= hi; }
};

// Pose-graph rule: uniform over forward/left/right among `ok` targets,
// reverse only if none is ok; -1 if not even that.
template <typename Ok>
int ChooseNonReverse(const GridPose& g, Rng& rng, const Ok& ok) {
  std::array<int, 3> candidates{};
  int n = 0;
  for (int turn : {kForward, kLeft, kRight}) {
    const GridPose next = Move(g, turn);
    if (ok(next)) candidates[n++] = turn;
  }
  if (n > 0) return candidates[rng.UniformInt(n)];
  return ok(Move(g, kReverse)) ? kReverse : -1;
}

// Range-only rule: weights forward 0.5, left 0.2, right 0.2, reverse 0.1,
// renormalised over the feasible turns.
int ChooseWeighted(const GridPose& g, Rng& rng, const VertexBox& area) {
  constexpr double kWeight[4] = {0.5, 0.2, 0.1, 0.2};  // indexed by turn
  double total = 0.0;
  for (int turn : kTurnOrder) {
    const GridPose next = Move(g, turn);
    if (area.Contains(next.ix, next.iy)) total += kWeight[turn];
  }
  NSFG_CHECK(total > 0.0) << "no feasible move";
  const double u = rng.Uniform() * total;
  double cumulative = 0.0;
  int last = -1;
  for (int turn : kTurnOrder) {
    const GridPose next = Move(g, turn);
    if (!area.Contains(next.ix, next.iy)) continue;
    cumulative += kWeight[turn];
    last = turn;
    if (u < cumulative) return turn;
  }
  return last;  // u rounded up to the total
}

// (append, not operator+: GCC 12 warns falsely on "L" + std::to_string(n).)
// "X12", "L1", "A0": a one-letter prefix and an index.
Key Name(char prefix, int index) { return std::string(1, prefix).append(std::to_string(index)); }

void AddPose(Problem* p, const Key& key, const Pose2& truth) {
  p->graph.AddVariable(Variable{key, VariableKind::kPose, Space::kSE2});
  p->ground_truth.SetPose(key, truth);
}

void AddLandmark(Problem* p, const Key& key, const Point2& truth) {
  p->graph.AddVariable(Variable{key, VariableKind::kLandmark, Space::kR2});
  p->ground_truth.SetPoint(key, truth);
}

void AddPrior(Problem* p, MeasurementSampler* m, const Key& key, const Pose2& truth,
              const Eigen::Vector3d& sigmas) {
  p->graph.AddFactor(
      FactorPtr(SE2PriorFactor::Create(key, m->PriorMean(truth, sigmas), Covariance(sigmas))));
}

void AddRelative(Problem* p, MeasurementSampler* m, const Key& ki, const Key& kj,
                 const Eigen::Vector3d& sigmas) {
  const Pose2 xi = p->ground_truth.PoseAt(ki), xj = p->ground_truth.PoseAt(kj);
  p->graph.AddFactor(std::make_shared<SE2BetweenFactor>(ki, kj, Xyt(m->Relative(xi, xj, sigmas)),
                                                        Covariance(sigmas)));
}

double TrueDistance(const Problem& p, const Key& a, const Key& b) {
  return (p.ground_truth.PointAt(a) - p.ground_truth.PointAt(b)).norm();
}

void AddRange(Problem* p, MeasurementSampler* m, RangeFactor::Kind kind, const Key& a, const Key& b,
              double sigma) {
  const double r = m->Range(TrueDistance(*p, a, b), sigma);
  p->graph.AddFactor(std::make_shared<RangeFactor>(kind, a, b, r, sigma));
}

// A uniformly random permutation of `items` (Fisher-Yates).
template <typename T>
void Shuffle(std::vector<T>* items, Rng& rng) {
  for (int i = static_cast<int>(items->size()) - 1; i > 0; --i)
    std::swap((*items)[i], (*items)[rng.UniformInt(i + 1)]);
}

}  // namespace

// --- 1. Pose graph --------------------------------------------------------------

void PoseGraphOptions::Validate() const {
  generator_checks::RequireAtLeast(num_poses, 1, "num_poses");
  generator_checks::RequireAtLeast(grid_size, 2, "grid_size");
  generator_checks::RequirePositive(cell_scale, "cell_scale");
  generator_checks::RequireProbability(loop_closure_probability, "loop_closure_probability");
  generator_checks::RequireSigmas(prior_sigmas, "prior_sigmas");
  generator_checks::RequireSigmas(odometry_sigmas, "odometry_sigmas");
}

Problem GeneratePoseGraph(const PoseGraphOptions& o, std::uint64_t seed) {
  o.Validate();
  Rng geometry(seed, kGeometryStream);
  Rng existence(seed, kExistenceStream);
  MeasurementSampler sampler(seed, o.noise_free);
  const VertexBox grid{0, o.grid_size - 1};
  auto inside = [&](const GridPose& g) { return grid.Contains(g.ix, g.iy); };

  Problem p;
  GridPose g;  // (0, 0), heading 0
  for (int k = 0; k < o.num_poses; ++k) {
    if (k > 0) g = Move(g, ChooseNonReverse(g, geometry, inside));
    AddPose(&p, Name('X', k), ToPose(g, o.cell_scale));
  }
  AddPrior(&p, &sampler, "X0", p.ground_truth.PoseAt("X0"), o.prior_sigmas);
  for (int k = 1; k < o.num_poses; ++k)
    AddRelative(&p, &sampler, Name('X', k - 1), Name('X', k), o.odometry_sigmas);
  for (int k = 2; k < o.num_poses; ++k) {
    // Both draws always happen, so the closures are nested in the probability.
    const double u = existence.Uniform();
    const int j = static_cast<int>(existence.UniformInt(k - 1));
    if (u < o.loop_closure_probability)
      AddRelative(&p, &sampler, Name('X', k), Name('X', j), o.odometry_sigmas);
  }
  p.metadata = Metadata(kPoseGraphKind, o.ToJson(), seed);
  return p;
}

// --- 2. Single-robot range-only ---------------------------------------------------

void RangeOnlyOptions::Validate() const {
  generator_checks::RequireAtLeast(num_poses, 1, "num_poses");
  generator_checks::RequireAtLeast(first_vertex, 1, "first_vertex");
  generator_checks::RequireAtLeast(area_vertices, 2, "area_vertices");
  generator_checks::RequireAtLeast(num_landmarks, 1, "num_landmarks");
  const int side = first_vertex + area_vertices;
  generator_checks::RequireAtMost(num_landmarks, side * side - area_vertices * area_vertices,
                                  "num_landmarks");
  generator_checks::RequirePositive(cell_scale, "cell_scale");
  generator_checks::RequireProbability(range_probability, "range_probability");
  generator_checks::RequirePositive(range_sigma, "range_sigma");
  generator_checks::RequireSigmas(odometry_sigmas, "odometry_sigmas");
  generator_checks::RequireSigmas(prior_sigmas, "prior_sigmas");
}

Problem GenerateRangeOnly(const RangeOnlyOptions& o, std::uint64_t seed) {
  o.Validate();
  Rng geometry(seed, kGeometryStream);
  Rng existence(seed, kExistenceStream);
  MeasurementSampler sampler(seed, o.noise_free);
  const VertexBox area{o.first_vertex, o.first_vertex + o.area_vertices - 1};

  Problem p;
  GridPose g;
  g.ix = o.first_vertex + static_cast<int>(geometry.UniformInt(o.area_vertices));
  g.iy = o.first_vertex + static_cast<int>(geometry.UniformInt(o.area_vertices));
  g.dir = static_cast<int>(geometry.UniformInt(4));
  for (int k = 0; k < o.num_poses; ++k) {
    if (k > 0) g = Move(g, ChooseWeighted(g, geometry, area));
    AddPose(&p, Name('X', k), ToPose(g, o.cell_scale));
  }
  // Landmarks after the trajectory, so that adding landmarks keeps the path.
  std::vector<std::pair<int, int>> candidates;
  const int side = area.hi + 1;
  for (int iy = 0; iy < side; ++iy)
    for (int ix = 0; ix < side; ++ix)
      if (!area.Contains(ix, iy) && !(ix == 0 && iy == 0)) candidates.emplace_back(ix, iy);
  std::vector<Key> landmarks;
  for (int l = 0; l < o.num_landmarks; ++l) {
    std::pair<int, int> vertex{0, 0};
    if (l > 0) {  // partial Fisher-Yates over the remaining candidates
      const int i = l - 1;
      const int j = i + static_cast<int>(geometry.UniformInt(candidates.size() - i));
      std::swap(candidates[i], candidates[j]);
      vertex = candidates[i];
    }
    landmarks.push_back(Name('L', l));
    AddLandmark(&p, landmarks.back(),
                Point2(o.cell_scale * vertex.first, o.cell_scale * vertex.second));
  }

  auto add_ranges = [&](const Key& pose) {
    for (const Key& l : landmarks)
      if (existence.Uniform() < o.range_probability)
        AddRange(&p, &sampler, RangeFactor::Kind::kSE2R2, pose, l, o.range_sigma);
  };
  AddPrior(&p, &sampler, "X0", p.ground_truth.PoseAt("X0"), o.prior_sigmas);
  add_ranges("X0");
  for (int k = 1; k < o.num_poses; ++k) {
    AddRelative(&p, &sampler, Name('X', k - 1), Name('X', k), o.odometry_sigmas);
    add_ranges(Name('X', k));
  }
  p.metadata = Metadata(kRangeOnlyKind, o.ToJson(), seed);
  return p;
}

// --- 3. Multi-robot range-only -----------------------------------------------------

namespace {
constexpr char kRobotNames[] = "ABCDEFGHIJ";
}

void MultiRobotRangeOptions::Validate() const {
  generator_checks::RequireAtLeast(num_robots, 1, "num_robots");
  generator_checks::RequireAtMost(num_robots, 10, "num_robots");
  generator_checks::RequireAtLeast(num_poses, 1, "num_poses");
  generator_checks::RequireAtLeast(grid_size, 2, "grid_size");
  generator_checks::RequirePositive(cell_scale, "cell_scale");
  generator_checks::RequireProbability(range_probability, "range_probability");
  generator_checks::RequirePositive(range_sigma, "range_sigma");
  generator_checks::RequireSigmas(prior_sigmas, "prior_sigmas");
  generator_checks::RequireSigmas(odometry_sigmas, "odometry_sigmas");
}

Problem GenerateMultiRobotRange(const MultiRobotRangeOptions& o, std::uint64_t seed) {
  o.Validate();
  Rng geometry(seed, kGeometryStream);
  Rng existence(seed, kExistenceStream);
  MeasurementSampler sampler(seed, o.noise_free);
  const VertexBox grid{0, o.grid_size - 1};
  const int R = o.num_robots, T = o.num_poses;

  std::vector<GridPose> current(R);
  for (int r = 1; r < R; ++r) {
    current[r].ix = static_cast<int>(geometry.UniformInt(o.grid_size));
    current[r].iy = static_cast<int>(geometry.UniformInt(o.grid_size));
    current[r].dir = static_cast<int>(geometry.UniformInt(4));
  }
  std::vector<std::vector<GridPose>> path(R);
  for (int r = 0; r < R; ++r) path[r].push_back(current[r]);
  for (int t = 1; t < T; ++t) {
    for (int r = 0; r < R; ++r) {
      auto free = [&](const GridPose& g) {
        if (!grid.Contains(g.ix, g.iy)) return false;
        for (int q = 0; q < R; ++q)
          if (q != r && current[q].ix == g.ix && current[q].iy == g.iy) return false;
        return true;
      };
      auto inside = [&](const GridPose& g) { return grid.Contains(g.ix, g.iy); };
      int turn = ChooseNonReverse(current[r], geometry, free);
      if (turn < 0) turn = ChooseNonReverse(current[r], geometry, inside);
      current[r] = Move(current[r], turn);
      path[r].push_back(current[r]);
    }
  }

  Problem p;
  for (int r = 0; r < R; ++r)
    for (int t = 0; t < T; ++t)
      AddPose(&p, Name(kRobotNames[r], t), ToPose(path[r][t], o.cell_scale));
  const Key a0 = Name(kRobotNames[0], 0);
  AddPrior(&p, &sampler, a0, p.ground_truth.PoseAt(a0), o.prior_sigmas);
  for (int r = 0; r < R; ++r)
    for (int t = 1; t < T; ++t)
      AddRelative(&p, &sampler, Name(kRobotNames[r], t - 1), Name(kRobotNames[r], t),
                  o.odometry_sigmas);
  for (int t = 0; t < T; ++t)
    for (int a = 0; a < R; ++a)
      for (int b = a + 1; b < R; ++b)
        if (existence.Uniform() < o.range_probability)
          AddRange(&p, &sampler, RangeFactor::Kind::kSE2SE2, Name(kRobotNames[a], t),
                   Name(kRobotNames[b], t), o.range_sigma);
  p.metadata = Metadata(kMultiRobotRangeKind, o.ToJson(), seed);
  return p;
}

// --- 4. Sensor network localization -------------------------------------------------

void SensorNetworkOptions::Validate() const {
  generator_checks::RequireAtLeast(num_unknown, 1, "num_unknown");
  generator_checks::RequireAtLeast(num_anchors, 0, "num_anchors");
  generator_checks::RequirePositive(range_sigma, "range_sigma");
  generator_checks::RequirePositive(detection_scale, "detection_scale");
}

Problem GenerateSensorNetwork(const SensorNetworkOptions& o, std::uint64_t seed) {
  o.Validate();
  Rng geometry(seed, kGeometryStream);
  Rng existence(seed, kExistenceStream);
  MeasurementSampler sampler(seed, o.noise_free);
  const int U = o.num_unknown, A = o.num_anchors;
  const bool paper_layout = !o.random_layout && U == 4 && A == 2;

  // Positions of sensors 0..U-1 then anchors U..U+A-1 (the paper's raw_data:
  // sensors 1-4 unknown, 5-6 known).
  std::vector<Point2> position;
  if (paper_layout) {
    position = {{0.57, 0.91}, {0.10, 0.37}, {0.26, 0.14}, {0.85, 0.04}, {0.50, 0.30}, {0.30, 0.70}};
  } else {
    for (int i = 0; i < U + A; ++i) {
      const double x = geometry.Uniform();
      const double y = geometry.Uniform();
      position.emplace_back(x, y);
    }
  }

  Problem p;
  for (int i = 0; i < U; ++i) {
    const Key key = std::to_string(i);
    p.graph.AddVariable(Variable{key, VariableKind::kPose, Space::kR2});
    p.ground_truth.SetPoint(key, position[i]);
  }
  const double two_r2 = 2.0 * o.detection_scale * o.detection_scale;
  for (int i = 0; i < U; ++i) {
    for (int j = U + A - 1; j > i; --j) {
      const double d = (position[i] - position[j]).norm();
      const bool observed = existence.Uniform() < std::exp(-d * d / two_r2);
      const double y = observed ? sampler.Range(d, o.range_sigma) : 0.0;
      const int w = observed ? 1 : 0;
      if (j >= U) {
        p.graph.AddFactor(std::make_shared<SensorRangeFactor>(std::to_string(i), position[j], y,
                                                              o.range_sigma, w, o.detection_scale));
      } else {
        p.graph.AddFactor(std::make_shared<SensorRangeFactor>(
            std::to_string(i), std::to_string(j), y, o.range_sigma, w, o.detection_scale));
      }
    }
  }
  nlohmann::json anchors = nlohmann::json::array();
  for (int j = U; j < U + A; ++j) anchors.push_back({position[j][0], position[j][1]});
  nlohmann::json parameters = o.ToJson();
  parameters["layout"] = paper_layout ? "paper" : "uniform";
  p.metadata = Metadata(kSensorNetworkKind, std::move(parameters), seed);
  p.metadata["anchors"] = anchors;
  return p;
}

// --- 5. Range-only with ambiguous data association ------------------------------------

void AmbiguousRangeOptions::Validate() const {
  generator_checks::RequireAtLeast(num_poses, 1, "num_poses");
  generator_checks::RequirePositive(side_length, "side_length");
  if (!std::isfinite(turn_radians))
    generator_checks::Invalid("turn_radians",
                              "must be finite, got " + generator_checks::Str(turn_radians));
  if (landmarks.empty()) generator_checks::Invalid("landmarks", "must hold at least one landmark");
  for (const Point2& l : landmarks)
    if (!l.allFinite()) generator_checks::Invalid("landmarks", "must have finite coordinates");
  generator_checks::RequireProbability(ambiguous_fraction, "ambiguous_fraction");
  const int L = static_cast<int>(landmarks.size());
  if (ambiguous_fraction > 0.0 && L < 2)
    generator_checks::Invalid("landmarks",
                              "must hold at least 2 landmarks for ambiguous ranges, got 1");
  if (num_components != 0) {
    generator_checks::RequireAtLeast(num_components, 2, "num_components");
    generator_checks::RequireAtMost(num_components, L, "num_components");
  }
  generator_checks::RequirePositive(range_sigma, "range_sigma");
  generator_checks::RequireSigmas(prior_sigmas, "prior_sigmas");
  generator_checks::RequireSigmas(odometry_sigmas, "odometry_sigmas");
}

Problem GenerateAmbiguousRange(const AmbiguousRangeOptions& o, std::uint64_t seed) {
  o.Validate();
  MeasurementSampler sampler(seed, o.noise_free);
  Rng selection_rng(seed, kSelectionStream);
  Rng order_rng(seed, kOrderStream);
  const int L = static_cast<int>(o.landmarks.size());
  const int K = o.num_components == 0 ? L : o.num_components;

  Problem p;
  Pose2 x;
  const Pose2 step(o.side_length, 0.0, o.turn_radians);
  for (int k = 0; k < o.num_poses; ++k) {
    if (k > 0) x = x.Compose(step);
    AddPose(&p, Name('X', k), x);
  }
  std::vector<Key> lmk;
  for (int l = 0; l < L; ++l) {
    lmk.push_back(Name('L', l + 1));
    AddLandmark(&p, lmk.back(), o.landmarks[l]);
  }
  AddPrior(&p, &sampler, "X0", p.ground_truth.PoseAt("X0"), o.prior_sigmas);
  for (int k = 1; k < o.num_poses; ++k)
    AddRelative(&p, &sampler, Name('X', k - 1), Name('X', k), o.odometry_sigmas);

  // Which landmark each later pose sees, and which of those become ambiguous.
  const int eligible = o.num_poses - 1;
  std::vector<int> seen(o.num_poses, 0);
  for (int k = 1; k < o.num_poses; ++k) {
    const Point2 t = p.ground_truth.PointAt(Name('X', k));
    for (int l = 1; l < L; ++l)
      if ((o.landmarks[l] - t).norm() < (o.landmarks[seen[k]] - t).norm()) seen[k] = l;
  }
  std::vector<bool> ambiguous(o.num_poses, false);
  if (o.selection == AmbiguousRangeOptions::Selection::kFirst) {
    const long count = std::lround(o.ambiguous_fraction * eligible);
    for (int k = 1; k <= count && k < o.num_poses; ++k) ambiguous[k] = true;
  } else {
    for (int k = 1; k < o.num_poses; ++k)
      ambiguous[k] = selection_rng.Uniform() < o.ambiguous_fraction;
  }

  for (int l = 0; l < L; ++l)
    AddRange(&p, &sampler, RangeFactor::Kind::kSE2R2, "X0", lmk[l], o.range_sigma);
  for (int k = 1; k < o.num_poses; ++k) {
    const Key pose = Name('X', k);
    // The alternatives' order is drawn for every eligible range, so that it
    // does not depend on the fraction or the selection.
    std::vector<int> others;
    for (int l = 0; l < L; ++l)
      if (l != seen[k]) others.push_back(l);
    Shuffle(&others, order_rng);
    if (!ambiguous[k]) {
      AddRange(&p, &sampler, RangeFactor::Kind::kSE2R2, pose, lmk[seen[k]], o.range_sigma);
      continue;
    }
    std::vector<int> hypotheses{seen[k]};
    hypotheses.insert(hypotheses.end(), others.begin(), others.begin() + (K - 1));
    if (o.observed_order == AmbiguousRangeOptions::ObservedOrder::kLandmarkOrder)
      std::sort(hypotheses.begin(), hypotheses.end());
    std::vector<Key> observed;
    for (int l : hypotheses) observed.push_back(lmk[l]);
    const double z = sampler.Range(TrueDistance(p, pose, lmk[seen[k]]), o.range_sigma);
    p.graph.AddFactor(std::make_shared<DataAssociationFactor>(
        pose, observed, std::vector<double>(K, 1.0 / K), "SE2R2RangeGaussianLikelihoodFactor",
        std::vector<double>{z}, std::vector<double>{o.range_sigma}));
  }

  nlohmann::json parameters = o.ToJson();
  parameters["num_components"] = K;  // the number used (0 means all landmarks)
  p.metadata = Metadata(kAmbiguousRangeKind, std::move(parameters), seed);
  return p;
}

// --- Parameters: one list per generator (metadata and suite params) -------

namespace {

template <typename O, typename V>
void PoseGraphParams(O& o, V&& field) {
  field("num_poses", o.num_poses);
  field("grid_size", o.grid_size);
  field("cell_scale", o.cell_scale);
  field("loop_closure_probability", o.loop_closure_probability);
  field("prior_sigmas", o.prior_sigmas);
  field("odometry_sigmas", o.odometry_sigmas);
  field("noise_free", o.noise_free);
}

template <typename O, typename V>
void RangeOnlyParams(O& o, V&& field) {
  field("num_poses", o.num_poses);
  field("num_landmarks", o.num_landmarks);
  field("first_vertex", o.first_vertex);
  field("area_vertices", o.area_vertices);
  field("cell_scale", o.cell_scale);
  field("range_probability", o.range_probability);
  field("range_sigma", o.range_sigma);
  field("odometry_sigmas", o.odometry_sigmas);
  field("prior_sigmas", o.prior_sigmas);
  field("noise_free", o.noise_free);
}

template <typename O, typename V>
void MultiRobotRangeParams(O& o, V&& field) {
  field("num_robots", o.num_robots);
  field("num_poses", o.num_poses);
  field("grid_size", o.grid_size);
  field("cell_scale", o.cell_scale);
  field("range_probability", o.range_probability);
  field("range_sigma", o.range_sigma);
  field("prior_sigmas", o.prior_sigmas);
  field("odometry_sigmas", o.odometry_sigmas);
  field("noise_free", o.noise_free);
}

template <typename O, typename V>
void SensorNetworkParams(O& o, V&& field) {
  field("num_unknown", o.num_unknown);
  field("num_anchors", o.num_anchors);
  field("random_layout", o.random_layout);
  field("range_sigma", o.range_sigma);
  field("detection_scale", o.detection_scale);
  field("noise_free", o.noise_free);
}

// The scalar and vector fields; landmarks, selection and observed_order are
// written and read beside the list (their JSON shapes are their own).
template <typename O, typename V>
void AmbiguousRangeParams(O& o, V&& field) {
  field("num_poses", o.num_poses);
  field("side_length", o.side_length);
  field("turn_radians", o.turn_radians);
  field("ambiguous_fraction", o.ambiguous_fraction);
  field("num_components", o.num_components);
  field("range_sigma", o.range_sigma);
  field("prior_sigmas", o.prior_sigmas);
  field("odometry_sigmas", o.odometry_sigmas);
  field("noise_free", o.noise_free);
}

}  // namespace

#define NSFG_GENERATOR_PARAMS(Options, List)                                                 \
  nlohmann::json Options::ToJson() const {                                                   \
    return internal::WriteParams(*this, [](auto& o, auto&& f) { List(o, f); });              \
  }                                                                                          \
  Options Options::FromJson(const nlohmann::json& params, const std::string& where) {        \
    return internal::ParamsFromJson<Options>(                                                \
        params, where, [](auto& o, auto&& f) { List(o, f); }, [](JsonFields&, Options&) {}); \
  }
NSFG_GENERATOR_PARAMS(PoseGraphOptions, PoseGraphParams)
NSFG_GENERATOR_PARAMS(RangeOnlyOptions, RangeOnlyParams)
NSFG_GENERATOR_PARAMS(MultiRobotRangeOptions, MultiRobotRangeParams)
NSFG_GENERATOR_PARAMS(SensorNetworkOptions, SensorNetworkParams)
#undef NSFG_GENERATOR_PARAMS

nlohmann::json AmbiguousRangeOptions::ToJson() const {
  nlohmann::json j =
      internal::WriteParams(*this, [](auto& o, auto&& f) { AmbiguousRangeParams(o, f); });
  nlohmann::json xy = nlohmann::json::array();
  for (const Point2& l : landmarks) xy.push_back({l[0], l[1]});
  j["landmarks"] = xy;
  j["selection"] = selection == Selection::kFirst ? "first" : "random";
  j["observed_order"] = observed_order == ObservedOrder::kLandmarkOrder ? "landmark" : "true-first";
  return j;
}

AmbiguousRangeOptions AmbiguousRangeOptions::FromJson(const nlohmann::json& params,
                                                      const std::string& where) {
  std::string selection = "first", order = "landmark";
  AmbiguousRangeOptions o = internal::ParamsFromJson<AmbiguousRangeOptions>(
      params, where, [](auto& x, auto&& v) { AmbiguousRangeParams(x, v); },
      [&](JsonFields& f, AmbiguousRangeOptions& x) {
        if (f.Has("landmarks")) {
          const nlohmann::json& v = f.Raw("landmarks");
          if (!v.is_array()) f.Fail("landmarks", "a list of [x, y] pairs", v);
          x.landmarks.clear();
          for (const nlohmann::json& xy : v) {
            if (!xy.is_array() || xy.size() != 2 || !xy[0].is_number() || !xy[1].is_number())
              f.Fail("landmarks", "a list of [x, y] pairs", v);
            x.landmarks.emplace_back(xy[0].get<double>(), xy[1].get<double>());
          }
        }
        f.String("selection", &selection);
        f.String("observed_order", &order);
      });
  if (selection != "first" && selection != "random")
    throw InputError(where + ".selection: expected first or random, got \"" + selection + "\"");
  if (order != "landmark" && order != "true-first")
    throw InputError(where + ".observed_order: expected landmark or true-first, got \"" + order +
                     "\"");
  o.selection = selection == "random" ? Selection::kRandom : Selection::kFirst;
  o.observed_order =
      order == "true-first" ? ObservedOrder::kTrueFirst : ObservedOrder::kLandmarkOrder;
  return o;
}

}  // namespace nsfg
