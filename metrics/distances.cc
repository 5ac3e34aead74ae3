#include "metrics/distances.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <stdexcept>
#include <string>

#include "problems/core.h"
#include "problems/math.h"
#include "problems/random.h"

namespace nsfg {
namespace {

void CheckColumns(const Eigen::MatrixXd& m, const Layout& layout, const char* what) {
  if (m.cols() != layout.dimension()) {
    throw InputError(std::string(what) + " has " + std::to_string(m.cols()) +
                     " columns, the layout has " + std::to_string(layout.dimension()));
  }
  NSFG_CHECK(m.allFinite()) << what << " contains non-finite values";
}

// At most `max_rows` rows, chosen without replacement by a partial
// Fisher-Yates shuffle; the input itself if it is small enough.
Eigen::MatrixXd Subsample(const Eigen::MatrixXd& m, int max_rows, std::uint64_t seed,
                          std::uint64_t stream) {
  const int n = static_cast<int>(m.rows());
  if (n <= max_rows) return m;
  Rng rng(seed, stream);
  std::vector<int> index(n);
  std::iota(index.begin(), index.end(), 0);
  for (int i = 0; i < max_rows; ++i) {
    const int j = i + static_cast<int>(rng.UniformInt(static_cast<std::uint64_t>(n - i)));
    std::swap(index[i], index[j]);
  }
  Eigen::MatrixXd out(max_rows, m.cols());
  for (int i = 0; i < max_rows; ++i) out.row(i) = m.row(index[i]);
  return out;
}

// Embedded, subsampled copy used by the O(n^2) statistics.
Eigen::MatrixXd Prepare(const Eigen::MatrixXd& m, const Layout& layout,
                        const DistanceOptions& options, std::uint64_t stream) {
  return EmbedCircular(Subsample(m, options.max_points, options.seed, stream), layout,
                       options.circular_scale);
}

// Points as the columns of a matrix, so that each point's coordinates are
// contiguous: the O(n^2) statistics below read a pair's coordinates with a
// plain loop instead of two strided Eigen rows (an eval of a 14-D posterior
// spent most of its time there, and 20x more under the sanitizers, where
// Eigen's row expressions are not inlined).
class Points {
 public:
  explicit Points(const Eigen::MatrixXd& rows) : columns_(rows.transpose()) {}
  int size() const { return static_cast<int>(columns_.cols()); }
  double SquaredDistance(int i, const Points& other, int j) const {
    const int d = static_cast<int>(columns_.rows());
    const double* a = columns_.data() + static_cast<std::ptrdiff_t>(i) * d;
    const double* b = other.columns_.data() + static_cast<std::ptrdiff_t>(j) * d;
    double sum = 0.0;
    for (int k = 0; k < d; ++k) {
      const double t = a[k] - b[k];
      sum += t * t;
    }
    return sum;
  }

 private:
  Eigen::MatrixXd columns_;
};

// Sum over pairs of f(|x_i - y_j|^2); `within` (x and y the same set) skips
// i == j and counts each unordered pair twice (f is symmetric), so it equals
// the sum over i != j.
template <typename F>
double PairSum(const Eigen::MatrixXd& x, const Eigen::MatrixXd& y, bool within, F f) {
  const Points px(x);
  double sum = 0.0;
  const int n = px.size();
  if (within) {
    for (int i = 0; i < n; ++i) {
      for (int j = i + 1; j < n; ++j) sum += 2.0 * f(px.SquaredDistance(i, px, j));
    }
  } else {
    const Points py(y);
    const int m = py.size();
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < m; ++j) sum += f(px.SquaredDistance(i, py, j));
    }
  }
  return sum;
}

double MmdSquaredU(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, double bandwidth) {
  const double n = static_cast<double>(a.rows());
  const double m = static_cast<double>(b.rows());
  if (n < 2 || m < 2) throw InputError("MMD needs at least 2 samples in each set");
  const double inv_two_h2 = 1.0 / (2.0 * bandwidth * bandwidth);
  auto k = [inv_two_h2](double d2) { return std::exp(-d2 * inv_two_h2); };
  const double kaa = PairSum(a, a, true, k) / (n * (n - 1.0));
  const double kbb = PairSum(b, b, true, k) / (m * (m - 1.0));
  const double kab = PairSum(a, b, false, k) / (n * m);
  return kaa + kbb - 2.0 * kab;
}

}  // namespace

void DistanceOptions::Validate() const {
  if (max_points < 2) throw std::invalid_argument("DistanceOptions::max_points must be >= 2");
  if (!(bandwidth >= 0.0) || !std::isfinite(bandwidth)) {
    throw std::invalid_argument("DistanceOptions::bandwidth must be finite and >= 0");
  }
  if (num_projections < 1) {
    throw std::invalid_argument("DistanceOptions::num_projections must be >= 1");
  }
  if (!(circular_scale > 0.0) || !std::isfinite(circular_scale)) {
    throw std::invalid_argument("DistanceOptions::circular_scale must be finite and > 0");
  }
}

Eigen::MatrixXd EmbedCircular(const Eigen::MatrixXd& samples, const Layout& layout,
                              double circular_scale) {
  CheckColumns(samples, layout, "samples");
  int out_cols = 0;
  for (int c = 0; c < layout.dimension(); ++c) out_cols += layout.IsCircularCoordinate(c) ? 2 : 1;
  Eigen::MatrixXd out(samples.rows(), out_cols);
  int o = 0;
  for (int c = 0; c < layout.dimension(); ++c) {
    if (layout.IsCircularCoordinate(c)) {
      out.col(o++) = circular_scale * samples.col(c).array().cos().matrix();
      out.col(o++) = circular_scale * samples.col(c).array().sin().matrix();
    } else {
      out.col(o++) = samples.col(c);
    }
  }
  return out;
}

Eigen::MatrixXd ResampleEqualWeights(const SampleSet& samples, int n, std::uint64_t seed) {
  if (samples.size() == 0 || n < 1) throw InputError("ResampleEqualWeights: empty input or output");
  const Eigen::VectorXd w = samples.NormalizedWeights();
  Rng rng(seed, 3);
  // Systematic resampling: points (u + k)/n against the cumulative weights.
  const double u = rng.UniformOpen();
  Eigen::MatrixXd out(n, samples.samples.cols());
  double cumulative = w[0];
  int i = 0;
  for (int k = 0; k < n; ++k) {
    const double target = (u + k) / n;
    while (cumulative < target && i + 1 < samples.size()) cumulative += w[++i];
    out.row(k) = samples.samples.row(i);
  }
  return out;
}

double MedianPairwiseDistance(const Eigen::MatrixXd& pooled) {
  const int n = static_cast<int>(pooled.rows());
  if (n < 2) throw InputError("median heuristic needs at least 2 samples");
  const Points points(pooled);
  std::vector<double> d;
  d.reserve(static_cast<std::size_t>(n) * (n - 1) / 2);
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) d.push_back(std::sqrt(points.SquaredDistance(i, points, j)));
  }
  // Lower median for an even count (as numpy's median would average; the
  // difference is immaterial for a bandwidth).
  const std::size_t mid = (d.size() - 1) / 2;
  std::nth_element(d.begin(), d.begin() + mid, d.end());
  return d[mid];
}

MmdResult Mmd(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, const Layout& layout,
              const DistanceOptions& options) {
  options.Validate();
  CheckColumns(a, layout, "candidate");
  CheckColumns(b, layout, "reference");
  const Eigen::MatrixXd ea = Prepare(a, layout, options, 1);
  const Eigen::MatrixXd eb = Prepare(b, layout, options, 2);
  MmdResult result;
  result.bandwidth = options.bandwidth;
  if (result.bandwidth <= 0.0) {
    Eigen::MatrixXd pooled(ea.rows() + eb.rows(), ea.cols());
    pooled << ea, eb;
    result.bandwidth =
        MedianPairwiseDistance(Subsample(pooled, options.max_points, options.seed, 4));
    if (!(result.bandwidth > 0.0)) {
      throw InputError("median heuristic bandwidth is 0 (all samples identical)");
    }
  }
  result.mmd2 = MmdSquaredU(ea, eb, result.bandwidth);
  return result;
}

double AuthorsMmd(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, const Layout& layout,
                  double bandwidth, const DistanceOptions& options) {
  if (!(bandwidth > 0.0) || !std::isfinite(bandwidth)) {
    throw std::invalid_argument("AuthorsMmd: bandwidth must be finite and > 0");
  }
  DistanceOptions o = options;
  o.bandwidth = bandwidth;
  return std::sqrt(std::max(0.0, Mmd(a, b, layout, o).mmd2));
}

double EnergyDistance(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, const Layout& layout,
                      const DistanceOptions& options) {
  options.Validate();
  CheckColumns(a, layout, "candidate");
  CheckColumns(b, layout, "reference");
  const Eigen::MatrixXd ea = Prepare(a, layout, options, 1);
  const Eigen::MatrixXd eb = Prepare(b, layout, options, 2);
  const double n = static_cast<double>(ea.rows());
  const double m = static_cast<double>(eb.rows());
  const bool u = options.energy_u_statistic;
  if (n < (u ? 2 : 1) || m < (u ? 2 : 1)) throw InputError("energy distance: too few samples");
  auto norm = [](double d2) { return std::sqrt(d2); };
  const double ab = PairSum(ea, eb, false, norm) / (n * m);
  const double aa = PairSum(ea, ea, true, norm) / (u ? n * (n - 1.0) : n * n);
  const double bb = PairSum(eb, eb, true, norm) / (u ? m * (m - 1.0) : m * m);
  return 2.0 * ab - aa - bb;
}

double Wasserstein2Squared1d(std::vector<double> a, std::vector<double> b) {
  if (a.empty() || b.empty()) throw InputError("W2: empty sample");
  std::sort(a.begin(), a.end());
  std::sort(b.begin(), b.end());
  // Quantile functions are step functions with breaks at i/n and j/m; in
  // integer units of 1/(n m) the breaks are i m and j n, so the walk is exact.
  const std::int64_t n = static_cast<std::int64_t>(a.size());
  const std::int64_t m = static_cast<std::int64_t>(b.size());
  std::int64_t i = 0, j = 0, position = 0;
  double sum = 0.0;
  while (i < n && j < m) {
    const std::int64_t next_a = (i + 1) * m;
    const std::int64_t next_b = (j + 1) * n;
    const std::int64_t next = std::min(next_a, next_b);
    const double d = a[i] - b[j];
    sum += d * d * static_cast<double>(next - position);
    position = next;
    if (next_a == next) ++i;
    if (next_b == next) ++j;
  }
  return sum / (static_cast<double>(n) * static_cast<double>(m));
}

double SlicedWasserstein2Squared(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b,
                                 const Layout& layout, const DistanceOptions& options) {
  options.Validate();
  CheckColumns(a, layout, "candidate");
  CheckColumns(b, layout, "reference");
  const Eigen::MatrixXd ea = EmbedCircular(a, layout, options.circular_scale);
  const Eigen::MatrixXd eb = EmbedCircular(b, layout, options.circular_scale);
  const int d = static_cast<int>(ea.cols());
  Rng rng(options.seed, 5);
  double sum = 0.0;
  Eigen::VectorXd direction(d);
  std::vector<double> pa(ea.rows()), pb(eb.rows());
  for (int l = 0; l < options.num_projections; ++l) {
    double norm = 0.0;
    do {
      for (int k = 0; k < d; ++k) direction[k] = rng.Normal();
      norm = direction.norm();
    } while (norm == 0.0);
    direction /= norm;
    Eigen::VectorXd::Map(pa.data(), ea.rows()) = ea * direction;
    Eigen::VectorXd::Map(pb.data(), eb.rows()) = eb * direction;
    sum += Wasserstein2Squared1d(pa, pb);
  }
  return sum / options.num_projections;
}

double KolmogorovSurvival(double lambda) {
  if (lambda <= 0.0) return 1.0;
  // For small lambda the alternating series converges slowly; use the
  // Jacobi-theta dual form 1 - sqrt(2 pi)/lambda sum exp(-(2k-1)^2 pi^2/(8
  // lambda^2)).
  if (lambda < 1.18) {
    const double y = -kPi * kPi / (8.0 * lambda * lambda);
    double s = 0.0;
    for (int k = 1; k <= 6; ++k) s += std::exp((2.0 * k - 1.0) * (2.0 * k - 1.0) * y);
    return std::clamp(1.0 - std::sqrt(kTwoPi) / lambda * s, 0.0, 1.0);
  }
  double s = 0.0;
  for (int k = 1; k <= 100; ++k) {
    const double term = std::exp(-2.0 * k * k * lambda * lambda);
    s += (k % 2 == 1 ? term : -term);
    if (term < 1e-17) break;
  }
  return std::clamp(2.0 * s, 0.0, 1.0);
}

std::vector<KsResult> MarginalKs(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b,
                                 const Layout& layout) {
  CheckColumns(a, layout, "candidate");
  CheckColumns(b, layout, "reference");
  const int n = static_cast<int>(a.rows());
  const int m = static_cast<int>(b.rows());
  if (n < 1 || m < 1) throw InputError("KS: empty sample");
  const std::vector<std::string> names = layout.ColumnNames();
  std::vector<KsResult> results;
  std::vector<double> x(n), y(m);
  for (int c = 0; c < layout.dimension(); ++c) {
    const bool circular = layout.IsCircularCoordinate(c);
    for (int i = 0; i < n; ++i) x[i] = circular ? WrapAngle(a(i, c)) : a(i, c);
    for (int j = 0; j < m; ++j) y[j] = circular ? WrapAngle(b(j, c)) : b(j, c);
    std::sort(x.begin(), x.end());
    std::sort(y.begin(), y.end());
    // Walk both sorted samples; ties advance both CDFs before comparing.
    int i = 0, j = 0;
    double d = 0.0;
    while (i < n && j < m) {
      const double v = std::min(x[i], y[j]);
      while (i < n && x[i] == v) ++i;
      while (j < m && y[j] == v) ++j;
      d = std::max(d, std::abs(static_cast<double>(i) / n - static_cast<double>(j) / m));
    }
    const double ne = static_cast<double>(n) * m / (n + m);
    const double sqrt_ne = std::sqrt(ne);
    KsResult r;
    r.column = names[c];
    r.statistic = d;
    r.p_value = KolmogorovSurvival((sqrt_ne + 0.12 + 0.11 / sqrt_ne) * d);
    results.push_back(std::move(r));
  }
  return results;
}

std::vector<KsResult> WeightedMarginalKs(const SampleSet& a, const SampleSet& b,
                                         const std::vector<double>* effective_a,
                                         const std::vector<double>* effective_b) {
  CheckColumns(a.samples, a.layout, "candidate");
  CheckColumns(b.samples, a.layout, "reference");
  const Eigen::VectorXd wa = a.NormalizedWeights(), wb = b.NormalizedWeights();
  auto kish = [](const Eigen::VectorXd& w) {
    const double s2 = w.squaredNorm();
    return s2 > 0 ? w.sum() * w.sum() / s2 : 0.0;
  };
  const double na = kish(wa), nb = kish(wb);
  const std::vector<std::string> names = a.layout.ColumnNames();
  std::vector<KsResult> results;
  struct Point {
    double value, weight;
    int set;
  };
  std::vector<Point> points;
  for (int c = 0; c < a.samples.cols(); ++c) {
    const bool circular = a.layout.IsCircularCoordinate(c);
    points.clear();
    for (int i = 0; i < a.samples.rows(); ++i) {
      if (wa[i] <= 0) continue;
      const double v = a.samples(i, c);
      points.push_back({circular ? WrapAngle(v) : v, wa[i], 0});
    }
    for (int i = 0; i < b.samples.rows(); ++i) {
      if (wb[i] <= 0) continue;
      const double v = b.samples(i, c);
      points.push_back({circular ? WrapAngle(v) : v, wb[i], 1});
    }
    std::sort(points.begin(), points.end(),
              [](const Point& x, const Point& y) { return x.value < y.value; });
    double fa = 0.0, fb = 0.0, d = 0.0;
    for (std::size_t k = 0; k < points.size(); ++k) {
      (points[k].set == 0 ? fa : fb) += points[k].weight;
      // Compare only after the last of a run of tied values.
      if (k + 1 < points.size() && points[k + 1].value == points[k].value) continue;
      d = std::max(d, std::abs(fa - fb));
    }
    KsResult r;
    r.column = names[c];
    r.statistic = d;
    const double ea = effective_a ? (*effective_a)[c] : na;
    const double eb = effective_b ? (*effective_b)[c] : nb;
    const double ne = ea + eb > 0 ? ea * eb / (ea + eb) : 0.0;
    const double sqrt_ne = std::sqrt(ne);
    r.p_value = ne > 0 ? KolmogorovSurvival((sqrt_ne + 0.12 + 0.11 / sqrt_ne) * d) : 1.0;
    results.push_back(std::move(r));
  }
  return results;
}

double NoiseFloor(const Eigen::MatrixXd& reference, const SampleMetric& metric,
                  std::uint64_t seed) {
  const int n = static_cast<int>(reference.rows());
  if (n < 4) throw InputError("NoiseFloor needs at least 4 reference samples");
  Rng rng(seed, 7);
  std::vector<int> index(n);
  std::iota(index.begin(), index.end(), 0);
  for (int i = n - 1; i > 0; --i) {
    std::swap(index[i], index[rng.UniformInt(static_cast<std::uint64_t>(i) + 1)]);
  }
  const int half = n / 2;
  Eigen::MatrixXd first(half, reference.cols()), second(half, reference.cols());
  for (int i = 0; i < half; ++i) {
    first.row(i) = reference.row(index[i]);
    second.row(i) = reference.row(index[half + i]);
  }
  return metric(first, second);
}

}  // namespace nsfg
