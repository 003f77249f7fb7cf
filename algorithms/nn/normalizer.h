// Running observation normalizer (trax's QWR setup): running mean and variance of the first
// `max_samples` observations (300,000 in the paper), then frozen;
//   normalized = (x - mean) / (sqrt(var) + eps),  eps = 1e-5, var the population variance.
// Statistics are kept in double with Welford's update; before the first sample mean = 0 and
// std = 1.
#ifndef QWR_ALGORITHMS_NN_NORMALIZER_H_
#define QWR_ALGORITHMS_NN_NORMALIZER_H_

#include <cstdint>
#include <span>
#include <vector>

#include "algorithms/nn/tensor.h"
#include "core/serialize.h"

namespace qwr::nn {

class RunningNormalizer {
 public:
  explicit RunningNormalizer(int dim = 0, int64_t max_samples = 300000, double eps = 1e-5);

  int dim() const { return static_cast<int>(mean_.size()); }
  int64_t count() const { return count_; }
  int64_t max_samples() const { return max_samples_; }
  bool frozen() const { return count_ >= max_samples_; }

  // Adds one observation (ignored once frozen).
  void Update(std::span<const double> obs);
  // Adds the columns of `batch` in order, up to the freeze.
  void Update(const Eigen::Ref<const Eigen::MatrixXd>& batch);

  // Current statistics.
  double mean(int i) const { return mean_[i]; }
  double std(int i) const;

  // out = (obs - mean) / (std + eps), one observation.
  template <typename T>
  void Normalize(std::span<const double> obs, std::span<T> out) const;
  // Column by column; `out` has the shape of `obs`.
  template <typename T>
  void Normalize(const Eigen::Ref<const Eigen::MatrixXd>& obs, Eigen::Ref<Mat<T>> out) const;

  // Exact state round trip (count, mean and squared-deviation sums, settings).
  void Save(core::Writer& out) const;
  void Load(core::Reader& in);

 private:
  int64_t max_samples_;
  double eps_;
  int64_t count_ = 0;
  std::vector<double> mean_, m2_;
};

}  // namespace qwr::nn

#endif  // QWR_ALGORITHMS_NN_NORMALIZER_H_
