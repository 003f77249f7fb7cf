// Elementwise activations (ReLU, tanh) with preallocated workspaces. Backward uses the layer's
// own output: relu'(x) = [y > 0], tanh'(x) = 1 - y².
#ifndef QWR_ALGORITHMS_NN_ACTIVATION_H_
#define QWR_ALGORITHMS_NN_ACTIVATION_H_

#include <string_view>

#include "algorithms/nn/tensor.h"

namespace qwr::nn {

enum class ActivationKind { kIdentity, kRelu, kTanh };

// "identity", "relu" or "tanh".
std::string_view ActivationName(ActivationKind kind);

template <typename T>
class Activation {
 public:
  explicit Activation(ActivationKind kind = ActivationKind::kRelu) : kind_(kind) {}

  ActivationKind kind() const { return kind_; }
  // y = f(x), kept for Backward.
  const Mat<T>& Forward(const ConstRef<T>& x);
  // dx = f'(x) ⊙ dy, from the output of the last Forward.
  const Mat<T>& Backward(const ConstRef<T>& dy);
  const Mat<T>& output() const { return y_; }

 private:
  ActivationKind kind_;
  Mat<T> y_, dx_;
};

// ReLU layer.
template <typename T>
class Relu : public Activation<T> {
 public:
  Relu() : Activation<T>(ActivationKind::kRelu) {}
};

// tanh layer.
template <typename T>
class Tanh : public Activation<T> {
 public:
  Tanh() : Activation<T>(ActivationKind::kTanh) {}
};

}  // namespace qwr::nn

#endif  // QWR_ALGORITHMS_NN_ACTIVATION_H_
