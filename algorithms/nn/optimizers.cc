#include "algorithms/nn/optimizers.h"

#include <cmath>
#include <span>
#include <string>
#include <utility>

namespace qwr::nn {

double ClipScale(double grad_norm, double clip_norm) {
  return (clip_norm > 0.0 && grad_norm > clip_norm) ? clip_norm / grad_norm : 1.0;
}

namespace {

template <typename T>
void SaveMoments(core::Writer& out, const std::vector<Vec<T>>& moments) {
  out.U64(moments.size());
  for (const auto& m : moments) out.Array(std::span<const T>(m.data(), m.size()));
}

template <typename T>
void LoadMoments(core::Reader& in, std::vector<Vec<T>>& moments) {
  const uint64_t n = in.U64();
  if (n != moments.size()) {
    in.Fail("optimizer state for " + std::to_string(n) + " blocks where " +
            std::to_string(moments.size()) + " were expected");
  }
  for (auto& m : moments) in.ArrayInto(std::span<T>(m.data(), m.size()));
}

}  // namespace

template <typename T>
Adam<T>::Adam(ParamList<T> params, AdamOptions options)
    : params_(std::move(params)), options_(options) {
  for (const auto& p : params_) {
    m_.push_back(Vec<T>::Zero(p.size));
    v_.push_back(Vec<T>::Zero(p.size));
  }
}

template <typename T>
double Adam<T>::Step() {
  const double norm = GradNorm(params_);
  const T scale = T(ClipScale(norm, options_.clip_norm));
  ++t_;
  const T b1 = T(options_.beta1), b2 = T(options_.beta2);
  const T c1 = T(1.0 / (1.0 - std::pow(options_.beta1, static_cast<double>(t_))));
  const T c2 = T(1.0 / (1.0 - std::pow(options_.beta2, static_cast<double>(t_))));
  const T lr = T(options_.learning_rate), eps = T(options_.eps);
  const T decay = T(1.0 - options_.learning_rate * options_.weight_decay);
  for (size_t i = 0; i < params_.size(); ++i) {
    Eigen::Map<Vec<T>> w = params_[i].Value();
    Eigen::Map<Vec<T>> g = params_[i].Grad();
    auto m = m_[i].array();
    auto v = v_[i].array();
    m = b1 * m + (T(1) - b1) * (g.array() * scale);
    v = b2 * v + (T(1) - b2) * (g.array() * scale).square();
    if (options_.weight_decay != 0.0) w *= decay;
    w.array() -= lr * (m * c1) / ((v * c2).sqrt() + eps);
  }
  return norm;
}

template <typename T>
void Adam<T>::Save(core::Writer& out) const {
  out.Tag("nn.adam");
  out.I64(t_);
  SaveMoments(out, m_);
  SaveMoments(out, v_);
}

template <typename T>
void Adam<T>::Load(core::Reader& in) {
  in.Tag("nn.adam");
  t_ = in.I64();
  LoadMoments(in, m_);
  LoadMoments(in, v_);
}

template <typename T>
Sgd<T>::Sgd(ParamList<T> params, SgdOptions options)
    : params_(std::move(params)), options_(options) {
  for (const auto& p : params_) u_.push_back(Vec<T>::Zero(p.size));
}

template <typename T>
double Sgd<T>::Step() {
  const double norm = GradNorm(params_);
  const T scale = T(ClipScale(norm, options_.clip_norm));
  ++t_;
  const T mu = T(options_.momentum), lr = T(options_.learning_rate);
  for (size_t i = 0; i < params_.size(); ++i) {
    auto u = u_[i].array();
    u = mu * u + params_[i].Grad().array() * scale;
    params_[i].Value().array() -= lr * u;
  }
  return norm;
}

template <typename T>
void Sgd<T>::Save(core::Writer& out) const {
  out.Tag("nn.sgd");
  out.I64(t_);
  SaveMoments(out, u_);
}

template <typename T>
void Sgd<T>::Load(core::Reader& in) {
  in.Tag("nn.sgd");
  t_ = in.I64();
  LoadMoments(in, u_);
}

template class Adam<float>;
template class Adam<double>;
template class Sgd<float>;
template class Sgd<double>;

}  // namespace qwr::nn
