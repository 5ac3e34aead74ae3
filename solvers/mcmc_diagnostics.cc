#include "solvers/mcmc_diagnostics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

#include "problems/core.h"
#include "problems/math.h"

namespace nsfg {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double Quantile(std::vector<double> v, double q) {
  // numpy's default "linear": position q (n - 1).
  std::sort(v.begin(), v.end());
  const double pos = q * (static_cast<double>(v.size()) - 1.0);
  const std::size_t lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - lo) * (v[hi] - v[lo]);
}

std::vector<double> Flat(const Eigen::MatrixXd& m) {
  return std::vector<double>(m.data(), m.data() + m.size());
}

void CheckShape(const Eigen::MatrixXd& draws) {
  NSFG_CHECK(draws.rows() >= 4 && draws.cols() >= 1)
      << "MCMC diagnostics need >= 4 draws per chain and >= 1 chain, got " << draws.rows() << " x "
      << draws.cols();
}

}  // namespace

namespace mcmc {

Eigen::MatrixXd SplitChains(const Eigen::MatrixXd& draws) {
  const long n = draws.rows(), half = n / 2, m = draws.cols();
  Eigen::MatrixXd out(half, 2 * m);
  for (long c = 0; c < m; ++c) {
    out.col(2 * c) = draws.col(c).head(half);
    out.col(2 * c + 1) = draws.col(c).tail(half);
  }
  return out;
}

Eigen::MatrixXd RankNormalize(const Eigen::MatrixXd& draws) {
  const long s = draws.size();
  std::vector<long> order(s);
  std::iota(order.begin(), order.end(), 0L);
  const double* d = draws.data();
  std::stable_sort(order.begin(), order.end(), [d](long a, long b) { return d[a] < d[b]; });
  Eigen::MatrixXd z(draws.rows(), draws.cols());
  double* out = z.data();
  for (long i = 0; i < s;) {
    long j = i;
    while (j + 1 < s && d[order[j + 1]] == d[order[i]]) ++j;
    const double rank = 0.5 * (i + j) + 1.0;  // average 1-based rank of the tie group
    const double p = (rank - 0.375) / (static_cast<double>(s) + 0.25);
    for (long k = i; k <= j; ++k) out[order[k]] = NormalQuantile(p);
    i = j + 1;
  }
  return z;
}

double Rhat(const Eigen::MatrixXd& chains) {
  const long n = chains.rows(), m = chains.cols();
  if (n < 2 || m < 2) return kNaN;
  const Eigen::RowVectorXd means = chains.colwise().mean();
  const double grand = means.mean();
  double b = 0.0, w = 0.0;
  for (long c = 0; c < m; ++c) {
    b += (means[c] - grand) * (means[c] - grand);
    w += (chains.col(c).array() - means[c]).square().sum() / (n - 1.0);
  }
  b *= static_cast<double>(n) / (m - 1.0);
  w /= m;
  if (!(w > 0.0)) return kNaN;
  return std::sqrt((b / w + n - 1.0) / n);
}

double Ess(const Eigen::MatrixXd& chains) {
  const long n = chains.rows(), m = chains.cols();
  if (n < 4) return kNaN;
  const Eigen::RowVectorXd means = chains.colwise().mean();
  Eigen::MatrixXd centered = chains.rowwise() - means;
  // Mean over chains of the biased autocovariance at lag t.
  auto acov = [&](long t) {
    double s = 0.0;
    for (long c = 0; c < m; ++c) s += centered.col(c).head(n - t).dot(centered.col(c).tail(n - t));
    return s / (static_cast<double>(n) * m);
  };
  const double mean_var = acov(0) * n / (n - 1.0);
  double var_plus = mean_var * (n - 1.0) / n;
  if (m > 1) {
    const double grand = means.mean();
    var_plus += (means.array() - grand).square().sum() / (m - 1.0);
  }
  if (!(var_plus > 0.0)) return kNaN;
  std::vector<double> rho(n, 0.0);
  double rho_even = 1.0;
  double rho_odd = 1.0 - (mean_var - acov(1)) / var_plus;
  rho[0] = rho_even;
  rho[1] = rho_odd;
  long t = 1;
  // Geyer's initial positive sequence.
  while (t < n - 3 && rho_even + rho_odd > 0.0) {
    rho_even = 1.0 - (mean_var - acov(t + 1)) / var_plus;
    rho_odd = 1.0 - (mean_var - acov(t + 2)) / var_plus;
    if (rho_even + rho_odd >= 0.0) {
      rho[t + 1] = rho_even;
      rho[t + 2] = rho_odd;
    }
    t += 2;
  }
  const long max_t = t - 2;
  if (rho_even > 0.0) rho[max_t + 1] = rho_even;
  // Geyer's initial monotone sequence.
  for (t = 1; t <= max_t - 2; t += 2) {
    if (rho[t + 1] + rho[t + 2] > rho[t - 1] + rho[t]) {
      rho[t + 1] = 0.5 * (rho[t - 1] + rho[t]);
      rho[t + 2] = rho[t + 1];
    }
  }
  const double s = static_cast<double>(n) * m;
  double sum = 0.0;
  for (long i = 0; i <= max_t; ++i) sum += rho[i];
  double tau = -1.0 + 2.0 * sum + rho[max_t + 1];
  tau = std::max(tau, 1.0 / std::log10(s));
  return s / tau;
}

}  // namespace mcmc

double SplitRhat(const Eigen::MatrixXd& draws) {
  CheckShape(draws);
  const Eigen::MatrixXd split = mcmc::SplitChains(draws);
  const double bulk = mcmc::Rhat(mcmc::RankNormalize(split));
  const double median = Quantile(Flat(split), 0.5);  // ArviZ: median of the split draws
  const Eigen::MatrixXd folded = (split.array() - median).abs().matrix();
  const double tail = mcmc::Rhat(mcmc::RankNormalize(folded));
  if (std::isnan(bulk) || std::isnan(tail)) return kNaN;
  return std::max(bulk, tail);
}

double BulkEss(const Eigen::MatrixXd& draws) {
  CheckShape(draws);
  return mcmc::Ess(mcmc::RankNormalize(mcmc::SplitChains(draws)));
}

double TailEss(const Eigen::MatrixXd& draws) {
  CheckShape(draws);
  const std::vector<double> flat = Flat(draws);
  double out = std::numeric_limits<double>::infinity();
  for (double q : {0.05, 0.95}) {
    const double cut = Quantile(flat, q);
    const Eigen::MatrixXd indicator = (draws.array() <= cut).cast<double>().matrix();
    const double e = mcmc::Ess(mcmc::SplitChains(indicator));
    if (std::isnan(e)) return kNaN;
    out = std::min(out, e);
  }
  return out;
}

ChainDiagnostics DiagnoseChains(const std::vector<Eigen::MatrixXd>& chains) {
  NSFG_CHECK(!chains.empty()) << "no chains";
  const long n = chains[0].rows(), d = chains[0].cols();
  for (const Eigen::MatrixXd& c : chains)
    NSFG_CHECK(c.rows() == n && c.cols() == d) << "chains of different shapes";
  ChainDiagnostics out;
  out.max_split_rhat = kNegInf;
  out.min_bulk_ess = out.min_tail_ess = std::numeric_limits<double>::infinity();
  Eigen::MatrixXd draws(n, static_cast<long>(chains.size()));
  for (long j = 0; j < d; ++j) {
    for (std::size_t m = 0; m < chains.size(); ++m)
      draws.col(static_cast<long>(m)) = chains[m].col(j);
    const double r = SplitRhat(draws), b = BulkEss(draws), t = TailEss(draws);
    out.split_rhat.push_back(r);
    out.bulk_ess.push_back(b);
    out.tail_ess.push_back(t);
    // NaN (a constant coordinate) propagates into the summaries.
    out.max_split_rhat =
        std::isnan(r) || std::isnan(out.max_split_rhat) ? kNaN : std::max(out.max_split_rhat, r);
    out.min_bulk_ess =
        std::isnan(b) || std::isnan(out.min_bulk_ess) ? kNaN : std::min(out.min_bulk_ess, b);
    out.min_tail_ess =
        std::isnan(t) || std::isnan(out.min_tail_ess) ? kNaN : std::min(out.min_tail_ess, t);
  }
  return out;
}

nlohmann::json ChainDiagnostics::ToJson(const std::vector<std::string>& names) const {
  auto number = [](double v) -> nlohmann::json {
    if (std::isfinite(v)) return v;
    return nullptr;
  };
  nlohmann::json per = nlohmann::json::object();
  for (std::size_t j = 0; j < split_rhat.size(); ++j) {
    const std::string name = j < names.size() ? names[j] : std::to_string(j);
    per[name] = {{"split_rhat", number(split_rhat[j])},
                 {"bulk_ess", number(bulk_ess[j])},
                 {"tail_ess", number(tail_ess[j])}};
  }
  return {{"max_split_rhat", number(max_split_rhat)},
          {"min_bulk_ess", number(min_bulk_ess)},
          {"min_tail_ess", number(min_tail_ess)},
          {"per_coordinate", per}};
}

}  // namespace nsfg
