// Convergence diagnostics of MCMC chains, as in Stan, ArviZ and the R
// package posterior: Vehtari, Gelman, Simpson, Carpenter & Buerkner (2021),
// "Rank-normalization, folding, and localization: an improved R-hat for
// assessing convergence of MCMC", Bayesian Analysis 16(2).
//
// Input: one coordinate's draws as a matrix with one column per chain and
// one row per draw (all chains the same length N >= 4).
//
//  * Split chains: each chain is cut into its first and last floor(N/2)
//    draws (the middle draw of an odd N is dropped), giving 2M chains.
//  * Rank normalisation: z = Phi^-1((r - 3/8) / (S + 1/4)), r the average
//    rank of a draw among all S pooled draws (ties get their mean rank).
//  * R-hat of chains of length n (Gelman et al. BDA3 11.4):
//      B = n var(chain means), W = mean of chain variances (both ddof 1),
//      R = sqrt(((n - 1)/n W + B/n) / W).
//  * SplitRhat: max(R(z(split x)), R(z(|split x - median|))): the rank
//    normalised split-R-hat of the bulk and of the folded draws (scale).
//  * Ess (Geyer 1992 initial monotone sequence on the multi-chain
//    autocorrelation of BDA3 11.5): rho_t = 1 - (W - mean_m acov_m(t)) / var+,
//    acov the biased (1/n) within-chain autocovariance, var+ = (n-1)/n W + B/n;
//    pairs rho_{2k} + rho_{2k+1} are summed while positive and made
//    monotone; tau = -1 + 2 sum rho_t (+ the last positive even term),
//    at least 1/log10(S); ESS = S / tau. This is ArviZ's `_ess`.
//  * BulkEss = Ess(z(split x)); TailEss = min over q in {0.05, 0.95} of
//    Ess(split I(x <= quantile_q(x))), quantiles by linear interpolation.
// Degenerate input (a constant coordinate, zero within-chain variance) gives
// NaN, as ArviZ does. Autocovariances are computed directly, lag by lag, and
// only as far as Geyer's sequence needs them.
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace nsfg {

// draws(i, m) = draw i of chain m.
double SplitRhat(const Eigen::MatrixXd& draws);
double BulkEss(const Eigen::MatrixXd& draws);
double TailEss(const Eigen::MatrixXd& draws);

// The building blocks (exposed for tests).
namespace mcmc {
Eigen::MatrixXd SplitChains(const Eigen::MatrixXd& draws);
Eigen::MatrixXd RankNormalize(const Eigen::MatrixXd& draws);
// Plain R-hat (no split, no ranks) of the given chains.
double Rhat(const Eigen::MatrixXd& chains);
// Plain ESS (no split, no ranks) of the given chains.
double Ess(const Eigen::MatrixXd& chains);
}  // namespace mcmc

// Per-coordinate diagnostics of D-dimensional chains: chains[m] is an
// N x D matrix (draws of chain m). Headings (`circular` true) are
// analysed as given: pass them unwrapped, or they are not meaningful near
// the +-pi seam.
struct ChainDiagnostics {
  std::vector<double> split_rhat, bulk_ess, tail_ess;
  double max_split_rhat = 0.0, min_bulk_ess = 0.0, min_tail_ess = 0.0;
  nlohmann::json ToJson(const std::vector<std::string>& names) const;
};
ChainDiagnostics DiagnoseChains(const std::vector<Eigen::MatrixXd>& chains);

}  // namespace nsfg
