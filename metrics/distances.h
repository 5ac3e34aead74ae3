// Two-sample distances between a candidate sample A and a reference sample B
// (e.g. nested-sampling posterior draws), both N x D matrices over the same
// Layout (rows = samples, columns = flat coordinates).
//
// Circular coordinates. For the multivariate distances (MMD, energy, sliced
// W2) every circular coordinate theta is embedded as s (cos theta, sin theta)
// with s = DistanceOptions::circular_scale (default 1, i.e. chord distance on
// the unit circle; 2 sin(|dtheta|/2) ~ |dtheta| for small differences), so an
// input of D columns with C angles becomes D + C Euclidean columns
// (`EmbedCircular`). This is smooth and invariant to where the cut at +-pi
// lies, unlike wrapped differences, which are not a proper embedding for
// sliced W2. For per-marginal KS the angles are compared as values wrapped to
// [-pi, pi): the cut is at +-pi for both samples, so the test stays valid
// (it is not rotation invariant, a known limitation for modes near +-pi).
//
// Weights. All functions take equal-weight samples. Weighted sets (nested
// sampling dead points) must first be resampled, e.g. with
// `ResampleEqualWeights`.
//
// Randomness. Subsampling and projections use nsfg::Rng seeded from
// `DistanceOptions::seed`, so results are reproducible bit for bit.
//
// References: Gretton et al., "A Kernel Two-Sample Test", JMLR 13 (2012),
// Lemma 6 (unbiased MMD^2_u); Lueckmann et al., "Benchmarking
// Simulation-Based Inference", AISTATS 2021 (sbibm, median heuristic);
// Szekely & Rizzo, "Energy statistics", J. Stat. Plan. Inference 143 (2013);
// Bonneel et al., "Sliced and Radon Wasserstein barycenters of measures",
// JMIV 51 (2015); Marsaglia, Tsang & Wang, "Evaluating Kolmogorov's
// distribution", JSS 8 (2003) and Numerical Recipes 3rd ed. §14.3.3 (KS).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "problems/sample_set.h"
#include "problems/values.h"

namespace nsfg {

struct DistanceOptions {
  // Seed of every random choice (subsampling, halves, projections).
  std::uint64_t seed = 0;
  // Each input is subsampled without replacement to at most this many rows
  // before the O(n^2) kernel/energy sums (sbibm uses full sets of 10000; 2000
  // keeps one evaluation under a second for D ~ 100).
  int max_points = 2000;
  // Gaussian kernel bandwidth h in k(x, y) = exp(-|x - y|^2 / (2 h^2)), in
  // embedded units; <= 0 selects the median heuristic: h = median pairwise
  // Euclidean distance over the pooled (subsampled) rows, thinned again to
  // at most max_points rows.
  double bandwidth = 0.0;
  // Number of random unit directions for sliced W2 (Monte Carlo error of
  // the direction average ~ 1/sqrt(num_projections)).
  int num_projections = 200;
  // Radius s of the circle embedding of angles, in length units per radian.
  double circular_scale = 1.0;
  // Energy distance: U-statistic (diagonal excluded from the within-set
  // means, unbiased, can be slightly negative) if true, else V-statistic
  // (all pairs, >= 0, exactly 0 for identical inputs).
  bool energy_u_statistic = true;

  // Throws std::invalid_argument naming the field.
  void Validate() const;
};

// Replaces each circular column theta of `samples` by two columns
// s cos theta, s sin theta (in place of the original column, order kept).
// Cost O(N D).
Eigen::MatrixXd EmbedCircular(const Eigen::MatrixXd& samples, const Layout& layout,
                              double circular_scale);

// `n` equal-weight rows drawn from a weighted set by systematic resampling
// (Kitagawa 1996) with one uniform from Rng(seed). Cost O(N + n).
Eigen::MatrixXd ResampleEqualWeights(const SampleSet& samples, int n, std::uint64_t seed);

// Median heuristic bandwidth: median of the pairwise Euclidean distances of
// the rows of `pooled` (already embedded). Cost O(n^2 D + n^2 log n).
double MedianPairwiseDistance(const Eigen::MatrixXd& pooled);

struct MmdResult {
  double mmd2 = 0.0;       // unbiased MMD^2_u (can be slightly < 0)
  double bandwidth = 0.0;  // h actually used
};

// Unbiased squared MMD with a Gaussian kernel (Gretton et al. 2012, Eq. 3):
//   MMD^2_u = 1/(n(n-1)) sum_{i!=j} k(a_i,a_j) + 1/(m(m-1)) sum_{i!=j}
//   k(b_i,b_j)
//             - 2/(nm) sum_{i,j} k(a_i, b_j)
// after embedding and subsampling; bandwidth from options (median heuristic
// by default). Needs >= 2 rows in each input. Cost O((n+m)^2 D).
MmdResult Mmd(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, const Layout& layout,
              const DistanceOptions& options = {});

// The authors' MMD (docs/MODEL.md §9.3, src/utils/Statistics.py): within-set
// means exclude the diagonal, the cross mean does not, each kernel is
// normalised by its value at 0 (so k(x,x) = 1, which is the kernel used
// here) and the result is square-rooted: sqrt(max(MMD^2_u, 0)) with the given
// bandwidth h (> 0). Same cost as Mmd.
double AuthorsMmd(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, const Layout& layout,
                  double bandwidth, const DistanceOptions& options = {});

// Energy distance 2 E|A - B| - E|A - A'| - E|B - B'| (Euclidean norms in the
// embedded space), U- or V-statistic per options. Cost O((n+m)^2 D).
double EnergyDistance(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, const Layout& layout,
                      const DistanceOptions& options = {});

// Squared sliced Wasserstein-2 distance
//   SW2^2 = mean over L random unit directions u of W2^2(u.A, u.B),
// directions uniform on the sphere of the embedded space (normalised normal
// vectors). The 1-D W2^2 is the exact integral over quantile levels of the
// squared difference of the empirical quantile functions, so unequal sizes
// are handled by quantile matching. All rows are used (no subsampling).
// Cost O(L (n + m)(D + log(n + m))).
double SlicedWasserstein2Squared(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b,
                                 const Layout& layout, const DistanceOptions& options = {});

// Exact 1-D W2^2 between two empirical distributions (inputs need not be
// sorted). Cost O((n + m) log(n + m)).
double Wasserstein2Squared1d(std::vector<double> a, std::vector<double> b);

struct KsResult {
  std::string column;      // layout column name, e.g. "X0.theta"
  double statistic = 0.0;  // sup |F_A - F_B|
  double p_value = 1.0;    // asymptotic Kolmogorov p-value
};

// Two-sample Kolmogorov-Smirnov statistic of every coordinate (angles
// wrapped to [-pi, pi)) and its asymptotic p-value Q_KS(lambda) with
// lambda = (sqrt(ne) + 0.12 + 0.11/sqrt(ne)) D, ne = nm/(n+m) (Numerical
// Recipes §14.3.3). All rows are used. Cost O(D (n + m) log(n + m)).
std::vector<KsResult> MarginalKs(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b,
                                 const Layout& layout);

// Two-sample Kolmogorov-Smirnov test of every coordinate between two
// *weighted* sets (e.g. the points of two nested-sampling runs with their
// posterior weights; angles wrapped to [-pi, pi)): D = sup |F_A - F_B| of
// the weighted empirical CDFs, p-value as MarginalKs with the sizes replaced
// by the Kish effective sample sizes (sum w)^2 / sum w^2 of each set (so
// resampled or unevenly weighted points do not make the test
// anti-conservative). Zero-weight points are ignored. Cost as MarginalKs.
// `effective_a` / `effective_b`, if given, hold one effective size per
// column instead of the Kish sizes (e.g. from a bootstrap of the CDF, for
// nested-sampling runs whose points are not independent).
std::vector<KsResult> WeightedMarginalKs(const SampleSet& a, const SampleSet& b,
                                         const std::vector<double>* effective_a = nullptr,
                                         const std::vector<double>* effective_b = nullptr);

// Kolmogorov survival function Q_KS(lambda) = 2 sum_{k>=1} (-1)^{k-1}
// exp(-2 k^2 lambda^2), 1 for lambda <= 0. Accurate to ~1e-12.
double KolmogorovSurvival(double lambda);

// A metric between two equal-weight sample matrices (over a fixed layout,
// captured by the caller).
using SampleMetric = std::function<double(const Eigen::MatrixXd&, const Eigen::MatrixXd&)>;

// The metric's value between two disjoint random halves of the reference
// (random permutation from Rng(seed, 7)): what a perfect candidate with half
// the reference's size would score. Report candidate scores relative to it.
// Needs >= 4 rows. Cost: one metric call on halves.
double NoiseFloor(const Eigen::MatrixXd& reference, const SampleMetric& metric, std::uint64_t seed);

}  // namespace nsfg
