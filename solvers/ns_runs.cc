#include "solvers/ns_runs.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

#include "problems/math.h"
#include "problems/random.h"
#include "solvers/internal/worker_pool.h"
#include "solvers/internal/ziggurat.h"

namespace nsfg {

// Death order: increasing log L, ties (and -inf) in index order.
std::vector<int> DeathOrder(const NsThreadedRun& run) {
  std::vector<int> order(run.log_likelihood.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return run.log_likelihood[a] < run.log_likelihood[b]; });
  return order;
}

namespace {

// is_last[k]: sorted point k is the last point of its thread.
std::vector<char> LastOfThread(const NsThreadedRun& run, const std::vector<int>& order) {
  std::vector<int> last(run.num_threads, -1);
  for (std::size_t k = 0; k < order.size(); ++k) last[run.thread[order[k]]] = static_cast<int>(k);
  std::vector<char> is_last(order.size(), 0);
  for (int k : last)
    if (k >= 0) is_last[k] = 1;
  return is_last;
}

}  // namespace

void NsThreadedRun::Append(const std::vector<double>& logl, const std::vector<int>& th,
                           int threads) {
  if (logl.size() != th.size())
    throw std::invalid_argument("NsThreadedRun::Append: log_likelihood and thread sizes differ");
  log_likelihood.insert(log_likelihood.end(), logl.begin(), logl.end());
  for (int t : th) thread.push_back(t + num_threads);
  num_threads += threads;
}

void NsThreadedRun::Validate() const {
  if (log_likelihood.size() != thread.size())
    throw std::invalid_argument("NsThreadedRun: log_likelihood has " +
                                std::to_string(log_likelihood.size()) + " points, thread " +
                                std::to_string(thread.size()));
  for (std::size_t i = 0; i < thread.size(); ++i) {
    if (thread[i] < 0 || thread[i] >= num_threads)
      throw std::invalid_argument("NsThreadedRun: thread[" + std::to_string(i) +
                                  "] = " + std::to_string(thread[i]) + " outside [0, " +
                                  std::to_string(num_threads) + ")");
    const double l = log_likelihood[i];
    if (std::isnan(l) || l == std::numeric_limits<double>::infinity())
      throw std::invalid_argument("NsThreadedRun: log_likelihood[" + std::to_string(i) +
                                  "] is not finite or -inf");
  }
}

NsRunWeights ComputeRunWeights(const NsThreadedRun& run) {
  run.Validate();
  const int total = static_cast<int>(run.log_likelihood.size());
  NsRunWeights w;
  w.order = DeathOrder(run);
  const std::vector<char> is_last = LastOfThread(run, w.order);
  int alive = 0;
  {
    std::vector<char> seen(run.num_threads, 0);
    for (int t : run.thread) {
      alive += !seen[t];
      seen[t] = 1;
    }
  }
  const int n_max = alive;
  w.log_volume.assign(total, 0.0);
  std::vector<double> log_wt(total, kNegInf), log_dvol(total, kNegInf);
  double log_x = 0.0, prev = kNegInf;
  for (int k = 0; k < total; ++k) {
    const int i = w.order[k];
    const double shrink = std::log1p(1.0 / alive);  // -log(n / (n + 1))
    const double next = log_x - shrink;
    log_dvol[k] = std::log(0.5) + log_x + std::log1p(-std::exp(-shrink));
    const double l = run.log_likelihood[i];
    log_wt[k] = LogAddExp(prev, l) + log_dvol[k];
    prev = l;
    log_x = next;
    w.log_volume[i] = log_x;
    if (is_last[k]) --alive;
  }
  const double log_z = total > 0 ? LogSumExp(log_wt) : kNegInf;
  w.log_evidence = log_z;
  w.log_weight.assign(total, kNegInf);
  if (!std::isfinite(log_z)) return w;
  double h = 0.0;
  prev = kNegInf;
  for (int k = 0; k < total; ++k) {
    const int i = w.order[k];
    w.log_weight[i] = log_wt[k] - log_z;
    const double l = run.log_likelihood[i];
    // The two halves of each trapezoid, as in the engine.
    if (prev != kNegInf) h += std::exp(log_dvol[k] + prev - log_z) * (prev - log_z);
    if (l != kNegInf) h += std::exp(log_dvol[k] + l - log_z) * (l - log_z);
    prev = l;
  }
  w.information = std::max(h, 0.0);
  w.log_evidence_error = n_max > 0 ? std::sqrt(w.information / n_max) : 0.0;
  double s1 = 0.0, s2 = 0.0;
  for (double lw : w.log_weight) {
    const double x = std::exp(lw);
    s1 += x;
    s2 += x * x;
  }
  w.effective_sample_size = s2 > 0 ? s1 * s1 / s2 : 0.0;
  return w;
}

namespace {

// Sorted view of a run shared by the bootstrap functions.
struct SortedRun {
  std::vector<int> order;
  std::vector<char> is_last;
  std::vector<double> logl;
  std::vector<int> thread;
  std::vector<int> present;  // threads that hold points
  double shift = 0.0;        // nominal log Z
  // What Replicate would otherwise recompute for every point of every
  // replicate (the bootstrap was a quarter of an `nsfg reference`'s CPU,
  // mostly in log1p and exp): by the number of threads alive a
  // (0..present.size()), the shrinkage log1p(1 / a), log1p(-exp(-shrink))
  // and, for the linear-space sums, exp(-shrink) = a / (a + 1) and
  // 1 - exp(-shrink); by sorted point k, the likelihood relative to the
  // nominal evidence, exp(logl - shift) (0 where that is not safely inside
  // the range of a double; those points take the log-space expression).
  std::vector<double> shrink, log_dvol_factor, shrink_factor, dvol_factor;
  std::vector<double> relative_l;
};

// Linear-space sums are used while the prior volume is above exp(-kLinearRange)
// and the likelihood below exp(kLinearRange) times the nominal evidence, so
// that neither factor of a term leaves the range of a double; beyond it the
// log-space expression (one exp per term) takes over.
constexpr double kLinearRange = 600.0;

SortedRun Sort(const NsThreadedRun& run) {
  SortedRun s;
  const int total = static_cast<int>(run.log_likelihood.size());
  s.order = DeathOrder(run);
  s.is_last = LastOfThread(run, s.order);
  s.logl.resize(total);
  s.thread.resize(total);
  for (int k = 0; k < total; ++k) {
    s.logl[k] = run.log_likelihood[s.order[k]];
    s.thread[k] = run.thread[s.order[k]];
  }
  std::vector<char> seen(run.num_threads, 0);
  for (int t : run.thread) seen[t] = 1;
  for (int t = 0; t < run.num_threads; ++t)
    if (seen[t]) s.present.push_back(t);
  s.shift = ComputeRunWeights(run).log_evidence;
  const int n = static_cast<int>(s.present.size());
  s.shrink.resize(n + 1);
  s.log_dvol_factor.resize(n + 1);
  s.shrink_factor.resize(n + 1);
  s.dvol_factor.resize(n + 1);
  for (int a = 0; a <= n; ++a) {
    s.shrink[a] = std::log1p(1.0 / a);
    s.log_dvol_factor[a] = std::log1p(-std::exp(-s.shrink[a]));
    s.shrink_factor[a] = std::exp(-s.shrink[a]);
    s.dvol_factor[a] = -std::expm1(-s.shrink[a]);
  }
  s.relative_l.assign(total, 0.0);
  for (int k = 0; k < total; ++k) {
    const double r = s.logl[k] - s.shift;
    if (r < kLinearRange) s.relative_l[k] = std::exp(r);  // 0 for -inf
  }
  return s;
}

// One replicate: threads resampled (multiplicities) and shrinkage drawn;
// returns Z / exp(shift) and, if weights != nullptr, each sorted point's
// weight (summed over its copies, relative to exp(shift)). Each term is
// the trapezoid 0.5 (L_prev + L) X (1 - t) of a copy, t its shrinkage
// factor; without jitter it is summed in linear space from the tables
// (no exp per term) while that is safe (kLinearRange).
double Replicate(const SortedRun& s, int num_threads, Rng* rng, bool resample_threads, bool jitter,
                 std::vector<double>* weights) {
  const int total = static_cast<int>(s.logl.size());
  std::vector<int> multiplicity(num_threads, 0);
  if (resample_threads) {
    for (std::size_t j = 0; j < s.present.size(); ++j)
      ++multiplicity[s.present[rng->UniformInt(s.present.size())]];
  } else {
    for (int t : s.present) multiplicity[t] = 1;
  }
  if (weights) weights->assign(total, 0.0);
  int alive = static_cast<int>(s.present.size());
  double log_x = 0.0, x = 1.0, prev = kNegInf, prev_relative = 0.0, acc = 0.0;
  for (int k = 0; k < total; ++k) {
    const int m = multiplicity[s.thread[k]];
    const double l = s.logl[k];
    const bool linear_l = l - s.shift < kLinearRange;
    for (int c = 0; c < m; ++c) {
      double shrink, log_dvol_factor;
      if (jitter) {
        shrink = internal::ZigguratExponential(rng) / alive;
        log_dvol_factor = std::log1p(-std::exp(-shrink));
      } else {
        shrink = s.shrink[alive];
        log_dvol_factor = s.log_dvol_factor[alive];
      }
      if (l != kNegInf) {
        double term;
        if (!jitter && linear_l && log_x > -kLinearRange) {
          term = 0.5 * (prev_relative + s.relative_l[k]) * x * s.dvol_factor[alive];
        } else {
          term = std::exp(LogAddExp(prev, l) + std::log(0.5) + log_x + log_dvol_factor - s.shift);
        }
        acc += term;
        if (weights) (*weights)[k] += term;
      }
      prev = l;
      prev_relative = s.relative_l[k];
      log_x -= shrink;
      if (!jitter) x *= s.shrink_factor[alive];
      if (s.is_last[k]) --alive;
    }
  }
  return acc;
}

}  // namespace

NsBootstrap BootstrapEvidence(const NsThreadedRun& run, int replicates, std::uint64_t seed,
                              bool resample_threads, bool jitter, int threads) {
  run.Validate();
  if (replicates < 2)
    throw std::invalid_argument("BootstrapEvidence: replicates must be >= 2, got " +
                                std::to_string(replicates));
  const SortedRun s = Sort(run);
  NsBootstrap out;
  out.replicates = replicates;
  out.log_evidence.assign(replicates, kNegInf);
  if (!std::isfinite(s.shift) || s.present.empty()) return out;
  internal::WorkerPool pool(std::max(1, threads));
  pool.ParallelFor(replicates, [&](int b, int) {
    Rng rng(seed, static_cast<std::uint64_t>(b));
    const double acc = Replicate(s, run.num_threads, &rng, resample_threads, jitter, nullptr);
    out.log_evidence[b] = acc > 0 ? s.shift + std::log(acc) : kNegInf;
  });
  double mean = 0.0;
  for (double v : out.log_evidence) mean += v;
  mean /= replicates;
  double var = 0.0;
  for (double v : out.log_evidence) var += (v - mean) * (v - mean);
  out.mean = mean;
  out.sd = std::sqrt(var / (replicates - 1));
  return out;
}

void ForEachBootstrapWeights(const NsThreadedRun& run, int replicates, std::uint64_t seed,
                             const std::function<void(int, const std::vector<double>&)>& fn) {
  run.Validate();
  if (replicates < 1)
    throw std::invalid_argument("ForEachBootstrapWeights: replicates must be >= 1");
  const SortedRun s = Sort(run);
  std::vector<double> weights(s.logl.size(), 0.0);
  for (int b = 0; b < replicates; ++b) {
    if (std::isfinite(s.shift) && !s.present.empty()) {
      Rng rng(seed, static_cast<std::uint64_t>(b));
      const double acc = Replicate(s, run.num_threads, &rng, true, false, &weights);
      for (double& w : weights) w = acc > 0 ? w / acc : 0.0;
    }
    fn(b, weights);
  }
}

}  // namespace nsfg
