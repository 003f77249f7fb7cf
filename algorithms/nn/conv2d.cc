#include "algorithms/nn/conv2d.h"

#include <cmath>

#include "core/error.h"

namespace qwr::nn {

template <typename T>
Conv2D<T>::Conv2D(int channels, int height, int width, ConvSpec spec)
    : channels_(channels), height_(height), width_(width), spec_(spec) {
  if (spec.kernel < 1 || spec.stride < 1 || spec.filters < 1 || height < spec.kernel ||
      width < spec.kernel) {
    throw core::UsageError("Conv2D: kernel larger than the input or non-positive sizes");
  }
  out_h_ = (height - spec.kernel) / spec.stride + 1;
  out_w_ = (width - spec.kernel) / spec.stride + 1;
  const int patch = channels * spec.kernel * spec.kernel;
  w_ = Mat<T>::Zero(spec.filters, patch);
  dw_ = Mat<T>::Zero(spec.filters, patch);
  b_ = Vec<T>::Zero(spec.filters);
  db_ = Vec<T>::Zero(spec.filters);
}

template <typename T>
void Conv2D<T>::Init(InitScheme scheme, core::Rng& rng) {
  const double k2 = spec_.kernel * spec_.kernel;
  const double fan_in = channels_ * k2, fan_out = spec_.filters * k2;
  const double limit = scheme == InitScheme::kGlorotUniform ? std::sqrt(6.0 / (fan_in + fan_out))
                                                            : std::sqrt(6.0 / fan_in);
  FillUniform<T>(w_, limit, rng);
  b_.setZero();
}

template <typename T>
const Mat<T>& Conv2D<T>::Forward(const ConstRef<T>& x) {
  const int k = spec_.kernel, s = spec_.stride;
  const Eigen::Index batch = x.cols();
  const Eigen::Index p_count = out_h_ * out_w_;
  const int hw = height_ * width_;
  col_.resize(w_.cols(), p_count * batch);
  // im2col: column b·P + (oy·out_w + ox) holds the patch under output pixel (oy, ox)
  for (Eigen::Index b = 0; b < batch; ++b) {
    const T* img = x.col(b).data();
    for (int oy = 0; oy < out_h_; ++oy) {
      for (int ox = 0; ox < out_w_; ++ox) {
        T* dst = col_.col(b * p_count + oy * out_w_ + ox).data();
        for (int c = 0; c < channels_; ++c) {
          for (int ky = 0; ky < k; ++ky) {
            const T* src = img + c * hw + (oy * s + ky) * width_ + ox * s;
            for (int kx = 0; kx < k; ++kx) *dst++ = src[kx];
          }
        }
      }
    }
  }
  ybig_.resize(w_.rows(), col_.cols());
  ybig_.noalias() = w_ * col_;
  // scatter to the channel-major output layout and add the bias
  y_.resize(out_size(), batch);
  for (Eigen::Index b = 0; b < batch; ++b) {
    Eigen::Map<Mat<T>> out(y_.col(b).data(), p_count, spec_.filters);
    out.noalias() = ybig_.middleCols(b * p_count, p_count).transpose();
    out.rowwise() += b_.transpose();
  }
  return y_;
}

template <typename T>
const Mat<T>& Conv2D<T>::Backward(const ConstRef<T>& dy, bool need_dx) {
  const int k = spec_.kernel, s = spec_.stride;
  const Eigen::Index batch = dy.cols();
  const Eigen::Index p_count = out_h_ * out_w_;
  const int hw = height_ * width_;
  dybig_.resize(w_.rows(), p_count * batch);
  for (Eigen::Index b = 0; b < batch; ++b) {
    Eigen::Map<const Mat<T>> g(dy.col(b).data(), p_count, spec_.filters);
    dybig_.middleCols(b * p_count, p_count).noalias() = g.transpose();
  }
  dw_.noalias() = dybig_ * col_.transpose();
  db_.noalias() = dybig_.rowwise().sum();
  if (!need_dx) return dx_;
  dcol_.resize(w_.cols(), dybig_.cols());
  dcol_.noalias() = w_.transpose() * dybig_;
  // col2im: accumulate every patch gradient back onto the pixels it came from
  dx_.setZero(in_size(), batch);
  for (Eigen::Index b = 0; b < batch; ++b) {
    T* img = dx_.col(b).data();
    for (int oy = 0; oy < out_h_; ++oy) {
      for (int ox = 0; ox < out_w_; ++ox) {
        const T* src = dcol_.col(b * p_count + oy * out_w_ + ox).data();
        for (int c = 0; c < channels_; ++c) {
          for (int ky = 0; ky < k; ++ky) {
            T* dst = img + c * hw + (oy * s + ky) * width_ + ox * s;
            for (int kx = 0; kx < k; ++kx) dst[kx] += *src++;
          }
        }
      }
    }
  }
  return dx_;
}

template <typename T>
void Conv2D<T>::AppendParams(ParamList<T>& out) {
  out.push_back(ViewOf<T>(w_, dw_));
  out.push_back(ViewOf<T>(b_, db_));
}

template <typename T>
void Conv2D<T>::AppendParams(ConstParamList<T>& out) const {
  out.push_back(ConstViewOf<T>(w_, dw_));
  out.push_back(ConstViewOf<T>(b_, db_));
}

template class Conv2D<float>;
template class Conv2D<double>;

}  // namespace qwr::nn
