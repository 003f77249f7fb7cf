// 2-D convolution with "valid" padding, via im2col + one GEMM per batch.
//   input column:  an image {channels, height, width}, channel-major (c * H * W + y * W + x)
//   output column: {filters, out_h, out_w} in the same layout, so a flattening Dense or a second
//                  Conv2D can consume it directly; out_h = (H - kernel) / stride + 1.
// Weights: filters × (channels · kernel · kernel), column index (c · k + ky) · k + kx.
#ifndef QWR_ALGORITHMS_NN_CONV2D_H_
#define QWR_ALGORITHMS_NN_CONV2D_H_

#include "algorithms/nn/dense.h"
#include "algorithms/nn/tensor.h"
#include "core/rng.h"

namespace qwr::nn {

// Shape of one convolution: filters, kernel size (square) and stride.
struct ConvSpec {
  int filters = 16;
  int kernel = 3;
  int stride = 1;
};

template <typename T>
class Conv2D {
 public:
  Conv2D() = default;
  Conv2D(int channels, int height, int width, ConvSpec spec);

  int in_size() const { return channels_ * height_ * width_; }
  int out_size() const { return spec_.filters * out_h_ * out_w_; }
  int out_channels() const { return spec_.filters; }
  int out_h() const { return out_h_; }
  int out_w() const { return out_w_; }

  // Initializes the filters with `scheme` (fan_in = C·k·k, fan_out = filters·k·k), biases 0.
  void Init(InitScheme scheme, core::Rng& rng);

  // y = conv(x) + bias for x of shape (in_size × batch).
  const Mat<T>& Forward(const ConstRef<T>& x);
  // After Forward on the same x: sets dW, db; returns dx if need_dx.
  const Mat<T>& Backward(const ConstRef<T>& dy, bool need_dx = true);

  // Appends {W, b} to `out`.
  void AppendParams(ParamList<T>& out);
  void AppendParams(ConstParamList<T>& out) const;

  Mat<T>& w() { return w_; }
  Vec<T>& b() { return b_; }

 private:
  int channels_ = 0, height_ = 0, width_ = 0;
  ConvSpec spec_;
  int out_h_ = 0, out_w_ = 0;
  Mat<T> w_, dw_;
  Vec<T> b_, db_;
  // workspaces: patches (C·k·k × P·B), GEMM result / its gradient (filters × P·B), outputs
  Mat<T> col_, ybig_, dybig_, dcol_, y_, dx_;
};

}  // namespace qwr::nn

#endif  // QWR_ALGORITHMS_NN_CONV2D_H_
