#include "algorithms/nn/distributions.h"

#include <cmath>
#include <numbers>
#include <string>

#include "core/error.h"

namespace qwr::nn {
namespace {

constexpr double kLog2Pi = 1.8378770664093453;  // log(2π)

template <typename T>
int IndexOf(T value, Eigen::Index k) {
  const long idx = std::lround(static_cast<double>(value));
  if (idx < 0 || idx >= k) {
    throw core::RuntimeError("Categorical: action " + std::to_string(idx) + " outside [0, " +
                             std::to_string(k) + ")");
  }
  return static_cast<int>(idx);
}

// log Σ exp(column), stably
template <typename T>
T LogSumExp(const Eigen::Ref<const Vec<T>>& logits) {
  const T mx = logits.maxCoeff();
  return mx + std::log((logits.array() - mx).exp().sum());
}

}  // namespace

template <typename T>
void DiagGaussian<T>::Sample(const ConstRef<T>& mean, const Vec<T>& log_std, core::Rng& rng,
                             Eigen::Ref<Mat<T>> out) {
  for (Eigen::Index b = 0; b < mean.cols(); ++b) {
    for (Eigen::Index i = 0; i < mean.rows(); ++i) {
      const double std = std::exp(static_cast<double>(log_std(i)));
      out(i, b) = static_cast<T>(static_cast<double>(mean(i, b)) + std * rng.Normal());
    }
  }
}

template <typename T>
void DiagGaussian<T>::LogProb(const ConstRef<T>& mean, const Vec<T>& log_std,
                              const ConstRef<T>& actions, Eigen::Ref<Mat<T>> out) {
  // a lazy expression: no temporary vector, so no allocation per call
  const auto inv_var = (T(-2) * log_std.array()).exp().matrix();
  const T constant = -log_std.sum() - T(0.5 * kLog2Pi * mean.rows());
  for (Eigen::Index b = 0; b < mean.cols(); ++b) {
    const T quad = ((actions.col(b) - mean.col(b)).array().square() * inv_var.array()).sum();
    out(0, b) = constant - T(0.5) * quad;
  }
}

template <typename T>
void DiagGaussian<T>::LogProbGrad(const ConstRef<T>& mean, const Vec<T>& log_std,
                                  const ConstRef<T>& actions, const ConstRef<T>& weights,
                                  Eigen::Ref<Mat<T>> dmean, Eigen::Ref<Vec<T>> dlog_std) {
  // a lazy expression: no temporary vector, so no allocation per call
  const auto inv_var = (T(-2) * log_std.array()).exp().matrix();
  dlog_std.setZero();
  for (Eigen::Index b = 0; b < mean.cols(); ++b) {
    const T w = weights(0, b);
    const auto diff = (actions.col(b) - mean.col(b)).array();
    dmean.col(b).array() = w * diff * inv_var.array();
    dlog_std.array() += w * (diff.square() * inv_var.array() - T(1));
  }
}

template <typename T>
double DiagGaussian<T>::Entropy(const Vec<T>& log_std) {
  return static_cast<double>(log_std.sum()) + 0.5 * log_std.size() * (1.0 + kLog2Pi);
}

template <typename T>
void Categorical<T>::Probs(const ConstRef<T>& logits, Eigen::Ref<Mat<T>> out) {
  for (Eigen::Index b = 0; b < logits.cols(); ++b) {
    const T mx = logits.col(b).maxCoeff();
    out.col(b).array() = (logits.col(b).array() - mx).exp();
    out.col(b) /= out.col(b).sum();
  }
}

template <typename T>
void Categorical<T>::Sample(const ConstRef<T>& logits, core::Rng& rng, Eigen::Ref<Mat<T>> out) {
  std::vector<double> probs(logits.rows());
  for (Eigen::Index b = 0; b < logits.cols(); ++b) {
    const double mx = static_cast<double>(logits.col(b).maxCoeff());
    for (Eigen::Index i = 0; i < logits.rows(); ++i) {
      probs[i] = std::exp(static_cast<double>(logits(i, b)) - mx);
    }
    out(0, b) = static_cast<T>(rng.Categorical(std::span<const double>(probs)));
  }
}

template <typename T>
void Categorical<T>::LogProb(const ConstRef<T>& logits, const ConstRef<T>& actions,
                             Eigen::Ref<Mat<T>> out) {
  for (Eigen::Index b = 0; b < logits.cols(); ++b) {
    const int a = IndexOf(actions(0, b), logits.rows());
    out(0, b) = logits(a, b) - LogSumExp<T>(logits.col(b));
  }
}

template <typename T>
void Categorical<T>::LogProbGrad(const ConstRef<T>& logits, const ConstRef<T>& actions,
                                 const ConstRef<T>& weights, Eigen::Ref<Mat<T>> dlogits) {
  Probs(logits, dlogits);
  for (Eigen::Index b = 0; b < logits.cols(); ++b) {
    const int a = IndexOf(actions(0, b), logits.rows());
    dlogits.col(b) *= -weights(0, b);
    dlogits(a, b) += weights(0, b);
  }
}

template <typename T>
void Categorical<T>::Entropy(const ConstRef<T>& logits, Eigen::Ref<Mat<T>> out) {
  for (Eigen::Index b = 0; b < logits.cols(); ++b) {
    const T lse = LogSumExp<T>(logits.col(b));
    const auto logp = logits.col(b).array() - lse;
    out(0, b) = -(logp.exp() * logp).sum();
  }
}

template <typename T>
void Categorical<T>::Mode(const ConstRef<T>& logits, Eigen::Ref<Mat<T>> out) {
  for (Eigen::Index b = 0; b < logits.cols(); ++b) {
    Eigen::Index best = 0;
    for (Eigen::Index i = 1; i < logits.rows(); ++i) {
      if (logits(i, b) > logits(best, b)) best = i;
    }
    out(0, b) = static_cast<T>(best);
  }
}

template struct DiagGaussian<float>;
template struct DiagGaussian<double>;
template struct Categorical<float>;
template struct Categorical<double>;

}  // namespace qwr::nn
