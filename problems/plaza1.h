// Plaza1 range-only SLAM problems built from the raw data set (Djugash,
// Hamner and Roth, JFR 2009; files in ../shared/data/Plaza1/raw, see its
// README.md): a vehicle in a parking lot with wheel odometry (DR), ultra-
// wideband ranges to four fixed tags (TD), RTK-GPS ground truth (GT) and the
// tag positions (TL).
//
// Construction. It re-implements the authors' converter, which is not part
// of the NSFG repository but of NF-iSAM (example/slam/plaza_dataset/
// GeslingPalaza2EFG.py and CorrectDRpDR.py); docs/MODEL.md §10.7 describes
// its output. With the defaults it reproduces their trimmed graph
// (Plaza1EFG/factor_graph_trim.fg) exactly in structure and to ~1e-10 in
// values, except for the odometry measurements (see 7.):
//
//  1. Time sync. Each TD range is assigned to the GT row nearest in time; it
//     is kept if that time difference is below `sync_tolerance_seconds`
//     (0.1 s: 3513 of the 3529 ranges). DR row j is the increment from GT row
//     j to GT row j+1 (the file times agree to 5e-8 s).
//  2. Range calibration (`calibrate_ranges`, default on, as the authors did).
//     The raw ranges are biased. Over ALL synced ranges of the file, the
//     error e = r - d (d = distance from the synced GT position to the tag)
//     is regressed linearly on d (least squares: slope 0.06939, intercept
//     0.03271 m) and every range is corrected to r - (slope d + intercept).
//     This uses the ground truth, as the authors' correction does; the
//     residual standard deviation (population std, 0.54360032806835 m) is the
//     range sigma of their files, 0.5436003280699547, the default
//     `range_sigma` (the 1.6e-12 difference is the GT files' 11 digits).
//  3. Pose selection. Walk the GT rows in order; row 0 is X0. The odometry
//     increment into each row, (d, 0, dtheta), is "standstill" if d < 0.01 m
//     and dtheta < 0.001 rad (compared with its sign, as the authors do: a
//     clockwise turn with d < 1 cm is dropped too; |dtheta| would change
//     their counts); every other increment is composed into an accumulator
//     and counted. Of the GT rows that have a synced range, the first and
//     then every `range_subsample`-th (4) is used: if nothing was composed
//     since the last pose, its ranges are attached to that pose (so X0
//     collects the ranges of the first 47 s at standstill, to all four tags,
//     and X9 those of a 15 s stop, to two tags); otherwise a new pose is
//     created at that GT row. This reproduces the authors' poses exactly:
//     X0 at t = 3856.86 s (GT row 0), X1 at 3903.49 s (row 233), ..., X28 at
//     3969.52 s (row 563). The first `num_poses` poses are kept (the authors'
//     file is the full 779-pose graph trimmed to 29 poses).
//  4. Odometry between consecutive poses: the composition of the counted
//     increments SE2(d, 0, dtheta) in between, with covariance n * C, n the
//     number of composed increments and C = Plaza1OdometryUnitCovariance().
//     The authors computed C as the sample covariance of the per-increment
//     error Log(GT_tf^-1 DRp_tf) over the whole file, from the data set's
//     dead-reckoned path DRp with headings re-aligned to the direction of
//     travel; DRp is not among the raw files, so C is taken from their file
//     (it cannot be re-estimated from DR: the GT heading is the integrated
//     DR heading, so the heading error would be identically 0).
//  5. Ranges: per pose and tag, the mean of the corrected ranges attached to
//     the pose (factors ordered by tag as in TL: tags 0, 1, 6, 5), sigma
//     `range_sigma`. Landmarks L0..L3 are the TL rows (tags 0, 1, 6, 5),
//     declared in the order first ranged. Prior on X0 at its GT pose with
//     covariance diag(1e-4, 1e-5, 1e-6)^2 = diag(1e-8, 1e-10, 1e-12).
//  6. File order as the authors': poses, landmarks, prior X0, X0's ranges,
//     then per k: odometry X_{k-1} X_k, X_k's ranges. Headings are wrapped
//     to [-pi, pi). Default: 29 poses, 4 landmarks, 95-D, Pr 1, Od 28,
//     Rg 33 (4 at X0, 2 at X9), 29 time steps.
//  7. Differences from the authors' trimmed graph, all from the missing
//     DRp: (a) odometry measurements differ by up to ~0.04 m and ~0.04 rad
//     per factor (theirs compose DRp steps, ours the DR increments); (b) the
//     X0-X1 covariance is 4 C here and 5 C there (presumably one standstill
//     increment passes their heading test on DRp but not on DR). All 27 other covariances equal
//     theirs bit for bit, and poses, landmarks, ranges (to 1e-10), prior and
//     factor order are the same.
//
// Ambiguous variants (docs/MODEL.md §10.7). A range is eligible if its pose is
// not X0, the pose ranges a single tag, and that landmark was declared by an
// earlier pose (the authors' rule: 27 eligible ranges by default; X0's four
// and X9's two never change). One uniform draw per eligible range, in file
// order, from Rng(seed, 3): it becomes ambiguous if the draw is below
// `ambiguous_fraction`, so the sets are nested in the fraction for a seed.
// (The authors' sets 0.2/0.4/0.6 are exactly Python's random.seed(10) with one
// random.random() per eligible range; nsfg's generator gives other sets,
// and `ambiguous_poses` can name theirs: {8, 15, 24} for 0.2,
// {4, 8, 11, 12, 15, 18, 19, 24} for 0.4 and {1, 2, 3, 4, 8, 10, 11, 12, 15,
// 18, 19, 21, 24} for 0.6.) An ambiguous
// range is replaced in place by an AmbiguousDataAssociationFactor with the
// same observer, observation and sigma over all declared landmarks (4): the
// true one first, then the others in an order drawn from Rng(seed, 4) (drawn
// for every eligible range, so it does not depend on the fraction), weights
// 1/K, binary class SE2R2RangeGaussianLikelihoodFactor.
//
// Errors. A missing or unreadable raw file throws InputError naming the file;
// a malformed row names file:line and the column; inconsistent files (DR not
// one row shorter than GT, mismatched times, unknown tag, non-increasing GT
// times) name the file and line too.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "problems/factor_graph.h"
#include "problems/pose2.h"

namespace nsfg {

inline constexpr const char* kPlaza1Kind = "plaza1";
// Calibrated range residual std of the authors' files (metres).
inline constexpr double kPlaza1RangeSigma = 0.5436003280699547;
// The unit odometry covariance C over (x, y, theta) (point 4 above): the
// authors' X8-X9 covariance (n = 2) halved, exact in binary.
Eigen::Matrix3d Plaza1OdometryUnitCovariance();

struct Plaza1Options {
  // Folder with Plaza1_{DR,GT,TD,TL}.txt. The default is relative to the
  // working directory (the repository root in this project's layout).
  std::string raw_dir = "../shared/data/Plaza1/raw";
  int num_poses = 29;               // keep X0..X{n-1}; >= 1
  double ambiguous_fraction = 0.0;  // in [0, 1]
  // Explicit ambiguous poses (indices k of X_k); when non-empty it replaces
  // the random draw. Each must be eligible, else std::invalid_argument.
  std::vector<int> ambiguous_poses;
  int range_subsample = 4;                 // use every n-th GT row with a range; >= 1
  double sync_tolerance_seconds = 0.1;     // > 0
  bool calibrate_ranges = true;            // the authors' linear bias correction
  double range_sigma = kPlaza1RangeSigma;  // > 0
  void Validate() const;
  // Every field but raw_dir (which comes from `--data`, not from a suite),
  // as the generators' ToJson / FromJson (problems/generators.h).
  nlohmann::json ToJson() const;
  static Plaza1Options FromJson(const nlohmann::json& params, const std::string& where);
};

// The four raw files, parsed.
struct Plaza1RawData {
  struct GroundTruth {
    double time;
    Pose2 pose;  // heading wrapped
  };
  struct Increment {
    double time, distance, heading_change;
  };
  struct Range {
    double time;
    int tag;
    double range;
  };
  struct Tag {
    int id;
    Point2 position;
  };
  std::vector<GroundTruth> ground_truth;
  std::vector<Increment> odometry;  // odometry[j]: GT row j -> j + 1
  std::vector<Range> ranges;
  std::vector<Tag> tags;  // TL file order
  std::string dir;
};

// Reads and cross-checks the raw files (see Errors above).
Plaza1RawData ReadPlaza1Raw(const std::string& dir);

struct Plaza1RangeCalibration {
  double slope = 0.0, intercept = 0.0;  // bias = slope d + intercept
  double residual_std = 0.0;            // population std of corrected errors
  int num_synced = 0, num_ranges = 0;
};
// Point 2 above (fits over every synced range of the file).
Plaza1RangeCalibration CalibratePlaza1Ranges(const Plaza1RawData& raw,
                                             double sync_tolerance_seconds);

// Builds the problem from parsed data. Metadata: generator "plaza1",
// parameters, seed, schema_version, and "range_calibration" {slope,
// intercept, residual_std, num_synced}, "pose_times" (seconds) and
// "ground_truth_rows" (0-based GT row of each pose).
Problem BuildPlaza1(const Plaza1RawData& raw, const Plaza1Options& options, std::uint64_t seed);
// ReadPlaza1Raw(options.raw_dir) + BuildPlaza1.
Problem GeneratePlaza1(const Plaza1Options& options, std::uint64_t seed);

}  // namespace nsfg
