// Dense (fully connected) layer y = W x + b over a batch of columns, with preallocated
// output and input-gradient workspaces.
#ifndef QWR_ALGORITHMS_NN_DENSE_H_
#define QWR_ALGORITHMS_NN_DENSE_H_

#include "algorithms/nn/tensor.h"
#include "core/rng.h"

namespace qwr::nn {

// Weight initialization schemes; biases start at zero.
enum class InitScheme {
  kGlorotUniform,  // U(±sqrt(6 / (fan_in + fan_out))), trax's Dense default
  kHeUniform,      // U(±sqrt(6 / fan_in))
};

// Fills `values` (storage order) with U(-limit, limit) draws from `rng`.
template <typename T>
void FillUniform(Eigen::Ref<Mat<T>> values, double limit, core::Rng& rng);

template <typename T>
class Dense {
 public:
  Dense() = default;
  Dense(int in, int out);

  int in() const { return static_cast<int>(w_.cols()); }
  int out() const { return static_cast<int>(w_.rows()); }

  // Initializes W with `scheme` (fan_in = in, fan_out = out) and b with zeros.
  void Init(InitScheme scheme, core::Rng& rng);
  // Initializes W with U(-limit, limit) and b with zeros (e.g. the value head's ±1e-6).
  void InitUniform(double limit, core::Rng& rng);

  // y = W x + b for x of shape (in × batch); the result lives in this layer's workspace.
  const Mat<T>& Forward(const ConstRef<T>& x);
  // Sets dW = dy xᵀ and db = Σ_columns dy; returns dx = Wᵀ dy if need_dx (else an empty matrix).
  const Mat<T>& Backward(const ConstRef<T>& x, const ConstRef<T>& dy, bool need_dx = true);

  // Appends {W, b} to `out`; with include_bias false only W (b then stays at its value).
  void AppendParams(ParamList<T>& out, bool include_bias = true);
  void AppendParams(ConstParamList<T>& out, bool include_bias = true) const;

  Mat<T>& w() { return w_; }
  Vec<T>& b() { return b_; }
  const Mat<T>& w() const { return w_; }
  const Vec<T>& b() const { return b_; }
  const Mat<T>& dw() const { return dw_; }
  const Vec<T>& db() const { return db_; }
  Mat<T>& mutable_dw() { return dw_; }
  Vec<T>& mutable_db() { return db_; }
  const Mat<T>& output() const { return y_; }

 private:
  Mat<T> w_, dw_;
  Vec<T> b_, db_;
  Mat<T> y_, dx_;
};

}  // namespace qwr::nn

#endif  // QWR_ALGORITHMS_NN_DENSE_H_
