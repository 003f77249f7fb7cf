#include "algorithms/nn/q_network.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <type_traits>

#include "algorithms/nn/gemm.h"
#include "core/error.h"

namespace qwr::nn {
namespace {

// te = tanh(W a + b) per block of columns
template <typename T>
class EmbedTanhPass final : public ColumnEpilogue<T> {
 public:
  EmbedTanhPass(Mat<T>& te, const Vec<T>& b) : te_(te), b_(b) {}
  void operator()(Eigen::Index begin, Eigen::Index end) override {
    for (Eigen::Index k = begin; k < end; ++k) {
      te_.col(k) = (te_.col(k) + b_).array().tanh().matrix();
    }
  }

 private:
  Mat<T>& te_;
  const Vec<T>& b_;
};

// z = ReLU(z + b) per block of columns; with fuse_head also q = w_q · z + b_q while the block is
// in cache (the blocked backend; Eigen's build keeps its separate GEMV for the portable bits)
template <typename T>
class HiddenPass final : public ColumnEpilogue<T> {
 public:
  HiddenPass(Mat<T>& z, const Vec<T>& b, const Mat<T>& w_head, T b_head, Mat<T>& q, bool fuse_head)
      : z_(z), b_(b), w_head_(w_head), b_head_(b_head), q_(q), fuse_head_(fuse_head) {}
  void operator()(Eigen::Index begin, Eigen::Index end) override {
    const auto wq = w_head_.row(0).transpose();
    for (Eigen::Index k = begin; k < end; ++k) {
      z_.col(k) = (z_.col(k) + b_).cwiseMax(T(0));
      if (fuse_head_) q_(0, k) = z_.col(k).dot(wq) + b_head_;
    }
  }

 private:
  Mat<T>& z_;
  const Vec<T>& b_;
  const Mat<T>& w_head_;
  T b_head_;
  Mat<T>& q_;
  bool fuse_head_;
};

}  // namespace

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
  PackBf16();
}

template <typename T>
void QNetwork<T>::SetBf16(bool bf16) {
  if constexpr (!std::is_same_v<T, float>) {
    if (bf16) throw core::UsageError("QNetwork: bf16 needs a float network");
  }
  if (bf16 && !HaveBf16Gemm()) {
    throw core::UsageError("precision = bf16 needs the libxsmm GEMM backend; this build has " +
                           GemmBackendString() + " (configure without -DQWR_PORTABLE=ON)");
  }
  bf16_ = bf16;
  PackBf16();
}

template <typename T>
void QNetwork<T>::PackBf16() {
  if constexpr (std::is_same_v<T, float>) {
    if (!bf16_) return;
    state_proj_q_.Pack(state_proj_.w());
    hidden_q_.Pack(hidden_.w());
  }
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
  CheckShapes(obs, actions, n);
  const bool kFusedHead = GemmBlocksColumns();
  if (bf16_ && training) {
    throw core::RuntimeError("QNetwork: a bf16 network only evaluates (no training forward)");
  }
  // state part, once per state
  features_ = &body_.Forward(obs);
  x_.resize(width, b);
  if constexpr (std::is_same_v<T, float>) {
    if (bf16_) {
      packed_features_.Pack(*features_);
      MatMulBf16(state_proj_q_, packed_features_, x_);
    }
  }
  if (!bf16_) {
    MatMul<T>(state_proj_.w(), /*trans_a=*/false, *features_, /*trans_b=*/false, x_);
  }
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
    EmbedTanhPass<T> embed_tanh(te_, embed_.b());
    MatMul<T>(embed_.w(), /*trans_a=*/false, actions, /*trans_b=*/false, te_,
              /*accumulate=*/false, &embed_tanh);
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

  // hidden layer with bias + ReLU (and, with the blocked backend, the head) fused per block of
  // columns
  z_.resize(width, bn);
  q_.resize(1, bn);
  HiddenPass<T> hidden_pass(z_, hidden_.b(), head_.w(), head_.b()(0), q_, kFusedHead);
  if constexpr (std::is_same_v<T, float>) {
    if (bf16_) {
      packed_h_.Pack(h_);
      MatMulBf16(hidden_q_, packed_h_, z_, &hidden_pass);
    }
  }
  if (!bf16_) {
    MatMul<T>(hidden_.w(), /*trans_a=*/false, h_, /*trans_b=*/false, z_, /*accumulate=*/false,
              &hidden_pass);
  }
  if (!kFusedHead) {
    q_.noalias() = head_.w() * z_;
    q_.array() += head_.b()(0);
  }
  return q_;
}

template <typename T>
const Mat<T>& QNetwork<T>::Evaluate(const ConstRef<T>& obs, const ConstRef<T>& actions, int n) {
  // the blocked backend evaluates the action part block by block in cache; Eigen's build keeps
  // the whole-matrix path (its GEMM blocking, and so its bits, depend on the column count)
  if (GemmBlocksColumns()) return RunBlocked(obs, actions, n);
  return Run(obs, actions, n, /*training=*/false);
}

template <typename T>
const Mat<T>& QNetwork<T>::RunBlocked(const ConstRef<T>& obs, const ConstRef<T>& actions, int n) {
  const Eigen::Index b = obs.cols(), bn = actions.cols(), width = spec_.width;
  CheckShapes(obs, actions, n);
  // state part, once per state
  features_ = &body_.Forward(obs);
  x_.resize(width, b);
  if constexpr (std::is_same_v<T, float>) {
    if (bf16_) {
      packed_features_.Pack(*features_);
      MatMulBf16(state_proj_q_, packed_features_, x_);
    }
  }
  if (!bf16_) MatMul<T>(state_proj_.w(), /*trans_a=*/false, *features_, /*trans_b=*/false, x_);
  x_.colwise() += state_proj_.b();

  // action part per block of columns: embedding + tanh, gate + LayerNorm, hidden + ReLU and the
  // head, each on a width × kBlock block that stays in L1/L2 (no width × B·n matrix is written);
  // blocks are split over the GEMM threads, each with its own workspace
  if (spec_.discrete()) {
    for (Eigen::Index k = 0; k < bn; ++k) ActionIndex(actions(0, k));  // throws on bad input
  }
  const int threads = GemmThreads();
  if (static_cast<int>(blocks_.size()) < threads) blocks_.resize(threads);
  q_.resize(1, bn);
  struct Job {
    QNetwork* net;
    const ConstRef<T>* actions;
    int n;
    Eigen::Index bn;
  } job{this, &actions, n, bn};
  ParallelFor((bn + kEvalBlock - 1) / kEvalBlock,
              [](void* ctx, int worker, Eigen::Index first, Eigen::Index last) {
                const Job& j = *static_cast<const Job*>(ctx);
                for (Eigen::Index blk = first; blk < last; ++blk) {
                  j.net->EvalBlock(j.net->blocks_[worker], *j.actions, j.n, blk * kEvalBlock,
                                   std::min(kEvalBlock, j.bn - blk * kEvalBlock));
                }
              },
              &job);
  return q_;
}

template <typename T>
void QNetwork<T>::EvalBlock(BlockWorkspace& w, const ConstRef<T>& actions, int n, Eigen::Index k0,
                            Eigen::Index cols) {
  const Eigen::Index width = spec_.width;
  w.te.resize(width, kEvalBlock);
  w.h.resize(width, kEvalBlock);
  w.z.resize(width, kEvalBlock);
  const T inv_width = T(1) / T(width);
  const T eps = T(spec_.layer_norm_eps);
  const auto& gain = norm_.gain();
  const auto& bias = norm_.bias();
  const auto& hb = hidden_.b();
  const auto wq = head_.w().row(0).transpose();
  const T bq = head_.b()(0);
  auto te = w.te.leftCols(cols);
  if (spec_.discrete()) {
    for (Eigen::Index c = 0; c < cols; ++c) {
      te.col(c) = embed_.w().col(static_cast<Eigen::Index>(std::lround(actions(0, k0 + c))));
    }
  } else {
    MatMul<T>(embed_.w(), /*trans_a=*/false, actions.middleCols(k0, cols), /*trans_b=*/false, te);
  }
  for (Eigen::Index c = 0; c < cols; ++c) {
    auto g = w.h.col(c);
    // the discrete embedding is a lookup without bias (as in Run)
    if (spec_.discrete()) {
      g.noalias() = x_.col((k0 + c) / n).cwiseProduct(te.col(c).array().tanh().matrix());
    } else {
      g.noalias() =
          x_.col((k0 + c) / n).cwiseProduct((te.col(c) + embed_.b()).array().tanh().matrix());
    }
    const T mean = g.sum() * inv_width;
    g.array() -= mean;
    const T inv = T(1) / std::sqrt(g.squaredNorm() * inv_width + eps);
    g.array() = (g.array() * inv) * gain.array() + bias.array();
  }
  auto z = w.z.leftCols(cols);
  if constexpr (std::is_same_v<T, float>) {
    if (bf16_) {
      w.packed_h.Pack(w.h.leftCols(cols));
      MatMulBf16(hidden_q_, w.packed_h, z);
    }
  }
  if (!bf16_) MatMul<T>(hidden_.w(), /*trans_a=*/false, w.h.leftCols(cols), /*trans_b=*/false, z);
  for (Eigen::Index c = 0; c < cols; ++c) {
    q_(0, k0 + c) = (z.col(c) + hb).cwiseMax(T(0)).dot(wq) + bq;
  }
}

template <typename T>
void QNetwork<T>::CheckShapes(const ConstRef<T>& obs, const ConstRef<T>& actions, int n) const {
  const Eigen::Index b = obs.cols(), bn = actions.cols();
  if (n < 1 || bn != b * n || actions.rows() != spec_.action_rows() ||
      obs.rows() != body_.in_size()) {
    throw core::RuntimeError("QNetwork: shapes do not match (obs " + std::to_string(obs.rows()) +
                             "x" + std::to_string(b) + ", actions " +
                             std::to_string(actions.rows()) + "x" + std::to_string(bn) + ", n " +
                             std::to_string(n) + ")");
  }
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
  MatMul<T>(hidden_.w(), /*trans_a=*/true, dz_, /*trans_b=*/false, dh_);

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
template <typename List, typename Self>
List QNetwork<T>::CollectParams(Self& self) {
  List out;
  self.body_.AppendParams(out);
  self.state_proj_.AppendParams(out);
  self.embed_.AppendParams(out, /*include_bias=*/!self.spec_.discrete());
  self.norm_.AppendParams(out);
  self.hidden_.AppendParams(out);
  self.head_.AppendParams(out);
  return out;
}

template <typename T>
ParamList<T> QNetwork<T>::Params() {
  return CollectParams<ParamList<T>>(*this);
}

template <typename T>
ConstParamList<T> QNetwork<T>::Params() const {
  return CollectParams<ConstParamList<T>>(*this);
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
  PackBf16();
}

template <typename T>
void QNetwork<T>::Save(core::Writer& out) const {
  out.Tag("nn.qnetwork");
  SaveParams(out, Params());
}

template <typename T>
void QNetwork<T>::Load(core::Reader& in) {
  in.Tag("nn.qnetwork");
  LoadParams(in, Params());
  PackBf16();
}

template <typename T>
uint64_t QNetwork<T>::ParameterHash() const {
  return HashParams(Params());
}

template <typename T>
bool QNetwork<T>::ParametersFinite() const {
  return ParamsFinite(Params());
}

template class QNetwork<float>;
template class QNetwork<double>;

}  // namespace qwr::nn
