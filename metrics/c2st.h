// Classifier two-sample test (C2ST) between a candidate sample A and a
// reference sample B over the same Layout, as in sbibm (Lueckmann et al.,
// "Benchmarking Simulation-Based Inference", AISTATS 2021, sbibm/metrics/
// c2st.py; Lopez-Paz & Oquab, "Revisiting Classifier Two-Sample Tests",
// ICLR 2017): a classifier is trained to tell A's rows from B's, and its
// held-out accuracy is reported. 0.5 = indistinguishable, 1.0 = perfectly
// separable. It is a lower bound on the Bayes accuracy of telling the two
// distributions apart (up to noise), so an under-trained classifier errs
// towards 0.5.
//
// Procedure (sbibm's, with the differences noted):
//  1. Circular coordinates are embedded as (cos theta, sin theta)
//     (`EmbedCircular`, scale 1), so D columns with C angles give D + C
//     features and the cut at +-pi plays no role.
//  2. Balanced classes: each set is subsampled without replacement (seeded)
//     to n = min(|A|, |B|, max_samples_per_class) rows. (sbibm assumes equal
//     sizes.)
//  3. Both sets are z-scored by the reference's per-feature mean and
//     standard deviation (sbibm z-scores by its first argument, the
//     reference); a constant reference feature keeps scale 1.
//  4. Stratified K-fold cross-validation (default 5): every class is
//     shuffled and dealt round-robin into K folds, so each row is tested
//     exactly once. (sbibm: unstratified shuffled KFold.)
//  5. Classifier: sklearn's MLPClassifier re-implemented with Eigen (float
//     arithmetic): two ReLU hidden layers of width 10 * d_features, one
//     logistic output, log-loss + L2 penalty alpha/2 |W|^2 / batch,
//     Glorot-uniform initialisation, Adam (lr 1e-3, betas 0.9/0.999, eps
//     1e-8), minibatches of min(200, n_train), reshuffled each epoch.
//     Stopping differs from sbibm's setting (early_stopping = False,
//     max_iter = 1000, which trains on the training loss for hundreds of
//     epochs): by default sklearn's early_stopping = True rule, i.e. 10 % of
//     each training fold is held out for validation and training stops
//     after 11 epochs without a validation-accuracy gain of 1e-4, keeping
//     the best network (~20 epochs for indistinguishable sets). This cuts
//     the cost ~10x; a less trained classifier can only err towards 0.5.
//  Everything is deterministic from `seed`: nsfg::Rng streams, no threads.
//
// Cost: O(K * epochs * n * (d w + w^2)) with w = 10 d features. Measured
// (Release build, `C2st.FourteenDimensionalSameDistribution`, one thread):
// two sets of the 14-D range-only layout (18 features, w = 180), same
// distribution: 0.87 s CPU with the default 1000 rows per class (~19
// epochs per fold), 1.7 s CPU with 2000 (wall time 1.8 s / 3.4 s on the
// shared 2-core machine at load ~6). Small problems (d <= 5) take
// 0.05-0.25 s.
//
// Noise floor: with n rows per class every row is tested once, so under the
// null the mean accuracy has binomial standard deviation
// sqrt(0.25 / (2 n)) (`C2stResult::binomial_sd`; 0.011 for n = 1000). The
// metric's floor for a given reference is C2ST between two halves of the
// reference (`NoiseFloor` in distances.h), which has half the rows.
//
// Duplicate rows. Resampled weighted sets (nested sampling) repeat rows; a
// held-out row whose twin is in the training folds is recognised, which
// biases the accuracy up when the twin has the same label (duplicates
// within a set) and down when it has the other label (rows shared by both
// sets: the reference against itself scores below 0.5). The noise floor is
// computed from rows with the same duplication, so read the accuracy
// against it rather than against 0.5.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "problems/values.h"

namespace nsfg {

struct C2stOptions {
  // Seed of subsampling, fold assignment, initialisation and minibatches.
  std::uint64_t seed = 0;
  // Number of cross-validation folds (sbibm: 5).
  int folds = 5;
  // Each set is subsampled to at most this many rows (the classes are
  // balanced to the smaller set anyway). Cost grows linearly in it.
  int max_samples_per_class = 1000;
  // Hidden layer width = hidden_width_factor * (number of features)
  // (sbibm: 10).
  int hidden_width_factor = 10;
  // If > 0, the hidden width is at most this (the cost grows with the
  // square of the width: a 95-D Plaza1 step has ~130 features, i.e. width
  // 1300 uncapped). 0 = sbibm's uncapped 10 x features. A narrower
  // network learns more slowly within `patience`, so a cap can only bias
  // the accuracy towards 0.5.
  int max_hidden_width = 0;
  // Epoch cap (sklearn max_iter; sbibm: 1000). Training normally stops
  // earlier through `patience`.
  int max_epochs = 200;
  // Early stopping (sklearn early_stopping = True, validation_fraction =
  // 0.1): this fraction of each training fold (stratified) is held out and
  // training stops after `patience` + 1 epochs without a validation
  // accuracy gain of at least `tolerance`, keeping the best network. 0
  // selects sklearn's default rule on the training loss instead (sbibm),
  // which typically runs to max_epochs and costs ~10x more.
  double validation_fraction = 0.1;
  // sklearn n_iter_no_change = 10, tol = 1e-4.
  int patience = 10;
  double tolerance = 1e-4;
  // Adam step size (sklearn learning_rate_init).
  double learning_rate = 1e-3;
  // L2 penalty (sklearn alpha).
  double l2_penalty = 1e-4;
  // Minibatch size cap (sklearn: min(200, n_train)).
  int batch_size = 200;

  // Throws std::invalid_argument naming the field.
  void Validate() const;
};

struct C2stResult {
  // Mean held-out accuracy over the folds, in [0, 1]; 0.5 = indistinguishable.
  double accuracy = 0.5;
  // Held-out accuracy of every fold.
  std::vector<double> fold_accuracies;
  // Rows per class actually used (after balancing and subsampling).
  int samples_per_class = 0;
  // Feature count after the circular embedding, and the hidden width.
  int num_features = 0;
  int hidden_width = 0;
  // Mean number of training epochs per fold.
  double mean_epochs = 0.0;
  // sqrt(0.25 / (2 samples_per_class)): sd of `accuracy` under the null.
  double binomial_sd = 0.0;
};

// C2ST of candidate `a` against reference `b` (N x layout.dimension(),
// equal-weight rows; resample weighted sets first). Needs at least `folds`
// rows in each set; throws InputError otherwise or on a column count that
// does not match the layout, NSFG_CHECK on non-finite entries.
C2stResult C2st(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, const Layout& layout,
                const C2stOptions& options = {});

}  // namespace nsfg
