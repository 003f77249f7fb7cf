// Optimizers over a network's flat list of parameter blocks, Adam and SGD behind one interface
// (Optimizer), with optional global gradient-norm clipping (trax's clip_grad_norm: if ‖g‖ > c,
// g ← g · c / ‖g‖, the norm taken over all blocks together, in double).
#ifndef QWR_ALGORITHMS_NN_OPTIMIZERS_H_
#define QWR_ALGORITHMS_NN_OPTIMIZERS_H_

#include <cstdint>
#include <vector>

#include "algorithms/nn/tensor.h"
#include "core/serialize.h"

namespace qwr::nn {

// An optimizer over a fixed list of parameter blocks: updates from their current gradients,
// and its exact state for checkpoints (the options come from the constructor).
template <typename T>
class Optimizer {
 public:
  virtual ~Optimizer() = default;

  // One update from the current gradients; returns the global gradient norm before clipping.
  virtual double Step() = 0;

  virtual void Save(core::Writer& out) const = 0;
  virtual void Load(core::Reader& in) = 0;
};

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
class Adam final : public Optimizer<T> {
 public:
  Adam(ParamList<T> params, AdamOptions options);

  double Step() override;

  const AdamOptions& options() const { return options_; }
  void set_learning_rate(double lr) { options_.learning_rate = lr; }
  int64_t steps() const { return t_; }

  // exact state: the step count and both moments
  void Save(core::Writer& out) const override;
  void Load(core::Reader& in) override;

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
class Sgd final : public Optimizer<T> {
 public:
  Sgd(ParamList<T> params, SgdOptions options);

  double Step() override;

  const SgdOptions& options() const { return options_; }
  void set_learning_rate(double lr) { options_.learning_rate = lr; }
  int64_t steps() const { return t_; }

  // exact state: the step count and the momentum buffers
  void Save(core::Writer& out) const override;
  void Load(core::Reader& in) override;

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
