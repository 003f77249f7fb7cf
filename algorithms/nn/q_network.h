// The Q network of QWR (trax `Value` with multiplicative action injection), per state s and
// action a:
//   x = Dense_H(body(s))             state part: computed once per state
//   e = Dense_H(a)                   discrete actions: Dense on the one-hot = a column lookup
//   h = LayerNorm(x ⊙ tanh(e))
//   h = ReLU(Dense_H(h))
//   q = Dense_1(h)                   the caller multiplies by the value scale 1/(1-γ)
// A call takes B states (columns of `obs`) and B·n actions; sample j of state i is column
// i·n + j of `actions` and of the result. The state part runs on B columns, the action part on
// B·n. For discrete actions `actions` has one row holding the action index.
#ifndef QWR_ALGORITHMS_NN_Q_NETWORK_H_
#define QWR_ALGORITHMS_NN_Q_NETWORK_H_

#include <cstdint>
#include <vector>

#include "algorithms/nn/dense.h"
#include "algorithms/nn/gemm.h"
#include "algorithms/nn/layer_norm.h"
#include "algorithms/nn/mlp.h"
#include "algorithms/nn/tensor.h"
#include "core/rng.h"
#include "core/serialize.h"

namespace qwr::nn {

// Shape of a Q network.
struct QNetworkSpec {
  BodySpec body;                 // state body: MLP {256, 256} (MuJoCo) or a conv body
  int width = 256;               // H: state projection, action embedding and hidden layer
  int action_dim = 0;            // continuous actions: their dimension (0 if discrete)
  int num_actions = 0;           // discrete actions: their count (0 if continuous)
  double layer_norm_eps = 1e-6;  // trax's LayerNorm default
  double head_init = 1e-6;       // value head weights ~ U(±head_init), bias 0

  bool discrete() const { return num_actions > 0; }
  // rows of the `actions` matrix: action_dim, or 1 (the index) when discrete
  int action_rows() const { return discrete() ? 1 : action_dim; }
};

template <typename T>
class QNetwork {
 public:
  explicit QNetwork(const QNetworkSpec& spec);

  const QNetworkSpec& spec() const { return spec_; }

  // Glorot-uniform body, state projection, embedding and hidden layer, LayerNorm gain 1 and
  // bias 0, value head U(±head_init); all draws from `rng`, in parameter order.
  void Init(core::Rng& rng);

  // Inference: q (1 × B·n) for B states and B·n actions. Overwrites the training caches.
  const Mat<T>& Evaluate(const ConstRef<T>& obs, const ConstRef<T>& actions, int n);
  // Training forward: as Evaluate, and keeps what Backward needs (copies of obs and actions).
  const Mat<T>& Forward(const ConstRef<T>& obs, const ConstRef<T>& actions, int n);
  // After Forward: given dL/dq (1 × B·n), sets the gradient of every parameter.
  void Backward(const ConstRef<T>& dq);

  // Views of all parameter blocks in a fixed order: body, state projection, action embedding,
  // LayerNorm, hidden, head. Valid while this network lives (also after copy-assignment to
  // it, which keeps the buffers).
  ParamList<T> Params();
  ConstParamList<T> Params() const;
  // bf16 evaluation (float networks, libxsmm build): the state projection and the hidden layer
  // multiply bf16-rounded weights and activations with fp32 accumulation; everything else,
  // and the parameters themselves, stay fp32. Only Evaluate is allowed on such a network (the
  // target network: no gradient flows through it). The rounded weights are refreshed by Init,
  // CopyParamsFrom and Load; call SetBf16 again after changing parameters any other way.
  void SetBf16(bool bf16);
  bool bf16() const { return bf16_; }

  // Copies parameter values from `other` (same spec), e.g. the target-network sync.
  void CopyParamsFrom(QNetwork& other);

  // Bit-exact parameter round trip.
  void Save(core::Writer& out) const;
  void Load(core::Reader& in);
  uint64_t ParameterHash() const;
  bool ParametersFinite() const;

 private:
  // the blocks of Params() into a list of either kind (Self: this class, const or not)
  template <typename List, typename Self>
  static List CollectParams(Self& self);
  const Mat<T>& Run(const ConstRef<T>& obs, const ConstRef<T>& actions, int n, bool training);
  // blocked evaluation: columns per block, and one workspace per GEMM thread
  static constexpr Eigen::Index kEvalBlock = 64;
  struct BlockWorkspace {
    Mat<T> te, h, z;
    Bf16Activations packed_h;
  };
  const Mat<T>& RunBlocked(const ConstRef<T>& obs, const ConstRef<T>& actions, int n);
  void EvalBlock(BlockWorkspace& w, const ConstRef<T>& actions, int n, Eigen::Index k0,
                 Eigen::Index cols);
  void CheckShapes(const ConstRef<T>& obs, const ConstRef<T>& actions, int n) const;
  int ActionIndex(T value) const;
  void PackBf16();

  QNetworkSpec spec_;
  Body<T> body_;
  Dense<T> state_proj_, embed_, hidden_, head_;
  LayerNorm<T> norm_;

  // workspaces (resized on first use for a batch shape, then reused)
  const Mat<T>* features_ = nullptr;  // body output of the last forward
  Mat<T> obs_, actions_;              // training copies
  std::vector<int> index_;            // discrete action indices
  Mat<T> x_;                          // H × B: state projection
  Mat<T> te_;                         // H × B·n: tanh(e)
  Mat<T> xhat_;                       // H × B·n: normalized gate (training)
  Eigen::Matrix<T, 1, Eigen::Dynamic> inv_std_;
  Mat<T> h_;                            // H × B·n: LayerNorm output
  Mat<T> z_;                            // H × B·n: ReLU(Dense_H(h))
  Mat<T> q_;                            // 1 × B·n
  Mat<T> dz_, dh_, de_, dx_;            // gradients
  std::vector<BlockWorkspace> blocks_;  // blocked evaluation
  // cached views for CopyParamsFrom, built on first use; a copy of the network rebuilds them
  // because their owner is another object
  ParamList<T> params_;
  const QNetwork* params_owner_ = nullptr;
  // bf16 evaluation: rounded weights and activations
  bool bf16_ = false;
  Bf16Weights state_proj_q_, hidden_q_;
  Bf16Activations packed_features_, packed_h_;
};

}  // namespace qwr::nn

#endif  // QWR_ALGORITHMS_NN_Q_NETWORK_H_
