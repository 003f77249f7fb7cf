// Multi-layer perceptrons and network bodies (optional convolutions followed by an MLP).
#ifndef QWR_ALGORITHMS_NN_MLP_H_
#define QWR_ALGORITHMS_NN_MLP_H_

#include <vector>

#include "algorithms/nn/activation.h"
#include "algorithms/nn/conv2d.h"
#include "algorithms/nn/dense.h"
#include "algorithms/nn/tensor.h"
#include "core/rng.h"

namespace qwr::nn {

// Dense layers of sizes[0] → sizes[1] → … → sizes.back(), each followed by `activation`
// except the last unless activate_last. sizes = {n} is the identity on n features.
template <typename T>
class Mlp {
 public:
  Mlp() = default;
  Mlp(std::vector<int> sizes, ActivationKind activation, bool activate_last);

  int in_size() const { return sizes_.front(); }
  int out_size() const { return sizes_.back(); }
  int num_layers() const { return static_cast<int>(dense_.size()); }
  Dense<T>& layer(int i) { return dense_[i]; }

  // Every layer with `scheme`, in order.
  void Init(InitScheme scheme, core::Rng& rng);
  // Forward over a batch of columns; intermediate outputs are kept for Backward.
  const Mat<T>& Forward(const ConstRef<T>& x);
  // After Forward(x): sets every gradient; returns dx if need_dx.
  const Mat<T>& Backward(const ConstRef<T>& x, const ConstRef<T>& dy, bool need_dx = true);
  // The output of the last Forward.
  const Mat<T>& output() const;

  void AppendParams(ParamList<T>& out);
  void AppendParams(ConstParamList<T>& out) const;

 private:
  bool Activated(int i) const { return i + 1 < num_layers() || activate_last_; }
  const Mat<T>& LayerOutput(int i) const;

  std::vector<int> sizes_;
  bool activate_last_ = false;
  std::vector<Dense<T>> dense_;
  std::vector<Activation<T>> act_;
  Mat<T> identity_;  // output / input gradient of the identity MLP
};

// What a body computes from an observation: convolutions (each followed by ReLU) when the
// observation is an image {C, H, W}, then an MLP over the flattened features with every layer
// activated.
struct BodySpec {
  std::vector<int> obs_shape;   // {n} for vectors, {C, H, W} for images
  std::vector<ConvSpec> convs;  // empty for an MLP body
  std::vector<int> hidden;      // widths of the dense layers
  ActivationKind activation = ActivationKind::kRelu;

  // MLP over a vector observation: obs → hidden… (ReLU), e.g. {256, 256} for MuJoCo.
  static BodySpec Mlp(int obs_size, std::vector<int> hidden);
  // MinAtar's network: conv 16 3×3 stride 1 → ReLU → Dense 128 → ReLU.
  static BodySpec MinAtar(std::vector<int> obs_shape);
  // Mnih et al. (2013): conv 16 8×8 stride 4 → ReLU → conv 32 4×4 stride 2 → ReLU → Dense 256.
  static BodySpec Mnih2013(std::vector<int> obs_shape);
};

template <typename T>
class Body {
 public:
  Body() = default;
  explicit Body(const BodySpec& spec);

  int in_size() const { return in_size_; }
  int out_size() const { return mlp_.out_size(); }
  const BodySpec& spec() const { return spec_; }

  // Convolutions and dense layers with `scheme`, in order.
  void Init(InitScheme scheme, core::Rng& rng);
  // Features (out_size × batch) of observations (in_size × batch).
  const Mat<T>& Forward(const ConstRef<T>& obs);
  // After Forward(obs): sets every gradient; returns d obs if need_dx.
  const Mat<T>& Backward(const ConstRef<T>& obs, const ConstRef<T>& dfeatures,
                         bool need_dx = false);

  void AppendParams(ParamList<T>& out);
  void AppendParams(ConstParamList<T>& out) const;

 private:
  BodySpec spec_;
  int in_size_ = 0;
  std::vector<Conv2D<T>> convs_;
  std::vector<Activation<T>> conv_act_;
  Mlp<T> mlp_;
};

}  // namespace qwr::nn

#endif  // QWR_ALGORITHMS_NN_MLP_H_
