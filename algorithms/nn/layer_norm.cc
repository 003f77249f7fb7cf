#include "algorithms/nn/layer_norm.h"

#include <cmath>

namespace qwr::nn {

template <typename T>
LayerNorm<T>::LayerNorm(int dim, double eps)
    : eps_(eps),
      gain_(Vec<T>::Ones(dim)),
      bias_(Vec<T>::Zero(dim)),
      dgain_(Vec<T>::Zero(dim)),
      dbias_(Vec<T>::Zero(dim)) {}

template <typename T>
void LayerNorm<T>::Init() {
  gain_.setOnes();
  bias_.setZero();
}

template <typename T>
const Mat<T>& LayerNorm<T>::Forward(const ConstRef<T>& x) {
  const Eigen::Index d = x.rows(), b = x.cols();
  xhat_.resize(d, b);
  y_.resize(d, b);
  inv_std_.resize(b);
  const T inv_d = T(1) / T(d);
  for (Eigen::Index k = 0; k < b; ++k) {
    const T mean = x.col(k).sum() * inv_d;
    xhat_.col(k).array() = x.col(k).array() - mean;
    const T var = xhat_.col(k).squaredNorm() * inv_d;
    const T inv = T(1) / std::sqrt(var + T(eps_));
    inv_std_(k) = inv;
    xhat_.col(k) *= inv;
    y_.col(k).array() = gain_.array() * xhat_.col(k).array() + bias_.array();
  }
  return y_;
}

template <typename T>
const Mat<T>& LayerNorm<T>::Backward(const ConstRef<T>& dy) {
  const Eigen::Index d = dy.rows(), b = dy.cols();
  dgain_.noalias() = (dy.array() * xhat_.array()).matrix().rowwise().sum();
  dbias_.noalias() = dy.rowwise().sum();
  dx_.resize(d, b);
  const T inv_d = T(1) / T(d);
  for (Eigen::Index k = 0; k < b; ++k) {
    // dx = inv_std (g - mean(g) - xhat mean(g ⊙ xhat)) with g = gain ⊙ dy
    dx_.col(k).array() = gain_.array() * dy.col(k).array();
    const T mean_g = dx_.col(k).sum() * inv_d;
    const T mean_gx = dx_.col(k).dot(xhat_.col(k)) * inv_d;
    dx_.col(k).array() =
        inv_std_(k) * (dx_.col(k).array() - mean_g - xhat_.col(k).array() * mean_gx);
  }
  return dx_;
}

template <typename T>
void LayerNorm<T>::AppendParams(ParamList<T>& out) {
  out.push_back(ViewOf<T>(gain_, dgain_));
  out.push_back(ViewOf<T>(bias_, dbias_));
}

template <typename T>
void LayerNorm<T>::AppendParams(ConstParamList<T>& out) const {
  out.push_back(ConstViewOf<T>(gain_, dgain_));
  out.push_back(ConstViewOf<T>(bias_, dbias_));
}

template class LayerNorm<float>;
template class LayerNorm<double>;

}  // namespace qwr::nn
