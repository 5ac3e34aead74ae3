// NSFG and NS(UnifPr) against closed-form evidences and posteriors, the
// independent Monte-Carlo values of docs/MODEL.md §12.3 and the authors'
// own NSFG samples. Tolerances come from the estimator's own reported error
// (or the Monte-Carlo error of the sample moments), with fixed seeds.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <fstream>
#include <sstream>

#include "problems/factors.h"
#include "problems/fg_io.h"
#include "problems/steps.h"
#include "solvers/solver.h"
#include "tests/common/linear_gaussian.h"
#include "tests/common/seed1.h"
#include "tests/common/test_data.h"

namespace nsfg {
namespace {

using testing::LinearGaussian;
using testing::LoadSeed1;
using testing::Seed1;
using testing::TrueModeFraction;

// ---------------------------------------------------------------------------
// A linear-Gaussian R^2 graph (tests/common/linear_gaussian.h FourPointLoop,
// 8-D): prior on P0, odometry P0-P1-P2-P3 and loop closures P0-P3, P1-P3,
// with the exact evidence and posterior of ExactLinearGaussianPosterior.
LinearGaussian MakeLinearGaussian() { return testing::MakeFourPointLoop(); }

double EffectiveSize(const SolverResult& r) {
  return r.diagnostics["nested_sampling"]["effective_sample_size"].get<double>();
}

// Weighted mean and covariance of the weighted points.
void WeightedMoments(const SampleSet& s, Eigen::VectorXd* mean, Eigen::MatrixXd* cov) {
  const Eigen::VectorXd w = s.NormalizedWeights();
  *mean = s.samples.transpose() * w;
  const Eigen::MatrixXd centered = s.samples.rowwise() - mean->transpose();
  *cov = centered.transpose() * w.asDiagonal() * centered;
}

TEST(Nsfg, LinearGaussianEvidenceAndPosterior) {
  const LinearGaussian lg = MakeLinearGaussian();
  SolverOptions o;
  o.seed = 3;
  o.nested.nlive = 500;
  const SolverResult r = Solve(lg.graph, o);
  ASSERT_EQ(r.status, SolverStatus::kConverged) << r.message;
  const double sigma = std::max(r.log_evidence_error, r.log_evidence_error_simulated);
  EXPECT_NEAR(r.log_evidence, lg.log_evidence, 3 * sigma);
  Eigen::VectorXd mean;
  Eigen::MatrixXd cov;
  WeightedMoments(r.weighted, &mean, &cov);
  const double ess = EffectiveSize(r);
  for (int i = 0; i < mean.size(); ++i) {
    EXPECT_NEAR(mean[i], lg.mean[i], 4 * std::sqrt(lg.covariance(i, i) / ess)) << i;
    for (int j = 0; j < mean.size(); ++j) {
      const double se = std::sqrt(
          (lg.covariance(i, i) * lg.covariance(j, j) + lg.covariance(i, j) * lg.covariance(i, j)) /
          ess);
      EXPECT_NEAR(cov(i, j), lg.covariance(i, j), 4 * se) << i << "," << j;
    }
  }
  // The equal-weight samples carry the same posterior.
  const Eigen::VectorXd eq_mean = r.samples.samples.colwise().mean();
  for (int i = 0; i < mean.size(); ++i)
    EXPECT_NEAR(eq_mean[i], lg.mean[i], 5 * std::sqrt(lg.covariance(i, i) / ess)) << i;
}

TEST(Nsfg, LinearGaussianEvidenceCoverageOverTwentySeeds) {
  const LinearGaussian lg = MakeLinearGaussian();
  int within = 0;
  for (int seed = 0; seed < 20; ++seed) {
    SolverOptions o;
    o.seed = 100 + seed;
    o.nested.nlive = 300;
    o.nested.dlogz = 0.05;
    const SolverResult r = Solve(lg.graph, o);
    ASSERT_EQ(r.status, SolverStatus::kConverged) << r.message;
    if (std::abs(r.log_evidence - lg.log_evidence) < 2 * r.log_evidence_error) ++within;
  }
  EXPECT_GE(within, 18) << "of 20 runs within 2 sigma";
}

TEST(NsUniform, LinearGaussianEvidenceIsShiftedByTheBoxVolume) {
  const LinearGaussian lg = MakeLinearGaussian();
  SolverOptions o;
  o.solver = "ns-uniform";
  o.box = UniformBox{-10, 20, -10, 20};
  o.seed = 5;
  o.nested.nlive = 500;
  o.nested.dlogz = 0.05;
  const SolverResult r = Solve(lg.graph, o);
  ASSERT_EQ(r.status, SolverStatus::kConverged) << r.message;
  const double log_volume = o.box.LogVolume(lg.graph.MakeLayout());
  const double sigma = std::max(r.log_evidence_error, r.log_evidence_error_simulated);
  EXPECT_NEAR(r.log_evidence, lg.log_evidence - log_volume, 3 * sigma);
}

TEST(Nsfg, ThreadsDoNotChangeTheResult) {
  const LinearGaussian lg = MakeLinearGaussian();
  SolverOptions o;
  o.seed = 9;
  o.nested.nlive = 200;
  o.threads = 1;
  const SolverResult a = Solve(lg.graph, o);
  const SolverResult a2 = Solve(lg.graph, o);
  o.threads = 2;
  const SolverResult b = Solve(lg.graph, o);
  const SolverResult b2 = Solve(lg.graph, o);
  EXPECT_EQ(a.log_evidence, a2.log_evidence);
  EXPECT_EQ(a.samples.samples, a2.samples.samples);
  EXPECT_EQ(b.log_evidence, b2.log_evidence);
  EXPECT_EQ(b.samples.samples, b2.samples.samples);
  EXPECT_EQ(a.log_evidence, b.log_evidence);
  EXPECT_EQ(a.samples.samples, b.samples.samples);
  o.seed = 10;
  EXPECT_NE(Solve(lg.graph, o).log_evidence, a.log_evidence);
}

TEST(Nsfg, OptionsAreValidatedBeforeWork) {
  const LinearGaussian lg = MakeLinearGaussian();
  SolverOptions o;
  o.solver = "magic";
  try {
    Solve(lg.graph, o);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("solver"), std::string::npos);
  }
  o = SolverOptions();
  o.threads = 0;
  EXPECT_THROW(Solve(lg.graph, o), std::invalid_argument);
  o = SolverOptions();
  o.nested.nlive = 1;
  EXPECT_THROW(Solve(lg.graph, o), std::invalid_argument);
  o = SolverOptions();
  o.association = AssociationMode::kEvidence;
  o.target = NsfgTarget::kAuthors;
  EXPECT_THROW(Solve(lg.graph, o), std::invalid_argument);
}

TEST(Nsfg, GraphWithoutPriorIsRefusedWithTheReason) {
  FactorGraph g;
  g.AddVariable({"P0", VariableKind::kPose, Space::kR2});
  g.AddVariable({"P1", VariableKind::kPose, Space::kR2});
  g.AddFactor(std::make_shared<R2BetweenFactor>("P0", "P1", Eigen::Vector2d(1, 0), "covariance",
                                                Eigen::Matrix2d::Identity()));
  try {
    Solve(g, SolverOptions());
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no prior factor"), std::string::npos) << e.what();
  }
}

// ---------------------------------------------------------------------------
// Mixture with known weights: a landmark seen by two ranges from poses on a
// line is mirror-symmetric, so its two modes have weight 1/2 each. A
// data-association factor with prior weights 0.3/0.7 between two landmarks
// whose geometry fits both equally has posterior weights 0.3/0.7.
TEST(Nsfg, DataAssociationWeightsMatchTheirClosedForm) {
  std::istringstream in(R"(Variable Pose SE2 X0 0 0 0
Variable Pose SE2 X1 20 0 0
Variable Landmark R2 L1 10 10
Variable Landmark R2 L2 10 -10
Factor UnarySE2ApproximateGaussianPriorFactor X0 0 0 0 covariance 0.01 0 0 0 0.01 0 0 0 0.0001
Factor SE2RelativeGaussianLikelihoodFactor X0 X1 20 0 0 covariance 0.01 0 0 0 0.01 0 0 0 0.0001
Factor UnaryR2GaussianPriorFactor L1 10 10 covariance 0.25 0 0 0.25
Factor UnaryR2GaussianPriorFactor L2 10 -10 covariance 0.25 0 0 0.25
Factor AmbiguousDataAssociationFactor Observer X1 Observed L1 L2 Weights 0.3 0.7 Binary SE2R2RangeGaussianLikelihoodFactor Observation 14.142135623730951 Sigma 0.5
)");
  const Problem p = ReadFg(in, "da");
  SolverOptions o;
  o.seed = 4;
  o.nested.nlive = 500;
  const SolverResult r = Solve(p.graph, o);
  ASSERT_EQ(r.status, SolverStatus::kConverged) << r.message;
  const auto& w = r.diagnostics["association_weights"][0]["posterior"];
  const double ess = EffectiveSize(r);
  const double se = std::sqrt(0.3 * 0.7 / ess);
  EXPECT_NEAR(w[0].get<double>(), 0.3, 4 * se + 0.01);
  EXPECT_NEAR(w[1].get<double>(), 0.7, 4 * se + 0.01);

  // The evidence route agrees on the weights and on log Z.
  SolverOptions e = o;
  e.association = AssociationMode::kEvidence;
  const SolverResult re = Solve(p.graph, e);
  ASSERT_EQ(re.status, SolverStatus::kConverged) << re.message;
  const auto& combos = re.diagnostics["combinations"];
  ASSERT_EQ(combos.size(), 2u);
  EXPECT_NEAR(combos[0]["posterior_weight"].get<double>(), 0.3, 0.03);
  const double sigma = std::hypot(r.log_evidence_error, re.log_evidence_error);
  EXPECT_NEAR(re.log_evidence, r.log_evidence, 3 * sigma);
  o.max_association_combinations = 1;
  e.max_association_combinations = 1;
  EXPECT_THROW(Solve(p.graph, e), InputError);
}

// ---------------------------------------------------------------------------
// SingleRobotRangeOnly seed1 (docs/MODEL.md §12.3).

SolverResult SolveSeed1(int step, NsfgTarget target, const std::string& solver = "nsfg",
                        std::uint64_t seed = 1, int nlive = 0) {
  SolverOptions o;  // the authors' settings: nlive 1000, dlogz 0.01, rwalk
  if (nlive > 0) o.nested.nlive = nlive;
  o.solver = solver;
  o.target = target;
  o.seed = seed;
  o.threads = 2;
  const Seed1& s = LoadSeed1();
  return Solve(StepGraph(s.problem.graph, s.plan, step), o);
}

TEST(NsfgSeed1, EvidenceOfTheAuthorsTarget) {
  NSFG_REQUIRE_SHARED_DATA();
  const double expected[] = {0, -3.876, -6.297, -9.163};
  for (int step = 1; step <= 3; ++step) {
    const SolverResult r = SolveSeed1(step, NsfgTarget::kAuthors);
    ASSERT_EQ(r.status, SolverStatus::kConverged) << r.message;
    EXPECT_NEAR(r.log_evidence, expected[step], 3 * r.log_evidence_error + 0.005) << step;
  }
}

TEST(NsfgSeed1, EvidenceOfTheExactTarget) {
  NSFG_REQUIRE_SHARED_DATA();
  const double expected[] = {0, 2.45, 0.03, -2.84};
  for (int step = 1; step <= 3; ++step) {
    const SolverResult r = SolveSeed1(step, NsfgTarget::kExact);
    ASSERT_EQ(r.status, SolverStatus::kConverged) << r.message;
    EXPECT_NEAR(r.log_evidence, expected[step], 3 * r.log_evidence_error + 0.01) << step;
  }
}

// Reads the authors' .sample file reordered to `layout` via its _ordering.
Eigen::MatrixXd ReadAuthorsSamples(const std::string& stem, const Layout& layout) {
  std::ifstream order_file(stem + "_ordering");
  std::vector<Key> order;
  std::string name;
  while (order_file >> name) order.push_back(name);
  std::ifstream f(stem + ".sample");
  std::vector<std::vector<double>> rows;
  std::string line;
  while (std::getline(f, line)) {
    std::istringstream s(line);
    std::vector<double> row;
    double v;
    while (s >> v) row.push_back(v);
    if (!row.empty()) rows.push_back(row);
  }
  Eigen::MatrixXd m(rows.size(), layout.dimension());
  int col = 0;
  for (const Key& k : order) {
    const int d = layout.variables()[layout.IndexOf(k)].dimension();
    const int off = layout.OffsetOf(k);
    for (std::size_t r = 0; r < rows.size(); ++r)
      for (int j = 0; j < d; ++j) m(r, off + j) = rows[r][col + j];
    col += d;
  }
  return m;
}

TEST(NsfgSeed1, SamplesAgreeWithTheAuthorsNestedSampling) {
  NSFG_REQUIRE_SHARED_DATA();
  const std::string dyn1 = testing::SharedData("SingleRobotRangeOnly/seed1/reference_runs/dyn1/");
  for (int step = 1; step <= 3; ++step) {
    const SolverResult r = SolveSeed1(step, NsfgTarget::kAuthors);
    const Layout& layout = r.samples.layout;
    const Eigen::MatrixXd ref = ReadAuthorsSamples(dyn1 + "step" + std::to_string(step), layout);
    const double ess = EffectiveSize(r);
    // The authors' rows are equal-weight resamples of ~7000-9000 dead points;
    // take their effective size as a third of the rows (duplicates).
    const double ess_ref = ref.rows() / 3.0;
    const int l0 = layout.OffsetOf("L0");
    const double ours = TrueModeFraction(r.samples.samples, l0);
    const double theirs = TrueModeFraction(ref, l0);
    const double se = std::sqrt(ours * (1 - ours) / ess + theirs * (1 - theirs) / ess_ref);
    EXPECT_NEAR(ours, theirs, 4 * se + 0.01) << "L0 mode weight, step " << step;
    if (step <= 2) {
      EXPECT_NEAR(ours, 0.5, 4 * std::sqrt(0.25 / ess) + 0.02) << step;
    }
    for (int j = 0; j < layout.dimension(); ++j) {
      if (layout.IsCircularCoordinate(j)) continue;
      const Eigen::VectorXd a = r.samples.samples.col(j), b = ref.col(j);
      const double ma = a.mean(), mb = b.mean();
      const double va = (a.array() - ma).square().mean(), vb = (b.array() - mb).square().mean();
      EXPECT_NEAR(ma, mb, 4 * std::sqrt(va / ess + vb / ess_ref) + 1e-3)
          << "mean of " << layout.ColumnNames()[j] << " at step " << step;
      // The authors' dynesty samples are under-dispersed: at step 3 their
      // standard deviations are 5-8 % below those of SMC with 20000
      // particles (L0.x 3.83 vs 4.08, X1.x 0.391 vs 0.413, X3.x 0.882 vs
      // 0.919), which NSFG in the Gaussian LRPS space matches (4.12, 0.414,
      // 0.933). So ours may be up to 10 % wider than theirs, never narrower
      // than the sampling error allows.
      const double se_spread = 4 * std::sqrt(va / (2 * ess) + vb / (2 * ess_ref)) + 1e-3;
      EXPECT_GT(std::sqrt(va), std::sqrt(vb) - se_spread)
          << "spread of " << layout.ColumnNames()[j] << " at step " << step;
      EXPECT_LT(std::sqrt(va), 1.10 * std::sqrt(vb) + se_spread)
          << "spread of " << layout.ColumnNames()[j] << " at step " << step;
    }
  }
}

TEST(NsUniformSeed1, EvidenceIsUnbiased) {
  NSFG_REQUIRE_SHARED_DATA();
  const double expected[] = {-18.94, -36.37, -52.35, -68.77};
  for (int step = 0; step <= 3; ++step) {
    const SolverResult r = SolveSeed1(step, NsfgTarget::kExact, "ns-uniform");
    ASSERT_EQ(r.status, SolverStatus::kConverged) << r.message;
    const double sigma = std::max(r.log_evidence_error, r.log_evidence_error_simulated);
    EXPECT_NEAR(r.log_evidence, expected[step], 3 * sigma + 0.01) << "step " << step;
  }
}

// NSFG (exact target) and NS(UnifPr) sample the same posterior, and their
// evidences differ by the log of the box volume. The Kish size of nested
// sampling's weights ignores the correlation of the random walks (for
// NS(UnifPr) its error is about 4x too small), so the Monte-Carlo error is
// taken from the spread over independent seeds instead. At nlive 400
// rather than the authors' 1000 (the test took 84 s): the tolerances scale
// with that spread, so the check is as strict relative to the noise.
TEST(NsUniformSeed1, SamplesAndEvidenceAgreeWithNsfg) {
  NSFG_REQUIRE_SHARED_DATA();
  const int step = 3, runs = 5, nlive = 400;
  std::vector<Eigen::VectorXd> means[2];
  std::vector<double> log_z[2];
  double log_volume = 0.0;
  for (int k = 0; k < 2; ++k) {
    for (int seed = 1; seed <= runs; ++seed) {
      const SolverResult r =
          SolveSeed1(step, NsfgTarget::kExact, k == 0 ? "nsfg" : "ns-uniform", seed, nlive);
      ASSERT_EQ(r.status, SolverStatus::kConverged) << r.message;
      Eigen::VectorXd mean;
      Eigen::MatrixXd cov;
      WeightedMoments(r.weighted, &mean, &cov);
      means[k].push_back(mean);
      log_z[k].push_back(r.log_evidence);
      if (k == 1) log_volume = r.diagnostics["box_log_volume"].get<double>();
    }
  }
  auto mean_and_se = [&](const std::vector<double>& v) {
    double m = 0, s2 = 0;
    for (double x : v) m += x / v.size();
    for (double x : v) s2 += (x - m) * (x - m) / (v.size() - 1);
    return std::pair<double, double>(m, std::sqrt(s2 / v.size()));
  };
  const auto [za, sa] = mean_and_se(log_z[0]);
  const auto [zb, sb] = mean_and_se(log_z[1]);
  EXPECT_NEAR(za - log_volume, zb, 4 * std::hypot(sa, sb) + 0.05);
  const Layout layout = StepGraph(LoadSeed1().problem.graph, LoadSeed1().plan, step).MakeLayout();
  for (int j = 0; j < layout.dimension(); ++j) {
    if (layout.IsCircularCoordinate(j)) continue;
    std::vector<double> a, b;
    for (int r = 0; r < runs; ++r) {
      a.push_back(means[0][r][j]);
      b.push_back(means[1][r][j]);
    }
    const auto [ma, ea] = mean_and_se(a);
    const auto [mb, eb] = mean_and_se(b);
    EXPECT_NEAR(ma, mb, 4 * std::hypot(ea, eb) + 0.02) << layout.ColumnNames()[j];
  }
}

}  // namespace
}  // namespace nsfg
