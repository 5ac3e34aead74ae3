// Split-R-hat, bulk-ESS and tail-ESS (Vehtari et al. 2021): a small case
// whose ArviZ values were computed by hand (a plain-Python transcription of
// ArviZ's _split_chains/_z_scale/_rhat/_ess, independent of this code),
// i.i.d. normal chains (R-hat ~ 1, ESS ~ N), AR(1) chains with the known
// ESS N (1 - rho) / (1 + rho), chains with shifted means (R-hat >> 1) and
// with different scales (only the folded R-hat sees them).
#include "solvers/mcmc_diagnostics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "problems/math.h"
#include "problems/random.h"

namespace nsfg {
namespace {

Eigen::MatrixXd Ar1Chains(int n, int m, double rho, std::uint64_t seed,
                          const std::vector<double>& means = {},
                          const std::vector<double>& scales = {}) {
  Eigen::MatrixXd d(n, m);
  for (int c = 0; c < m; ++c) {
    Rng rng(seed, c);
    double x = rng.Normal();  // stationary start
    const double s = std::sqrt(1.0 - rho * rho);
    for (int i = 0; i < n; ++i) {
      d(i, c) = (means.empty() ? 0.0 : means[c]) + (scales.empty() ? 1.0 : scales[c]) * x;
      x = rho * x + s * rng.Normal();
    }
  }
  return d;
}

TEST(McmcDiagnostics, SmallCaseMatchesArvizByHand) {
  // Three chains of 11 draws (odd: the middle draw is dropped by the split).
  const double a[3][11] = {{0.3, -1.2, 0.8, 1.9, 0.1, -0.4, 0.7, 2.2, -0.9, 0.5, 1.1},
                           {1.4, 0.9, 2.8, 1.7, 2.1, 0.6, 1.3, 3.0, 2.4, 1.8, 0.2},
                           {-0.5, 0.4, -1.1, 0.0, 0.9, -0.2, 0.3, -1.6, 0.8, 0.1, -0.7}};
  Eigen::MatrixXd d(11, 3);
  for (int c = 0; c < 3; ++c)
    for (int i = 0; i < 11; ++i) d(i, c) = a[c][i];
  EXPECT_NEAR(SplitRhat(d), 1.256458942769079, 1e-12);
  EXPECT_NEAR(BulkEss(d), 17.45554845321509, 1e-10);
  EXPECT_NEAR(TailEss(d), 44.31363764158987, 1e-10);
  EXPECT_NEAR(mcmc::Rhat(d), 1.3823656438524072, 1e-12);
  EXPECT_NEAR(mcmc::Ess(d), 4.968276738696204, 1e-10);
  // The split halves of an odd chain drop its middle draw.
  const Eigen::MatrixXd s = mcmc::SplitChains(d);
  EXPECT_EQ(s.rows(), 5);
  EXPECT_EQ(s.cols(), 6);
  EXPECT_EQ(s(0, 1), a[0][6]);
}

TEST(McmcDiagnostics, RankNormalizationAveragesTies) {
  Eigen::MatrixXd d(2, 2);
  d << 1.0, 3.0, 2.0, 1.0;  // pooled ranks: 1 -> 1.5 (twice), 2 -> 3, 3 -> 4
  const Eigen::MatrixXd z = mcmc::RankNormalize(d);
  EXPECT_EQ(z(0, 0), z(1, 1));
  EXPECT_NEAR(z(0, 0), NormalQuantile((1.5 - 0.375) / 4.25), 1e-15);
  EXPECT_NEAR(z(0, 1), NormalQuantile((4 - 0.375) / 4.25), 1e-15);
}

TEST(McmcDiagnostics, IidNormalChains) {
  const int n = 2000, m = 4;
  const Eigen::MatrixXd d = Ar1Chains(n, m, 0.0, 1);
  EXPECT_LT(SplitRhat(d), 1.01);
  EXPECT_GT(SplitRhat(d), 0.99);
  // The ESS estimate's relative sd is a few per cent at this size.
  EXPECT_NEAR(BulkEss(d) / (n * m), 1.0, 0.1);
  EXPECT_NEAR(TailEss(d) / (n * m), 1.0, 0.15);
}

TEST(McmcDiagnostics, Ar1ChainsHaveTheKnownEss) {
  const int n = 5000, m = 4;
  for (double rho : {0.5, 0.9}) {
    const Eigen::MatrixXd d = Ar1Chains(n, m, rho, 2);
    const double expected = n * m * (1 - rho) / (1 + rho);
    EXPECT_NEAR(BulkEss(d) / expected, 1.0, 0.15) << rho;
    EXPECT_NEAR(mcmc::Ess(d) / expected, 1.0, 0.15) << rho;
    EXPECT_LT(SplitRhat(d), 1.01) << rho;
  }
  // Anti-correlated chains: ESS above N (capped by the Geyer sequence).
  const Eigen::MatrixXd anti = Ar1Chains(n, m, -0.3, 3);
  EXPECT_GT(BulkEss(anti), n * m);
}

TEST(McmcDiagnostics, ShiftedMeansGiveLargeRhat) {
  // One chain of four 3 sd away (rank normalisation bounds R-hat: ~1.47).
  const Eigen::MatrixXd d = Ar1Chains(1000, 4, 0.3, 4, {0.0, 0.0, 0.0, 3.0});
  EXPECT_GT(SplitRhat(d), 1.3);
  EXPECT_GT(mcmc::Rhat(d), 1.5);
  // A chain whose two halves disagree (a drift) is caught by the split.
  Eigen::MatrixXd drift = Ar1Chains(1000, 1, 0.3, 5);
  for (int i = 500; i < 1000; ++i) drift(i, 0) += 2.0;
  EXPECT_GT(SplitRhat(drift), 1.3);
}

TEST(McmcDiagnostics, FoldedRhatSeesDifferentScales) {
  // Same centre, scale 1 vs 3: the bulk R-hat is ~1, the folded one is not.
  const Eigen::MatrixXd d = Ar1Chains(2000, 4, 0.0, 6, {}, {1.0, 1.0, 3.0, 3.0});
  EXPECT_LT(mcmc::Rhat(mcmc::RankNormalize(mcmc::SplitChains(d))), 1.02);
  EXPECT_GT(SplitRhat(d), 1.1);
}

TEST(McmcDiagnostics, DiagnoseChainsPerCoordinate) {
  std::vector<Eigen::MatrixXd> chains;
  for (int c = 0; c < 4; ++c) {
    Eigen::MatrixXd m(500, 2);
    Rng rng(7, c);
    for (int i = 0; i < 500; ++i) {
      m(i, 0) = rng.Normal();
      m(i, 1) = rng.Normal() + (c == 3 ? 5.0 : 0.0);
    }
    chains.push_back(m);
  }
  const ChainDiagnostics diag = DiagnoseChains(chains);
  ASSERT_EQ(diag.split_rhat.size(), 2u);
  EXPECT_LT(diag.split_rhat[0], 1.01);
  EXPECT_GT(diag.split_rhat[1], 1.5);
  EXPECT_EQ(diag.max_split_rhat, diag.split_rhat[1]);
  EXPECT_EQ(diag.min_bulk_ess, std::min(diag.bulk_ess[0], diag.bulk_ess[1]));
  const nlohmann::json j = diag.ToJson({"a", "b"});
  EXPECT_EQ(j.at("per_coordinate").at("b").at("split_rhat").get<double>(), diag.split_rhat[1]);
  // A constant coordinate has no R-hat (NaN, null in JSON).
  for (auto& m : chains) m.col(0).setConstant(1.0);
  const ChainDiagnostics constant = DiagnoseChains(chains);
  EXPECT_TRUE(std::isnan(constant.split_rhat[0]));
  EXPECT_TRUE(constant.ToJson({"a", "b"}).at("max_split_rhat").is_null());
}

}  // namespace
}  // namespace nsfg
