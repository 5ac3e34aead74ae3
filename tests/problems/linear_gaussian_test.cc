// Closed-form Gaussian truth (problems/linear_gaussian.h): the exact
// evidence against hand-written closed forms and brute-force integration,
// the Gauss-Newton Laplace truth against it, the SE(2) variant against its
// R2 analogue, and the linear-gaussian generator.
#include "problems/linear_gaussian.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "problems/factors.h"
#include "problems/fg_io.h"
#include "problems/math.h"
#include "tests/common/linear_gaussian.h"

namespace nsfg {
namespace {

using testing::BuildGraph;
using testing::R2GraphSpec;
using testing::R2Relative;

// --- The hand-written closed form (kept here only, as the independent check)
// --- Every factor is e = A x - b ~ N(0, C) with dense A; J = sum A^T C^-1 A,
// h = sum A^T C^-1 b, const = sum [-0.5 log det(2 pi C) - 0.5 b^T C^-1 b], and
// log Z = const + 0.5 h^T J^-1 h + (D/2) log 2 pi - 0.5 log det J.
struct HandWritten {
  double log_evidence;
  Eigen::VectorXd mean;
  Eigen::MatrixXd covariance;
};

HandWritten HandWrittenClosedForm(const R2GraphSpec& s) {
  const int d = 2 * s.num_points;
  Eigen::MatrixXd jm = Eigen::MatrixXd::Zero(d, d);
  Eigen::VectorXd h = Eigen::VectorXd::Zero(d);
  double constant = 0.0;
  auto add = [&](const Eigen::MatrixXd& a, const Eigen::Vector2d& b, const Eigen::Matrix2d& c) {
    const Eigen::Matrix2d w = c.inverse();
    jm += a.transpose() * w * a;
    h += a.transpose() * w * b;
    constant += -0.5 * std::log((2 * kPi * c).determinant()) - 0.5 * b.dot(w * b);
  };
  Eigen::MatrixXd a0 = Eigen::MatrixXd::Zero(2, d);
  a0.block(0, 0, 2, 2).setIdentity();
  add(a0, s.prior_mean, s.prior_covariance);
  for (const R2Relative& r : s.relatives) {
    Eigen::MatrixXd a = Eigen::MatrixXd::Zero(2, d);
    a.block(0, 2 * r.i, 2, 2) = -Eigen::Matrix2d::Identity();
    a.block(0, 2 * r.j, 2, 2) += Eigen::Matrix2d::Identity();
    add(a, r.m, r.c);
  }
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(jm);
  HandWritten out;
  out.mean = ldlt.solve(h);
  out.covariance = ldlt.solve(Eigen::MatrixXd::Identity(d, d));
  out.log_evidence =
      constant + 0.5 * h.dot(out.mean) + 0.5 * d * kLogTwoPi - 0.5 * std::log(jm.determinant());
  return out;
}

void ExpectSameGaussian(const GaussianTruth& a, const Eigen::VectorXd& mean,
                        const Eigen::MatrixXd& cov, double log_z, double tol,
                        const std::string& what) {
  ASSERT_EQ(a.mean.size(), mean.size()) << what;
  EXPECT_NEAR(a.log_evidence, log_z, tol) << what;
  for (int i = 0; i < mean.size(); ++i) {
    EXPECT_NEAR(a.mean[i], mean[i], tol) << what << " mean " << i;
    for (int j = 0; j < mean.size(); ++j)
      EXPECT_NEAR(a.covariance(i, j), cov(i, j), tol) << what << " cov " << i << "," << j;
  }
}

TEST(LinearGaussian, ExactMatchesTheHandWrittenClosedForms) {
  for (const auto& [name, spec] : {std::pair{"ChainWithLoops", testing::ChainWithLoopsSpec()},
                                   std::pair{"FourPointLoop", testing::FourPointLoopSpec()}}) {
    const HandWritten hw = HandWrittenClosedForm(spec);
    const GaussianTruth t = ExactLinearGaussianPosterior(BuildGraph(spec));
    EXPECT_EQ(t.method, "exact");
    ExpectSameGaussian(t, hw.mean, hw.covariance, hw.log_evidence, 1e-10, name);
    EXPECT_NEAR(t.log_det_covariance, std::log(hw.covariance.determinant()), 1e-10) << name;
  }
}

// Midpoint rule on a grid over a box: for a Gaussian integrand with spacing
// h <= sigma_min / 2 the error is ~exp(-2 pi^2 sigma^2 / h^2) (spectral),
// far below 1e-9 once the box covers +-9 sigma.
struct GridMoments {
  double log_z;
  Eigen::VectorXd mean;
  Eigen::MatrixXd covariance;
};

GridMoments BruteForce(const FactorGraph& g, const Eigen::VectorXd& lo, const Eigen::VectorXd& hi,
                       int n) {
  const int d = static_cast<int>(lo.size());
  const FlatEvaluator evaluator(g, g.MakeLayout());
  const Eigen::VectorXd step = (hi - lo) / n;
  std::vector<int> idx(d, 0);
  Eigen::VectorXd x(d);
  // First pass: log-sum-exp shift (the max of the grid).
  double shift = kNegInf;
  std::vector<double> logs;
  std::vector<Eigen::VectorXd> points;
  long total = 1;
  for (int k = 0; k < d; ++k) total *= n;
  logs.reserve(total);
  double sum = 0.0;
  Eigen::VectorXd s1 = Eigen::VectorXd::Zero(d);
  Eigen::MatrixXd s2 = Eigen::MatrixXd::Zero(d, d);
  for (long c = 0; c < total; ++c) {
    long r = c;
    for (int k = 0; k < d; ++k) {
      x[k] = lo[k] + (r % n + 0.5) * step[k];
      r /= n;
    }
    logs.push_back(evaluator.LogPosterior(x.data()));
    shift = std::max(shift, logs.back());
  }
  for (long c = 0; c < total; ++c) {
    long r = c;
    for (int k = 0; k < d; ++k) {
      x[k] = lo[k] + (r % n + 0.5) * step[k];
      r /= n;
    }
    const double w = std::exp(logs[c] - shift);
    sum += w;
    s1 += w * x;
    s2 += w * x * x.transpose();
  }
  GridMoments m;
  m.log_z = shift + std::log(sum) + step.array().log().sum();
  m.mean = s1 / sum;
  m.covariance = s2 / sum - m.mean * m.mean.transpose();
  return m;
}

TEST(LinearGaussian, ExactMatchesBruteForceIntegrationIn2DAnd4D) {
  Eigen::Matrix2d c1, c2, c3;
  c1 << 0.5, 0.15, 0.15, 0.4;
  c2 << 0.6, -0.2, -0.2, 0.9;
  c3 << 0.7, 0.1, 0.1, 0.5;
  {  // 2-D: one point, two priors.
    FactorGraph g;
    g.AddVariable({"P0", VariableKind::kPose, Space::kR2});
    g.AddFactor(
        std::make_shared<R2PriorFactor>("P0", Eigen::Vector2d(1.0, -0.5), "covariance", c1));
    g.AddFactor(std::make_shared<R2PriorFactor>("P0", Eigen::Vector2d(2.0, 0.5), "covariance", c2));
    const GaussianTruth t = ExactLinearGaussianPosterior(g);
    const GridMoments m = BruteForce(g, Eigen::Vector2d(-6, -7), Eigen::Vector2d(8, 7), 400);
    ExpectSameGaussian(t, m.mean, m.covariance, m.log_z, 1e-9, "2-D");
  }
  {  // 4-D: prior on P0, a relative P0-P1 and a (precision-form) prior on P1.
    FactorGraph g;
    g.AddVariable({"P0", VariableKind::kPose, Space::kR2});
    g.AddVariable({"P1", VariableKind::kPose, Space::kR2});
    g.AddFactor(std::make_shared<R2PriorFactor>("P0", Eigen::Vector2d(0.5, 0.0), "covariance", c1));
    g.AddFactor(
        std::make_shared<R2BetweenFactor>("P0", "P1", Eigen::Vector2d(2.0, 1.0), "covariance", c2));
    g.AddFactor(std::make_shared<R2PriorFactor>("P1", Eigen::Vector2d(3.0, 0.5), "precision",
                                                c3.inverse()));
    const GaussianTruth t = ExactLinearGaussianPosterior(g);
    // +-9 sigma boxes around (0.5, 0) and (2.5, 1), 44 points per axis.
    Eigen::Vector4d lo(-5.5, -6.0, -3.5, -5.0), hi(6.5, 6.0, 8.5, 7.0);
    const GridMoments m = BruteForce(g, lo, hi, 44);
    ExpectSameGaussian(t, m.mean, m.covariance, m.log_z, 1e-8, "4-D");
  }
}

TEST(LinearGaussian, RejectsNonLinearFactorsAndImproperGraphsByName) {
  // An SE2 variable.
  FactorGraph se2;
  se2.AddVariable({"X0", VariableKind::kPose, Space::kSE2});
  std::string reason;
  EXPECT_FALSE(IsLinearGaussian(se2, &reason));
  EXPECT_NE(reason.find("variable X0 is SE2"), std::string::npos) << reason;
  try {
    ExactLinearGaussianPosterior(se2);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("X0"), std::string::npos) << e.what();
  }
  // A range factor between R2 points.
  FactorGraph range = BuildGraph(testing::FourPointLoopSpec());
  range.AddFactor(std::make_shared<RangeFactor>(RangeFactor::Kind::kR2R2, "P1", "P2", 3.0, 0.5));
  EXPECT_FALSE(IsLinearGaussian(range, &reason));
  try {
    ExactLinearGaussianPosterior(range);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("factor #6 R2RangeGaussianLikelihoodFactor on P1 P2"),
              std::string::npos)
        << e.what();
  }
  // No prior: the translation gauge is free (J singular).
  FactorGraph improper;
  improper.AddVariable({"P0", VariableKind::kPose, Space::kR2});
  improper.AddVariable({"P1", VariableKind::kPose, Space::kR2});
  improper.AddFactor(std::make_shared<R2BetweenFactor>("P0", "P1", Eigen::Vector2d(1, 0),
                                                       "covariance", Eigen::Matrix2d::Identity()));
  EXPECT_TRUE(IsLinearGaussian(improper));
  try {
    ExactLinearGaussianPosterior(improper);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("improper posterior"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("P0 P1"), std::string::npos) << e.what();
  }
}

// --- Generator
// -------------------------------------------------------------------

std::string Bytes(const Problem& p) {
  std::ostringstream out;
  WriteFg(p, out);
  return out.str();
}

LinearGaussianOptions Options(int num_poses, Space space) {
  LinearGaussianOptions o;
  o.num_poses = num_poses;
  o.space = space;
  return o;
}

TEST(LinearGaussianGenerator, DeterministicRoundTripsAndRecordsItsParameters) {
  for (Space space : {Space::kR2, Space::kSE2}) {
    const LinearGaussianOptions o = Options(12, space);
    const std::string a = Bytes(GenerateLinearGaussian(o, 7));
    EXPECT_EQ(a, Bytes(GenerateLinearGaussian(o, 7)));
    EXPECT_NE(a, Bytes(GenerateLinearGaussian(o, 8)));
    std::istringstream in(a);
    const Problem q = ReadFg(in, "lg.fg");
    EXPECT_EQ(Bytes(q), a);
    EXPECT_EQ(q.metadata["generator"], kLinearGaussianKind);
    EXPECT_EQ(q.metadata["seed"], 7u);
    EXPECT_EQ(q.metadata["parameters"]["space"], LinearGaussianSpaceName(space));
    EXPECT_EQ(q.metadata["parameters"]["num_poses"], 12);
    EXPECT_EQ(q.metadata["parameters"]["loop_fraction"], 1.0);
    EXPECT_EQ(q.metadata["parameters"]["rotation_sigma"], 1e-4);
    // The file's truth is what the library computes from the file.
    if (space == Space::kR2) {
      EXPECT_EQ(ExactLinearGaussianPosterior(q.graph).log_evidence,
                ExactLinearGaussianPosterior(GenerateLinearGaussian(o, 7).graph).log_evidence);
    }
  }
}

TEST(LinearGaussianGenerator, SizesThirtyToThreeHundredDimensions) {
  for (int n : {15, 45, 75, 150}) {
    const Problem p = GenerateLinearGaussian(Options(n, Space::kR2), 1);
    EXPECT_EQ(p.graph.dimension(), 2 * n);
    EXPECT_TRUE(IsLinearGaussian(p.graph));
    const auto counts = p.graph.FactorCounts();
    EXPECT_EQ(counts.at("UnaryR2GaussianPriorFactor"), 1);
    // Odometry n - 1 plus one loop closure per pose k >= 2 (loop_fraction 1).
    EXPECT_EQ(counts.at("R2RelativeGaussianLikelihoodFactor"), (n - 1) + (n - 2));
  }
  for (int n : {10, 30, 50, 100}) {
    const Problem p = GenerateLinearGaussian(Options(n, Space::kSE2), 1);
    EXPECT_EQ(p.graph.dimension(), 3 * n);
    EXPECT_FALSE(IsLinearGaussian(p.graph));
    EXPECT_EQ(p.graph.FactorCounts().at("SE2RelativeGaussianLikelihoodFactor"), (n - 1) + (n - 2));
  }
  LinearGaussianOptions half = Options(45, Space::kR2);
  half.loop_fraction = 0.5;
  const int loops = GenerateLinearGaussian(half, 1).graph.num_factors() - 1 - 44;
  EXPECT_GT(loops, 10);
  EXPECT_LT(loops, 33);
}

TEST(LinearGaussianGenerator, LoopPairsAreNonAdjacentAndShareThePoseGraphWalk) {
  const Problem r2 = GenerateLinearGaussian(Options(45, Space::kR2), 3);
  const Problem se2 = GenerateLinearGaussian(Options(45, Space::kSE2), 3);
  ASSERT_EQ(r2.graph.num_factors(), se2.graph.num_factors());
  for (int i = 0; i < r2.graph.num_factors(); ++i) {
    const auto& kr = r2.graph.factors()[i]->keys();
    EXPECT_EQ(kr, se2.graph.factors()[i]->keys()) << i;
    if (i >= 45) {  // loop closures X_k X_j, j <= k - 2
      const int k = std::stoi(kr[0].substr(1)), j = std::stoi(kr[1].substr(1));
      EXPECT_LE(j, k - 2) << i;
    }
  }
  for (const Variable& v : r2.graph.variables())
    EXPECT_EQ(r2.ground_truth.PointAt(v.key), se2.ground_truth.PointAt(v.key)) << v.key;
}

// The ground truth is a draw from the model: its squared Mahalanobis distance
// under the exact posterior is chi-square with D degrees of freedom, and the
// whitened measurement errors are standard normal.
TEST(LinearGaussianGenerator, TruthIsADrawFromTheModel) {
  const Problem p = GenerateLinearGaussian(Options(150, Space::kR2), 11);
  const GaussianTruth t = ExactLinearGaussianPosterior(p.graph);
  const Eigen::VectorXd x = t.layout.Flatten(p.ground_truth);
  const Eigen::VectorXd e = x - t.mean;
  const double m2 = e.dot(t.covariance.ldlt().solve(e));
  const double d = 300;
  EXPECT_NEAR(m2, d, 5 * std::sqrt(2 * d));
  std::vector<double> z;
  for (const FactorPtr& f : p.graph.factors()) {
    if (auto* b = dynamic_cast<const R2BetweenFactor*>(f.get())) {
      const Eigen::Vector2d err = b->measured() - (p.ground_truth.PointAt(b->keys()[1]) -
                                                   p.ground_truth.PointAt(b->keys()[0]));
      z.push_back(err[0]);
      z.push_back(err[1]);
    }
  }
  double mean = 0, var = 0;
  for (double v : z) mean += v / z.size();
  for (double v : z) var += (v - mean) * (v - mean) / (z.size() - 1);
  EXPECT_LT(std::abs(mean), 4 / std::sqrt(z.size()));
  EXPECT_LT(std::abs(var - 1), 4 * std::sqrt(2.0 / z.size()));
  // noise_free: the truth is the measurement.
  LinearGaussianOptions nf = Options(15, Space::kR2);
  nf.noise_free = true;
  const Problem q = GenerateLinearGaussian(nf, 11);
  for (const FactorPtr& f : q.graph.factors()) {
    if (auto* b = dynamic_cast<const R2BetweenFactor*>(f.get())) {
      EXPECT_EQ(b->measured(),
                q.ground_truth.PointAt(b->keys()[1]) - q.ground_truth.PointAt(b->keys()[0]));
    }
  }
}

TEST(LinearGaussianGenerator, ValidateRejectsBadOptions) {
  auto expect_field = [](LinearGaussianOptions o, const std::string& field) {
    try {
      GenerateLinearGaussian(o, 0);
      FAIL() << field;
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()).rfind(field, 0), 0u) << e.what();
    }
  };
  LinearGaussianOptions o;
  o.num_poses = 0;
  expect_field(o, "num_poses");
  o = {};
  o.space = Space::kR1;
  expect_field(o, "space");
  o = {};
  o.loop_fraction = 1.5;
  expect_field(o, "loop_fraction");
  o = {};
  o.rotation_sigma = 0;
  expect_field(o, "rotation_sigma");
  o = {};
  o.odometry_sigma = -1;
  expect_field(o, "odometry_sigma");
  EXPECT_THROW(ParseLinearGaussianSpace("r3"), std::invalid_argument);
  EXPECT_EQ(ParseLinearGaussianSpace("se2"), Space::kSE2);
}

// --- Laplace truth
// -----------------------------------------------------------------

TEST(LaplaceTruth, EqualsTheExactPosteriorOnLinearGaussianGraphs) {
  for (int n : {15, 150}) {
    const Problem p = GenerateLinearGaussian(Options(n, Space::kR2), 5);
    const GaussianTruth exact = ExactLinearGaussianPosterior(p.graph);
    const GaussianTruth laplace = LaplaceGaussianPosterior(p.graph, p.ground_truth);
    EXPECT_EQ(laplace.method, "laplace");
    EXPECT_LE(laplace.iterations, 3);
    EXPECT_NEAR(laplace.log_evidence, exact.log_evidence, 1e-8) << n;
    EXPECT_LT((laplace.mean - exact.mean).cwiseAbs().maxCoeff(), 1e-9) << n;
    EXPECT_LT((laplace.covariance - exact.covariance).cwiseAbs().maxCoeff(),
              1e-9 * exact.covariance.cwiseAbs().maxCoeff())
        << n;
  }
}

// The R2 analogue of an SE(2) graph at small rotation noise (linear_gaussian.h
// file comment): headings and translations decouple to first order, so
//   log Z_SE2 ~= log Z_t + log Z_theta,
// with Z_t the evidence of the translations alone (measurements rotated into
// the world frame at the Laplace MAP headings) and Z_theta that of the
// headings (a 1-D linear chain; built as an R2 graph with two identical
// coordinates, whose evidence is Z_theta^2). Heading measurements are
// wrapped; the analogue unwraps each one to the branch nearest the MAP
// headings' difference, so that the chain and its loops agree.
TEST(LaplaceTruth, Se2AtSmallRotationNoiseMatchesItsR2Analogue) {
  for (int n : {10, 100}) {
    const Problem p = GenerateLinearGaussian(Options(n, Space::kSE2), 4);
    const GaussianTruth se2 = LaplaceGaussianPosterior(p.graph, p.ground_truth);
    const Layout& layout = se2.layout;
    auto heading = [&](const Key& k) { return se2.mean[layout.OffsetOf(k) + 2]; };
    FactorGraph gt, gh;
    for (const Variable& v : p.graph.variables()) {
      gt.AddVariable({v.key, VariableKind::kPose, Space::kR2});
      gh.AddVariable({v.key, VariableKind::kPose, Space::kR2});
    }
    for (const FactorPtr& f : p.graph.factors()) {
      auto rot = [](double a) { return Eigen::Rotation2Dd(a).toRotationMatrix(); };
      if (auto* pr = dynamic_cast<const SE2PriorFactor*>(f.get())) {
        // Log(P^-1 X): t = p_t + R(p_theta) e_t.
        const Eigen::Matrix3d c = pr->noise().covariance();
        const Eigen::Matrix2d r = rot(pr->mean().theta());
        gt.AddFactor(std::make_shared<R2PriorFactor>(
            pr->keys()[0], pr->mean().translation(), "covariance",
            Eigen::Matrix2d(r * c.topLeftCorner<2, 2>() * r.transpose())));
        const double t0 = heading(pr->keys()[0]);
        gh.AddFactor(std::make_shared<R2PriorFactor>(
            pr->keys()[0], Eigen::Vector2d::Constant(t0 + WrapAngle(pr->mean().theta() - t0)),
            "covariance", Eigen::Matrix2d(c(2, 2) * Eigen::Matrix2d::Identity())));
      } else {
        auto* b = dynamic_cast<const SE2BetweenFactor*>(f.get());
        ASSERT_NE(b, nullptr);
        // Log(M^-1 Xi^-1 Xj): t_j - t_i = R(theta_i) (m_t + R(m_theta) e_t).
        const Eigen::Matrix3d c = b->noise().covariance();
        const double ti = heading(b->keys()[0]);
        const Eigen::Matrix2d r = rot(ti + b->measured().theta());
        gt.AddFactor(std::make_shared<R2BetweenFactor>(
            b->keys()[0], b->keys()[1], Eigen::Vector2d(rot(ti) * b->measured().translation()),
            "covariance", Eigen::Matrix2d(r * c.topLeftCorner<2, 2>() * r.transpose())));
        const double dt = heading(b->keys()[1]) - ti;
        gh.AddFactor(std::make_shared<R2BetweenFactor>(
            b->keys()[0], b->keys()[1],
            Eigen::Vector2d::Constant(dt + WrapAngle(b->measured().theta() - dt)), "covariance",
            Eigen::Matrix2d(c(2, 2) * Eigen::Matrix2d::Identity())));
      }
    }
    const GaussianTruth t = ExactLinearGaussianPosterior(gt);
    const GaussianTruth h = ExactLinearGaussianPosterior(gh);
    const double analogue = t.log_evidence + 0.5 * h.log_evidence;
    // The evidence itself is ~ -9 nats per factor (log of the 1e-4 heading
    // sigma): a missing normaliser or Jacobian would be off by >> 1.
    EXPECT_NEAR(se2.log_evidence, analogue, 1e-3) << n << "-pose SE2";
    for (int i = 0; i < n; ++i) {
      const int o = 3 * i;
      EXPECT_NEAR(se2.mean[o], t.mean[2 * i], 1e-3) << i;
      EXPECT_NEAR(se2.mean[o + 1], t.mean[2 * i + 1], 1e-3) << i;
      EXPECT_NEAR(WrapAngle(se2.mean[o + 2] - h.mean[2 * i]), 0.0,
                  1e-2 * std::sqrt(h.covariance(2 * i, 2 * i)))
          << i;
      EXPECT_NEAR(se2.covariance(o, o), t.covariance(2 * i, 2 * i),
                  1e-3 * t.covariance(2 * i, 2 * i));
      EXPECT_NEAR(se2.covariance(o + 2, o + 2), h.covariance(2 * i, 2 * i),
                  1e-3 * h.covariance(2 * i, 2 * i));
    }
  }
}

}  // namespace
}  // namespace nsfg
