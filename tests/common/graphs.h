// Small factor graphs shared by several tests.
#pragma once

namespace nsfg::testing {

// A 3-robot, 2-time-step graph in the file order of the authors'
// MultiRobotRangeOnly files (docs/MODEL.md §10.4): poses A0..C1, a prior on
// A0, odometry of A, B, C, then inter-robot ranges grouped by time.
inline constexpr const char* kMultiRobotFg = R"(Variable Pose SE2 A0 0 0 0
Variable Pose SE2 A1 20 0 0
Variable Pose SE2 B0 40 0 0
Variable Pose SE2 B1 40 20 1.5707963267948966
Variable Pose SE2 C0 0 40 0
Variable Pose SE2 C1 20 40 0
Factor UnarySE2ApproximateGaussianPriorFactor A0 0 0 0 covariance 1 0 0 0 1 0 0 0 0.0025
Factor SE2RelativeGaussianLikelihoodFactor A0 A1 20 0 0 covariance 1 0 0 0 1 0 0 0 0.04
Factor SE2RelativeGaussianLikelihoodFactor B0 B1 0 20 1.5707963267948966 covariance 1 0 0 0 1 0 0 0 0.04
Factor SE2RelativeGaussianLikelihoodFactor C0 C1 20 0 0 covariance 1 0 0 0 1 0 0 0 0.04
Factor SE2SE2RangeGaussianLikelihoodFactor A0 B0 40 2
Factor SE2SE2RangeGaussianLikelihoodFactor A0 C0 40 2
Factor SE2SE2RangeGaussianLikelihoodFactor B0 C0 56.568542494923804 2
Factor SE2SE2RangeGaussianLikelihoodFactor A1 B1 28.284271247461902 2
Factor SE2SE2RangeGaussianLikelihoodFactor A1 C1 40 2
Factor SE2SE2RangeGaussianLikelihoodFactor B1 C1 31.622776601683793 2
)";

}  // namespace nsfg::testing
