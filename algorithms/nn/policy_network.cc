#include "algorithms/nn/policy_network.h"

#include "core/error.h"

namespace qwr::nn {

template <typename T>
PolicyNetwork<T>::PolicyNetwork(const PolicySpec& spec)
    : spec_(spec),
      body_(spec.body),
      head_(body_.out_size(), spec.out_size),
      log_std_(Vec<T>::Constant(spec.out_size, T(spec.init_log_std))),
      dlog_std_(Vec<T>::Zero(spec.out_size)) {
  ConfigureEigenForReproducibility();
}

template <typename T>
void PolicyNetwork<T>::Init(core::Rng& rng) {
  body_.Init(InitScheme::kGlorotUniform, rng);
  head_.InitUniform(spec_.head_init, rng);
  log_std_.setConstant(T(spec_.init_log_std));
}

template <typename T>
const Mat<T>& PolicyNetwork<T>::Forward(const ConstRef<T>& obs) {
  obs_.resize(obs.rows(), obs.cols());
  obs_ = obs;
  features_ = &body_.Forward(obs_);
  return head_.Forward(*features_);
}

template <typename T>
void PolicyNetwork<T>::Backward(const ConstRef<T>& dout) {
  if (features_ == nullptr || dout.cols() != obs_.cols()) {
    throw core::RuntimeError("PolicyNetwork::Backward: call Forward first with matching shapes");
  }
  const Mat<T>& dfeatures = head_.Backward(*features_, dout, /*need_dx=*/true);
  body_.Backward(obs_, dfeatures, /*need_dx=*/false);
}

template <typename T>
template <typename List, typename Self>
List PolicyNetwork<T>::CollectParams(Self& self) {
  List out;
  self.body_.AppendParams(out);
  self.head_.AppendParams(out, self.spec_.head_bias);
  if (self.spec_.learned_log_std) {
    out.push_back({self.log_std_.data(), self.dlog_std_.data(), self.log_std_.size()});
  }
  return out;
}

template <typename T>
ParamList<T> PolicyNetwork<T>::Params() {
  return CollectParams<ParamList<T>>(*this);
}

template <typename T>
ConstParamList<T> PolicyNetwork<T>::Params() const {
  return CollectParams<ConstParamList<T>>(*this);
}

template <typename T>
void PolicyNetwork<T>::Save(core::Writer& out) const {
  out.Tag("nn.policy");
  SaveParams(out, Params());
}

template <typename T>
void PolicyNetwork<T>::Load(core::Reader& in) {
  in.Tag("nn.policy");
  LoadParams(in, Params());
}

template <typename T>
uint64_t PolicyNetwork<T>::ParameterHash() const {
  return HashParams(Params());
}

template <typename T>
bool PolicyNetwork<T>::ParametersFinite() const {
  return ParamsFinite(Params());
}

template class PolicyNetwork<float>;
template class PolicyNetwork<double>;

}  // namespace qwr::nn
