// Two small hand-written linear-Gaussian R^2 graphs shared by the solver
// tests, with their exact evidence and posterior from the library
// (ExactLinearGaussianPosterior, problems/linear_gaussian.h). Their
// hand-written closed forms (dense A_f, det(2 pi C_f)) are checked against the
// library once, in tests/problems/linear_gaussian_test.cc.
//  * ChainWithLoops (5 points, 10-D): prior on P0, odometry P0-P1-...-P4 and
//    loops P0-P3, P1-P4, P0-P4.
//  * FourPointLoop (4 points, 8-D): prior on P0, odometry P0-P1-P2-P3 and
//    loops P0-P3, P1-P3.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "problems/factor_graph.h"
#include "problems/factors.h"
#include "problems/linear_gaussian.h"

namespace nsfg::testing {

// "P<i>" (appending avoids GCC 12's false -Wrestrict on "P" + to_string).
inline std::string PoseName(int i) {
  std::string name = "P";
  name += std::to_string(i);
  return name;
}

// A graph as numbers: e = P_j - P_i - m ~ N(0, c) per relative factor and
// P0 - prior_mean ~ N(0, prior_covariance).
struct R2Relative {
  int i, j;
  Eigen::Vector2d m;
  Eigen::Matrix2d c;
};
struct R2GraphSpec {
  int num_points = 0;
  Eigen::Vector2d prior_mean;
  Eigen::Matrix2d prior_covariance;
  std::vector<R2Relative> relatives;
};

inline R2GraphSpec ChainWithLoopsSpec() {
  R2GraphSpec s;
  s.num_points = 5;
  s.prior_covariance << 0.3, -0.05, -0.05, 0.6;
  s.prior_mean = Eigen::Vector2d(-1.0, 2.5);
  Eigen::Matrix2d odo, loop;
  odo << 0.25, 0.02, 0.02, 0.35;
  loop << 0.9, 0.2, 0.2, 1.1;
  s.relatives = {{0, 1, {2.0, 0.4}, odo},   {1, 2, {1.5, 2.0}, odo},  {2, 3, {-1.0, 2.2}, odo},
                 {3, 4, {-2.5, -0.5}, odo}, {0, 3, {2.9, 4.1}, loop}, {1, 4, {-2.3, 4.0}, loop},
                 {0, 4, {0.2, 3.5}, loop}};
  return s;
}

inline R2GraphSpec FourPointLoopSpec() {
  R2GraphSpec s;
  s.num_points = 4;
  s.prior_covariance << 0.5, 0.1, 0.1, 0.3;
  s.prior_mean = Eigen::Vector2d(1.0, -2.0);
  Eigen::Matrix2d odo, loop;
  odo << 0.2, 0.05, 0.05, 0.4;
  loop << 1.0, -0.3, -0.3, 0.8;
  s.relatives = {{0, 1, {3.0, 0.5}, odo},
                 {1, 2, {2.5, 1.0}, odo},
                 {2, 3, {-0.5, 3.0}, odo},
                 {0, 3, {5.5, 4.0}, loop},
                 {1, 3, {1.8, 4.2}, loop}};
  return s;
}

inline FactorGraph BuildGraph(const R2GraphSpec& s) {
  FactorGraph g;
  for (int i = 0; i < s.num_points; ++i)
    g.AddVariable({PoseName(i), VariableKind::kPose, Space::kR2});
  g.AddFactor(
      std::make_shared<R2PriorFactor>("P0", s.prior_mean, "covariance", s.prior_covariance));
  for (const R2Relative& r : s.relatives)
    g.AddFactor(
        std::make_shared<R2BetweenFactor>(PoseName(r.i), PoseName(r.j), r.m, "covariance", r.c));
  return g;
}

struct LinearGaussian {
  FactorGraph graph;
  Eigen::VectorXd mean;
  Eigen::MatrixXd covariance;
  double log_evidence = 0.0;
};

inline LinearGaussian MakeLinearGaussian(FactorGraph graph) {
  LinearGaussian lg;
  const GaussianTruth truth = ExactLinearGaussianPosterior(graph);
  lg.graph = std::move(graph);
  lg.mean = truth.mean;
  lg.covariance = truth.covariance;
  lg.log_evidence = truth.log_evidence;
  return lg;
}

inline LinearGaussian MakeChainWithLoops() {
  return MakeLinearGaussian(BuildGraph(ChainWithLoopsSpec()));
}
inline LinearGaussian MakeFourPointLoop() {
  return MakeLinearGaussian(BuildGraph(FourPointLoopSpec()));
}

}  // namespace nsfg::testing
