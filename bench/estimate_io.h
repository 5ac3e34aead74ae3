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
#pragma once

#include <optional>
#include <string>

#include <Eigen/Core>

#include "problems/sample_set.h"

namespace nsfg::cli {

struct GaussianEstimate {
  Eigen::VectorXd mean;        // in layout order
  Eigen::MatrixXd covariance;  // in layout order
};

struct Estimate {
  std::string path;
  std::string kind;                  // "samples", "gaussian"
  std::optional<SampleSet> samples;  // over the layout
  std::optional<GaussianEstimate> gaussian;
};

Estimate ReadEstimate(const std::string& path, const Layout& layout);

}  // namespace nsfg::cli
