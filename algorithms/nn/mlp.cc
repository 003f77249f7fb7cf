#include "algorithms/nn/mlp.h"

#include <utility>

#include "core/error.h"

namespace qwr::nn {

template <typename T>
Mlp<T>::Mlp(std::vector<int> sizes, ActivationKind activation, bool activate_last)
    : sizes_(std::move(sizes)), activate_last_(activate_last) {
  if (sizes_.empty()) throw core::UsageError("Mlp: needs at least the input size");
  for (size_t i = 0; i + 1 < sizes_.size(); ++i) {
    dense_.emplace_back(sizes_[i], sizes_[i + 1]);
    act_.emplace_back(activation);
  }
}

template <typename T>
void Mlp<T>::Init(InitScheme scheme, core::Rng& rng) {
  for (auto& d : dense_) d.Init(scheme, rng);
}

template <typename T>
const Mat<T>& Mlp<T>::LayerOutput(int i) const {
  return Activated(i) ? act_[i].output() : dense_[i].output();
}

template <typename T>
const Mat<T>& Mlp<T>::output() const {
  return dense_.empty() ? identity_ : LayerOutput(num_layers() - 1);
}

template <typename T>
const Mat<T>& Mlp<T>::Forward(const ConstRef<T>& x) {
  if (dense_.empty()) {
    identity_ = x;
    return identity_;
  }
  for (int i = 0; i < num_layers(); ++i) {
    const Mat<T>& y = i == 0 ? dense_[0].Forward(x) : dense_[i].Forward(LayerOutput(i - 1));
    if (Activated(i)) act_[i].Forward(y);
  }
  return LayerOutput(num_layers() - 1);
}

template <typename T>
const Mat<T>& Mlp<T>::Backward(const ConstRef<T>& x, const ConstRef<T>& dy, bool need_dx) {
  if (dense_.empty()) {
    identity_ = dy;
    return identity_;
  }
  const Mat<T>* g = nullptr;
  for (int i = num_layers() - 1; i >= 0; --i) {
    const bool top = i == num_layers() - 1;
    if (Activated(i)) g = top ? &act_[i].Backward(dy) : &act_[i].Backward(*g);
    const bool want_dx = need_dx || i > 0;
    if (i == 0) {
      g = g ? &dense_[0].Backward(x, *g, want_dx) : &dense_[0].Backward(x, dy, want_dx);
    } else {
      g = g ? &dense_[i].Backward(LayerOutput(i - 1), *g, want_dx)
            : &dense_[i].Backward(LayerOutput(i - 1), dy, want_dx);
    }
  }
  return *g;
}

template <typename T>
void Mlp<T>::AppendParams(ParamList<T>& out) {
  for (auto& d : dense_) d.AppendParams(out);
}

template <typename T>
void Mlp<T>::AppendParams(ConstParamList<T>& out) const {
  for (const auto& d : dense_) d.AppendParams(out);
}

BodySpec BodySpec::Mlp(int obs_size, std::vector<int> hidden) {
  return BodySpec{{obs_size}, {}, std::move(hidden), ActivationKind::kRelu};
}

BodySpec BodySpec::MinAtar(std::vector<int> obs_shape) {
  return BodySpec{std::move(obs_shape), {{16, 3, 1}}, {128}, ActivationKind::kRelu};
}

BodySpec BodySpec::Mnih2013(std::vector<int> obs_shape) {
  return BodySpec{std::move(obs_shape), {{16, 8, 4}, {32, 4, 2}}, {256}, ActivationKind::kRelu};
}

template <typename T>
Body<T>::Body(const BodySpec& spec) : spec_(spec) {
  in_size_ = 1;
  for (int d : spec.obs_shape) in_size_ *= d;
  int features = in_size_;
  if (!spec.convs.empty()) {
    if (spec.obs_shape.size() != 3) {
      throw core::UsageError("Body: convolutions need an image observation {C, H, W}");
    }
    int c = spec.obs_shape[0], h = spec.obs_shape[1], w = spec.obs_shape[2];
    for (const ConvSpec& cs : spec.convs) {
      convs_.emplace_back(c, h, w, cs);
      conv_act_.emplace_back(ActivationKind::kRelu);
      c = convs_.back().out_channels();
      h = convs_.back().out_h();
      w = convs_.back().out_w();
    }
    features = convs_.back().out_size();
  }
  std::vector<int> sizes = {features};
  sizes.insert(sizes.end(), spec.hidden.begin(), spec.hidden.end());
  mlp_ = Mlp<T>(std::move(sizes), spec.activation, /*activate_last=*/true);
}

template <typename T>
void Body<T>::Init(InitScheme scheme, core::Rng& rng) {
  for (auto& c : convs_) c.Init(scheme, rng);
  mlp_.Init(scheme, rng);
}

template <typename T>
const Mat<T>& Body<T>::Forward(const ConstRef<T>& obs) {
  if (convs_.empty()) return mlp_.Forward(obs);
  for (size_t i = 0; i < convs_.size(); ++i) {
    const Mat<T>& y =
        i == 0 ? convs_[0].Forward(obs) : convs_[i].Forward(conv_act_[i - 1].output());
    conv_act_[i].Forward(y);
  }
  return mlp_.Forward(conv_act_.back().output());
}

template <typename T>
const Mat<T>& Body<T>::Backward(const ConstRef<T>& obs, const ConstRef<T>& dfeatures,
                                bool need_dx) {
  if (convs_.empty()) return mlp_.Backward(obs, dfeatures, need_dx);
  const Mat<T>* g = &mlp_.Backward(conv_act_.back().output(), dfeatures, /*need_dx=*/true);
  for (int i = static_cast<int>(convs_.size()) - 1; i >= 0; --i) {
    g = &conv_act_[i].Backward(*g);
    g = &convs_[i].Backward(*g, need_dx || i > 0);
  }
  return *g;
}

template <typename T>
void Body<T>::AppendParams(ParamList<T>& out) {
  for (auto& c : convs_) c.AppendParams(out);
  mlp_.AppendParams(out);
}

template <typename T>
void Body<T>::AppendParams(ConstParamList<T>& out) const {
  for (const auto& c : convs_) c.AppendParams(out);
  mlp_.AppendParams(out);
}

template class Mlp<float>;
template class Mlp<double>;
template class Body<float>;
template class Body<double>;

}  // namespace qwr::nn
