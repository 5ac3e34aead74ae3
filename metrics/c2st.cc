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
    std::swap(p[i], p[rng->UniformInt(static_cast<std::uint64_t>(i) + 1)]);
  return p;
}

// `n` rows of `m` without replacement, as columns (features x samples).
Eigen::MatrixXd SubsampleAsColumns(const Eigen::MatrixXd& m, int n, std::uint64_t seed,
                                   std::uint64_t stream) {
  Rng rng(seed, stream);
  const std::vector<int> p = Permutation(static_cast<int>(m.rows()), &rng);
  Eigen::MatrixXd out(m.cols(), n);
  for (int i = 0; i < n; ++i) out.col(i) = m.row(p[i]).transpose();
  return out;
}

// The MLP d -> w -> w -> 1 (ReLU, ReLU, logistic). Parameters in the order
// W1, b1, W2, b2, W3, b3; biases are column vectors.
using MatrixF = Eigen::MatrixXf;
using RowVectorF = Eigen::RowVectorXf;

struct Mlp {
  std::array<MatrixF, 6> p;

  Mlp(int d, int w, Rng* rng) {
    const std::array<std::pair<int, int>, 3> shapes = {std::pair{w, d}, std::pair{w, w},
                                                       std::pair{1, w}};
    for (int l = 0; l < 3; ++l) {
      const auto [out, in] = shapes[l];
      // sklearn's Glorot-uniform: factor 6 for ReLU layers, 2 for the
      // logistic output; biases drawn from the same range.
      const double bound = std::sqrt((l == 2 ? 2.0 : 6.0) / (in + out));
      p[2 * l].resize(out, in);
      p[2 * l + 1].resize(out, 1);
      for (MatrixF* m : {&p[2 * l], &p[2 * l + 1]})
        for (Eigen::Index k = 0; k < m->size(); ++k)
          m->data()[k] = static_cast<float>(rng->Uniform(-bound, bound));
    }
  }

  // Logits z (1 x B) of the columns of x, keeping the pre-activations.
  RowVectorF Forward(const MatrixF& x, MatrixF* z1, MatrixF* h1, MatrixF* z2, MatrixF* h2) const {
    z1->noalias() = p[0] * x;
    z1->colwise() += p[1].col(0);
    *h1 = z1->cwiseMax(0.0f);
    z2->noalias() = p[2] * *h1;
    z2->colwise() += p[3].col(0);
    *h2 = z2->cwiseMax(0.0f);
    RowVectorF z = p[4] * *h2;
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
      m_[k] = MatrixF::Zero(net.p[k].rows(), net.p[k].cols());
      v_[k] = m_[k];
    }
  }
  void Step(const std::array<MatrixF, 6>& grad, Mlp* net) {
    constexpr float kBeta1 = 0.9f, kBeta2 = 0.999f, kEpsilon = 1e-8f;
    ++t_;
    const float lr = static_cast<float>(learning_rate_ * std::sqrt(1.0 - std::pow(0.999, t_)) /
                                        (1.0 - std::pow(0.9, t_)));
    for (int k = 0; k < 6; ++k) {
      m_[k] = kBeta1 * m_[k] + (1.0f - kBeta1) * grad[k];
      v_[k] = kBeta2 * v_[k] + (1.0f - kBeta2) * grad[k].cwiseAbs2();
      net->p[k].array() -= lr * m_[k].array() / (v_[k].array().sqrt() + kEpsilon);
    }
  }

 private:
  double learning_rate_;
  std::array<MatrixF, 6> m_, v_;
  int t_ = 0;
};

// log(1 + e^z) without overflow.
double Softplus(double z) {
  return z > 0.0 ? z + std::log1p(std::exp(-z)) : std::log1p(std::exp(z));
}

// Number of columns of x classified correctly (logit > 0 <=> label 1).
int CountCorrect(const Mlp& net, const MatrixF& x, const Eigen::VectorXf& y) {
  MatrixF z1, h1, z2, h2;
  const RowVectorF z = net.Forward(x, &z1, &h1, &z2, &h2);
  int correct = 0;
  for (Eigen::Index i = 0; i < x.cols(); ++i) correct += (z[i] > 0.0f) == (y[i] > 0.5f);
  return correct;
}

// Trains a fresh MLP on (x, y) and returns it; *epochs = epochs run.
Mlp Train(const MatrixF& x_all, const Eigen::VectorXf& y_all, int width, const C2stOptions& o,
          Rng* rng, int* epochs) {
  const int d = static_cast<int>(x_all.rows());
  // sklearn early_stopping: a stratified validation split of the training
  // rows, never trained on.
  MatrixF x = x_all, x_val;
  Eigen::VectorXf y = y_all, y_val;
  if (o.validation_fraction > 0.0) {
    const int total = static_cast<int>(x_all.cols());
    const std::vector<int> p = Permutation(total, rng);
    int want[2] = {0, 0};
    for (int c = 0; c < 2; ++c) {
      const int count = static_cast<int>((y_all.array() == static_cast<float>(c)).count());
      want[c] = std::max(1, static_cast<int>(std::lround(o.validation_fraction * count)));
    }
    std::vector<int> train, val;
    for (int i : p) {
      const int c = y_all[i] > 0.5f;
      (want[c] > 0 ? (--want[c], val) : train).push_back(i);
    }
    x.resize(d, train.size());
    y.resize(train.size());
    x_val.resize(d, val.size());
    y_val.resize(val.size());
    for (std::size_t i = 0; i < train.size(); ++i) {
      x.col(i) = x_all.col(train[i]);
      y[i] = y_all[train[i]];
    }
    for (std::size_t i = 0; i < val.size(); ++i) {
      x_val.col(i) = x_all.col(val[i]);
      y_val[i] = y_all[val[i]];
    }
  }
  const int n = static_cast<int>(x.cols());
  Mlp net(d, width, rng);
  Mlp best_net = net;
  Adam adam(net, o.learning_rate);
  const int batch = std::min(o.batch_size, n);
  MatrixF xb, z1, h1, z2, h2, dz2, dz1;
  std::array<MatrixF, 6> grad;
  double best = std::numeric_limits<double>::infinity();  // loss, or -accuracy
  int no_improvement = 0;
  *epochs = 0;
  for (int epoch = 0; epoch < o.max_epochs; ++epoch) {
    ++*epochs;
    const std::vector<int> order = Permutation(n, rng);
    double epoch_loss = 0.0;
    for (int start = 0; start < n; start += batch) {
      const int b = std::min(batch, n - start);
      xb.resize(d, b);
      RowVectorF yb(b);
      for (int i = 0; i < b; ++i) {
        xb.col(i) = x.col(order[start + i]);
        yb[i] = y[order[start + i]];
      }
      const RowVectorF z = net.Forward(xb, &z1, &h1, &z2, &h2);
      // Log-loss softplus(z) - y z, its gradient (sigmoid(z) - y) / b.
      RowVectorF dz(b);
      double loss = 0.0;
      for (int i = 0; i < b; ++i) {
        loss += Softplus(z[i]) - yb[i] * z[i];
        dz[i] = (1.0f / (1.0f + std::exp(-z[i])) - yb[i]) / b;
      }
      double penalty = 0.0;
      for (int k = 0; k < 6; k += 2) penalty += net.p[k].squaredNorm();
      epoch_loss += loss + 0.5 * o.l2_penalty * penalty;  // sklearn: per batch
      const float decay = static_cast<float>(o.l2_penalty / b);
      grad[4].noalias() = dz * h2.transpose();
      grad[4] += decay * net.p[4];
      grad[5].setConstant(1, 1, dz.sum());
      dz2.noalias() = net.p[4].transpose() * dz;
      dz2.array() *= (z2.array() > 0.0f).cast<float>();
      grad[2].noalias() = dz2 * h1.transpose();
      grad[2] += decay * net.p[2];
      grad[3] = dz2.rowwise().sum();
      dz1.noalias() = net.p[2].transpose() * dz2;
      dz1.array() *= (z1.array() > 0.0f).cast<float>();
      grad[0].noalias() = dz1 * xb.transpose();
      grad[0] += decay * net.p[0];
      grad[1] = dz1.rowwise().sum();
      adam.Step(grad, &net);
    }
    epoch_loss /= n;
    NSFG_CHECK(std::isfinite(epoch_loss)) << "C2ST: training loss is not finite";
    // sklearn's _update_no_improvement_count: validation accuracy with
    // early stopping (keeping the best network), else training loss.
    const double score = o.validation_fraction > 0.0
                             ? -static_cast<double>(CountCorrect(net, x_val, y_val)) / x_val.cols()
                             : epoch_loss;
    if (score > best - o.tolerance) {
      ++no_improvement;
    } else {
      no_improvement = 0;
    }
    if (score < best) {
      best = score;
      if (o.validation_fraction > 0.0) best_net = net;
    }
    if (no_improvement > o.patience) break;
  }
  return o.validation_fraction > 0.0 ? best_net : net;
}

}  // namespace

void C2stOptions::Validate() const {
  if (folds < 2) throw std::invalid_argument("C2stOptions::folds must be >= 2");
  if (max_samples_per_class < folds)
    throw std::invalid_argument("C2stOptions::max_samples_per_class must be >= folds");
  if (hidden_width_factor < 1)
    throw std::invalid_argument("C2stOptions::hidden_width_factor must be >= 1");
  if (max_hidden_width < 0)
    throw std::invalid_argument("C2stOptions::max_hidden_width must be >= 0");
  if (max_epochs < 1) throw std::invalid_argument("C2stOptions::max_epochs must be >= 1");
  if (patience < 0) throw std::invalid_argument("C2stOptions::patience must be >= 0");
  if (!(validation_fraction >= 0.0 && validation_fraction < 0.5))
    throw std::invalid_argument("C2stOptions::validation_fraction must be in [0, 0.5)");
  if (!(tolerance >= 0.0)) throw std::invalid_argument("C2stOptions::tolerance must be >= 0");
  if (!(learning_rate > 0.0) || !std::isfinite(learning_rate))
    throw std::invalid_argument("C2stOptions::learning_rate must be finite and > 0");
  if (!(l2_penalty >= 0.0) || !std::isfinite(l2_penalty))
    throw std::invalid_argument("C2stOptions::l2_penalty must be finite and >= 0");
  if (batch_size < 1) throw std::invalid_argument("C2stOptions::batch_size must be >= 1");
}

C2stResult C2st(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, const Layout& layout,
                const C2stOptions& options) {
  options.Validate();
  for (const auto& [m, what] : {std::pair{&a, "candidate"}, {&b, "reference"}}) {
    if (m->cols() != layout.dimension())
      throw InputError(std::string("C2ST: the ") + what + " has " + std::to_string(m->cols()) +
                       " columns, the layout has " + std::to_string(layout.dimension()));
    NSFG_CHECK(m->allFinite()) << "C2ST: the " << what << " contains non-finite values";
  }
  const int n = static_cast<int>(std::min<Eigen::Index>(
      {a.rows(), b.rows(), static_cast<Eigen::Index>(options.max_samples_per_class)}));
  if (n < options.folds)
    throw InputError("C2ST needs at least " + std::to_string(options.folds) +
                     " samples in each set, got " + std::to_string(n));
  const Eigen::MatrixXd xa = SubsampleAsColumns(EmbedCircular(a, layout, 1.0), n, options.seed, 21);
  const Eigen::MatrixXd xb = SubsampleAsColumns(EmbedCircular(b, layout, 1.0), n, options.seed, 22);
  const int d = static_cast<int>(xa.rows());

  // z-score by the reference (sbibm); sample standard deviation.
  const Eigen::VectorXd mean = xb.rowwise().mean();
  Eigen::VectorXd scale(d);
  for (int k = 0; k < d; ++k) {
    const double sd = std::sqrt((xb.row(k).array() - mean[k]).square().sum() / std::max(1, n - 1));
    scale[k] = sd > 1e-12 * (1.0 + std::abs(mean[k])) ? 1.0 / sd : 1.0;
  }
  MatrixF x(d, 2 * n);
  x.leftCols(n) = ((xa.colwise() - mean).array().colwise() * scale.array()).matrix().cast<float>();
  x.rightCols(n) = ((xb.colwise() - mean).array().colwise() * scale.array()).matrix().cast<float>();
  Eigen::VectorXf y(2 * n);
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
  if (options.max_hidden_width > 0)
    result.hidden_width = std::min(result.hidden_width, options.max_hidden_width);
  result.binomial_sd = std::sqrt(0.25 / (2.0 * n));
  double total_epochs = 0.0;
  for (int f = 0; f < options.folds; ++f) {
    std::vector<int> train, test;
    for (int i = 0; i < 2 * n; ++i) (fold[i] == f ? test : train).push_back(i);
    MatrixF x_train(d, train.size()), x_test(d, test.size());
    Eigen::VectorXf y_train(train.size()), y_test(test.size());
    for (std::size_t i = 0; i < train.size(); ++i) {
      x_train.col(i) = x.col(train[i]);
      y_train[i] = y[train[i]];
    }
    for (std::size_t i = 0; i < test.size(); ++i) {
      x_test.col(i) = x.col(test[i]);
      y_test[i] = y[test[i]];
    }
    Rng rng(options.seed, 30 + static_cast<std::uint64_t>(f));
    int epochs = 0;
    const Mlp net = Train(x_train, y_train, result.hidden_width, options, &rng, &epochs);
    total_epochs += epochs;
    result.fold_accuracies.push_back(static_cast<double>(CountCorrect(net, x_test, y_test)) /
                                     test.size());
  }
  // sbibm averages the folds' scores; the folds are (nearly) equal in size.
  result.accuracy =
      std::accumulate(result.fold_accuracies.begin(), result.fold_accuracies.end(), 0.0) /
      options.folds;
  result.mean_epochs = total_epochs / options.folds;
  return result;
}

}  // namespace nsfg
