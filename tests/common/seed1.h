// The authors' SingleRobotRangeOnly seed1 problem (../shared/data), shared by
// the solver tests: loaded once per test program, with its time steps.
// Callers check NSFG_REQUIRE_SHARED_DATA() first.
#pragma once

#include <Eigen/Core>
#include <cmath>

#include "problems/factor_graph.h"
#include "problems/fg_io.h"
#include "problems/steps.h"
#include "tests/common/test_data.h"

namespace nsfg::testing {

struct Seed1 {
  Problem problem;
  StepPlan plan;
};

inline const Seed1& LoadSeed1() {
  static const Seed1 s = [] {
    Seed1 s;
    s.problem = ReadFgFile(SharedData("SingleRobotRangeOnly/seed1/factor_graph.fg"));
    s.plan = PlanSteps(s.problem.graph);
    return s;
  }();
  return s;
}

// Fraction of rows of `samples` whose landmark L0 (x at column l0, y at
// l0 + 1) lies within 40 of the truth (0, 0) rather than near its mirror
// (160, 0) (docs/MODEL.md §12.2).
inline double TrueModeFraction(const Eigen::MatrixXd& samples, int l0) {
  int n = 0;
  for (int i = 0; i < samples.rows(); ++i)
    n += std::hypot(samples(i, l0), samples(i, l0 + 1)) < 40.0;
  return static_cast<double>(n) / samples.rows();
}

}  // namespace nsfg::testing
