#include "algorithms/nn/normalizer.h"

#include <cmath>
#include <string>

#include "core/error.h"

namespace qwr::nn {

RunningNormalizer::RunningNormalizer(int dim, int64_t max_samples, double eps)
    : max_samples_(max_samples), eps_(eps), mean_(dim, 0.0), m2_(dim, 0.0) {}

void RunningNormalizer::Update(std::span<const double> obs) {
  if (static_cast<int>(obs.size()) != dim()) {
    throw core::RuntimeError("RunningNormalizer: observation of size " +
                             std::to_string(obs.size()) + " where " + std::to_string(dim()) +
                             " was expected");
  }
  if (frozen()) return;
  ++count_;
  const double inv = 1.0 / static_cast<double>(count_);
  for (int i = 0; i < dim(); ++i) {
    const double delta = obs[i] - mean_[i];
    mean_[i] += delta * inv;
    m2_[i] += delta * (obs[i] - mean_[i]);
  }
}

void RunningNormalizer::Update(const Eigen::Ref<const Eigen::MatrixXd>& batch) {
  for (Eigen::Index b = 0; b < batch.cols() && !frozen(); ++b) {
    Update(std::span<const double>(batch.col(b).data(), batch.rows()));
  }
}

double RunningNormalizer::std(int i) const {
  return count_ == 0 ? 1.0 : std::sqrt(m2_[i] / static_cast<double>(count_));
}

template <typename T>
void RunningNormalizer::Normalize(std::span<const double> obs, std::span<T> out) const {
  for (int i = 0; i < dim(); ++i) out[i] = static_cast<T>((obs[i] - mean_[i]) / (std(i) + eps_));
}

template <typename T>
void RunningNormalizer::Normalize(const Eigen::Ref<const Eigen::MatrixXd>& obs,
                                  Eigen::Ref<Mat<T>> out) const {
  for (int i = 0; i < dim(); ++i) {
    const double m = mean_[i], inv = 1.0 / (std(i) + eps_);
    for (Eigen::Index b = 0; b < obs.cols(); ++b) {
      out(i, b) = static_cast<T>((obs(i, b) - m) * inv);
    }
  }
}

void RunningNormalizer::Save(core::Writer& out) const {
  out.Tag("nn.normalizer");
  out.I64(max_samples_);
  out.F64(eps_);
  out.I64(count_);
  out.Vec(mean_);
  out.Vec(m2_);
}

void RunningNormalizer::Load(core::Reader& in) {
  in.Tag("nn.normalizer");
  max_samples_ = in.I64();
  eps_ = in.F64();
  count_ = in.I64();
  in.ArrayInto(std::span<double>(mean_));
  in.ArrayInto(std::span<double>(m2_));
}

template void RunningNormalizer::Normalize<float>(std::span<const double>, std::span<float>) const;
template void RunningNormalizer::Normalize<double>(std::span<const double>,
                                                   std::span<double>) const;
template void RunningNormalizer::Normalize<float>(const Eigen::Ref<const Eigen::MatrixXd>&,
                                                  Eigen::Ref<Mat<float>>) const;
template void RunningNormalizer::Normalize<double>(const Eigen::Ref<const Eigen::MatrixXd>&,
                                                   Eigen::Ref<Mat<double>>) const;

}  // namespace qwr::nn
