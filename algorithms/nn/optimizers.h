// Optimizers over a network's flat list of parameter blocks, with optional global
// gradient-norm clipping (trax's clip_grad_norm: if ‖g‖ > c, g ← g · c / ‖g‖, the norm taken over
// all blocks together, in double).
#ifndef QWR_ALGORITHMS_NN_OPTIMIZERS_H_
#define QWR_ALGORITHMS_NN_OPTIMIZERS_H_

#include <cstdint>
#include <vector>

#include "algorithms/nn/tensor.h"
#include "core/serialize.h"

namespace qwr::nn {

// Adam as in trax (trax/optimizers/adam.py), with trax's default eps = 1e-5 added to the
// bias-corrected sqrt(v):
//   m ← β1 m + (1-β1) g,  v ← β2 v + (1-β2) g²,  t ← t + 1
//   w ← (1 - lr·weight_decay) w - lr · (m / (1-β1^t)) / (sqrt(v / (1-β2^t)) + eps)
// The paper preset uses no weight decay and clips at 50.
struct AdamOptions {
  double learning_rate = 1e-3;
  double beta1 = 0.9;
  double beta2 = 0.999;
  double eps = 1e-5;
  double clip_norm = 0.0;     // 0: no clipping
  double weight_decay = 0.0;  // decoupled, as trax's weight_decay_rate; 0 in the paper preset
};

template <typename T>
class Adam {
 public:
  Adam(ParamList<T> params, AdamOptions options);

  // One update from the current gradients; returns the global gradient norm before clipping.
  double Step();

  const AdamOptions& options() const { return options_; }
  void set_learning_rate(double lr) { options_.learning_rate = lr; }
  int64_t steps() const { return t_; }

  // Exact state (step count, both moments); the options come from the constructor.
  void Save(core::Writer& out) const;
  void Load(core::Reader& in);

 private:
  ParamList<T> params_;
  AdamOptions options_;
  std::vector<Vec<T>> m_, v_;
  int64_t t_ = 0;
};

// SGD with (heavy-ball) momentum, PyTorch's form: u ← μ u + g; w ← w - lr · u.
struct SgdOptions {
  double learning_rate = 1e-2;
  double momentum = 0.9;
  double clip_norm = 0.0;  // 0: no clipping
};

template <typename T>
class Sgd {
 public:
  Sgd(ParamList<T> params, SgdOptions options);

  // One update; returns the global gradient norm before clipping.
  double Step();

  const SgdOptions& options() const { return options_; }
  void set_learning_rate(double lr) { options_.learning_rate = lr; }
  int64_t steps() const { return t_; }

  // Exact state (step count, momentum buffers).
  void Save(core::Writer& out) const;
  void Load(core::Reader& in);

 private:
  ParamList<T> params_;
  SgdOptions options_;
  std::vector<Vec<T>> u_;
  int64_t t_ = 0;
};

// The factor trax's clipping multiplies gradients by: c / norm if norm > c > 0, else 1.
double ClipScale(double grad_norm, double clip_norm);

}  // namespace qwr::nn

#endif  // QWR_ALGORITHMS_NN_OPTIMIZERS_H_
