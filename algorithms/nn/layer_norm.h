// Layer normalization over the rows of each column, with learnable gain and bias:
// y = gain ⊙ (x - mean(x)) / sqrt(var(x) + eps) + bias (biased variance, eps inside the root,
// as trax's LayerNorm; trax's default eps is 1e-6).
#ifndef QWR_ALGORITHMS_NN_LAYER_NORM_H_
#define QWR_ALGORITHMS_NN_LAYER_NORM_H_

#include "algorithms/nn/tensor.h"

namespace qwr::nn {

template <typename T>
class LayerNorm {
 public:
  LayerNorm() = default;
  explicit LayerNorm(int dim, double eps = 1e-6);

  int dim() const { return static_cast<int>(gain_.size()); }
  double eps() const { return eps_; }
  // Gain 1, bias 0.
  void Init();

  // Normalizes every column; keeps the normalized input and inverse std for Backward.
  const Mat<T>& Forward(const ConstRef<T>& x);
  // Sets dgain, dbias; returns dx.
  const Mat<T>& Backward(const ConstRef<T>& dy);

  // Appends {gain, bias} to `out`.
  void AppendParams(ParamList<T>& out);
  void AppendParams(ConstParamList<T>& out) const;

  Vec<T>& gain() { return gain_; }
  Vec<T>& bias() { return bias_; }
  const Vec<T>& gain() const { return gain_; }
  const Vec<T>& bias() const { return bias_; }
  Vec<T>& mutable_dgain() { return dgain_; }
  Vec<T>& mutable_dbias() { return dbias_; }

 private:
  double eps_ = 1e-6;
  Vec<T> gain_, bias_, dgain_, dbias_;
  Mat<T> xhat_, y_, dx_;
  Eigen::Matrix<T, 1, Eigen::Dynamic> inv_std_;
};

}  // namespace qwr::nn

#endif  // QWR_ALGORITHMS_NN_LAYER_NORM_H_
