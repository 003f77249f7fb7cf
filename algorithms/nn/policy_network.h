// The actor: a body followed by a linear head giving the distribution parameters (Gaussian mean
// or categorical logits), plus an optional learned state-independent log-std vector.
#ifndef QWR_ALGORITHMS_NN_POLICY_NETWORK_H_
#define QWR_ALGORITHMS_NN_POLICY_NETWORK_H_

#include <cstdint>

#include "algorithms/nn/dense.h"
#include "algorithms/nn/mlp.h"
#include "algorithms/nn/tensor.h"
#include "core/rng.h"
#include "core/serialize.h"

namespace qwr::nn {

// Shape of a policy network.
struct PolicySpec {
  BodySpec body;                 // MLP {256, 256} (MuJoCo) or a conv body
  int out_size = 0;              // action dimension (mean) or number of actions (logits)
  double head_init = 0.01;       // head weights ~ U(±head_init), bias 0 (trax's policy head)
  bool learned_log_std = false;  // append a trainable log-std vector (Gaussian only)
  double init_log_std = -0.916290731874155;  // log(0.4): trax's fixed std
  bool head_bias = true;  // false: the head's bias stays 0 (no state-independent part)
};

template <typename T>
class PolicyNetwork {
 public:
  explicit PolicyNetwork(const PolicySpec& spec);

  const PolicySpec& spec() const { return spec_; }

  // Glorot-uniform body, U(±head_init) head, log-std = init_log_std.
  void Init(core::Rng& rng);
  // Distribution parameters (out_size × B) of observations (obs_size × B); keeps caches.
  const Mat<T>& Forward(const ConstRef<T>& obs);
  // After Forward: given dL/d(output), sets the body and head gradients (the log-std gradient
  // is set by the caller through mutable_dlog_std()).
  void Backward(const ConstRef<T>& dout);

  // The log-std vector (learned or fixed at init_log_std).
  Vec<T>& log_std() { return log_std_; }
  const Vec<T>& log_std() const { return log_std_; }
  Vec<T>& mutable_dlog_std() { return dlog_std_; }

  // Body, head, then the log-std block if learned.
  ParamList<T> Params();
  ConstParamList<T> Params() const;
  void Save(core::Writer& out) const;
  void Load(core::Reader& in);
  uint64_t ParameterHash() const;
  bool ParametersFinite() const;

 private:
  // the blocks of Params() into a list of either kind (Self: this class, const or not)
  template <typename List, typename Self>
  static List CollectParams(Self& self);

  PolicySpec spec_;
  Body<T> body_;
  Dense<T> head_;
  Vec<T> log_std_, dlog_std_;
  Mat<T> obs_;
  const Mat<T>* features_ = nullptr;  // body output of the last Forward
};

}  // namespace qwr::nn

#endif  // QWR_ALGORITHMS_NN_POLICY_NETWORK_H_
