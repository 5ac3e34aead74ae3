// Reading estimates to score with `nsfg eval`, aligned to a step's Layout by
// variable name (never by position alone):
//  * a result directory of `nsfg solve` (result.json + samples.npy; a
//    map-laplace result also carries its Gaussian);
//  * samples as CSV with a header of coordinate names ("X0.x,X0.y,...");
//  * samples as .npy next to a result.json naming its columns;
//  * the authors' sample files: FILE (or FILE.sample) + FILE_ordering (the
//    variable names; each variable's coordinates x y [theta]);
//  * a Gaussian as JSON: {"variables": ["X0", "L0", ...], "mean": [...],
//    "covariance": [[...], ...]} (or a flat row-major list).
// A variable set or dimension that does not match the layout is an
// InputError naming the file and what is missing or extra.
//
// A MAP trajectory (`ReadTumEstimate`) is a point estimate: a TUM file
// (`timestamp tx ty tz qx qy qz qw` per line, '#' comments; Sturm et al.,
// "A Benchmark for the Evaluation of RGB-D SLAM Systems", IROS 2012) for the
// SE2 variables plus an optional CSV `name,x,y` (with that header) for the
// R2 variables. Timestamp k names the pose <prefix>k ("3" or "3.0" -> X3),
// where prefix is the one letter prefix shared by the step's SE2 variable
// names (or `prefix` if given); the heading is the quaternion's yaw.
//
// A g2o file of optimised vertices (`ReadG2oEstimate`; what g2o's `-o`,
// GTSAM's writeG2o and most pose-graph back ends write) is a point
// estimate, or a Gaussian when every vertex has a marginal covariance.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>

#include "problems/sample_set.h"

namespace nsfg::cli {

struct GaussianEstimate {
  Eigen::VectorXd mean;        // in layout order
  Eigen::MatrixXd covariance;  // in layout order
};

struct Estimate {
  std::string path;
  std::string kind;                  // "samples", "gaussian", "point"
  std::optional<SampleSet> samples;  // over the layout
  std::optional<GaussianEstimate> gaussian;
  std::optional<Eigen::VectorXd> point;  // over the layout (a MAP estimate)
};

// Reads any of the formats above: a directory, by suffix (.csv, .json,
// .npy, .g2o, .tum is not read here: ReadTumEstimate), the authors' pair,
// else by content (a first record VERTEX_* / VERTEX2 / EDGE*: g2o).
Estimate ReadEstimate(const std::string& path, const Layout& layout);

// A g2o (or TORO) file of vertex values, aligned by name: VERTEX_SE2 id x y
// theta and VERTEX2 id x y theta are the pose "X<id>", VERTEX_XY id x y the
// point "L<id>" (problems/g2o_io.h's names); every variable of the layout
// needs exactly one vertex and every vertex a variable. Edge, FIX and EQUIV
// records (the graph the back ends write beside the vertices) are skipped.
// Optional marginal covariances, one per vertex, upper triangle in (x, y,
// theta) order (nsfg's records; no back end writes them by itself):
//   COVARIANCE_SE2 id c11 c12 c13 c22 c23 c33
//   COVARIANCE_XY id c11 c12 c22
// With one for every vertex the estimate is a Gaussian (block-diagonal: the
// marginals, no cross-covariances) with the vertices as its mean; with none
// it is a point; some but not all is an error. Headings are wrapped to
// [-pi, pi). Throws InputError "path:line: ..." for a wrong field count, a
// non-finite number, a bad id, a duplicate, a vertex that is not a variable
// of the step, a covariance that is not positive definite or names no
// vertex, a 3-D record, an unknown record type; and (naming the file)
// missing variables.
Estimate ReadG2oEstimate(const std::string& path, const Layout& layout);

// n samples of a Gaussian estimate in (x, y, theta) coordinates: mean + L z
// (L the Cholesky factor), headings wrapped. Throws InputError if the
// covariance is not positive definite.
Eigen::MatrixXd DrawGaussian(const GaussianEstimate& g, const Layout& layout, int n,
                             std::uint64_t seed);

// Tolerance of the TUM reader's planarity (|tz| in metres, |qx|, |qy|) and
// unit-norm (| |q| - 1 |) checks: loose enough for 4-decimal quaternions
// (the error messages spell it "1e-4").
inline constexpr double kTumTolerance = 1e-4;

// The point estimate of a TUM trajectory + landmark CSV (`landmarks_path`
// may be empty if the layout has no R2 variables). Every SE2 variable needs
// exactly one line and every line one SE2 variable; every R2 variable one
// CSV row. Throws InputError with `path:line:` for: a wrong field count, a
// non-finite or unparsable number, a timestamp that is not a non-negative
// integer, a duplicate timestamp or landmark, |tz|, |qx| or |qy| above
// kTumTolerance (not planar), a quaternion norm off 1 by more than it, a
// timestamp or landmark with no variable in the step; and (naming the file)
// missing poses or landmarks, ambiguous pose-name prefixes, or variables
// of other spaces (R1, Bearing2D).
Estimate ReadTumEstimate(const std::string& path, const std::string& landmarks_path,
                         const Layout& layout, const std::string& prefix = "");

}  // namespace nsfg::cli
