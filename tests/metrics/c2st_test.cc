#include "metrics/c2st.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <stdexcept>
#include <vector>

#include "problems/core.h"
#include "problems/math.h"
#include "problems/random.h"

namespace nsfg {
namespace {

// `d` R1 coordinates.
Layout LinearLayout(int d) {
  std::vector<Variable> v;
  for (int i = 0; i < d; ++i)
    v.push_back(Variable{std::string("r").append(std::to_string(i)), VariableKind::kMeasurement,
                         Space::kR1});
  return Layout(v);
}

// n rows of N(mean, I).
Eigen::MatrixXd Normals(int n, const Eigen::VectorXd& mean, std::uint64_t seed) {
  Rng rng(seed);
  Eigen::MatrixXd m(n, mean.size());
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < mean.size(); ++j) m(i, j) = mean[j] + rng.Normal();
  return m;
}

TEST(C2st, SameDistributionIsNearOneHalf) {
  const Layout layout = LinearLayout(2);
  const Eigen::MatrixXd a = Normals(1000, Eigen::Vector2d::Zero(), 1);
  const Eigen::MatrixXd b = Normals(1000, Eigen::Vector2d::Zero(), 2);
  const C2stResult r = C2st(a, b, layout);
  EXPECT_EQ(r.samples_per_class, 1000);
  EXPECT_EQ(r.fold_accuracies.size(), 5u);
  EXPECT_NEAR(r.binomial_sd, std::sqrt(0.25 / 2000.0), 1e-15);
  EXPECT_NEAR(r.accuracy, 0.5, 3.0 * r.binomial_sd) << r.accuracy;
}

// Bayes accuracy of N(0, I) vs N(mu, I) with equal priors: Phi(|mu| / 2).
void ExpectBayesAccuracy(int d, double shift, double validation_fraction = 0.1) {
  const Layout layout = LinearLayout(d);
  const Eigen::VectorXd mu = Eigen::VectorXd::Constant(d, shift / std::sqrt(d));
  const Eigen::MatrixXd a = Normals(1000, mu, 3);
  const Eigen::MatrixXd b = Normals(1000, Eigen::VectorXd::Zero(d), 4);
  C2stOptions o;
  o.validation_fraction = validation_fraction;
  const C2stResult r = C2st(a, b, layout, o);
  const double bayes = NormalCdf(shift / 2.0);
  // Upper: no classifier beats Bayes beyond noise. Lower: a well-trained
  // MLP loses at most a few percent in 1-5 D with 1600 training rows.
  EXPECT_LE(r.accuracy, bayes + 3.0 * r.binomial_sd) << "d=" << d;
  EXPECT_GE(r.accuracy, bayes - 0.04) << "d=" << d << " bayes=" << bayes;
}

TEST(C2st, ShiftedGaussianIn1dReachesBayesAccuracy) {
  ExpectBayesAccuracy(1, 1.0);
  ExpectBayesAccuracy(1, 1.0, 0.0);  // sbibm's stopping rule on the training loss
}
TEST(C2st, ShiftedGaussianIn5dReachesBayesAccuracy) { ExpectBayesAccuracy(5, 1.5); }

TEST(C2st, SeparatedSetsAreDistinguished) {
  const Layout layout = LinearLayout(3);
  const Eigen::MatrixXd a = Normals(500, Eigen::Vector3d(20, 0, 0), 5);
  const Eigen::MatrixXd b = Normals(800, Eigen::Vector3d::Zero(), 6);
  const C2stResult r = C2st(a, b, layout);
  EXPECT_EQ(r.samples_per_class, 500);  // balanced to the smaller set
  EXPECT_GE(r.accuracy, 0.99);
}

TEST(C2st, CappedHiddenWidthStillSeparates) {
  const Layout layout = LinearLayout(3);
  const Eigen::MatrixXd a = Normals(500, Eigen::Vector3d(20, 0, 0), 5);
  const Eigen::MatrixXd b = Normals(500, Eigen::Vector3d::Zero(), 6);
  C2stOptions o;
  o.max_hidden_width = 16;  // uncapped: 10 x 3 = 30
  const C2stResult r = C2st(a, b, layout, o);
  EXPECT_EQ(r.hidden_width, 16);
  // A narrower network learns more slowly within the early-stopping
  // patience (uncapped: >= 0.99 on these sets), but still separates them.
  EXPECT_GE(r.accuracy, 0.95);
  o.max_hidden_width = -1;
  EXPECT_THROW(C2st(a, b, layout, o), std::invalid_argument);
}

TEST(C2st, HeadingsAreCircular) {
  // The same wrapped-normal heading around +-pi, once wrapped to [-pi, pi)
  // and once unwrapped (values near pi and beyond): indistinguishable on
  // the circle, trivially separable as real numbers.
  const Layout layout({Variable{"X0", VariableKind::kPose, Space::kSE2}});
  Rng rng(7);
  Eigen::MatrixXd a(800, 3), b(800, 3);
  for (int i = 0; i < 800; ++i) {
    a.row(i) << rng.Normal(), rng.Normal(), WrapAngle(kPi + 0.3 * rng.Normal());
    b.row(i) << rng.Normal(), rng.Normal(), kPi + 0.3 * rng.Normal();
  }
  const C2stResult r = C2st(a, b, layout);
  EXPECT_EQ(r.num_features, 4);
  EXPECT_NEAR(r.accuracy, 0.5, 3.0 * r.binomial_sd);
}

TEST(C2st, IsDeterministicFromTheSeed) {
  const Layout layout = LinearLayout(2);
  const Eigen::MatrixXd a = Normals(300, Eigen::Vector2d(0.5, 0), 8);
  const Eigen::MatrixXd b = Normals(300, Eigen::Vector2d::Zero(), 9);
  C2stOptions o;
  o.seed = 3;
  const C2stResult r1 = C2st(a, b, layout, o);
  const C2stResult r2 = C2st(a, b, layout, o);
  EXPECT_EQ(r1.fold_accuracies, r2.fold_accuracies);
  EXPECT_EQ(r1.mean_epochs, r2.mean_epochs);
  o.seed = 4;
  EXPECT_NE(C2st(a, b, layout, o).fold_accuracies, r1.fold_accuracies);
}

TEST(C2st, RejectsBadInput) {
  const Layout layout = LinearLayout(2);
  const Eigen::MatrixXd a = Normals(50, Eigen::Vector2d::Zero(), 1);
  EXPECT_THROW(C2st(a, Eigen::MatrixXd::Zero(50, 3), layout), InputError);
  EXPECT_THROW(C2st(a, a.topRows(3), layout), InputError);  // < folds rows
  C2stOptions o;
  o.folds = 1;
  EXPECT_THROW(C2st(a, a, layout, o), std::invalid_argument);
}

// The header's cost figure: two 2000-row sets of a 14-D range-only layout
// (4 SE2 poses + 1 landmark, 18 features), same distribution.
TEST(C2st, FourteenDimensionalSameDistribution) {
  std::vector<Variable> v;
  for (int i = 0; i < 4; ++i)
    v.push_back(
        Variable{std::string("X").append(std::to_string(i)), VariableKind::kPose, Space::kSE2});
  v.push_back(Variable{"L0", VariableKind::kLandmark, Space::kR2});
  const Layout layout(v);
  const Eigen::MatrixXd a = Normals(2000, Eigen::VectorXd::Zero(14), 10);
  const Eigen::MatrixXd b = Normals(2000, Eigen::VectorXd::Zero(14), 11);
  for (int cap : {1000, 2000}) {
    C2stOptions o;
    o.max_samples_per_class = cap;
    const auto start = std::chrono::steady_clock::now();
    const std::clock_t cpu_start = std::clock();
    const C2stResult r = C2st(a, b, layout, o);
    const double cpu = static_cast<double>(std::clock() - cpu_start) / CLOCKS_PER_SEC;
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::printf(
        "C2ST 14-D, %d per class: %.3f s wall, %.3f s CPU, %.1f epochs/fold, "
        "accuracy %.4f\n",
        cap, seconds, cpu, r.mean_epochs, r.accuracy);
    EXPECT_EQ(r.num_features, 18);
    EXPECT_EQ(r.hidden_width, 180);
    // An over-fitting classifier may score below 0.5 on held-out rows, never
    // clearly above it.
    EXPECT_NEAR(r.accuracy, 0.5, 3.5 * r.binomial_sd);
  }
}

}  // namespace
}  // namespace nsfg
