#include "algorithms/nn/activation.h"

namespace qwr::nn {

std::string_view ActivationName(ActivationKind kind) {
  switch (kind) {
    case ActivationKind::kIdentity:
      return "identity";
    case ActivationKind::kRelu:
      return "relu";
    case ActivationKind::kTanh:
      return "tanh";
  }
  return "?";
}

template <typename T>
const Mat<T>& Activation<T>::Forward(const ConstRef<T>& x) {
  y_.resize(x.rows(), x.cols());
  switch (kind_) {
    case ActivationKind::kIdentity:
      y_ = x;
      break;
    case ActivationKind::kRelu:
      y_.array() = x.array().max(T(0));
      break;
    case ActivationKind::kTanh:
      y_.array() = x.array().tanh();
      break;
  }
  return y_;
}

template <typename T>
const Mat<T>& Activation<T>::Backward(const ConstRef<T>& dy) {
  dx_.resize(dy.rows(), dy.cols());
  switch (kind_) {
    case ActivationKind::kIdentity:
      dx_ = dy;
      break;
    case ActivationKind::kRelu:
      dx_.array() = (y_.array() > T(0)).select(dy.array(), T(0));
      break;
    case ActivationKind::kTanh:
      dx_.array() = dy.array() * (T(1) - y_.array().square());
      break;
  }
  return dx_;
}

template class Activation<float>;
template class Activation<double>;

}  // namespace qwr::nn
