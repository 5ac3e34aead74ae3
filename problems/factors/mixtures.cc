#include "problems/factors/mixtures.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include "problems/internal/format.h"
#include "problems/math.h"

namespace nsfg {
namespace {

using internal::FormatDouble;
using internal::FormatDoubles;

std::vector<double> NormalizedWeights(const std::vector<double>& w) {
  double sum = 0.0;
  for (std::size_t k = 0; k < w.size(); ++k) {
    if (!std::isfinite(w[k]) || w[k] < 0.0)
      throw InputError("Weights must be non-negative and finite, got " + FormatDouble(w[k]));
    sum += w[k];
  }
  if (!(std::abs(sum - 1.0) <= 1e-6))
    throw InputError("Weights must sum to 1, got a sum of " + FormatDouble(sum));
  std::vector<double> out(w);
  for (double& v : out) v /= sum;
  return out;
}

std::vector<Key> ObserverAndDistinct(const Key& observer, const std::vector<Key>& observed) {
  std::vector<Key> keys{observer};
  for (const Key& k : observed) {
    if (k == observer) throw InputError("observed variable " + k + " is the observer");
    bool seen = false;
    for (const Key& e : keys) seen = seen || e == k;
    if (!seen) keys.push_back(k);
  }
  return keys;
}

std::string Joined(const std::vector<Key>& keys) {
  std::string out;
  for (const Key& k : keys) out += (out.empty() ? "" : " ") + k;
  return out;
}

std::vector<int> BlockSizes(const Factor& f) {
  std::vector<int> sizes;
  for (Space s : f.KeySpaces()) sizes.push_back(SpaceDimension(s));
  return sizes;
}

// The fields of the two mixture classes (docs/FORMATS.md §2.3), located by
// keyword: Observer o Observed v.. Weights w.. Binary C Observation z..
// Sigma s.. [NullSigmaScale k].
struct MixtureFields {
  Key observer;
  std::vector<Key> observed;
  std::vector<double> weights;
  std::string binary;
  std::vector<double> z, sigma;
  double null_scale = 0.0;
};

MixtureFields ParseMixture(const FgLine& line, bool null_hypo) {
  const std::vector<std::string> order =
      null_hypo ? std::vector<std::string>{"Observer",    "Observed", "Weights",       "Binary",
                                           "Observation", "Sigma",    "NullSigmaScale"}
                : std::vector<std::string>{"Observer", "Observed",    "Weights",
                                           "Binary",   "Observation", "Sigma"};
  std::vector<int> at;
  int from = 2;
  for (const std::string& k : order) {
    const int i = line.Find(k, from);
    if (i < 0) line.Fail(line[1] + " is missing the keyword \"" + k + "\"");
    at.push_back(i);
    from = i + 1;
  }
  at.push_back(line.size());
  auto span = [&](int k) { return std::pair<int, int>(at[k] + 1, at[k + 1]); };
  MixtureFields m;
  if (at[0] != 2) line.Fail("expected keyword \"Observer\" first, got \"" + line[2] + "\"");
  auto [o0, o1] = span(0);
  if (o1 - o0 != 1) line.Fail("Observer needs exactly 1 variable, got " + std::to_string(o1 - o0));
  m.observer = line[o0];
  auto [v0, v1] = span(1);
  for (int i = v0; i < v1; ++i) m.observed.push_back(line[i]);
  if (m.observed.empty()) line.Fail("Observed needs at least 1 variable");
  if (m.observed.size() + 1 > static_cast<std::size_t>(kMaxFactorKeys))
    line.Fail("Observed has " + std::to_string(m.observed.size()) + " variables, at most " +
              std::to_string(kMaxFactorKeys - 1) + " are supported");
  if (null_hypo && m.observed.size() != 1)
    line.Fail("Observed of BinaryFactorWithNullHypo needs exactly 1 variable, got " +
              std::to_string(m.observed.size()));
  auto [w0, w1] = span(2);
  for (int i = w0; i < w1; ++i) m.weights.push_back(line.Number(i, "Weights"));
  const std::size_t num_weights = null_hypo ? 2 : m.observed.size();
  if (m.weights.size() != num_weights)
    line.Fail("Weights needs " + std::to_string(num_weights) + " numbers, got " +
              std::to_string(m.weights.size()));
  auto [b0, b1] = span(3);
  if (b1 - b0 != 1) line.Fail("Binary needs exactly 1 class name, got " + std::to_string(b1 - b0));
  m.binary = line[b0];
  auto [z0, z1] = span(4);
  for (int i = z0; i < z1; ++i) m.z.push_back(line.Number(i, "Observation"));
  if (m.z.empty()) line.Fail("Observation needs at least 1 number");
  auto [s0, s1] = span(5);
  for (int i = s0; i < s1; ++i) m.sigma.push_back(line.Number(i, "Sigma"));
  const std::size_t n = m.z.size();
  if (!(m.sigma.size() == 1 || m.sigma.size() == n * n) || (n == 1 && m.sigma.size() != 1))
    line.Fail("Sigma needs " +
              (n == 1 ? std::string("1 number") : "1 or " + std::to_string(n * n) + " numbers") +
              ", got " + std::to_string(m.sigma.size()));
  if (null_hypo) {
    auto [k0, k1] = span(6);
    if (k1 - k0 != 1)
      line.Fail("NullSigmaScale needs exactly 1 number, got " + std::to_string(k1 - k0));
    m.null_scale = line.Number(k0, "NullSigmaScale");
  }
  return m;
}

}  // namespace

// --- MaxMixtureCost
// ------------------------------------------------------------

namespace internal {

MaxMixtureCost::MaxMixtureCost(std::vector<Component> components, std::vector<int> block_sizes)
    : components_(std::move(components)), block_sizes_(std::move(block_sizes)) {
  int max_dim = 0;
  c_max_ = kNegInf;
  for (const Component& c : components_) {
    if (c.factor->MapResidualDimension() == 0) return;  // dimension_ stays 0
    max_dim = std::max(max_dim, c.factor->MapResidualDimension());
    c_max_ = std::max(c_max_, c.log_weight_normalizer);
  }
  offset_row_ = max_dim;
  dimension_ = max_dim + 1;
}

bool MaxMixtureCost::Evaluate(const double* const* x, double* residuals,
                              double* const* jacobians) const {
  NSFG_CHECK(dimension_ > 0) << "a mixture component has no MAP cost";
  const int n = dimension_;
  std::vector<double> r(n);
  int best = -1;
  double best_cost = std::numeric_limits<double>::infinity();
  std::vector<const double*> p;
  for (std::size_t k = 0; k < components_.size(); ++k) {
    const Component& c = components_[k];
    p.clear();
    for (int b : c.blocks) p.push_back(x[b]);
    if (!c.factor->MapResidual(p.data(), r.data(), nullptr)) continue;
    double sq = 0.0;
    for (int i = 0; i < c.factor->MapResidualDimension(); ++i) sq += r[i] * r[i];
    const double cost = 0.5 * sq - c.log_weight_normalizer;
    if (best < 0 || cost < best_cost) {
      best = static_cast<int>(k);
      best_cost = cost;
    }
  }
  if (best < 0) return false;
  const Component& c = components_[best];
  p.clear();
  for (int b : c.blocks) p.push_back(x[b]);
  const int m = c.factor->MapResidualDimension();
  std::vector<std::vector<double>> jac(c.blocks.size());
  std::vector<double*> jac_ptr(c.blocks.size(), nullptr);
  if (jacobians) {
    for (std::size_t j = 0; j < c.blocks.size(); ++j) {
      jac[j].resize(static_cast<std::size_t>(m) * block_sizes_[c.blocks[j]]);
      jac_ptr[j] = jac[j].data();
    }
  }
  if (!c.factor->MapResidual(p.data(), residuals, jacobians ? jac_ptr.data() : nullptr))
    return false;
  for (int i = m; i < n; ++i) residuals[i] = 0.0;
  residuals[offset_row_] = std::sqrt(2.0 * std::max(0.0, c_max_ - c.log_weight_normalizer));
  if (jacobians) {
    for (std::size_t b = 0; b < block_sizes_.size(); ++b)
      if (jacobians[b]) std::fill(jacobians[b], jacobians[b] + n * block_sizes_[b], 0.0);
    for (std::size_t j = 0; j < c.blocks.size(); ++j) {
      double* out = jacobians[c.blocks[j]];
      if (!out) continue;
      // Row-major: rows 0..m-1 of the component, then zeros.
      std::copy(jac[j].begin(), jac[j].end(), out);
    }
  }
  return true;
}

}  // namespace internal

// --- DataAssociationFactor ---------------------------------------------------

DataAssociationFactor::DataAssociationFactor(Key observer, std::vector<Key> observed,
                                             std::vector<double> weights, std::string binary_type,
                                             std::vector<double> z, std::vector<double> sigma)
    : FactorImpl(ObserverAndDistinct(observer, observed)),
      observed_(std::move(observed)),
      weights_raw_(std::move(weights)),
      binary_type_(std::move(binary_type)),
      z_(std::move(z)),
      sigma_(std::move(sigma)) {
  if (observed_.empty()) throw InputError("Observed needs at least one variable");
  if (weights_raw_.size() != observed_.size())
    throw InputError("Weights needs " + std::to_string(observed_.size()) + " numbers, got " +
                     std::to_string(weights_raw_.size()));
  weights_ = NormalizedWeights(weights_raw_);
  for (double w : weights_) log_weights_.push_back(std::log(w));
  std::vector<internal::MaxMixtureCost::Component> costs;
  for (const Key& v : observed_) {
    components_.push_back(MakeBinaryFactor(binary_type_, keys()[0], v, z_, sigma_));
    int slot = 0;
    while (keys()[slot] != v) ++slot;
    slots_.push_back(slot);
  }
  for (int k = 0; k < num_components(); ++k) {
    if (!(weights_[k] > 0.0)) continue;  // a zero-weight hypothesis never wins
    costs.push_back({components_[k].get(),
                     {0, slots_[k]},
                     std::log(weights_[k]) + components_[k]->LogNormalizer()});
  }
  map_cost_ = internal::MaxMixtureCost(std::move(costs), BlockSizes(*this));
}

std::vector<Space> DataAssociationFactor::KeySpaces() const {
  std::vector<Space> spaces(keys().size());
  for (int k = 0; k < num_components(); ++k) {
    const std::vector<Space> s = components_[k]->KeySpaces();
    spaces[0] = s[0];
    spaces[slots_[k]] = s[1];
  }
  return spaces;
}

void DataAssociationFactor::ComponentLogLikelihoods(const double* const* x, double* a) const {
  for (int k = 0; k < num_components(); ++k) {
    const double* pair[2] = {x[0], x[slots_[k]]};
    a[k] = components_[k]->LogLikelihood(pair) + log_weights_[k];
  }
}

bool DataAssociationFactor::MapResidual(const double* const* x, double* r,
                                        double* const* jacobians) const {
  return map_cost_.Evaluate(x, r, jacobians);
}

std::string DataAssociationFactor::FgFields() const {
  return "Observer " + keys()[0] + " Observed " + Joined(observed_) + " Weights " +
         FormatDoubles(weights_raw_) + " Binary " + binary_type_ + " Observation " +
         FormatDoubles(z_) + " Sigma " + FormatDoubles(sigma_);
}

std::vector<FactorClass> DataAssociationFactor::FgClasses() {
  auto parse = [](const FgLine& line) -> FactorPtr {
    MixtureFields m = ParseMixture(line, false);
    return std::make_shared<DataAssociationFactor>(m.observer, m.observed, m.weights, m.binary, m.z,
                                                   m.sigma);
  };
  return {{"AmbiguousDataAssociationFactor",
           parse,
           nullptr,
           {// 6 keys, 13 coordinates: more than one 8-direction AD pass.
            "Observer X0 Observed L0 L1 L2 L3 L4 Weights 0.2 0.2 0.2 0.2 0.2 "
            "Binary SE2R2RangeGaussianLikelihoodFactor Observation 4 Sigma 0.8",
            "Observer X0 Observed X1 X2 Weights 0.7 0.3 Binary "
            "SE2RelativeGaussianLikelihoodFactor Observation 1 2 0.3 Sigma 0.5",
            "Observer L0 Observed L1 L2 L1 Weights 0.5 0.3 0.2 Binary "
            "R2RelativeGaussianLikelihoodFactor Observation 1 1 Sigma 0.6 0.1 "
            "0.1 0.8"}}};
}

// --- NullHypothesisFactor ----------------------------------------------------

NullHypothesisFactor::NullHypothesisFactor(Key key1, Key key2, double w1, double w2,
                                           std::string binary_type, std::vector<double> z,
                                           std::vector<double> sigma, double null_scale)
    : FactorImpl({key1, key2}),
      weights_raw_{w1, w2},
      binary_type_(std::move(binary_type)),
      z_(std::move(z)),
      sigma_(std::move(sigma)),
      null_scale_(null_scale) {
  if (key1 == key2) throw InputError("Observer and Observed are the same variable " + key1);
  const std::vector<double> w = NormalizedWeights({w1, w2});
  weights_[0] = w[0];
  weights_[1] = w[1];
  internal::RequirePositive(null_scale, "NullSigmaScale");
  components_[0] = MakeBinaryFactor(binary_type_, key1, key2, z_, sigma_);
  // A standard deviation scales by k, a covariance by k (docs/FORMATS.md §2.3).
  std::vector<double> scaled(sigma_);
  for (double& s : scaled) s *= null_scale;
  components_[1] = MakeBinaryFactor(binary_type_, key1, key2, z_, scaled);
  std::vector<internal::MaxMixtureCost::Component> costs;
  for (int k = 0; k < 2; ++k) {
    if (!(weights_[k] > 0.0)) continue;
    costs.push_back(
        {components_[k].get(), {0, 1}, std::log(weights_[k]) + components_[k]->LogNormalizer()});
  }
  map_cost_ = internal::MaxMixtureCost(std::move(costs), BlockSizes(*this));
}

void NullHypothesisFactor::Generate(int child, const double* u, const double* const* x,
                                    double* out) const {
  // u0 < w1 picks component 0 (u0' = u0 / w1), else component 1
  // (u0' = (u0 - w1) / w2); the other coordinates pass unchanged.
  const int dim = SpaceDimension(KeySpaces()[child]);
  double v[3] = {0.0, 0.0, 0.0};
  for (int i = 1; i < dim; ++i) v[i] = u[i];
  const int k = (u[0] < weights_[0] || weights_[1] == 0.0) ? 0 : 1;
  v[0] = k == 0 ? u[0] / weights_[0] : (u[0] - weights_[0]) / weights_[1];
  v[0] = std::clamp(v[0], 0x1.0p-60, 1.0 - 0x1.0p-53);
  components_[k]->Generate(child, v, x, out);
}

double NullHypothesisFactor::LogTreeCorrection(int child, const double* const* x) const {
  // f = sum_k w_k f_k and q = sum_k w_k q_k with log q_k = l_k - c_k.
  double lf[2], lq[2];
  for (int k = 0; k < 2; ++k) {
    const double l =
        weights_[k] > 0.0 ? components_[k]->LogLikelihood(x) + std::log(weights_[k]) : kNegInf;
    lf[k] = l;
    lq[k] = l - components_[k]->LogTreeCorrection(child, x);
  }
  return LogSumExp(lf, 2) - LogSumExp(lq, 2);
}

bool NullHypothesisFactor::MapResidual(const double* const* x, double* r,
                                       double* const* jacobians) const {
  return map_cost_.Evaluate(x, r, jacobians);
}

std::string NullHypothesisFactor::FgFields() const {
  return "Observer " + keys()[0] + " Observed " + keys()[1] + " Weights " +
         FormatDouble(weights_raw_[0]) + " " + FormatDouble(weights_raw_[1]) + " Binary " +
         binary_type_ + " Observation " + FormatDoubles(z_) + " Sigma " + FormatDoubles(sigma_) +
         " NullSigmaScale " + FormatDouble(null_scale_);
}

std::vector<FactorClass> NullHypothesisFactor::FgClasses() {
  auto parse = [](const FgLine& line) -> FactorPtr {
    MixtureFields m = ParseMixture(line, true);
    return std::make_shared<NullHypothesisFactor>(m.observer, m.observed[0], m.weights[0],
                                                  m.weights[1], m.binary, m.z, m.sigma,
                                                  m.null_scale);
  };
  return {{"BinaryFactorWithNullHypo",
           parse,
           nullptr,
           {"Observer X0 Observed L0 Weights 0.8 0.2 Binary "
            "SE2R2RangeGaussianLikelihoodFactor Observation 4 Sigma 0.5 "
            "NullSigmaScale 10",
            "Observer X0 Observed X1 Weights 0.9 0.1 Binary "
            "SE2RelativeGaussianLikelihoodFactor Observation 2 0 0.5 Sigma 0.3 "
            "NullSigmaScale 5"}}};
}

// The members of the bases, instantiated here only (extern template in
// mixtures.h; problems/factors/factor_impl.h "Compile time").
template class FactorImpl<DataAssociationFactor>;
template class FactorImpl<NullHypothesisFactor>;

}  // namespace nsfg
