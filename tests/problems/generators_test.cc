// Problem generators (problems/generators.h) and the Plaza1 builder
// (problems/plaza1.h): determinism, structure, file round trips, time steps,
// noise statistics and option validation.
#include "problems/generators.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "problems/core.h"
#include "problems/factors.h"
#include "problems/fg_io.h"
#include "problems/plaza1.h"
#include "problems/steps.h"

namespace nsfg {
namespace {

Key X(int k) { return std::string("X").append(std::to_string(k)); }

std::string Bytes(const Problem& p) {
  std::ostringstream out;
  WriteFg(p, out);
  return out.str();
}

int Count(const FactorGraph& g, const std::string& type) {
  const auto counts = g.FactorCounts();
  const auto it = counts.find(type);
  return it == counts.end() ? 0 : it->second;
}

constexpr const char* kPr = "UnarySE2ApproximateGaussianPriorFactor";
constexpr const char* kOd = "SE2RelativeGaussianLikelihoodFactor";
constexpr const char* kRg = "SE2R2RangeGaussianLikelihoodFactor";
constexpr const char* kRR = "SE2SE2RangeGaussianLikelihoodFactor";
constexpr const char* kDA = "AmbiguousDataAssociationFactor";
constexpr const char* kUU = "UncertainUnaryR2RangeGaussianPriorFactor";
constexpr const char* kUR = "UncertainR2RangeGaussianLikelihoodFactor";

// Every generator with its default options, as a function of the seed.
std::vector<std::pair<std::string, std::function<Problem(std::uint64_t)>>> AllGenerators(
    bool noise_free = false) {
  PoseGraphOptions pg;
  pg.noise_free = noise_free;
  RangeOnlyOptions ro;
  ro.noise_free = noise_free;
  MultiRobotRangeOptions mr;
  mr.noise_free = noise_free;
  SensorNetworkOptions sn;
  sn.noise_free = noise_free;
  AmbiguousRangeOptions ar;
  ar.noise_free = noise_free;
  return {
      {kPoseGraphKind, [=](std::uint64_t s) { return GeneratePoseGraph(pg, s); }},
      {kRangeOnlyKind, [=](std::uint64_t s) { return GenerateRangeOnly(ro, s); }},
      {kMultiRobotRangeKind, [=](std::uint64_t s) { return GenerateMultiRobotRange(mr, s); }},
      {kSensorNetworkKind, [=](std::uint64_t s) { return GenerateSensorNetwork(sn, s); }},
      {kAmbiguousRangeKind, [=](std::uint64_t s) { return GenerateAmbiguousRange(ar, s); }},
  };
}

// Normalised measurement errors of a problem against its ground truth:
// SE(2) factors give Log((Xi^-1 Xj)^-1 M) / sigma per coordinate (priors
// Log(X^-1 P)), ranges (r - d) / sigma.
struct Errors {
  std::vector<double> se2[3];
  std::vector<double> prior[3];
  std::vector<double> range;
  double max_abs = 0.0;  // unnormalised
  void Add(std::vector<double>* v, double e, double sigma) {
    v->push_back(e / sigma);
    max_abs = std::max(max_abs, std::abs(e));
  }
};

Errors MeasurementErrors(const Problem& p) {
  Errors out;
  const Values& truth = p.ground_truth;
  for (const FactorPtr& f : p.graph.factors()) {
    if (auto* b = dynamic_cast<const SE2BetweenFactor*>(f.get())) {
      const Pose2 exact = truth.PoseAt(b->keys()[0]).Between(truth.PoseAt(b->keys()[1]));
      const Eigen::Vector3d e = exact.Between(b->measured()).Log();
      for (int i = 0; i < 3; ++i)
        out.Add(&out.se2[i], e[i], std::sqrt(b->noise().covariance()(i, i)));
    } else if (auto* pr = dynamic_cast<const SE2PriorFactor*>(f.get())) {
      const Eigen::Vector3d e = truth.PoseAt(pr->keys()[0]).Between(pr->mean()).Log();
      for (int i = 0; i < 3; ++i)
        out.Add(&out.prior[i], e[i], std::sqrt(pr->noise().covariance()(i, i)));
    } else if (auto* r = dynamic_cast<const RangeFactor*>(f.get())) {
      const double d = (truth.PointAt(r->keys()[0]) - truth.PointAt(r->keys()[1])).norm();
      out.Add(&out.range, r->range() - d, r->sigma());
    } else if (auto* da = dynamic_cast<const DataAssociationFactor*>(f.get())) {
      // Which hypothesis is true is not recorded in the factor: take the one
      // with the smallest error (exactly the true one for noise-free data).
      const auto& c = dynamic_cast<const RangeFactor&>(da->component(0));
      double best = 1e300;
      for (const Key& l : da->observed()) {
        const double d = (truth.PointAt(da->keys()[0]) - truth.PointAt(l)).norm();
        if (std::abs(c.range() - d) < std::abs(best)) best = c.range() - d;
      }
      out.max_abs = std::max(out.max_abs, std::abs(best));
    } else if (auto* s = dynamic_cast<const SensorRangeFactor*>(f.get())) {
      if (!s->observed()) continue;
      // Fields: "i center cx cy mu y ..." (unary) or "i j y ..." (binary).
      std::istringstream fields(s->FgFields());
      std::string key, word;
      Point2 other;
      double y = 0.0;
      fields >> key;
      if (s->unary()) {
        fields >> word >> other[0] >> other[1] >> word >> y;
      } else {
        fields >> word >> y;
        other = truth.PointAt(word);
      }
      const double d = (truth.PointAt(key) - other).norm();
      out.Add(&out.range, y - d, 0.02);
    }
  }
  return out;
}

// Mean ~ 0 and variance ~ 1 within 4 standard errors.
void ExpectStandardNormal(const std::vector<double>& z, const std::string& what) {
  const double n = static_cast<double>(z.size());
  ASSERT_GT(n, 100) << what;
  double mean = 0.0;
  for (double v : z) mean += v;
  mean /= n;
  double var = 0.0;
  for (double v : z) var += (v - mean) * (v - mean);
  var /= n - 1.0;
  EXPECT_LT(std::abs(mean), 4.0 / std::sqrt(n)) << what << " mean over " << n;
  EXPECT_LT(std::abs(var - 1.0), 4.0 * std::sqrt(2.0 / n)) << what << " variance over " << n;
}

// --- Determinism and file round trips ---------------------------------------------

TEST(Generators, SameSeedSameBytesDifferentSeedsDiffer) {
  for (const auto& [kind, generate] : AllGenerators()) {
    const std::string a = Bytes(generate(7));
    EXPECT_EQ(a, Bytes(generate(7))) << kind;
    EXPECT_NE(a, Bytes(generate(8))) << kind;
  }
}

TEST(Generators, WriteReadWriteIsByteIdentical) {
  for (bool noise_free : {false, true}) {
    for (const auto& [kind, generate] : AllGenerators(noise_free)) {
      const Problem p = generate(3);
      const std::string bytes = Bytes(p);
      std::istringstream in(bytes);
      const Problem q = ReadFg(in, kind + ".fg");
      EXPECT_EQ(bytes, Bytes(q)) << kind;
      EXPECT_EQ(q.metadata["generator"], kind);
      EXPECT_EQ(q.metadata["seed"], 3u);
      EXPECT_EQ(q.metadata["schema_version"], kProblemSchemaVersion);
      EXPECT_EQ(q.metadata["parameters"]["noise_free"], noise_free);
    }
  }
}

// --- Structure of the defaults (docs/MODEL.md §11) -------------------------------

TEST(Generators, PoseGraphDefaultsAreThePapersGraphs) {
  for (std::uint64_t seed : {1, 2, 3}) {
    const Problem p = GeneratePoseGraph({}, seed);
    EXPECT_EQ(p.graph.dimension(), 30);
    EXPECT_EQ(p.graph.num_factors(), 18);
    EXPECT_EQ(Count(p.graph, kPr), 1);
    EXPECT_EQ(Count(p.graph, kOd), 17);
    EXPECT_EQ(PlanSteps(p.graph).num_steps(), 10);
    // Grid {0,20,40}^2, axis headings, no reversal on a 3x3 grid, loop
    // closures X_k -> X_j with j <= k - 2 in time order after the odometry.
    for (int k = 0; k < 10; ++k) {
      const Pose2 x = p.ground_truth.PoseAt(X(k));
      EXPECT_TRUE(x.x() == 0 || x.x() == 20 || x.x() == 40) << x.x();
      EXPECT_TRUE(x.y() == 0 || x.y() == 20 || x.y() == 40) << x.y();
    }
    const auto& f = p.graph.factors();
    for (int k = 1; k <= 9; ++k) {
      EXPECT_EQ(f[k]->keys()[0], X(k - 1));
      EXPECT_EQ(f[k]->keys()[1], X(k));
    }
    for (int k = 2; k <= 9; ++k) {
      const auto& lc = f[8 + k]->keys();
      EXPECT_EQ(lc[0], X(k));
      EXPECT_LE(std::stoi(lc[1].substr(1)), k - 2);
    }
  }
}

TEST(Generators, RangeOnlyDefaultsAreThePapersGraphs) {
  for (std::uint64_t seed : {1, 2, 3, 4}) {
    const Problem p = GenerateRangeOnly({}, seed);
    EXPECT_EQ(p.graph.dimension(), 14);
    EXPECT_EQ(Count(p.graph, kPr), 1);
    EXPECT_EQ(Count(p.graph, kOd), 3);
    EXPECT_EQ(Count(p.graph, kRg), 4);
    EXPECT_EQ(PlanSteps(p.graph).num_steps(), 4);
    // File order: prior, range X0, then odometry/range pairs.
    const auto& f = p.graph.factors();
    EXPECT_EQ(std::string(f[0]->TypeName()), kPr);
    EXPECT_EQ(std::string(f[1]->TypeName()), kRg);
    for (int k = 1; k <= 3; ++k) {
      EXPECT_EQ(std::string(f[2 * k]->TypeName()), kOd);
      EXPECT_EQ(std::string(f[2 * k + 1]->TypeName()), kRg);
    }
    for (int k = 0; k < 4; ++k) {  // the robot area {40, 60, 80}^2
      const Pose2 x = p.ground_truth.PoseAt(X(k));
      EXPECT_GE(std::min(x.x(), x.y()), 40.0);
      EXPECT_LE(std::max(x.x(), x.y()), 80.0);
    }
    EXPECT_EQ(p.ground_truth.PointAt("L0"), Point2(0, 0));
  }
  RangeOnlyOptions more;
  more.num_landmarks = 3;
  const Problem p = GenerateRangeOnly(more, 5);
  EXPECT_EQ(p.graph.dimension(), 12 + 6);
  EXPECT_EQ(Count(p.graph, kRg), 12);
  // Extra landmarks keep the trajectory.
  const Problem q = GenerateRangeOnly({}, 5);
  for (int k = 0; k < 4; ++k) {
    const Key x = X(k);
    EXPECT_EQ(p.ground_truth.At(x), q.ground_truth.At(x));
  }
}

TEST(Generators, MultiRobotDefaultsAreThePapersGraphs) {
  for (std::uint64_t seed : {1, 2, 3}) {
    const Problem p = GenerateMultiRobotRange({}, seed);
    EXPECT_EQ(p.graph.dimension(), 54);
    EXPECT_EQ(Count(p.graph, kPr), 1);
    EXPECT_EQ(Count(p.graph, kOd), 15);
    EXPECT_EQ(Count(p.graph, kRR), 18);
    EXPECT_EQ(PlanSteps(p.graph).num_steps(), 6);
    EXPECT_EQ(p.graph.variables()[0].key, "A0");
    EXPECT_EQ(p.graph.variables()[6].key, "B0");
    EXPECT_EQ(p.graph.factors()[16]->keys(), (std::vector<Key>{"A0", "B0"}));
    EXPECT_EQ(p.graph.factors()[18]->keys(), (std::vector<Key>{"B0", "C0"}));
  }
}

TEST(Generators, SensorNetworkDefaultIsThePapersLayoutAndOrder) {
  const Problem p = GenerateSensorNetwork({}, 1);
  EXPECT_EQ(p.graph.dimension(), 8);
  EXPECT_EQ(Count(p.graph, kUU), 8);
  EXPECT_EQ(Count(p.graph, kUR), 6);
  const StepPlan plan = PlanSteps(p.graph);
  EXPECT_EQ(plan.num_steps(), 1);
  EXPECT_EQ(p.ground_truth.PointAt("1"), Point2(0.10, 0.37));
  // gen_fg_run.py order: for i, j = 5, 4, ..., i+1 (4, 5 anchors).
  const std::vector<std::vector<Key>> keys = {{"0"}, {"0"},      {"0", "3"}, {"0", "2"}, {"0", "1"},
                                              {"1"}, {"1"},      {"1", "3"}, {"1", "2"}, {"2"},
                                              {"2"}, {"2", "3"}, {"3"},      {"3"}};
  for (int i = 0; i < 14; ++i) EXPECT_EQ(p.graph.factors()[i]->keys(), keys[i]) << i;
  EXPECT_NE(p.graph.factors()[0]->FgFields().find("center 0.3 0.7"), std::string::npos);
  EXPECT_NE(p.graph.factors()[1]->FgFields().find("center 0.5 0.3"), std::string::npos);

  SensorNetworkOptions big;
  big.num_unknown = 6;
  big.num_anchors = 3;
  const Problem q = GenerateSensorNetwork(big, 1);
  EXPECT_EQ(q.graph.dimension(), 12);
  EXPECT_EQ(Count(q.graph, kUU), 18);
  EXPECT_EQ(Count(q.graph, kUR), 15);
}

TEST(Generators, AmbiguousRangeDefaultIsTheAuthorsHandBuiltSet) {
  AmbiguousRangeOptions o;
  o.noise_free = true;
  const Problem p = GenerateAmbiguousRange(o, 1);
  EXPECT_EQ(p.graph.dimension(), 28);
  EXPECT_EQ(Count(p.graph, kPr), 1);
  EXPECT_EQ(Count(p.graph, kOd), 7);
  EXPECT_EQ(Count(p.graph, kRg), 5);
  EXPECT_EQ(Count(p.graph, kDA), 4);
  EXPECT_EQ(PlanSteps(p.graph).num_steps(), 8);
  // Compare with the authors' file when it is there (truth to ~1e-8, their
  // ranges to ~2e-5, structure exactly).
  const std::string path =
      std::string(NSFG_SHARED_DATA) + "/RangeOnlyMultimodalDataAssociation/factor_graph.fg";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "authors' DA file not found at " << path;
  const Problem theirs = ReadFgFile(path);
  ASSERT_EQ(theirs.graph.num_factors(), p.graph.num_factors());
  for (int i = 0; i < p.graph.num_factors(); ++i) {
    EXPECT_STREQ(theirs.graph.factors()[i]->TypeName(), p.graph.factors()[i]->TypeName());
    EXPECT_EQ(theirs.graph.factors()[i]->keys(), p.graph.factors()[i]->keys()) << i;
  }
  for (const Variable& v : p.graph.variables()) {
    const Eigen::VectorXd a = p.ground_truth.At(v.key), b = theirs.ground_truth.At(v.key);
    for (int i = 0; i < 2; ++i) EXPECT_NEAR(a[i], b[i], 1e-7) << v.key;
    if (v.space == Space::kSE2) {
      EXPECT_NEAR(WrapAngle(a[2] - b[2]), 0.0, 1e-7) << v.key;
    }
  }
  for (int i = 8; i < p.graph.num_factors(); ++i) {
    const Factor* f = p.graph.factors()[i].get();
    const Factor* g = theirs.graph.factors()[i].get();
    auto range = [](const Factor* x) {
      if (auto* r = dynamic_cast<const RangeFactor*>(x)) return r->range();
      return dynamic_cast<const RangeFactor&>(
                 dynamic_cast<const DataAssociationFactor*>(x)->component(0))
          .range();
    };
    EXPECT_NEAR(range(f), range(g), 3e-5) << i;
  }
}

TEST(Generators, AmbiguousRangeRandomSelectionIsNestedInTheFraction) {
  AmbiguousRangeOptions o;
  o.num_poses = 40;
  o.selection = AmbiguousRangeOptions::Selection::kRandom;
  o.observed_order = AmbiguousRangeOptions::ObservedOrder::kTrueFirst;
  o.landmarks = {{0, 14.142135623730951}, {0, 34.14213562373095}, {30, 30}, {-20, 10}};
  o.num_components = 3;
  o.noise_free = true;
  std::set<Key> previous;
  for (double fraction : {0.0, 0.25, 0.5, 0.75, 1.0}) {
    o.ambiguous_fraction = fraction;
    const Problem p = GenerateAmbiguousRange(o, 11);
    std::set<Key> observers;
    for (const FactorPtr& f : p.graph.factors()) {
      auto* da = dynamic_cast<const DataAssociationFactor*>(f.get());
      if (!da) continue;
      observers.insert(da->keys()[0]);
      ASSERT_EQ(da->num_components(), 3);
      EXPECT_DOUBLE_EQ(da->weight(0), 1.0 / 3.0);
      // True landmark first: its distance matches the noise-free observation.
      const auto& c = dynamic_cast<const RangeFactor&>(da->component(0));
      const double d =
          (p.ground_truth.PointAt(da->keys()[0]) - p.ground_truth.PointAt(da->observed()[0]))
              .norm();
      EXPECT_NEAR(c.range(), d, 1e-9);
    }
    EXPECT_TRUE(std::includes(observers.begin(), observers.end(), previous.begin(), previous.end()))
        << fraction;
    EXPECT_EQ(observers.count("X0"), 0u);
    if (fraction == 0.0) {
      EXPECT_TRUE(observers.empty());
    }
    if (fraction == 1.0) {
      EXPECT_EQ(observers.size(), 39u);
    }
    previous = observers;
  }
}

// Relative bearings of interior moves: range-only weights 0.5 / 0.2 / 0.2 /
// 0.1 (forward, left, right, reverse); pose-graph uniform over three, never
// reverse.
TEST(Generators, GridMovesFollowTheTurnWeights) {
  auto turn_fractions = [](const Problem& p, double lo, double hi) {
    std::map<int, double> count;
    double n = 0;
    for (const FactorPtr& f : p.graph.factors()) {
      auto* b = dynamic_cast<const SE2BetweenFactor*>(f.get());
      if (!b || b->keys()[1] != X(std::stoi(b->keys()[0].substr(1)) + 1)) continue;
      const Pose2 from = p.ground_truth.PoseAt(b->keys()[0]);
      if (std::min(from.x(), from.y()) <= lo || std::max(from.x(), from.y()) >= hi) continue;
      ++count[static_cast<int>(std::lround(b->measured().theta() / (kPi / 2)))];
      ++n;
    }
    for (auto& [turn, c] : count) c /= n;
    return std::make_pair(count, n);
  };
  RangeOnlyOptions ro;
  ro.noise_free = true;
  ro.num_poses = 4000;
  ro.first_vertex = 1;
  ro.area_vertices = 12;
  const auto [weighted, n1] = turn_fractions(GenerateRangeOnly(ro, 9), 20.0, 240.0);
  ASSERT_GT(n1, 1500);
  // Turns in units of pi/2: reverse is pi, wrapped to -pi.
  const std::map<int, double> expected = {{0, 0.5}, {1, 0.2}, {-1, 0.2}, {-2, 0.1}};
  for (const auto& [turn, target] : expected)
    EXPECT_NEAR(weighted.count(turn) ? weighted.at(turn) : 0.0, target, 4 * std::sqrt(0.25 / n1))
        << "turn " << turn;
  EXPECT_EQ(weighted.count(2), 0u);
  PoseGraphOptions pg;
  pg.noise_free = true;
  pg.num_poses = 3000;
  pg.grid_size = 12;
  pg.loop_closure_probability = 0.0;
  const auto [uniform, n2] = turn_fractions(GeneratePoseGraph(pg, 9), 0.0, 220.0);
  ASSERT_GT(n2, 1500);
  for (int turn : {0, 1, -1}) EXPECT_NEAR(uniform.at(turn), 1.0 / 3.0, 4 * std::sqrt(0.25 / n2));
  EXPECT_EQ(uniform.count(-2) + uniform.count(2), 0u);
}

// --- Noise statistics ------------------------------------------------------------------

TEST(Generators, NoiseFreeMeasurementsEqualTheTruth) {
  for (const auto& [kind, generate] : AllGenerators(true)) {
    for (std::uint64_t seed : {1, 2}) {
      EXPECT_LT(MeasurementErrors(generate(seed)).max_abs, 1e-9) << kind;
    }
  }
}

TEST(Generators, SE2AndRangeNoiseHaveTheConfiguredDistribution) {
  PoseGraphOptions pg;
  pg.num_poses = 3000;
  pg.grid_size = 12;
  pg.odometry_sigmas = {0.5, 0.3, 0.05};
  const Errors pose_graph = MeasurementErrors(GeneratePoseGraph(pg, 21));
  for (int i = 0; i < 3; ++i)
    ExpectStandardNormal(pose_graph.se2[i], "pose-graph SE2 coord " + std::to_string(i));

  RangeOnlyOptions ro;
  ro.num_poses = 1500;
  ro.num_landmarks = 4;
  ro.range_sigma = 1.5;
  const Errors range_only = MeasurementErrors(GenerateRangeOnly(ro, 22));
  ExpectStandardNormal(range_only.range, "range-only ranges");
  for (int i = 0; i < 3; ++i) ExpectStandardNormal(range_only.se2[i], "range-only odometry");

  MultiRobotRangeOptions mr;
  mr.num_poses = 1000;
  mr.grid_size = 30;        // large enough that robots are rarely close (clamp at 0)
  std::vector<double> far;  // ranges whose truth is > 5 sigma away from 0
  const Problem mp = GenerateMultiRobotRange(mr, 23);
  for (const FactorPtr& f : mp.graph.factors())
    if (auto* r = dynamic_cast<const RangeFactor*>(f.get())) {
      const double d =
          (mp.ground_truth.PointAt(r->keys()[0]) - mp.ground_truth.PointAt(r->keys()[1])).norm();
      if (d > 5 * r->sigma()) far.push_back((r->range() - d) / r->sigma());
    }
  ExpectStandardNormal(far, "multi-robot SE2-SE2 ranges");
  EXPECT_GT(far.size(), 2000u);
  for (int i = 0; i < 3; ++i) ExpectStandardNormal(MeasurementErrors(mp).se2[i], "multi odometry");

  // Priors: one per problem, so many problems.
  std::vector<double> prior[3];
  RangeOnlyOptions one;
  one.num_poses = 1;
  for (std::uint64_t seed = 0; seed < 2000; ++seed) {
    const Errors e = MeasurementErrors(GenerateRangeOnly(one, seed));
    for (int i = 0; i < 3; ++i) prior[i].push_back(e.prior[i][0]);
  }
  for (int i = 0; i < 3; ++i) ExpectStandardNormal(prior[i], "prior coord " + std::to_string(i));
}

TEST(Generators, SensorNetworkDetectionAndRangeNoise) {
  // Pair (sensor 1, sensor 2) of the paper's layout: d = |(0.10,0.37) -
  // (0.26,0.14)|, detected with probability exp(-d^2 / (2 R^2)).
  const double d = (Point2(0.10, 0.37) - Point2(0.26, 0.14)).norm();
  const double p_detect = std::exp(-d * d / (2 * 0.3 * 0.3));
  const int n = 2000;
  int detected = 0;
  std::vector<double> z;
  for (int seed = 0; seed < n; ++seed) {
    const Problem p = GenerateSensorNetwork({}, seed);
    const Factor& f = *p.graph.factors()[8];  // (1, 2)
    ASSERT_EQ(f.keys(), (std::vector<Key>{"1", "2"}));
    const auto& s = dynamic_cast<const SensorRangeFactor&>(f);
    if (!s.observed()) {
      EXPECT_NE(f.FgFields().find("1 2 0 "), std::string::npos) << f.FgFields();
      continue;
    }
    ++detected;
    std::istringstream fields(f.FgFields());
    std::string a, b;
    double y = 0;
    fields >> a >> b >> y;
    z.push_back((y - d) / 0.02);
  }
  EXPECT_NEAR(detected, n * p_detect, 4 * std::sqrt(n * p_detect * (1 - p_detect)));
  ExpectStandardNormal(z, "sensor-network ranges");
}

// --- Validation ------------------------------------------------------------------------

template <typename Options, typename Generate>
void ExpectRejected(Options o, const std::function<void(Options*)>& spoil, const std::string& field,
                    Generate generate) {
  spoil(&o);
  try {
    o.Validate();
    ADD_FAILURE() << field << " accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
  EXPECT_THROW(generate(o, 1), std::invalid_argument) << field;
}

TEST(Generators, ValidateRejectsBadOptions) {
  auto pg = [](const PoseGraphOptions& o, int s) { return GeneratePoseGraph(o, s); };
  using PG = PoseGraphOptions;
  ExpectRejected<PG>(
      {}, [](PG* o) { o->num_poses = 0; }, "num_poses", pg);
  ExpectRejected<PG>(
      {}, [](PG* o) { o->grid_size = 1; }, "grid_size", pg);
  ExpectRejected<PG>(
      {}, [](PG* o) { o->cell_scale = -1; }, "cell_scale", pg);
  ExpectRejected<PG>(
      {}, [](PG* o) { o->loop_closure_probability = 1.5; }, "loop_closure_probability", pg);
  ExpectRejected<PG>(
      {}, [](PG* o) { o->odometry_sigmas[2] = -0.1; }, "odometry_sigmas", pg);
  ExpectRejected<PG>(
      {}, [](PG* o) { o->prior_sigmas[0] = std::nan(""); }, "prior_sigmas", pg);

  auto ro = [](const RangeOnlyOptions& o, int s) { return GenerateRangeOnly(o, s); };
  using RO = RangeOnlyOptions;
  ExpectRejected<RO>(
      {}, [](RO* o) { o->num_poses = -3; }, "num_poses", ro);
  ExpectRejected<RO>(
      {}, [](RO* o) { o->range_sigma = -2; }, "range_sigma", ro);
  ExpectRejected<RO>(
      {}, [](RO* o) { o->range_probability = -0.1; }, "range_probability", ro);
  ExpectRejected<RO>(
      {}, [](RO* o) { o->num_landmarks = 17; }, "num_landmarks", ro);
  ExpectRejected<RO>(
      {}, [](RO* o) { o->first_vertex = 0; }, "first_vertex", ro);

  auto mr = [](const MultiRobotRangeOptions& o, int s) { return GenerateMultiRobotRange(o, s); };
  using MR = MultiRobotRangeOptions;
  ExpectRejected<MR>(
      {}, [](MR* o) { o->num_robots = 11; }, "num_robots", mr);
  ExpectRejected<MR>(
      {}, [](MR* o) { o->range_sigma = 0; }, "range_sigma", mr);

  auto sn = [](const SensorNetworkOptions& o, int s) { return GenerateSensorNetwork(o, s); };
  using SN = SensorNetworkOptions;
  ExpectRejected<SN>(
      {}, [](SN* o) { o->num_unknown = 0; }, "num_unknown", sn);
  ExpectRejected<SN>(
      {}, [](SN* o) { o->num_anchors = -1; }, "num_anchors", sn);
  ExpectRejected<SN>(
      {}, [](SN* o) { o->detection_scale = 0; }, "detection_scale", sn);

  auto ar = [](const AmbiguousRangeOptions& o, int s) { return GenerateAmbiguousRange(o, s); };
  using AR = AmbiguousRangeOptions;
  ExpectRejected<AR>(
      {}, [](AR* o) { o->ambiguous_fraction = 1.01; }, "ambiguous_fraction", ar);
  ExpectRejected<AR>(
      {}, [](AR* o) { o->num_components = 3; }, "num_components", ar);
  ExpectRejected<AR>(
      {}, [](AR* o) { o->landmarks.resize(1); }, "landmarks", ar);

  auto pz = [](const Plaza1Options& o, int s) { return GeneratePlaza1(o, s); };
  using PZ = Plaza1Options;
  ExpectRejected<PZ>(
      {}, [](PZ* o) { o->num_poses = 0; }, "num_poses", pz);
  ExpectRejected<PZ>(
      {}, [](PZ* o) { o->ambiguous_fraction = -0.5; }, "ambiguous_fraction", pz);
  ExpectRejected<PZ>(
      {}, [](PZ* o) { o->range_sigma = -1; }, "range_sigma", pz);
  ExpectRejected<PZ>(
      {}, [](PZ* o) { o->range_subsample = 0; }, "range_subsample", pz);
  ExpectRejected<PZ>(
      {}, [](PZ* o) { o->ambiguous_poses = {0}; }, "ambiguous_poses", pz);
}

// --- Plaza1 ----------------------------------------------------------------------------

const std::string kPlazaRaw = std::string(NSFG_SHARED_DATA) + "/Plaza1/raw";
const std::string kPlazaEfg = std::string(NSFG_SHARED_DATA) + "/Plaza1";

#define NSFG_REQUIRE_PLAZA1()                                       \
  do {                                                              \
    if (!std::filesystem::is_directory(kPlazaRaw))                  \
      GTEST_SKIP() << "Plaza1 raw data not found at " << kPlazaRaw; \
  } while (0)

// Parsed once: the raw files are ~1.8 MB.
const Plaza1RawData& PlazaRaw() {
  static const Plaza1RawData raw = ReadPlaza1Raw(kPlazaRaw);
  return raw;
}

Plaza1Options PlazaOptions() {
  Plaza1Options o;
  o.raw_dir = kPlazaRaw;
  return o;
}

TEST(Generators, Plaza1DefaultMatchesTheAuthorsTrimmedGraph) {
  NSFG_REQUIRE_PLAZA1();
  const Problem p = BuildPlaza1(PlazaRaw(), PlazaOptions(), 1);
  EXPECT_EQ(p.graph.dimension(), 95);
  EXPECT_EQ(p.graph.num_variables(), 33);
  EXPECT_EQ(Count(p.graph, kPr), 1);
  EXPECT_EQ(Count(p.graph, kOd), 28);
  EXPECT_EQ(Count(p.graph, kRg), 33);
  EXPECT_EQ(PlanSteps(p.graph).num_steps(), 29);
  EXPECT_NEAR(p.metadata["pose_times"][0].get<double>(), 3856.86, 0.005);
  EXPECT_NEAR(p.metadata["pose_times"][1].get<double>(), 3903.49, 0.005);
  EXPECT_NEAR(p.metadata["pose_times"][28].get<double>(), 3969.52, 0.005);
  EXPECT_NEAR(p.metadata["range_calibration"]["residual_std"].get<double>(), kPlaza1RangeSigma,
              1e-9);
  const std::string bytes = Bytes(p);
  std::istringstream in(bytes);
  EXPECT_EQ(Bytes(ReadFg(in, "plaza1.fg")), bytes);

  const std::string theirs_path = kPlazaEfg + "/Plaza1EFG/factor_graph_trim.fg";
  if (!std::filesystem::exists(theirs_path)) GTEST_SKIP() << "no " << theirs_path;
  const Problem theirs = ReadFgFile(theirs_path);
  // Same variables in the same order, truth within 1e-6 (their GT has more
  // digits than Plaza1_GT.txt).
  ASSERT_EQ(theirs.graph.num_variables(), p.graph.num_variables());
  for (int i = 0; i < p.graph.num_variables(); ++i) {
    const Key& key = p.graph.variables()[i].key;
    ASSERT_EQ(theirs.graph.variables()[i].key, key);
    const Eigen::VectorXd a = p.ground_truth.At(key), b = theirs.ground_truth.At(key);
    for (int j = 0; j < 2; ++j) EXPECT_NEAR(a[j], b[j], 1e-6) << key;
    if (a.size() == 3) {
      EXPECT_NEAR(WrapAngle(a[2] - b[2]), 0.0, 1e-6) << key;
    }
  }
  // Same factors in the same order; ranges within 1e-6; odometry covariances
  // n * C exactly as theirs except X0-X1 (see plaza1.h); measurements close.
  ASSERT_EQ(theirs.graph.num_factors(), p.graph.num_factors());
  const Eigen::Matrix3d unit = Plaza1OdometryUnitCovariance();
  for (int i = 0; i < p.graph.num_factors(); ++i) {
    const Factor* f = p.graph.factors()[i].get();
    const Factor* g = theirs.graph.factors()[i].get();
    ASSERT_STREQ(f->TypeName(), g->TypeName()) << i;
    ASSERT_EQ(f->keys(), g->keys()) << i;
    if (auto* r = dynamic_cast<const RangeFactor*>(f)) {
      EXPECT_NEAR(r->range(), dynamic_cast<const RangeFactor*>(g)->range(), 1e-6) << i;
      EXPECT_EQ(r->sigma(), kPlaza1RangeSigma);
    } else if (auto* b = dynamic_cast<const SE2BetweenFactor*>(f)) {
      auto* c = dynamic_cast<const SE2BetweenFactor*>(g);
      const double n_ours = b->noise().covariance()(0, 0) / unit(0, 0);
      const double n_theirs = c->noise().covariance()(0, 0) / unit(0, 0);
      EXPECT_NEAR(n_ours, std::round(n_ours), 1e-9);
      if (f->keys()[0] == "X0") {
        EXPECT_EQ(std::round(n_ours), 4);
        EXPECT_EQ(std::round(n_theirs), 5);
      } else {
        EXPECT_EQ(b->noise().covariance(), c->noise().covariance()) << f->keys()[0];
      }
      const Eigen::Vector3d e = c->measured().Between(b->measured()).Log();
      EXPECT_LT(e.head<2>().norm(), 0.05) << f->keys()[0];
      EXPECT_LT(std::abs(e[2]), 0.05) << f->keys()[0];
    } else if (auto* pr = dynamic_cast<const SE2PriorFactor*>(f)) {
      EXPECT_EQ(pr->noise().covariance(),
                dynamic_cast<const SE2PriorFactor*>(g)->noise().covariance());
    }
  }
}

TEST(Generators, Plaza1AmbiguousVariantsAreNestedAndInPlace) {
  NSFG_REQUIRE_PLAZA1();
  const Problem base = BuildPlaza1(PlazaRaw(), PlazaOptions(), 5);
  std::set<Key> previous;
  for (double fraction : {0.2, 0.4, 0.6, 1.0}) {
    Plaza1Options o = PlazaOptions();
    o.ambiguous_fraction = fraction;
    const Problem p = BuildPlaza1(PlazaRaw(), o, 5);
    ASSERT_EQ(p.graph.num_factors(), base.graph.num_factors());
    EXPECT_EQ(p.graph.dimension(), 95);
    EXPECT_EQ(PlanSteps(p.graph).num_steps(), 29);
    std::set<Key> observers;
    for (int i = 0; i < p.graph.num_factors(); ++i) {
      const Factor* f = p.graph.factors()[i].get();
      auto* da = dynamic_cast<const DataAssociationFactor*>(f);
      if (!da) {
        EXPECT_EQ(f->FgFields(), base.graph.factors()[i]->FgFields()) << i;
        continue;
      }
      auto* r = dynamic_cast<const RangeFactor*>(base.graph.factors()[i].get());
      ASSERT_NE(r, nullptr) << "DA replaced a non-range factor at " << i;
      observers.insert(da->keys()[0]);
      EXPECT_EQ(da->keys()[0], r->keys()[0]);
      ASSERT_EQ(da->num_components(), 4);
      EXPECT_EQ(da->observed()[0], r->keys()[1]);  // true landmark first
      EXPECT_EQ(std::set<Key>(da->observed().begin(), da->observed().end()),
                (std::set<Key>{"L0", "L1", "L2", "L3"}));
      EXPECT_EQ(da->weight(2), 0.25);
      EXPECT_EQ(dynamic_cast<const RangeFactor&>(da->component(0)).range(), r->range());
    }
    EXPECT_TRUE(std::includes(observers.begin(), observers.end(), previous.begin(), previous.end()))
        << fraction;
    EXPECT_EQ(observers.count("X0"), 0u);
    EXPECT_EQ(observers.count("X9"), 0u);
    if (fraction == 1.0) {
      EXPECT_EQ(observers.size(), 27u);  // every eligible range
    }
    previous = observers;
  }
  // The authors' sets named explicitly give their factor types line by line.
  const std::vector<std::pair<std::string, std::vector<int>>> authors = {
      {"0.2", {8, 15, 24}},
      {"0.4", {4, 8, 11, 12, 15, 18, 19, 24}},
      {"0.6", {1, 2, 3, 4, 8, 10, 11, 12, 15, 18, 19, 21, 24}}};
  Plaza1Options o = PlazaOptions();
  for (const auto& [name, poses] : authors) {
    o.ambiguous_poses = poses;
    const Problem p = BuildPlaza1(PlazaRaw(), o, 5);
    EXPECT_EQ(Count(p.graph, kDA), static_cast<int>(poses.size()));
    const std::string path = kPlazaEfg + "/Plaza1ADA" + name + "EFG/factor_graph_trim.fg";
    if (!std::filesystem::exists(path)) continue;
    const Problem theirs = ReadFgFile(path);
    ASSERT_EQ(theirs.graph.num_factors(), p.graph.num_factors());
    for (int i = 0; i < p.graph.num_factors(); ++i) {
      const Factor* f = p.graph.factors()[i].get();
      const Factor* g = theirs.graph.factors()[i].get();
      ASSERT_STREQ(f->TypeName(), g->TypeName()) << name << " factor " << i;
      if (auto* da = dynamic_cast<const DataAssociationFactor*>(f)) {  // same true landmark
        EXPECT_EQ(da->observed()[0], dynamic_cast<const DataAssociationFactor*>(g)->observed()[0]);
      }
    }
  }
  o.ambiguous_poses = {9};
  EXPECT_THROW(BuildPlaza1(PlazaRaw(), o, 5), std::invalid_argument);
}

TEST(Generators, Plaza1PoseCountAndRawErrors) {
  NSFG_REQUIRE_PLAZA1();
  Plaza1Options o = PlazaOptions();
  o.num_poses = 5;
  const Problem five = BuildPlaza1(PlazaRaw(), o, 1);
  EXPECT_EQ(five.graph.dimension(), 15 + 8);
  o.num_poses = 100000;
  EXPECT_THROW(BuildPlaza1(PlazaRaw(), o, 1), InputError);

  // Missing directory / file: InputError naming the file.
  Plaza1Options missing = PlazaOptions();
  missing.raw_dir = "/nonexistent/plaza";
  try {
    GeneratePlaza1(missing, 1);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/plaza/Plaza1_"), std::string::npos)
        << e.what();
  }
  // A malformed TD row: file and line in the message.
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("nsfg_plaza1_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  for (const char* name : {"Plaza1_DR.txt", "Plaza1_GT.txt", "Plaza1_TL.txt"})
    std::filesystem::copy_file(kPlazaRaw + "/" + name, dir / name,
                               std::filesystem::copy_options::overwrite_existing);
  {
    std::ifstream in(kPlazaRaw + "/Plaza1_TD.txt");
    std::ofstream out(dir / "Plaza1_TD.txt");
    std::string line;
    for (int n = 1; std::getline(in, line); ++n) out << (n == 3 ? "3858.5 2 6 abc" : line) << "\n";
  }
  try {
    ReadPlaza1Raw(dir.string());
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("Plaza1_TD.txt:3: expected a number for range"),
              std::string::npos)
        << e.what();
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace nsfg
