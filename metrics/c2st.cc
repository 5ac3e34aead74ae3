#include "metrics/c2st.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

#include "metrics/distances.h"
#include "problems/core.h"
#include "problems/random.h"

namespace nsfg {
namespace {

// Random permutation of 0..n-1 (Fisher-Yates).
std::vector<int> Permutation(int n, Rng* rng) {
  std::vector<int> p(n);
  std::iota(p.begin(), p.end(), 0);
  for (int i = n - 1; i > 0; --i)
    std::swap(p[i], p[rng->UniformInt(static_cast<std::uint64_t>(i + 1))]);
  return p;
}

// `n` rows of `m` without replacement, as columns (features x samples).
Eigen::MatrixXd SubsampleAsColumns(const Eigen::MatrixXd& m, int n,
                                   std::uint64_t seed, std::uint64_t stream) {
  Rng rng(seed, stream);
  const std::vector<int> p = Permutation(static_cast<int>(m.rows()), &rng);
  Eigen::MatrixXd out(m.cols(), n);
  for (int i = 0; i < n; ++i) out.col(i) = m.row(p[i]).transpose();
  return out;
}

// The MLP d -> w -> w -> 1 (ReLU, ReLU, logistic). Parameters in the order
// W1, b1, W2, b2, W3, b3; biases are column vectors.
struct Mlp {
  std::array<Eigen::MatrixXd, 6> p;

  Mlp(int d, int w, Rng* rng) {
    const std::array<std::pair<int, int>, 3> shapes = {
        std::pair{w, d}, std::pair{w, w}, std::pair{1, w}};
    for (int l = 0; l < 3; ++l) {
      const auto [out, in] = shapes[l];
      // sklearn's Glorot-uniform: factor 6 for ReLU layers, 2 for the
      // logistic output; biases drawn from the same range.
      const double bound = std::sqrt((l == 2 ? 2.0 : 6.0) / (in + out));
      p[2 * l].resize(out, in);
      p[2 * l + 1].resize(out, 1);
      for (Eigen::MatrixXd* m : {&p[2 * l], &p[2 * l + 1]})
        for (Eigen::Index k = 0; k < m->size(); ++k)
          m->data()[k] = rng->Uniform(-bound, bound);
    }
  }

  // Logits z (1 x B) of the columns of x, keeping the pre-activations.
  Eigen::RowVectorXd Forward(const Eigen::MatrixXd& x, Eigen::MatrixXd* z1,
                             Eigen::MatrixXd* h1, Eigen::MatrixXd* z2,
                             Eigen::MatrixXd* h2) const {
    z1->noalias() = p[0] * x;
    z1->colwise() += p[1].col(0);
    *h1 = z1->cwiseMax(0.0);
    z2->noalias() = p[2] * *h1;
    z2->colwise() += p[3].col(0);
    *h2 = z2->cwiseMax(0.0);
    Eigen::RowVectorXd z = p[4] * *h2;
    z.array() += p[5](0, 0);
    return z;
  }
};

// sklearn's Adam: lr_t = lr sqrt(1 - b2^t) / (1 - b1^t),
// theta -= lr_t m / (sqrt(v) + eps).
class Adam {
 public:
  Adam(const Mlp& net, double learning_rate) : learning_rate_(learning_rate) {
    for (int k = 0; k < 6; ++k) {
      m_[k] = Eigen::MatrixXd::Zero(net.p[k].rows(), net.p[k].cols());
      v_[k] = m_[k];
    }
  }
  void Step(const std::array<Eigen::MatrixXd, 6>& grad, Mlp* net) {
    constexpr double kBeta1 = 0.9, kBeta2 = 0.999, kEpsilon = 1e-8;
    ++t_;
    const double lr = learning_rate_ * std::sqrt(1.0 - std::pow(kBeta2, t_)) /
                      (1.0 - std::pow(kBeta1, t_));
    for (int k = 0; k < 6; ++k) {
      m_[k] = kBeta1 * m_[k] + (1.0 - kBeta1) * grad[k];
      v_[k] = kBeta2 * v_[k] + (1.0 - kBeta2) * grad[k].cwiseAbs2();
      net->p[k].array() -=
          lr * m_[k].array() / (v_[k].array().sqrt() + kEpsilon);
    }
  }

 private:
  double learning_rate_;
  std::array<Eigen::MatrixXd, 6> m_, v_;
  int t_ = 0;
};

// log(1 + e^z) without overflow.
double Softplus(double z) {
  return z > 0.0 ? z + std::log1p(std::exp(-z)) : std::log1p(std::exp(z));
}

// Trains a fresh MLP on (x, y) and returns it; *epochs = epochs run.
Mlp Train(const Eigen::MatrixXd& x, const Eigen::VectorXd& y, int width,
          const C2stOptions& o, Rng* rng, int* epochs) {
  const int n = static_cast<int>(x.cols());
  const int d = static_cast<int>(x.rows());
  Mlp net(d, width, rng);
  Adam adam(net, o.learning_rate);
  const int batch = std::min(o.batch_size, n);
  Eigen::MatrixXd xb, z1, h1, z2, h2, dz2, dz1;
  std::array<Eigen::MatrixXd, 6> grad;
  double best_loss = std::numeric_limits<double>::infinity();
  int no_improvement = 0;
  *epochs = 0;
  for (int epoch = 0; epoch < o.max_epochs; ++epoch) {
    ++*epochs;
    const std::vector<int> order = Permutation(n, rng);
    double epoch_loss = 0.0;
    for (int start = 0; start < n; start += batch) {
      const int b = std::min(batch, n - start);
      xb.resize(d, b);
      Eigen::RowVectorXd yb(b);
      for (int i = 0; i < b; ++i) {
        xb.col(i) = x.col(order[start + i]);
        yb[i] = y[order[start + i]];
      }
      const Eigen::RowVectorXd z = net.Forward(xb, &z1, &h1, &z2, &h2);
      // Log-loss softplus(z) - y z, its gradient (sigmoid(z) - y) / b.
      Eigen::RowVectorXd dz(b);
      double loss = 0.0;
      for (int i = 0; i < b; ++i) {
        loss += Softplus(z[i]) - yb[i] * z[i];
        dz[i] = (1.0 / (1.0 + std::exp(-z[i])) - yb[i]) / b;
      }
      double penalty = 0.0;
      for (int k = 0; k < 6; k += 2) penalty += net.p[k].squaredNorm();
      epoch_loss += loss + 0.5 * o.l2_penalty * penalty;  // sklearn: per batch
      const double decay = o.l2_penalty / b;
      grad[4].noalias() = dz * h2.transpose();
      grad[4] += decay * net.p[4];
      grad[5].setConstant(1, 1, dz.sum());
      dz2.noalias() = net.p[4].transpose() * dz;
      dz2.array() *= (z2.array() > 0.0).cast<double>();
      grad[2].noalias() = dz2 * h1.transpose();
      grad[2] += decay * net.p[2];
      grad[3] = dz2.rowwise().sum();
      dz1.noalias() = net.p[2].transpose() * dz2;
      dz1.array() *= (z1.array() > 0.0).cast<double>();
      grad[0].noalias() = dz1 * xb.transpose();
      grad[0] += decay * net.p[0];
      grad[1] = dz1.rowwise().sum();
      adam.Step(grad, &net);
    }
    epoch_loss /= n;
    NSFG_CHECK(std::isfinite(epoch_loss)) << "C2ST: training loss is not finite";
    // sklearn's _update_no_improvement_count (training loss).
    if (epoch_loss > best_loss - o.tolerance) {
      ++no_improvement;
    } else {
      no_improvement = 0;
    }
    best_loss = std::min(best_loss, epoch_loss);
    if (no_improvement > o.patience) break;
  }
  return net;
}

}  // namespace

void C2stOptions::Validate() const {
  if (folds < 2) throw std::invalid_argument("C2stOptions::folds must be >= 2");
  if (max_samples_per_class < folds)
    throw std::invalid_argument(
        "C2stOptions::max_samples_per_class must be >= folds");
  if (hidden_width_factor < 1)
    throw std::invalid_argument(
        "C2stOptions::hidden_width_factor must be >= 1");
  if (max_epochs < 1)
    throw std::invalid_argument("C2stOptions::max_epochs must be >= 1");
  if (patience < 0)
    throw std::invalid_argument("C2stOptions::patience must be >= 0");
  if (!(tolerance >= 0.0))
    throw std::invalid_argument("C2stOptions::tolerance must be >= 0");
  if (!(learning_rate > 0.0) || !std::isfinite(learning_rate))
    throw std::invalid_argument(
        "C2stOptions::learning_rate must be finite and > 0");
  if (!(l2_penalty >= 0.0) || !std::isfinite(l2_penalty))
    throw std::invalid_argument(
        "C2stOptions::l2_penalty must be finite and >= 0");
  if (batch_size < 1)
    throw std::invalid_argument("C2stOptions::batch_size must be >= 1");
}

C2stResult C2st(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b,
                const Layout& layout, const C2stOptions& options) {
  options.Validate();
  for (const auto& [m, what] : {std::pair{&a, "candidate"}, {&b, "reference"}}) {
    if (m->cols() != layout.dimension())
      throw InputError(std::string("C2ST: the ") + what + " has " +
                       std::to_string(m->cols()) + " columns, the layout has " +
                       std::to_string(layout.dimension()));
    NSFG_CHECK(m->allFinite()) << "C2ST: the " << what
                               << " contains non-finite values";
  }
  const int n = static_cast<int>(
      std::min<Eigen::Index>({a.rows(), b.rows(),
                              static_cast<Eigen::Index>(
                                  options.max_samples_per_class)}));
  if (n < options.folds)
    throw InputError("C2ST needs at least " + std::to_string(options.folds) +
                     " samples in each set, got " + std::to_string(n));
  const Eigen::MatrixXd xa =
      SubsampleAsColumns(EmbedCircular(a, layout, 1.0), n, options.seed, 21);
  const Eigen::MatrixXd xb =
      SubsampleAsColumns(EmbedCircular(b, layout, 1.0), n, options.seed, 22);
  const int d = static_cast<int>(xa.rows());

  // z-score by the reference (sbibm); sample standard deviation.
  const Eigen::VectorXd mean = xb.rowwise().mean();
  Eigen::VectorXd scale(d);
  for (int k = 0; k < d; ++k) {
    const double sd = std::sqrt((xb.row(k).array() - mean[k]).square().sum() /
                                std::max(1, n - 1));
    scale[k] = sd > 1e-12 * (1.0 + std::abs(mean[k])) ? 1.0 / sd : 1.0;
  }
  Eigen::MatrixXd x(d, 2 * n);
  x.leftCols(n) = (xa.colwise() - mean).array().colwise() * scale.array();
  x.rightCols(n) = (xb.colwise() - mean).array().colwise() * scale.array();
  Eigen::VectorXd y(2 * n);
  y.head(n).setOnes();  // candidate = class 1
  y.tail(n).setZero();

  // Stratified folds: each class shuffled and dealt round-robin.
  std::vector<int> fold(2 * n);
  Rng fold_rng(options.seed, 23);
  for (int c = 0; c < 2; ++c) {
    const std::vector<int> p = Permutation(n, &fold_rng);
    for (int i = 0; i < n; ++i) fold[c * n + p[i]] = i % options.folds;
  }

  C2stResult result;
  result.samples_per_class = n;
  result.num_features = d;
  result.hidden_width = options.hidden_width_factor * d;
  result.binomial_sd = std::sqrt(0.25 / (2.0 * n));
  double total_epochs = 0.0;
  for (int f = 0; f < options.folds; ++f) {
    std::vector<int> train, test;
    for (int i = 0; i < 2 * n; ++i) (fold[i] == f ? test : train).push_back(i);
    Eigen::MatrixXd x_train(d, train.size()), x_test(d, test.size());
    Eigen::VectorXd y_train(train.size());
    for (std::size_t i = 0; i < train.size(); ++i) {
      x_train.col(i) = x.col(train[i]);
      y_train[i] = y[train[i]];
    }
    for (std::size_t i = 0; i < test.size(); ++i) x_test.col(i) = x.col(test[i]);
    Rng rng(options.seed, 30 + static_cast<std::uint64_t>(f));
    int epochs = 0;
    const Mlp net = Train(x_train, y_train, result.hidden_width, options, &rng, &epochs);
    total_epochs += epochs;
    Eigen::MatrixXd z1, h1, z2, h2;
    const Eigen::RowVectorXd z = net.Forward(x_test, &z1, &h1, &z2, &h2);
    int correct = 0;
    for (std::size_t i = 0; i < test.size(); ++i)
      correct += (z[i] > 0.0) == (y[test[i]] > 0.5);
    result.fold_accuracies.push_back(static_cast<double>(correct) / test.size());
  }
  // sbibm averages the folds' scores; the folds are (nearly) equal in size.
  result.accuracy = std::accumulate(result.fold_accuracies.begin(),
                                    result.fold_accuracies.end(), 0.0) /
                    options.folds;
  result.mean_epochs = total_epochs / options.folds;
  return result;
}

}  // namespace nsfg
