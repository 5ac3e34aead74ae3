// A linear-Gaussian R^2 chain with loop closures (5 points, 10-D): prior on
// P0, odometry P0-P1-...-P4 and loops P0-P3, P1-P4, P0-P4. The factor product
// integrates to exp(log_evidence) over R^10 with mean and covariance in
// closed form (J = sum A^T W A, h = sum A^T W b).
#pragma once

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "problems/factor_graph.h"
#include "problems/factors.h"

namespace nsfg::testing {

struct LinearGaussian {
  FactorGraph graph;
  Eigen::VectorXd mean;
  Eigen::MatrixXd covariance;
  double log_evidence = 0.0;
};

// "P<i>" (appending avoids GCC 12's false -Wrestrict on "P" + to_string).
inline std::string PoseName(int i) {
  std::string name = "P";
  name += std::to_string(i);
  return name;
}

inline LinearGaussian MakeChainWithLoops() {
  LinearGaussian lg;
  const int n = 5, d = 2 * n;
  for (int i = 0; i < n; ++i)
    lg.graph.AddVariable({PoseName(i), VariableKind::kPose, Space::kR2});
  Eigen::MatrixXd jm = Eigen::MatrixXd::Zero(d, d);
  Eigen::VectorXd h = Eigen::VectorXd::Zero(d);
  double constant = 0.0;
  auto accumulate = [&](int i, int j, const Eigen::Vector2d& b, const Eigen::Matrix2d& c) {
    Eigen::MatrixXd a = Eigen::MatrixXd::Zero(2, d);
    if (i >= 0) a.block(0, 2 * i, 2, 2) = -Eigen::Matrix2d::Identity();
    a.block(0, 2 * j, 2, 2) += Eigen::Matrix2d::Identity();
    const Eigen::Matrix2d w = c.inverse();
    jm += a.transpose() * w * a;
    h += a.transpose() * w * b;
    constant += -0.5 * std::log((2 * kPi * c).determinant()) - 0.5 * b.dot(w * b);
  };
  Eigen::Matrix2d c0;
  c0 << 0.3, -0.05, -0.05, 0.6;
  const Eigen::Vector2d m0(-1.0, 2.5);
  lg.graph.AddFactor(std::make_shared<R2PriorFactor>("P0", m0, "covariance", c0));
  accumulate(-1, 0, m0, c0);
  Eigen::Matrix2d odo, loop;
  odo << 0.25, 0.02, 0.02, 0.35;
  loop << 0.9, 0.2, 0.2, 1.1;
  struct Rel {
    int i, j;
    Eigen::Vector2d m;
    Eigen::Matrix2d c;
  };
  const std::vector<Rel> rels = {{0, 1, {2.0, 0.4}, odo},  {1, 2, {1.5, 2.0}, odo},
                                 {2, 3, {-1.0, 2.2}, odo}, {3, 4, {-2.5, -0.5}, odo},
                                 {0, 3, {2.9, 4.1}, loop}, {1, 4, {-2.3, 4.0}, loop},
                                 {0, 4, {0.2, 3.5}, loop}};
  for (const Rel& r : rels) {
    lg.graph.AddFactor(std::make_shared<R2BetweenFactor>(
        PoseName(r.i), PoseName(r.j), r.m, "covariance", r.c));
    accumulate(r.i, r.j, r.m, r.c);
  }
  const Eigen::LLT<Eigen::MatrixXd> llt(jm);
  lg.mean = llt.solve(h);
  lg.covariance = llt.solve(Eigen::MatrixXd::Identity(d, d));
  lg.log_evidence = constant + 0.5 * h.dot(lg.mean) + 0.5 * d * kLogTwoPi -
                    0.5 * std::log(jm.determinant());
  return lg;
}

}  // namespace nsfg::testing
