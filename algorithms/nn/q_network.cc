#include "algorithms/nn/q_network.h"

#include <cmath>
#include <string>

#include "core/error.h"

namespace qwr::nn {

template <typename T>
QNetwork<T>::QNetwork(const QNetworkSpec& spec)
    : spec_(spec),
      body_(spec.body),
      state_proj_(body_.out_size(), spec.width),
      embed_(spec.discrete() ? spec.num_actions : spec.action_dim, spec.width),
      hidden_(spec.width, spec.width),
      head_(spec.width, 1),
      norm_(spec.width, spec.layer_norm_eps) {
  ConfigureEigenForReproducibility();
  if (spec.discrete() == (spec.action_dim > 0)) {
    throw core::UsageError("QNetwork: give exactly one of action_dim and num_actions");
  }
}

template <typename T>
void QNetwork<T>::Init(core::Rng& rng) {
  body_.Init(InitScheme::kGlorotUniform, rng);
  state_proj_.Init(InitScheme::kGlorotUniform, rng);
  embed_.Init(InitScheme::kGlorotUniform, rng);
  norm_.Init();
  hidden_.Init(InitScheme::kGlorotUniform, rng);
  head_.InitUniform(spec_.head_init, rng);
}

template <typename T>
int QNetwork<T>::ActionIndex(T value) const {
  const long idx = std::lround(static_cast<double>(value));
  if (idx < 0 || idx >= spec_.num_actions) {
    throw core::RuntimeError("QNetwork: action index " + std::to_string(idx) + " outside [0, " +
                             std::to_string(spec_.num_actions) + ")");
  }
  return static_cast<int>(idx);
}

template <typename T>
const Mat<T>& QNetwork<T>::Run(const ConstRef<T>& obs, const ConstRef<T>& actions, int n,
                               bool training) {
  const Eigen::Index b = obs.cols(), bn = actions.cols(), width = spec_.width;
  if (n < 1 || bn != b * n || actions.rows() != spec_.action_rows() ||
      obs.rows() != body_.in_size()) {
    throw core::RuntimeError("QNetwork: shapes do not match (obs " + std::to_string(obs.rows()) +
                             "x" + std::to_string(b) + ", actions " +
                             std::to_string(actions.rows()) + "x" + std::to_string(bn) + ", n " +
                             std::to_string(n) + ")");
  }
  // state part, once per state
  features_ = &body_.Forward(obs);
  x_.resize(width, b);
  x_.noalias() = state_proj_.w() * *features_;
  x_.colwise() += state_proj_.b();

  // action embedding, then tanh in place
  te_.resize(width, bn);
  if (spec_.discrete()) {
    index_.resize(bn);
    for (Eigen::Index k = 0; k < bn; ++k) {
      index_[k] = ActionIndex(actions(0, k));
      // trax's discrete encoder is an Embedding, which has no bias (models/rl.py:81-84)
      te_.col(k) = embed_.w().col(index_[k]).array().tanh().matrix();
    }
  } else {
    te_.noalias() = embed_.w() * actions;
    for (Eigen::Index k = 0; k < bn; ++k) {
      te_.col(k) = (te_.col(k) + embed_.b()).array().tanh().matrix();
    }
  }

  // gate and LayerNorm, fused per column
  h_.resize(width, bn);
  if (training) {
    xhat_.resize(width, bn);
    inv_std_.resize(bn);
  }
  const T inv_width = T(1) / T(width);
  const T eps = T(spec_.layer_norm_eps);
  const auto& gain = norm_.gain();
  const auto& bias = norm_.bias();
  for (Eigen::Index i = 0; i < b; ++i) {
    for (int j = 0; j < n; ++j) {
      const Eigen::Index k = i * n + j;
      auto g = h_.col(k);
      g.noalias() = x_.col(i).cwiseProduct(te_.col(k));
      const T mean = g.sum() * inv_width;
      g.array() -= mean;
      const T inv = T(1) / std::sqrt(g.squaredNorm() * inv_width + eps);
      if (training) {
        xhat_.col(k) = g * inv;
        inv_std_(k) = inv;
        g.array() = gain.array() * xhat_.col(k).array() + bias.array();
      } else {
        g.array() = (g.array() * inv) * gain.array() + bias.array();
      }
    }
  }

  // hidden layer with fused bias + ReLU, then the head
  z_.resize(width, bn);
  z_.noalias() = hidden_.w() * h_;
  const auto& hb = hidden_.b();
  for (Eigen::Index k = 0; k < bn; ++k) z_.col(k) = (z_.col(k) + hb).cwiseMax(T(0));
  q_.resize(1, bn);
  q_.noalias() = head_.w() * z_;
  q_.array() += head_.b()(0);
  return q_;
}

template <typename T>
const Mat<T>& QNetwork<T>::Evaluate(const ConstRef<T>& obs, const ConstRef<T>& actions, int n) {
  return Run(obs, actions, n, /*training=*/false);
}

template <typename T>
const Mat<T>& QNetwork<T>::Forward(const ConstRef<T>& obs, const ConstRef<T>& actions, int n) {
  obs_.resize(obs.rows(), obs.cols());
  obs_ = obs;
  actions_.resize(actions.rows(), actions.cols());
  actions_ = actions;
  return Run(obs_, actions_, n, /*training=*/true);
}

template <typename T>
void QNetwork<T>::Backward(const ConstRef<T>& dq) {
  const Eigen::Index b = obs_.cols(), bn = actions_.cols(), width = spec_.width;
  if (xhat_.cols() != bn || dq.cols() != bn || dq.rows() != 1) {
    throw core::RuntimeError("QNetwork::Backward: call Forward first with matching shapes");
  }
  const int n = static_cast<int>(bn / b);

  // head, and the ReLU mask fused with dz = w_headᵀ dq
  head_.mutable_dw().noalias() = dq * z_.transpose();
  head_.mutable_db()(0) = dq.sum();
  dz_.resize(width, bn);
  const auto wq = head_.w().row(0).transpose();
  for (Eigen::Index k = 0; k < bn; ++k) {
    dz_.col(k) = (z_.col(k).array() > T(0)).select(wq.array() * dq(0, k), T(0)).matrix();
  }

  // hidden layer
  hidden_.Backward(h_, dz_, /*need_dx=*/false);
  dh_.resize(width, bn);
  dh_.noalias() = hidden_.w().transpose() * dz_;

  // LayerNorm parameters, then the gate: g = x_i ⊙ tanh(e_k)
  norm_.mutable_dgain().noalias() = (dh_.array() * xhat_.array()).matrix().rowwise().sum();
  norm_.mutable_dbias().noalias() = dh_.rowwise().sum();
  de_.resize(width, bn);
  dx_.setZero(width, b);
  const T inv_width = T(1) / T(width);
  const auto& gain = norm_.gain();
  for (Eigen::Index i = 0; i < b; ++i) {
    for (int j = 0; j < n; ++j) {
      const Eigen::Index k = i * n + j;
      auto dg = dh_.col(k);
      dg.array() *= gain.array();
      const T mean_g = dg.sum() * inv_width;
      const T mean_gx = dg.dot(xhat_.col(k)) * inv_width;
      dg.array() = inv_std_(k) * (dg.array() - mean_g - xhat_.col(k).array() * mean_gx);
      dx_.col(i).array() += dg.array() * te_.col(k).array();
      de_.col(k).array() = dg.array() * x_.col(i).array() * (T(1) - te_.col(k).array().square());
    }
  }

  // action embedding
  if (spec_.discrete()) {
    Mat<T>& dwe = embed_.mutable_dw();
    dwe.setZero();
    for (Eigen::Index k = 0; k < bn; ++k) dwe.col(index_[k]) += de_.col(k);
  } else {
    embed_.Backward(actions_, de_, /*need_dx=*/false);
  }

  // state projection and body
  const Mat<T>& dfeatures = state_proj_.Backward(*features_, dx_, /*need_dx=*/true);
  body_.Backward(obs_, dfeatures, /*need_dx=*/false);
}

template <typename T>
ParamList<T> QNetwork<T>::Params() {
  ParamList<T> out;
  body_.AppendParams(out);
  state_proj_.AppendParams(out);
  embed_.AppendParams(out, /*include_bias=*/!spec_.discrete());
  norm_.AppendParams(out);
  hidden_.AppendParams(out);
  head_.AppendParams(out);
  return out;
}

template <typename T>
void QNetwork<T>::CopyParamsFrom(QNetwork& other) {
  // the cached views: a target sync allocates nothing
  for (QNetwork* net : {this, &other}) {
    if (net->params_owner_ != net) {
      net->params_ = net->Params();
      net->params_owner_ = net;
    }
  }
  CopyParamValues(other.params_, params_);
}

template <typename T>
void QNetwork<T>::Save(core::Writer& out) const {
  out.Tag("nn.qnetwork");
  SaveParams(out, const_cast<QNetwork*>(this)->Params());
}

template <typename T>
void QNetwork<T>::Load(core::Reader& in) {
  in.Tag("nn.qnetwork");
  LoadParams(in, Params());
}

template <typename T>
uint64_t QNetwork<T>::ParameterHash() const {
  return HashParams(const_cast<QNetwork*>(this)->Params());
}

template <typename T>
bool QNetwork<T>::ParametersFinite() const {
  return ParamsFinite(const_cast<QNetwork*>(this)->Params());
}

template class QNetwork<float>;
template class QNetwork<double>;

}  // namespace qwr::nn
