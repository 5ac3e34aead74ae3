// Nested-sampling runs as sets of threads: weights of merged runs and the
// bootstrap error of log Z.
//
// A static run with nlive live points decomposes into nlive "threads"
// (Higson, Handley, Hobson & Lasenby 2018, "Sampling errors in nested
// sampling parameter estimation", Bayesian Analysis 13, 873; and
// Statistics and Computing 29, 881): the points that occupied one live
// slot, in death order, each drawn from the prior restricted to L above the
// previous one. A thread is a valid nested-sampling run with one live point;
// any set of threads is a valid run whose number of live points at a level L
// is the number of threads still alive there (a thread, born at the prior,
// is alive up to its last point). This gives
//  * merging: R independent runs of nlive points are one run of R nlive
//    points (dynesty `merge_runs`), whose weights and evidence follow from
//    the pooled log-likelihoods alone;
//  * the bootstrap (dynesty `resample_run`; Higson et al. 2018): resample
//    the threads with replacement and recompute the run with expected
//    volumes; the standard deviation of log Z over replicates estimates its
//    sampling error, the prior-volume shrinkage noise included (threads are
//    independent realisations of it). Simulating the shrinkage t ~ Beta(n, 1)
//    afresh as well (dynesty `jitter_run`) estimates the same first-order
//    error a second time: combined, the two overstate it by ~sqrt(2)
//    (measured on seed1 step 3: 0.122 against 0.086 from the spread of
//    independent runs), so the reference uses the thread bootstrap alone.
//
// Volumes: the i-th death (in increasing log L) with n threads alive shrinks
// the volume by t_i, log X_i = log X_(i-1) + log t_i; its expectation in the
// arithmetic sense (the engine's and dynesty's convention) is
// log t_i = log(n / (n + 1)). Weights: the trapezoid rule of the engine,
// w_i = (L_(i-1) + L_i) (X_(i-1) - X_i) / 2 with L_0 = 0, X_0 = 1. For a
// single static run (dead points plus final live points) this reproduces
// RunNestedSampler's log Z and weights exactly (final live point k, counted
// from the lowest, has n - k threads alive).
//
// Neither merging nor the bootstrap knows about errors from correlated
// likelihood-restricted draws (threads are not independent then); the
// spread between independent runs is the check for that
// (bench/reference.h).
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

namespace nsfg {

// The points of one run or of several merged runs. log_likelihood may hold
// -inf (zero weight); thread[i] in [0, num_threads). Points need not be
// sorted.
struct NsThreadedRun {
  std::vector<double> log_likelihood;
  std::vector<int> thread;
  int num_threads = 0;

  // Appends another run's points with its threads renumbered after ours.
  void Append(const std::vector<double>& log_likelihood, const std::vector<int>& thread,
              int num_threads);
  // Throws std::invalid_argument if sizes differ, a thread id is out of
  // range or a log-likelihood is NaN or +inf.
  void Validate() const;
};

struct NsRunWeights {
  // Point indices in death order (increasing log L; ties in index order).
  std::vector<int> order;
  // Per point (indexed like the input): expected log X at its death and the
  // normalised log-weight (logsumexp = 0; all -inf if log Z = -inf).
  std::vector<double> log_volume;
  std::vector<double> log_weight;
  double log_evidence = 0.0;
  // KL divergence posterior || prior (nats) and sqrt(H / n_max), n_max the
  // number of threads (the first-order shrinkage error of log Z).
  double information = 0.0;
  double log_evidence_error = 0.0;
  double effective_sample_size = 0.0;  // Kish
};

// Weights and evidence of a threaded run. O(N log N).
NsRunWeights ComputeRunWeights(const NsThreadedRun& run);

struct NsBootstrap {
  int replicates = 0;
  double mean = 0.0;                 // of log Z over replicates
  double sd = 0.0;                   // the bootstrap error of log Z
  std::vector<double> log_evidence;  // per replicate
};

// `replicates` bootstrap replicates (>= 2) of log Z: threads resampled with
// replacement (if resample_threads) and/or shrinkage simulated (if jitter;
// use one of the two, see above),
// from Rng(seed, replicate); parallel over `threads` workers, the result
// does not depend on their number. O(replicates N) after one sort.
NsBootstrap BootstrapEvidence(const NsThreadedRun& run, int replicates, std::uint64_t seed,
                              bool resample_threads = true, bool jitter = false, int threads = 1);

// Death order of a run's points (increasing log L; ties in index order),
// NsRunWeights::order without the weights.
std::vector<int> DeathOrder(const NsThreadedRun& run);

// `replicates` bootstrap replicates of the points' normalised posterior
// weights (threads resampled, expected volumes; a point whose thread is
// drawn m times gets the sum of its m copies' weights), streamed:
// fn(b, weights) for every replicate b, in order, from the calling thread,
// with weights[k] the weight of point DeathOrder(run)[k] (summing to 1, or
// all 0 if the replicate has no mass). For the sampling variance of
// posterior expectations (Higson et al. 2018), e.g. the effective sample
// size of a marginal CDF. Replicate b draws from Rng(seed, b). O(replicates
// N) after one sort, and O(N) memory.
void ForEachBootstrapWeights(const NsThreadedRun& run, int replicates, std::uint64_t seed,
                             const std::function<void(int, const std::vector<double>&)>& fn);

}  // namespace nsfg
