// Batched action distributions; column b of every matrix is sample b. Sampling draws from
// core::Rng in double (column by column, row by row) so a seed gives the same actions
// everywhere.
#ifndef QWR_ALGORITHMS_NN_DISTRIBUTIONS_H_
#define QWR_ALGORITHMS_NN_DISTRIBUTIONS_H_

#include <vector>

#include "algorithms/nn/tensor.h"
#include "core/rng.h"

namespace qwr::nn {

// A diagonal Gaussian with per-sample mean (A × B) and a state-independent log-std (A): fixed
// (e.g. log 0.4, trax's QWR policy) or a learned parameter vector.
template <typename T>
struct DiagGaussian {
  // out = mean + exp(log_std) ⊙ ξ, ξ ~ N(0, 1) from rng.Normal().
  static void Sample(const ConstRef<T>& mean, const Vec<T>& log_std, core::Rng& rng,
                     Eigen::Ref<Mat<T>> out);
  // log N(a; mean, σ²) summed over dimensions: out is 1 × B.
  static void LogProb(const ConstRef<T>& mean, const Vec<T>& log_std, const ConstRef<T>& actions,
                      Eigen::Ref<Mat<T>> out);
  // Gradient of L = Σ_b weights_b log p_b (weights 1 × B):
  //   dmean (A × B) = weights_b (a - μ) / σ²,  dlog_std (A) = Σ_b weights_b ((a - μ)² / σ² - 1).
  static void LogProbGrad(const ConstRef<T>& mean, const Vec<T>& log_std,
                          const ConstRef<T>& actions, const ConstRef<T>& weights,
                          Eigen::Ref<Mat<T>> dmean, Eigen::Ref<Vec<T>> dlog_std);
  // Entropy per sample: Σ log_std + A/2 · (1 + log 2π).
  static double Entropy(const Vec<T>& log_std);
  // The mode: the mean.
  static void Mode(const ConstRef<T>& mean, Eigen::Ref<Mat<T>> out) { out = mean; }
};

// A categorical distribution from logits (K × B); actions are a 1 × B matrix of indices.
template <typename T>
struct Categorical {
  // Softmax of every column (computed stably, max subtracted).
  static void Probs(const ConstRef<T>& logits, Eigen::Ref<Mat<T>> out);
  // One index per column by core::Rng::Categorical on the double-precision softmax.
  static void Sample(const ConstRef<T>& logits, core::Rng& rng, Eigen::Ref<Mat<T>> out);
  // log softmax(logits)[a] per column: out is 1 × B.
  static void LogProb(const ConstRef<T>& logits, const ConstRef<T>& actions,
                      Eigen::Ref<Mat<T>> out);
  // Gradient of L = Σ_b weights_b log p_b: dlogits = weights_b (onehot(a_b) - softmax_b).
  static void LogProbGrad(const ConstRef<T>& logits, const ConstRef<T>& actions,
                          const ConstRef<T>& weights, Eigen::Ref<Mat<T>> dlogits);
  // -Σ p log p per column: out is 1 × B.
  static void Entropy(const ConstRef<T>& logits, Eigen::Ref<Mat<T>> out);
  // argmax per column (the first on ties): out is 1 × B.
  static void Mode(const ConstRef<T>& logits, Eigen::Ref<Mat<T>> out);
};

}  // namespace qwr::nn

#endif  // QWR_ALGORITHMS_NN_DISTRIBUTIONS_H_
