// Simulated benchmark problems: the grid worlds of the NSFG paper's simulated
// data sets (docs/MODEL.md §10.2-§10.6), made reproducible and parameterised.
//
// Every generator is a pure function of (options, seed): all randomness comes
// from nsfg::Rng(seed, stream), so the same inputs give the same Problem bit
// for bit on every platform. Streams are split by purpose so that changing
// one option does not reshuffle unrelated draws:
//   stream 0  geometry (start vertices, headings, moves, landmark placement,
//             sensor positions),
//   stream 1  measurement noise (drawn factor by factor in file order),
//   stream 2  which measurements exist (loop closures, range probability,
//             sensor detection),
//   stream 3  which ranges become ambiguous, stream 4 hypothesis orders.
// In particular a `noise_free` problem has exactly the geometry and the
// factor structure of the noisy problem with the same seed.
//
// Measurements. The authors' simulated measurements were noise-free
// (docs/MODEL.md §10.1); ours add noise drawn from each factor's own noise
// model unless `noise_free` is set:
//   SE(2) relative pose  M = (Xi^-1 Xj) Exp(e),  e ~ N(0, diag(sigma^2))
//   SE(2) prior mean     P = X Exp(e)  (the prior is treated as one more
//                        measurement, so the truth is a draw from the model
//                        and posterior coverage of the truth is nominal)
//   range                r = max(0, d + sigma n),  n ~ N(0, 1)
// Noise-free measurements are computed from the ground truth in double
// precision (e.g. odometry 20 1.2246467991473533e-15 0, as in the authors'
// files).
//
// Grid moves (docs/MODEL.md §10.1): the robot sits on a vertex of a square grid
// with spacing `cell_scale`, heading along an axis; a move goes to a
// 4-neighbour vertex at relative bearing b in {0 (forward), +pi/2 (left),
// -pi/2 (right), pi (reverse)}, with relative pose (s cos b, s sin b, b), so
// the heading after a move is the direction of travel. Ground-truth poses are
// the exact vertex coordinates with headings in {0, pi/2, -pi, -pi/2}.
//
// Metadata of every problem: {"generator": kind, "parameters": {all options},
// "seed": S, "schema_version": kProblemSchemaVersion}.
//
// Options structs have in-class defaults (the paper's data sets) and a
// Validate() that throws std::invalid_argument naming the field; every
// generator calls it before doing any work. ToJson() is the metadata's
// "parameters" (the fields by their C++ names); FromJson(params, where)
// reads a suite's generator "params" (absent fields keep their defaults;
// an unknown key or a wrong type throws InputError "<where>.<key>: ...";
// not validated). Both read one list of fields per struct
// (problems/internal/generator_params.h).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <vector>

#include "problems/factor_graph.h"
#include "problems/pose2.h"

namespace nsfg {

// --- 1. Pose graph (docs/MODEL.md §10.3) -------------------------------------
// One robot on a grid_size x grid_size grid starting at vertex (0, 0) with
// heading 0. Each move goes to a uniformly chosen neighbour inside the grid
// that is not behind the robot (forward/left/right); it reverses only when
// nothing else is possible. At every pose X_k, k >= 2, with probability
// `loop_closure_probability` one loop closure X_k -> X_j, j uniform in
// {0, ..., k-2} (factor keys X_k, X_j; measurement X_k^-1 X_j).
// File order: poses, prior X0, odometry X_{k-1} X_k, loop closures in time
// order. Defaults = the paper's 30-D PoseGraphs (10 poses, Pr 1, Od 17).
struct PoseGraphOptions {
  int num_poses = 10;                   // poses X0..X{n-1}, >= 1
  int grid_size = 3;                    // vertices per side (3 -> {0,20,40}^2), >= 2
  double cell_scale = 20.0;             // vertex spacing, > 0
  double loop_closure_probability = 1;  // per pose k >= 2, in [0, 1]
  // Standard deviations (x, y, theta) of the prior on X0: diag(1, 1, 0.0025).
  Eigen::Vector3d prior_sigmas{1.0, 1.0, 0.05};
  // Of odometry and loop closures: diag(1, 1, 0.04).
  Eigen::Vector3d odometry_sigmas{1.0, 1.0, 0.2};
  bool noise_free = false;  // measurements equal the truth
  void Validate() const;
  nlohmann::json ToJson() const;
  static PoseGraphOptions FromJson(const nlohmann::json& params, const std::string& where);
};
Problem GeneratePoseGraph(const PoseGraphOptions& options, std::uint64_t seed);

// --- 2. Single-robot range-only (docs/MODEL.md §10.2) ------------------------
// Feasible area: the robot vertices are {first_vertex, ...,
// first_vertex + area_vertices - 1}^2 (default {2,3,4}^2 = {40,60,80}^2). The
// start vertex is uniform in the area and the heading uniform in
// {0, pi/2, pi, -pi/2}. Each move picks a neighbour inside the area with
// weights forward 0.5, right 0.2, left 0.2, reverse 0.1, renormalised over
// the feasible neighbours (NF-iSAM GridRobot defaults).
// Landmarks: L0 at vertex (0, 0); further landmarks at distinct vertices of
// {0, ..., first_vertex + area_vertices - 1}^2 outside the area, chosen
// uniformly (so no landmark is ever closer than one cell to the robot).
// A range to each landmark at every pose with probability
// `range_probability`. File order: poses, landmarks, prior X0, ranges X0-L*,
// then per k: odometry X_{k-1} X_k, ranges X_k-L*. Defaults = the paper's
// 14-D SingleRobotRangeOnly (4 poses, 1 landmark, Pr 1, Od 3, Rg 4).
struct RangeOnlyOptions {
  int num_poses = 4;               // >= 1
  int num_landmarks = 1;           // >= 1, at most the vertices outside the area
  int first_vertex = 2;            // lowest vertex index of the robot area, >= 1
  int area_vertices = 3;           // robot area side in vertices, >= 2
  double cell_scale = 20.0;        // > 0
  double range_probability = 1.0;  // per (pose, landmark), in [0, 1]
  double range_sigma = 2.0;        // > 0
  // (x, y, theta) std-devs: odometry 20 * (0.01, 0.002, 0.001) ->
  // diag(0.04, 0.0016, 0.0004); prior diag(0.01, 0.01, 0.0004).
  Eigen::Vector3d odometry_sigmas{0.2, 0.04, 0.02};
  Eigen::Vector3d prior_sigmas{0.1, 0.1, 0.02};
  bool noise_free = false;
  void Validate() const;
  nlohmann::json ToJson() const;
  static RangeOnlyOptions FromJson(const nlohmann::json& params, const std::string& where);
};
Problem GenerateRangeOnly(const RangeOnlyOptions& options, std::uint64_t seed);

// --- 3. Multi-robot range-only (docs/MODEL.md §10.4) -------------------------
// Robots A, B, C, ... on a grid_size^2 grid ({0..60}^2 by default). A starts
// at (0, 0, 0); the others at uniform vertices with uniform axis headings
// (start vertices may coincide, as in the authors' test_0). At each time the
// robots move in order A, B, C, ... with the pose-graph rule (uniform over
// forward/left/right inside the grid, reverse only if forced), additionally
// avoiding vertices currently occupied by another robot (inferred from the
// data); if every neighbour is occupied the occupancy rule is dropped.
// At every time t an SE2-SE2 range between every pair (AB, AC, BC, ...) with
// probability `range_probability`. File order: poses A0..A{n-1}, B0.., ...;
// prior A0; odometry of A, then B, ...; ranges grouped by t, pairs in order.
// Defaults = the paper's 54-D MultiRobotRangeOnly (Pr 1, Od 15, RR 18).
struct MultiRobotRangeOptions {
  int num_robots = 3;                              // 1..10, named A..J
  int num_poses = 6;                               // per robot, >= 1
  int grid_size = 4;                               // >= 2
  double cell_scale = 20.0;                        // > 0
  double range_probability = 1.0;                  // per pair and time, in [0, 1]
  double range_sigma = 2.0;                        // > 0
  Eigen::Vector3d prior_sigmas{1.0, 1.0, 0.05};    // diag(1, 1, 0.0025)
  Eigen::Vector3d odometry_sigmas{1.0, 1.0, 0.2};  // diag(1, 1, 0.04)
  bool noise_free = false;
  void Validate() const;
  nlohmann::json ToJson() const;
  static MultiRobotRangeOptions FromJson(const nlohmann::json& params, const std::string& where);
};
Problem GenerateMultiRobotRange(const MultiRobotRangeOptions& options, std::uint64_t seed);

// --- 4. Sensor network localization (docs/MODEL.md §10.6, Tak et al. 2018) ---
// Unknown sensors are R2 variables of kind Pose named "0", "1", ...; anchors
// are known points (not variables). With num_unknown = 4, num_anchors = 2
// and random_layout = false the positions are the paper's raw_data; otherwise
// all positions are uniform in [0, 1]^2 (sensors first, then anchors).
// Each pair (sensor-anchor, sensor-sensor) is detected with probability
// exp(-d^2 / (2 R^2)); a detected pair gets w = 1 and y = max(0, d + sigma n)
// (y = d if noise_free), an undetected one w = 0 and y = 0.
// Factor order exactly as the authors' gen_fg_run.py: for each unknown i and
// each j = U+A-1, ..., i+1 (anchors are indices U..U+A-1): the unary factor
// for an anchor, the binary factor for a sensor. Defaults: 8-D, 8 unary +
// 6 binary factors, one batch step (the names do not group, §6.2).
struct SensorNetworkOptions {
  int num_unknown = 4;           // >= 1
  int num_anchors = 2;           // >= 0
  bool random_layout = false;    // force uniform positions for 4 + 2 too
  double range_sigma = 0.02;     // > 0
  double detection_scale = 0.3;  // R, > 0
  bool noise_free = false;
  void Validate() const;
  nlohmann::json ToJson() const;
  static SensorNetworkOptions FromJson(const nlohmann::json& params, const std::string& where);
};
Problem GenerateSensorNetwork(const SensorNetworkOptions& options, std::uint64_t seed);

// --- 5. Range-only with ambiguous data association (docs/MODEL.md §10.5) -----
// One robot drives a regular polygon: X0 = (0, 0, 0), X_k = X_{k-1} (side, 0,
// turn). X0 ranges every landmark (known association: this anchors the
// landmarks); every later pose ranges its nearest landmark (ties: lowest
// index). Of those later ranges (the eligible ones) a fraction becomes
// AmbiguousDataAssociationFactors over `num_components` landmarks with equal
// weights, binary class SE2R2RangeGaussianLikelihoodFactor, replacing the
// range in place:
//   kFirst   the first round(fraction * eligible) eligible ranges in time order;
//   kRandom  each eligible range independently: one uniform draw per range,
//            thresholded at `ambiguous_fraction` (nested in the fraction).
// Observed list: kLandmarkOrder lists the hypotheses in landmark order (as
// the authors' file); kTrueFirst puts the true landmark first, then the
// others in a seeded order. With fewer components than landmarks the
// alternatives are a seeded subset.
// Landmarks are named L1, L2, ... as in the authors' file. File order:
// poses, landmarks, prior X0, all odometry, then ranges/DA in pose order.
// Defaults reproduce the authors' hand-built set: octagon of side 20, L1 =
// (0, 10 sqrt 2), L2 = (0, 20 + 10 sqrt 2), DA (K = 2) at X1..X4 (4 of the 7
// eligible ranges), prior diag(1e-4, 1e-6, 1e-8), 28-D, Pr 1, Od 7, Rg 5, DA 4.
struct AmbiguousRangeOptions {
  enum class Selection { kFirst, kRandom };
  enum class ObservedOrder { kLandmarkOrder, kTrueFirst };

  int num_poses = 8;                // >= 1
  double side_length = 20.0;        // > 0
  double turn_radians = kPi / 4.0;  // finite
  std::vector<Point2> landmarks{{0.0, 14.142135623730951}, {0.0, 34.14213562373095}};
  double ambiguous_fraction = 4.0 / 7.0;  // in [0, 1]
  Selection selection = Selection::kFirst;
  ObservedOrder observed_order = ObservedOrder::kLandmarkOrder;
  int num_components = 0;    // 0 = all landmarks; else 2..#landmarks
  double range_sigma = 2.0;  // > 0
  Eigen::Vector3d prior_sigmas{0.01, 0.001, 0.0001};
  Eigen::Vector3d odometry_sigmas{0.2, 0.04, 0.02};
  bool noise_free = false;
  void Validate() const;
  nlohmann::json ToJson() const;
  static AmbiguousRangeOptions FromJson(const nlohmann::json& params, const std::string& where);
};
Problem GenerateAmbiguousRange(const AmbiguousRangeOptions& options, std::uint64_t seed);

// Names used in metadata "generator" and by `nsfg generate`.
inline constexpr const char* kPoseGraphKind = "pose-graph";
inline constexpr const char* kRangeOnlyKind = "range-only";
inline constexpr const char* kMultiRobotRangeKind = "multi-robot-range";
inline constexpr const char* kSensorNetworkKind = "sensor-network";
inline constexpr const char* kAmbiguousRangeKind = "ambiguous-range";

}  // namespace nsfg
