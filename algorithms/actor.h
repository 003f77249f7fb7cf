// What QWR and AWR share: the observation normalizer, the actor (policy network over optional
// random Fourier features), acting, the distribution μ stored with every step, sampling from a
// stored μ, and the weighted log-likelihood actor step both algorithms reduce to.
#ifndef QWR_ALGORITHMS_ACTOR_H_
#define QWR_ALGORITHMS_ACTOR_H_

#include <memory>
#include <span>
#include <vector>

#include "algorithms/agent.h"
#include "algorithms/nn/normalizer.h"
#include "algorithms/nn/optimizers.h"
#include "algorithms/nn/policy_network.h"
#include "algorithms/policy_settings.h"
#include "core/rng.h"
#include "core/spaces.h"

namespace qwr::algorithms {

using Matf = nn::Mat<float>;

// The body of an actor or critic: an MLP for vector observations, MinAtar's conv layer (16
// filters 3×3 stride 1, ReLU) followed by dense `hidden` layers for image observations.
nn::BodySpec MakeBody(const std::vector<int>& obs_shape, const std::vector<int>& hidden);

// Observation normalization shared by actor and critic: running mean/std over the first
// `samples` observations, then frozen; x' = clip((x - mean) / (max(std, floor) + 1e-5)), or the
// identity. It also measures what it hands the networks (TakeStats).
class ObsNormalizer {
 public:
  ObsNormalizer(const core::Spaces& spaces, const ObsNormSettings& settings);
  // feeds the step rows of the latest iteration (until frozen) and refreshes the float scale
  void Update(const replay::ReplayBuffer& buffer);
  // column b of `out` = normalized observation of `rows[b]`
  // (diagnostics pass record = false: they stay out of TakeStats)
  void Batch(const replay::ReplayBuffer& buffer, std::span<const int64_t> rows,
             Eigen::Ref<Matf> out, bool record = true) const;
  // one observation; `record` (the exploring policy's inputs) enters the statistics
  void One(std::span<const double> obs, Eigen::Ref<Matf> out, bool record = false) const;
  void Save(core::Writer& out) const;
  void Load(core::Reader& in);

  bool identity() const { return identity_; }
  // appends obs_norm_abs_max (the largest |normalized input| before the clip) and
  // obs_clipped_fraction over the inputs since the last call (training batches and the
  // exploring policy's observations), then resets them
  void TakeStats(IterationStats& stats);

 private:
  void Refresh();
  // normalizes and clips one observation; `record` enters it into the statistics
  void Normalize(const float* x, float* out, bool record) const;
  ObsNormSettings settings_;
  bool identity_;
  nn::RunningNormalizer stats_;
  Eigen::VectorXf mean_, inv_scale_;
  mutable std::vector<float> one_;  // One()'s observation as float
  // what the networks were handed since the last TakeStats
  mutable double abs_max_ = 0;
  mutable int64_t clipped_ = 0, seen_ = 0;
};

// The agents' choice of optimizer, made from their settings: Adam or SGD with momentum, owned
// as an nn::Optimizer. Default-constructed it holds none (Save and Load then do nothing).
class Optimizer {
 public:
  static Optimizer Adam(nn::ParamList<float> params, double lr, double clip);
  static Optimizer Sgd(nn::ParamList<float> params, double lr, double momentum, double clip);
  double Step() { return impl_->Step(); }
  void Save(core::Writer& out) const;
  void Load(core::Reader& in);

 private:
  std::unique_ptr<nn::Optimizer<float>> impl_;
};

class Actor {
 public:
  Actor(const PolicySettings& settings, const core::Spaces& spaces, core::Rng& init_rng);

  bool discrete() const { return discrete_; }
  // rows of an action column: the action dimension, or 1 (the index)
  int action_rows() const { return action_rows_; }
  // μ: the Gaussian mean (and log-std if learned), or the logits
  int dist_size() const { return dist_size_; }

  // acts on one normalized observation (column); writes action and μ
  void Act(const Eigen::Ref<const Matf>& obs_norm, ActMode mode, core::Rng& rng,
           std::span<double> action, std::span<float> dist);

  // n actions per row drawn from the stored μ of `rows` into `out` (in env units; action_rows ×
  // rows·n, sample j of row i in column i·n + j). With `enumerate` (discrete, n = |A|) the actions
  // are 0..|A|-1 and `mu_probs` (1 × rows·n) receives μ(a); otherwise it is filled with 1/n.
  void SampleFromStored(const replay::ReplayBuffer& buffer, std::span<const int64_t> rows, int n,
                        bool enumerate, core::Rng& rng, Eigen::Ref<Matf> out,
                        Eigen::Ref<Matf> mu_probs) const;

  // One ascent step on J = (1/B) Σ_i Σ_j c_ij log π(a_ij | s_i) for B states (columns of
  // obs_norm) and n actions each; `mean_penalty`, if positive, adds AWR's action-bound
  // penalty on Gaussian means outside [-1, 1]·bound with that weight. Returns the loss -J
  // (plus penalty).
  double Step(const Eigen::Ref<const Matf>& obs_norm, const Eigen::Ref<const Matf>& actions, int n,
              const Eigen::Ref<const Matf>& coeffs, Optimizer& optimizer, double mean_penalty = 0);

  // diagnostics on buffer states: fraction where the mode equals the buffer action (discrete;
  // NaN for continuous), mean log-probability of the buffer actions, mean entropy
  struct BufferFit {
    double agreement = 0, logprob = 0, entropy = 0;
  };
  BufferFit FitOnBuffer(const replay::ReplayBuffer& buffer, std::span<const int64_t> rows,
                        const Eigen::Ref<const Matf>& obs_norm);

  nn::ParamList<float> Params() { return policy_.Params(); }
  void Save(core::Writer& out) const;
  void Load(core::Reader& in);
  uint64_t ParameterHash() const;
  bool ParametersFinite() const { return policy_.ParametersFinite(); }
  double log_std_mean() const { return policy_.log_std().cast<double>().mean(); }

 private:
  // policy input of normalized observations: themselves, or sqrt(2/F) cos(W x + b)
  const Matf& Features(const Eigen::Ref<const Matf>& obs_norm);
  // env-unit actions in the Gaussian's units ((a - mid) / half-range when normalizing)
  const Matf& PolicyUnits(const Eigen::Ref<const Matf>& actions);

  PolicySettings settings_;
  core::ActionSpace space_;
  bool discrete_;
  int action_rows_, dist_size_;
  bool normalize_actions_ = false;
  Eigen::VectorXf a_mid_, a_half_;  // a = mid + half · u (0 and 1 when not normalizing)
  Matf fourier_w_;
  Eigen::VectorXf fourier_b_;
  nn::PolicyNetwork<float> policy_;
  // workspaces
  Matf features_, expanded_, grad_out_, dexp_, logp_, policy_actions_;
  Eigen::VectorXf dlog_std_;
  mutable std::vector<double> probs_;  // softmax scratch (sized once)
};

// How the policy fits the buffer's own actions (the state-determines-action diagnostics), on an
// evenly strided subset of at most 2000 step rows: appends policy_entropy,
// buffer_action_logprob and, for discrete actions, buffer_action_agreement, or for Gaussians
// policy_log_std (the mean log-std).
void AppendFitStats(IterationStats& stats, const replay::ReplayBuffer& buffer,
                    const ObsNormalizer& normalizer, Actor& actor);

}  // namespace qwr::algorithms

#endif  // QWR_ALGORITHMS_ACTOR_H_
