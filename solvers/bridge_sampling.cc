// Bridge sampling (Meng & Wong 1996; Gronau et al. 2017): see the header for
// the estimator, its error and the treatment of headings.
#include "solvers/bridge_sampling.h"

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <stdexcept>
#include <vector>

#include "solvers/internal/ziggurat.h"
#include "solvers/mcmc_diagnostics.h"

namespace nsfg {
namespace {

// Sample variance (ddof 1) and mean of v.
void MeanAndVariance(const Eigen::VectorXd& v, double* mean, double* variance) {
  *mean = v.mean();
  *variance = v.size() > 1 ? (v.array() - *mean).square().sum() / (v.size() - 1.0) : 0.0;
}

double Median(std::vector<double> v) {
  NSFG_CHECK(!v.empty()) << "median of nothing";
  const std::size_t h = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + h, v.end());
  const double upper = v[h];
  if (v.size() % 2 == 1) return upper;
  return 0.5 * (upper + *std::max_element(v.begin(), v.begin() + h));
}

// Geyer's initial-monotone-sequence ESS of one series (capped at its
// length; its length when the series is constant, whose mean has no error).
double SeriesEss(const Eigen::VectorXd& series) {
  const Eigen::MatrixXd chain = series;  // N x 1: one chain
  const double ess = mcmc::Ess(chain);
  const double n = static_cast<double>(series.size());
  if (!std::isfinite(ess)) return n;
  return std::min(ess, n);
}

// Group id of every row of `rows`: equal ids for bitwise-equal rows,
// numbered in order of first occurrence.
std::vector<int> DuplicateGroups(const Eigen::MatrixXd& rows, int* num_groups) {
  const int n = static_cast<int>(rows.rows()), d = static_cast<int>(rows.cols());
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  auto less = [&](int a, int b) {
    for (int k = 0; k < d; ++k) {
      if (rows(a, k) < rows(b, k)) return true;
      if (rows(a, k) > rows(b, k)) return false;
    }
    return false;
  };
  std::stable_sort(order.begin(), order.end(), less);
  std::vector<int> first(n);  // first occurrence of each row's value
  for (int i = 0; i < n;) {
    int j = i + 1;
    while (j < n && !less(order[i], order[j])) ++j;
    for (int t = i; t < j; ++t) first[order[t]] = order[i];  // stable: order[i] is the first
    i = j;
  }
  std::vector<int> group(n, -1), id_of_first(n, -1);
  int groups = 0;
  for (int i = 0; i < n; ++i) {
    if (id_of_first[first[i]] < 0) id_of_first[first[i]] = groups++;
    group[i] = id_of_first[first[i]];
  }
  *num_groups = groups;
  return group;
}

// N^2 / sum_u k_u^2 over the groups u of the given rows (k_u = rows of u).
double DuplicateEss(const std::vector<int>& groups_of_rows, int num_groups, int* num_unique) {
  std::vector<double> count(num_groups, 0.0);
  for (int g : groups_of_rows) count[g] += 1.0;
  double sum_k2 = 0.0;
  int unique = 0;
  for (double k : count) {
    sum_k2 += k * k;
    unique += k > 0;
  }
  *num_unique = unique;
  const double n = static_cast<double>(groups_of_rows.size());
  return n > 0 ? n * n / sum_k2 : 0.0;
}

// Chi-square(dof) = 2 Gamma(dof / 2). Marsaglia-Tsang needs shape >= 1; for
// shape < 1, Gamma(a) = Gamma(a + 1) U^(1/a) (Marsaglia & Tsang 2000, §6).
double ChiSquareVariate(double dof, Rng* rng) {
  const double shape = 0.5 * dof;
  if (shape >= 1.0) return 2.0 * internal::GammaVariate(shape, rng);
  const double g = internal::GammaVariate(shape + 1.0, rng);
  return 2.0 * g * std::pow(rng->UniformOpen(), 1.0 / shape);
}

// A multivariate normal N(m, S) or t_nu(m, S) (scale S) in d dimensions,
// with its Cholesky factor and log normaliser.
class Proposal {
 public:
  Proposal(BridgeProposal kind, double dof, const Eigen::VectorXd& mean,
           const Eigen::MatrixXd& scale)
      : kind_(kind), dof_(dof), mean_(mean) {
    const int d = static_cast<int>(mean.size());
    Eigen::LLT<Eigen::MatrixXd> llt(scale);
    ok_ = llt.info() == Eigen::Success;
    if (!ok_) return;
    chol_ = llt.matrixL();
    double log_det = 0.0;
    for (int k = 0; k < d; ++k) log_det += 2.0 * std::log(chol_(k, k));
    ok_ = std::isfinite(log_det);
    // Normal: -d/2 log(2 pi) - 1/2 log|S|.
    // t: lgamma((nu + d)/2) - lgamma(nu/2) - d/2 log(nu pi) - 1/2 log|S|.
    if (kind_ == BridgeProposal::kNormal) {
      log_norm_ = -0.5 * d * kLogTwoPi - 0.5 * log_det;
    } else {
      log_norm_ = std::lgamma(0.5 * (dof_ + d)) - std::lgamma(0.5 * dof_) -
                  0.5 * d * std::log(dof_ * kPi) - 0.5 * log_det;
    }
  }
  bool ok() const { return ok_; }
  int dimension() const { return static_cast<int>(mean_.size()); }

  // log g0(x): normal -1/2 delta^2; t -(nu + d)/2 log(1 + delta^2 / nu),
  // delta^2 = (x - m)^T S^-1 (x - m), plus the log normaliser.
  double LogDensity(const Eigen::VectorXd& x) const {
    const Eigen::VectorXd z = chol_.triangularView<Eigen::Lower>().solve(x - mean_);
    const double delta2 = z.squaredNorm();
    if (kind_ == BridgeProposal::kNormal) return log_norm_ - 0.5 * delta2;
    return log_norm_ - 0.5 * (dof_ + dimension()) * std::log1p(delta2 / dof_);
  }

  // m + L z (normal) or m + L z / sqrt(W / nu), W ~ chi-square(nu) (t).
  void Draw(Rng* rng, Eigen::VectorXd* x) const {
    const int d = dimension();
    Eigen::VectorXd z(d);
    for (int k = 0; k < d; ++k) z[k] = internal::ZigguratNormal(rng);
    double factor = 1.0;
    if (kind_ == BridgeProposal::kStudentT)
      factor = 1.0 / std::sqrt(ChiSquareVariate(dof_, rng) / dof_);
    const Eigen::VectorXd lz = chol_.triangularView<Eigen::Lower>() * z;
    *x = mean_ + factor * lz;
  }

 private:
  BridgeProposal kind_;
  double dof_;
  Eigen::VectorXd mean_;
  Eigen::MatrixXd chol_;
  double log_norm_ = 0.0;
  bool ok_ = false;
};

bool InHeadingBox(const Eigen::VectorXd& x, const std::vector<int>& headings) {
  for (int k : headings)
    if (!(x[k] >= -kPi && x[k] < kPi)) return false;
  return true;
}

double Seconds(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

const char* ToString(BridgeProposal proposal) {
  switch (proposal) {
    case BridgeProposal::kNormal:
      return "normal";
    case BridgeProposal::kStudentT:
      return "student-t";
  }
  return "unknown";
}

bool ParseBridgeProposal(const std::string& name, BridgeProposal* proposal) {
  if (name == "normal") {
    *proposal = BridgeProposal::kNormal;
  } else if (name == "student-t") {
    *proposal = BridgeProposal::kStudentT;
  } else {
    return false;
  }
  return true;
}

const char* ToString(BridgeStatus status) {
  switch (status) {
    case BridgeStatus::kConverged:
      return "converged";
    case BridgeStatus::kMaxIterations:
      return "max_iterations";
    case BridgeStatus::kFailed:
      return "failed";
  }
  return "unknown";
}

void BridgeSamplingOptions::Validate() const {
  auto fail = [](const std::string& what) {
    throw std::invalid_argument("BridgeSamplingOptions." + what);
  };
  if (!(dof > 0.0) || !std::isfinite(dof)) fail("dof must be a finite number > 0");
  if (num_proposal_draws < 0) fail("num_proposal_draws must be >= 0 (0 = N1)");
  if (!(tolerance > 0.0) || !std::isfinite(tolerance)) fail("tolerance must be > 0");
  if (max_iterations < 1) fail("max_iterations must be >= 1");
  if (truncation_draws < 1) fail("truncation_draws must be >= 1");
  if (!(min_truncation_mass > 0.0 && min_truncation_mass <= 1.0))
    fail("min_truncation_mass must be in (0, 1]");
}

nlohmann::json BridgeSamplingOptions::ToJson() const {
  nlohmann::json j = {{"proposal", ToString(proposal)},
                      {"num_proposal_draws", num_proposal_draws},
                      {"tolerance", tolerance},
                      {"max_iterations", max_iterations},
                      {"truncation_draws", truncation_draws},
                      {"min_truncation_mass", min_truncation_mass},
                      {"seed", seed}};
  if (proposal == BridgeProposal::kStudentT) j["dof"] = dof;
  return j;
}

nlohmann::json BridgeSamplingResult::ToJson() const {
  auto num = [](double v) {
    return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
  };
  nlohmann::json j = {{"method", "bridge_sampling"},
                      {"status", ToString(status)},
                      {"message", message},
                      {"log_evidence", num(log_evidence)},
                      {"log_evidence_error", num(log_evidence_error)},
                      {"relative_mse", num(relative_mse)},
                      {"relative_mse_proposal", num(relative_mse_proposal)},
                      {"relative_mse_posterior", num(relative_mse_posterior)},
                      {"iterations", iterations},
                      {"proposal", ToString(proposal)},
                      {"num_fit", num_fit},
                      {"n1", n1},
                      {"n2", n2},
                      {"effective_n1", num(effective_n1)},
                      {"effective_n1_error", num(effective_n1_error)},
                      {"effective_n1_autocorrelation", num(effective_n1_autocorrelation)},
                      {"effective_n1_f2_autocorrelation", num(effective_n1_f2_autocorrelation)},
                      {"effective_n1_unique_rows", num(effective_n1_unique_rows)},
                      {"num_unique_rows", num_unique_rows},
                      {"num_headings", num_headings},
                      {"log_truncation_mass", num(log_truncation_mass)},
                      {"truncation_relative_variance", num(truncation_relative_variance)},
                      {"proposal_attempts", proposal_attempts},
                      {"num_log_density_calls", num_log_density_calls},
                      {"wall_seconds", wall_seconds}};
  if (proposal == BridgeProposal::kStudentT) j["dof"] = dof;
  return j;
}

std::string BridgeSamplingResult::BriefReport() const {
  char buf[512];
  if (status == BridgeStatus::kFailed) {
    std::snprintf(buf, sizeof(buf), "bridge sampling failed (%s proposal): %s", ToString(proposal),
                  message.c_str());
    return buf;
  }
  std::string kind = ToString(proposal);
  if (proposal == BridgeProposal::kStudentT)
    kind += " (dof " + std::to_string(dof).substr(0, 4) + ")";
  std::snprintf(buf, sizeof(buf),
                "log Z = %.4f +- %.4f (bridge sampling, %s proposal; N1 %d, "
                "effective %.0f; N2 %d; "
                "%d iterations, %s)",
                log_evidence, log_evidence_error, kind.c_str(), n1, effective_n1_error, n2,
                iterations, ToString(status));
  return buf;
}

BridgeSamplingResult BridgeSamplingEvidence(const LogDensityFunction& log_density,
                                            const SampleSet& posterior,
                                            const BridgeSamplingOptions& options, Rng* rng) {
  options.Validate();
  const auto start = std::chrono::steady_clock::now();
  const int n = posterior.size();
  const int d = posterior.layout.dimension();
  if (posterior.samples.cols() != d)
    throw std::invalid_argument("posterior: samples have " +
                                std::to_string(posterior.samples.cols()) + " columns, the layout " +
                                std::to_string(d));
  if (!posterior.equal_weights())
    throw std::invalid_argument(
        "posterior: bridge sampling needs equal-weight samples (resample "
        "weighted points first)");
  if (d < 1) throw std::invalid_argument("posterior: the layout has no coordinates");
  if (n < 2 * (d + 2))
    throw std::invalid_argument("posterior: " + std::to_string(n) +
                                " rows; bridge sampling needs " +
                                "at least 2 (D + 2) = " + std::to_string(2 * (d + 2)));
  if (!posterior.samples.allFinite())
    throw std::invalid_argument("posterior: samples contain non-finite values");

  BridgeSamplingResult result;
  result.proposal = options.proposal;
  result.dof = options.proposal == BridgeProposal::kStudentT ? options.dof : 0.0;
  // Split: whole groups of repeated rows, in order of first occurrence, go
  // to the fitting set until it holds n / 2 rows; the rest (in row order)
  // enter the iteration. A row shared by both halves would make g depend on
  // the iteration rows, and a fitted density is larger at its own data
  // (by ~ its number of parameters / num_fit in log g on average), which
  // biases log Z low.
  int num_groups = 0;
  const std::vector<int> group = DuplicateGroups(posterior.samples, &num_groups);
  std::vector<int> group_size(num_groups, 0);
  for (int g : group) ++group_size[g];
  std::vector<bool> group_fits(num_groups, false);
  int num_fit = 0;
  for (int g = 0; g < num_groups && num_fit < n / 2; ++g) {
    group_fits[g] = true;
    num_fit += group_size[g];
  }
  std::vector<int> fit_rows, iter_rows;
  for (int i = 0; i < n; ++i) (group_fits[group[i]] ? fit_rows : iter_rows).push_back(i);
  const int n1 = n - num_fit;
  if (num_fit < d + 2 || n1 < d + 2)
    throw std::invalid_argument("posterior: " + std::to_string(num_groups) +
                                " distinct rows split into " + std::to_string(num_fit) + " and " +
                                std::to_string(n1) +
                                "; both halves need at least D + 2 = " + std::to_string(d + 2));
  const int n2 = options.num_proposal_draws > 0 ? options.num_proposal_draws : n1;
  result.num_fit = num_fit;
  result.n1 = n1;
  result.n2 = n2;
  auto fail = [&](const std::string& message) {
    result.status = BridgeStatus::kFailed;
    result.message = message;
    result.wall_seconds = Seconds(start);
    return result;
  };

  // Tangent coordinates: theta' = wrap(theta - c), c the circular mean of
  // the fitting rows.
  std::vector<int> headings;
  for (int k = 0; k < d; ++k)
    if (posterior.layout.IsCircularCoordinate(k)) headings.push_back(k);
  result.num_headings = static_cast<int>(headings.size());
  Eigen::VectorXd centre = Eigen::VectorXd::Zero(d);
  for (int k : headings) {
    double s = 0.0, c = 0.0;
    for (int i : fit_rows) {
      s += std::sin(posterior.samples(i, k));
      c += std::cos(posterior.samples(i, k));
    }
    centre[k] = (s == 0.0 && c == 0.0) ? 0.0 : std::atan2(s, c);
  }
  // Tangent coordinates of the fitting rows and of the iteration rows (in
  // their order), and the iteration rows as given.
  auto tangent_rows = [&](const std::vector<int>& rows) {
    Eigen::MatrixXd t(rows.size(), d);
    for (std::size_t r = 0; r < rows.size(); ++r) {
      t.row(r) = posterior.samples.row(rows[r]);
      for (int k : headings) t(r, k) = WrapAngle(t(r, k) - centre[k]);
    }
    return t;
  };
  const Eigen::MatrixXd fit = tangent_rows(fit_rows);
  const Eigen::MatrixXd iter_tangent = tangent_rows(iter_rows);

  // Fit g0 to the fitting rows.
  const Eigen::VectorXd mean = fit.colwise().mean().transpose();
  const Eigen::MatrixXd centered = fit.rowwise() - mean.transpose();
  const Eigen::MatrixXd covariance = centered.transpose() * centered / (num_fit - 1.0);
  Eigen::MatrixXd scale = covariance;
  if (options.proposal == BridgeProposal::kStudentT && options.dof > 2.0)
    scale *= (options.dof - 2.0) / options.dof;
  const Proposal g0(options.proposal, options.dof, mean, scale);
  if (!g0.ok())
    return fail("the covariance of the " + std::to_string(num_fit) +
                " fitting rows is not positive definite (a constant or "
                "collinear coordinate)");

  // P0(B): mass of g0's heading marginal in [-pi, pi)^h (a normal or t with
  // the same dof, mean and scale restricted to the headings).
  double log_mass = 0.0;
  if (!headings.empty()) {
    const int h = static_cast<int>(headings.size());
    Eigen::VectorXd mh(h);
    Eigen::MatrixXd sh(h, h);
    for (int a = 0; a < h; ++a) {
      mh[a] = mean[headings[a]];
      for (int b = 0; b < h; ++b) sh(a, b) = scale(headings[a], headings[b]);
    }
    const Proposal marginal(options.proposal, options.dof, mh, sh);
    NSFG_CHECK(marginal.ok()) << "heading block of a positive-definite scale is not";
    std::vector<int> all(h);
    std::iota(all.begin(), all.end(), 0);
    std::int64_t hits = 0;
    Eigen::VectorXd y;
    for (int t = 0; t < options.truncation_draws; ++t) {
      marginal.Draw(rng, &y);
      hits += InHeadingBox(y, all);
    }
    const double p = static_cast<double>(hits) / options.truncation_draws;
    if (hits == 0 || p < options.min_truncation_mass)
      return fail("the proposal puts only " + std::to_string(p) +
                  " of its mass in the heading domain [-pi, pi) (below "
                  "min_truncation_mass)");
    log_mass = std::log(p);
    result.truncation_relative_variance = (1.0 - p) / (p * options.truncation_draws);
  }
  result.log_truncation_mass = log_mass;

  // q11, q12 on the iteration half; q21, q22 on the proposal draws
  // (log q and log g, g = g0 / P0(B) on B).
  Eigen::VectorXd q11(n1), q12(n1), q21(n2), q22(n2);
  for (int i = 0; i < n1; ++i) {
    const Eigen::VectorXd row = posterior.samples.row(iter_rows[i]).transpose();
    q11[i] = log_density(row.data());
    q12[i] = g0.LogDensity(iter_tangent.row(i).transpose()) - log_mass;
  }
  const std::int64_t max_attempts =
      static_cast<std::int64_t>(std::ceil(20.0 * n2 / std::exp(log_mass))) + 1000;
  Eigen::VectorXd y, x(d);
  for (int j = 0; j < n2; ++j) {
    do {
      if (result.proposal_attempts >= max_attempts)
        return fail(
            "rejection sampling of the proposal in the heading domain needed "
            "more than " +
            std::to_string(max_attempts) + " draws");
      g0.Draw(rng, &y);
      ++result.proposal_attempts;
    } while (!InHeadingBox(y, headings));
    q22[j] = g0.LogDensity(y) - log_mass;
    x = y;
    for (int k : headings) x[k] = WrapAngle(y[k] + centre[k]);
    q21[j] = log_density(x.data());
  }
  result.num_log_density_calls = n1 + n2;
  for (int i = 0; i < n1; ++i)
    if (std::isnan(q11[i]) || !(q11[i] > kNegInf))
      return fail("the log density is " + std::to_string(q11[i]) + " at posterior row " +
                  std::to_string(iter_rows[i]) + ": the samples are not from its support");
  for (int j = 0; j < n2; ++j)
    if (std::isnan(q21[j]) || q21[j] == std::numeric_limits<double>::infinity())
      return fail("the log density is " + std::to_string(q21[j]) + " at proposal draw " +
                  std::to_string(j));

  // Effective size of the iteration half.
  std::vector<int> iter_groups;
  for (int i : iter_rows) iter_groups.push_back(group[i]);
  result.effective_n1_unique_rows = DuplicateEss(iter_groups, num_groups, &result.num_unique_rows);
  std::vector<double> column_ess;
  for (int k = 0; k < d; ++k) column_ess.push_back(SeriesEss(iter_tangent.col(k)));
  result.effective_n1_autocorrelation = Median(column_ess);
  const double neff = std::min({static_cast<double>(n1), result.effective_n1_autocorrelation,
                                result.effective_n1_unique_rows});
  result.effective_n1 = neff;

  // The iterative scheme on the log scale: log l1, log l2 shifted by lstar.
  const Eigen::VectorXd l1 = q11 - q12, l2 = q21 - q22;
  const double lstar = Median(std::vector<double>(l1.data(), l1.data() + n1));
  const double log_s1 = std::log(neff / (neff + n2)), log_s2 = std::log(n2 / (neff + n2));
  std::vector<double> log_num(n2), log_den(n1);
  double log_r = 0.0;  // r0 = 1, relative to exp(lstar)
  bool converged = false;
  int it = 0;
  while (it < options.max_iterations) {
    ++it;
    for (int j = 0; j < n2; ++j) {
      const double a = l2[j] - lstar;
      log_num[j] = a == kNegInf ? kNegInf : a - LogAddExp(log_s1 + a, log_s2 + log_r);
    }
    for (int i = 0; i < n1; ++i) log_den[i] = -LogAddExp(log_s1 + l1[i] - lstar, log_s2 + log_r);
    const double log_r_new =
        std::log(static_cast<double>(n1) / n2) + LogSumExp(log_num) - LogSumExp(log_den);
    if (!std::isfinite(log_r_new))
      return fail("the bridge iteration produced log r = " + std::to_string(log_r_new) +
                  " (no proposal draw has positive density)");
    const double criterion = std::abs(1.0 - std::exp(log_r - log_r_new));  // |r - r_old| / r
    log_r = log_r_new;
    if (criterion < options.tolerance) {
      converged = true;
      break;
    }
  }
  result.iterations = it;
  const double log_z = log_r + lstar;
  result.log_evidence = log_z;

  // Frühwirth-Schnatter's RE^2 with p = q / Z-hat (header).
  Eigen::VectorXd f1(n2), f2(n1);
  for (int j = 0; j < n2; ++j) {
    const double lp = q21[j] - log_z;
    f1[j] = lp == kNegInf ? 0.0 : std::exp(lp - LogAddExp(log_s1 + lp, log_s2 + q22[j]));
  }
  for (int i = 0; i < n1; ++i) {
    const double lp = q11[i] - log_z;
    f2[i] = std::exp(q12[i] - LogAddExp(log_s1 + lp, log_s2 + q12[i]));
  }
  result.effective_n1_f2_autocorrelation = SeriesEss(f2);
  result.effective_n1_error =
      std::min({static_cast<double>(n1), result.effective_n1_f2_autocorrelation,
                result.effective_n1_unique_rows});
  double m1, v1, m2, v2;
  MeanAndVariance(f1, &m1, &v1);
  MeanAndVariance(f2, &m2, &v2);
  result.relative_mse_proposal = v1 / (n2 * m1 * m1);
  result.relative_mse_posterior = v2 / (result.effective_n1_error * m2 * m2);
  result.relative_mse = result.relative_mse_proposal + result.relative_mse_posterior +
                        result.truncation_relative_variance;
  result.log_evidence_error = std::sqrt(result.relative_mse);
  if (!std::isfinite(result.relative_mse))
    return fail(
        "the relative mean-square error is not finite (no proposal draw "
        "reached the "
        "posterior: E(f1) = " +
        std::to_string(m1) + ")");
  if (converged) {
    result.status = BridgeStatus::kConverged;
    result.message = "converged in " + std::to_string(it) + " iterations";
  } else {
    result.status = BridgeStatus::kMaxIterations;
    result.message = "not converged: max_iterations (" + std::to_string(options.max_iterations) +
                     ") reached; log_evidence is the last iterate";
  }
  result.wall_seconds = Seconds(start);
  return result;
}

BridgeSamplingResult BridgeSamplingEvidence(const LogDensityFunction& log_density,
                                            const SampleSet& posterior,
                                            const BridgeSamplingOptions& options) {
  Rng rng(options.seed, /*stream=*/0xB41D6E);
  return BridgeSamplingEvidence(log_density, posterior, options, &rng);
}

BridgeSamplingResult BridgeSamplingEvidence(const FactorGraph& graph, const SampleSet& posterior,
                                            const BridgeSamplingOptions& options) {
  const Layout& layout = posterior.layout;
  if (layout.num_variables() != graph.num_variables())
    throw std::invalid_argument("posterior: the layout has " +
                                std::to_string(layout.num_variables()) + " variables, the graph " +
                                std::to_string(graph.num_variables()));
  for (const Variable& v : graph.variables()) {
    const int i = layout.IndexOf(v.key);
    if (i < 0) throw std::invalid_argument("posterior: the layout lacks variable " + v.key);
    if (layout.variables()[i].space != v.space)
      throw std::invalid_argument("posterior: variable " + v.key + " is " +
                                  SpaceName(layout.variables()[i].space) + " in the layout, " +
                                  SpaceName(v.space) + " in the graph");
  }
  const FlatEvaluator evaluator(graph, layout);
  return BridgeSamplingEvidence([&](const double* x) { return evaluator.LogPosterior(x); },
                                posterior, options);
}

}  // namespace nsfg
