// `nsfg generate`: one CLI11 subcommand per generator kind. The options
// mirror the generators' Options structs (problems/generators.h,
// problems/plaza1.h), whose in-class defaults are the paper's data sets.
#include "bench/cli/cli_generate.h"

#include <cstdint>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "problems/fg_io.h"
#include "problems/generators.h"
#include "problems/linear_gaussian.h"
#include "problems/plaza1.h"

namespace nsfg::cli {
namespace {

struct Common {
  std::uint64_t seed = 0;
  std::string out;
  bool noise_free = false;
};

void AddCommon(CLI::App* sub, Common* common, bool simulated) {
  sub->add_option("--seed", common->seed, "Seed of the generator's random streams")
      ->capture_default_str();
  sub->add_option("--out", common->out, "Output .fg file (written atomically)")->required();
  if (simulated)
    sub->add_flag("--noise-free", common->noise_free,
                  "Measurements equal the ground truth (as in the authors' files)");
}

// A 3-vector of standard deviations given as three numbers.
class Sigmas {
 public:
  Sigmas(CLI::App* sub, const std::string& name, const std::string& what,
         const Eigen::Vector3d& defaults)
      : name_(name), values_{defaults[0], defaults[1], defaults[2]} {
    sub->add_option(name, values_, what + ": std-devs of x, y, theta")
        ->expected(3)
        ->capture_default_str();
  }
  Eigen::Vector3d Get() const {
    if (values_.size() != 3) throw std::invalid_argument(name_ + " needs 3 numbers");
    return Eigen::Vector3d(values_[0], values_[1], values_[2]);
  }

 private:
  std::string name_;
  std::vector<double> values_;
};

void Write(const Problem& problem, const std::string& out) {
  WriteFgFile(problem, out);
  std::cout << "wrote " << out << " (" << problem.graph.dimension() << "-D, "
            << problem.graph.num_variables() << " variables, " << problem.graph.num_factors()
            << " factors)" << std::endl;
}

void AddPoseGraph(CLI::App* generate) {
  CLI::App* sub = generate->add_subcommand(
      kPoseGraphKind, "Grid-world pose graph with loop closures (docs/MODEL.md §10.3)");
  auto common = std::make_shared<Common>();
  auto o = std::make_shared<PoseGraphOptions>();
  AddCommon(sub, common.get(), true);
  sub->add_option("--num-poses", o->num_poses, "Number of poses")->capture_default_str();
  sub->add_option("--grid-size", o->grid_size, "Grid vertices per side")->capture_default_str();
  sub->add_option("--cell-scale", o->cell_scale, "Vertex spacing")->capture_default_str();
  sub->add_option("--loop-closure-probability", o->loop_closure_probability,
                  "Probability of a loop closure at each pose k >= 2")
      ->capture_default_str();
  auto prior = std::make_shared<Sigmas>(sub, "--prior-sigmas", "Prior on X0", o->prior_sigmas);
  auto odom = std::make_shared<Sigmas>(sub, "--odometry-sigmas", "Odometry and loop closures",
                                       o->odometry_sigmas);
  sub->callback([=] {
    PoseGraphOptions options = *o;
    options.prior_sigmas = prior->Get();
    options.odometry_sigmas = odom->Get();
    options.noise_free = common->noise_free;
    Write(GeneratePoseGraph(options, common->seed), common->out);
  });
}

void AddRangeOnly(CLI::App* generate) {
  CLI::App* sub = generate->add_subcommand(
      kRangeOnlyKind, "Single-robot range-only grid world (docs/MODEL.md §10.2)");
  auto common = std::make_shared<Common>();
  auto o = std::make_shared<RangeOnlyOptions>();
  AddCommon(sub, common.get(), true);
  sub->add_option("--num-poses", o->num_poses, "Number of poses")->capture_default_str();
  sub->add_option("--num-landmarks", o->num_landmarks, "Number of landmarks (L0 at the origin)")
      ->capture_default_str();
  sub->add_option("--first-vertex", o->first_vertex, "Lowest vertex index of the robot area")
      ->capture_default_str();
  sub->add_option("--area-vertices", o->area_vertices, "Robot area side in vertices")
      ->capture_default_str();
  sub->add_option("--cell-scale", o->cell_scale, "Vertex spacing")->capture_default_str();
  sub->add_option("--range-probability", o->range_probability,
                  "Probability of each pose-landmark range")
      ->capture_default_str();
  sub->add_option("--range-sigma", o->range_sigma, "Range std-dev")->capture_default_str();
  auto odom = std::make_shared<Sigmas>(sub, "--odometry-sigmas", "Odometry", o->odometry_sigmas);
  auto prior = std::make_shared<Sigmas>(sub, "--prior-sigmas", "Prior on X0", o->prior_sigmas);
  sub->callback([=] {
    RangeOnlyOptions options = *o;
    options.odometry_sigmas = odom->Get();
    options.prior_sigmas = prior->Get();
    options.noise_free = common->noise_free;
    Write(GenerateRangeOnly(options, common->seed), common->out);
  });
}

void AddMultiRobot(CLI::App* generate) {
  CLI::App* sub = generate->add_subcommand(
      kMultiRobotRangeKind, "Multi-robot grid world with inter-robot ranges (docs/MODEL.md §10.4)");
  auto common = std::make_shared<Common>();
  auto o = std::make_shared<MultiRobotRangeOptions>();
  AddCommon(sub, common.get(), true);
  sub->add_option("--num-robots", o->num_robots, "Number of robots (A, B, ...)")
      ->capture_default_str();
  sub->add_option("--num-poses", o->num_poses, "Poses per robot")->capture_default_str();
  sub->add_option("--grid-size", o->grid_size, "Grid vertices per side")->capture_default_str();
  sub->add_option("--cell-scale", o->cell_scale, "Vertex spacing")->capture_default_str();
  sub->add_option("--range-probability", o->range_probability, "Probability of each pairwise range")
      ->capture_default_str();
  sub->add_option("--range-sigma", o->range_sigma, "Range std-dev")->capture_default_str();
  auto prior = std::make_shared<Sigmas>(sub, "--prior-sigmas", "Prior on A0", o->prior_sigmas);
  auto odom = std::make_shared<Sigmas>(sub, "--odometry-sigmas", "Odometry", o->odometry_sigmas);
  sub->callback([=] {
    MultiRobotRangeOptions options = *o;
    options.prior_sigmas = prior->Get();
    options.odometry_sigmas = odom->Get();
    options.noise_free = common->noise_free;
    Write(GenerateMultiRobotRange(options, common->seed), common->out);
  });
}

void AddSensorNetwork(CLI::App* generate) {
  CLI::App* sub = generate->add_subcommand(
      kSensorNetworkKind, "Sensor network localization, Tak et al. 2018 (docs/MODEL.md §10.6)");
  auto common = std::make_shared<Common>();
  auto o = std::make_shared<SensorNetworkOptions>();
  AddCommon(sub, common.get(), true);
  sub->add_option("--num-unknown", o->num_unknown, "Unknown sensors")->capture_default_str();
  sub->add_option("--num-anchors", o->num_anchors, "Known anchors")->capture_default_str();
  sub->add_flag("--random-layout", o->random_layout,
                "Uniform positions in [0,1]^2 even for the paper's 4 + 2 sensors");
  sub->add_option("--range-sigma", o->range_sigma, "Range std-dev")->capture_default_str();
  sub->add_option("--detection-scale", o->detection_scale, "Detection scale R")
      ->capture_default_str();
  sub->callback([=] {
    SensorNetworkOptions options = *o;
    options.noise_free = common->noise_free;
    Write(GenerateSensorNetwork(options, common->seed), common->out);
  });
}

void AddAmbiguousRange(CLI::App* generate) {
  CLI::App* sub = generate->add_subcommand(
      kAmbiguousRangeKind,
      "Range-only polygon drive with ambiguous data association (docs/MODEL.md §10.5)");
  auto common = std::make_shared<Common>();
  auto o = std::make_shared<AmbiguousRangeOptions>();
  auto selection = std::make_shared<std::string>("first");
  auto order = std::make_shared<std::string>("landmark");
  auto landmarks = std::make_shared<std::vector<double>>();
  AddCommon(sub, common.get(), true);
  sub->add_option("--num-poses", o->num_poses, "Number of poses")->capture_default_str();
  sub->add_option("--side-length", o->side_length, "Polygon side (odometry x)")
      ->capture_default_str();
  sub->add_option("--turn", o->turn_radians, "Heading change per step (radians)")
      ->capture_default_str();
  sub->add_option("--landmarks", *landmarks,
                  "Landmark positions x1 y1 x2 y2 ... (default: the authors' L1, L2)")
      ->expected(2, 2000);
  sub->add_option("--fraction,--ambiguous-fraction", o->ambiguous_fraction,
                  "Fraction of the eligible ranges (poses >= 1) made ambiguous")
      ->capture_default_str();
  sub->add_option("--selection", *selection,
                  "first: the first ranges in time order; random: one seeded draw per range")
      ->check(CLI::IsMember({"first", "random"}))
      ->capture_default_str();
  sub->add_option("--observed-order", *order,
                  "landmark: hypotheses in landmark order; true-first: true one first")
      ->check(CLI::IsMember({"landmark", "true-first"}))
      ->capture_default_str();
  sub->add_option("--num-components", o->num_components,
                  "Hypotheses per ambiguous range (0: all landmarks)")
      ->capture_default_str();
  sub->add_option("--range-sigma", o->range_sigma, "Range std-dev")->capture_default_str();
  auto prior = std::make_shared<Sigmas>(sub, "--prior-sigmas", "Prior on X0", o->prior_sigmas);
  auto odom = std::make_shared<Sigmas>(sub, "--odometry-sigmas", "Odometry", o->odometry_sigmas);
  sub->callback([=] {
    AmbiguousRangeOptions options = *o;
    options.selection = *selection == "random" ? AmbiguousRangeOptions::Selection::kRandom
                                               : AmbiguousRangeOptions::Selection::kFirst;
    options.observed_order = *order == "true-first"
                                 ? AmbiguousRangeOptions::ObservedOrder::kTrueFirst
                                 : AmbiguousRangeOptions::ObservedOrder::kLandmarkOrder;
    if (!landmarks->empty()) {
      if (landmarks->size() % 2 != 0)
        throw std::invalid_argument("landmarks needs x y pairs, got " +
                                    std::to_string(landmarks->size()) + " numbers");
      options.landmarks.clear();
      for (std::size_t i = 0; i < landmarks->size(); i += 2)
        options.landmarks.emplace_back((*landmarks)[i], (*landmarks)[i + 1]);
    }
    options.prior_sigmas = prior->Get();
    options.odometry_sigmas = odom->Get();
    options.noise_free = common->noise_free;
    Write(GenerateAmbiguousRange(options, common->seed), common->out);
  });
}

void AddPlaza1(CLI::App* generate) {
  CLI::App* sub = generate->add_subcommand(
      kPlaza1Kind, "Plaza1 range-only graph from the raw data set (see problems/plaza1.h)");
  auto common = std::make_shared<Common>();
  auto o = std::make_shared<Plaza1Options>();
  auto no_calibration = std::make_shared<bool>(false);
  AddCommon(sub, common.get(), false);
  sub->add_option("--raw", o->raw_dir, "Folder with Plaza1_{DR,GT,TD,TL}.txt")
      ->capture_default_str();
  sub->add_option("--num-poses", o->num_poses, "Keep the first N poses")->capture_default_str();
  sub->add_option("--ambiguous-fraction", o->ambiguous_fraction,
                  "Fraction of the eligible ranges made 4-way ambiguous (seeded)")
      ->capture_default_str();
  sub->add_option("--ambiguous-poses", o->ambiguous_poses,
                  "Pose indices whose range is made ambiguous (replaces the draw)");
  sub->add_option("--range-subsample", o->range_subsample,
                  "Use every n-th ground-truth row that has a range")
      ->capture_default_str();
  sub->add_option("--sync-tolerance", o->sync_tolerance_seconds,
                  "Max range-to-ground-truth time difference (s)")
      ->capture_default_str();
  sub->add_flag("--no-range-calibration", *no_calibration,
                "Keep the raw (biased) ranges instead of the authors' linear correction");
  sub->add_option("--range-sigma", o->range_sigma, "Range std-dev")->capture_default_str();
  sub->callback([=] {
    Plaza1Options options = *o;
    options.calibrate_ranges = !*no_calibration;
    Write(GeneratePlaza1(options, common->seed), common->out);
  });
}

void AddLinearGaussian(CLI::App* generate) {
  CLI::App* sub = generate->add_subcommand(
      kLinearGaussianKind,
      "Pose-graph walk with closed-form truth: R2 (exact) or SE2 at tiny rotation noise "
      "(problems/linear_gaussian.h)");
  auto common = std::make_shared<Common>();
  auto o = std::make_shared<LinearGaussianOptions>();
  auto space = std::make_shared<std::string>("r2");
  AddCommon(sub, common.get(), true);
  sub->add_option("--num-poses", o->num_poses, "Number of poses (2 or 3 dimensions each)")
      ->capture_default_str();
  sub->add_option("--space", *space, "r2: R^2 points (exact truth); se2: SE(2) poses (Laplace)")
      ->check(CLI::IsMember({"r2", "se2"}))
      ->capture_default_str();
  sub->add_option("--grid-size", o->grid_size, "Grid vertices per side")->capture_default_str();
  sub->add_option("--cell-scale", o->cell_scale, "Vertex spacing")->capture_default_str();
  sub->add_option("--loop-fraction", o->loop_fraction,
                  "Probability of a loop closure to an earlier non-adjacent pose at each pose "
                  "k >= 2")
      ->capture_default_str();
  sub->add_option("--prior-sigma", o->prior_sigma, "Translation std-dev of the prior on X0")
      ->capture_default_str();
  sub->add_option("--odometry-sigma", o->odometry_sigma,
                  "Translation std-dev of odometry and loop closures")
      ->capture_default_str();
  sub->add_option("--rotation-sigma", o->rotation_sigma,
                  "se2: heading std-dev of every factor (radians)")
      ->capture_default_str();
  sub->callback([=] {
    LinearGaussianOptions options = *o;
    options.space = ParseLinearGaussianSpace(*space);
    options.noise_free = common->noise_free;
    Write(GenerateLinearGaussian(options, common->seed), common->out);
  });
}

}  // namespace

void AddGenerateCommand(CLI::App& app) {
  CLI::App* generate =
      app.add_subcommand("generate",
                         "Write a generated benchmark problem as an .fg file: nsfg generate <kind> "
                         "--seed S --out FILE [options]");
  generate->require_subcommand(1);
  AddPoseGraph(generate);
  AddRangeOnly(generate);
  AddMultiRobot(generate);
  AddSensorNetwork(generate);
  AddAmbiguousRange(generate);
  AddPlaza1(generate);
  AddLinearGaussian(generate);
}

}  // namespace nsfg::cli
