// Q-Value Weighted Regression (Kozakowski et al. 2021, Algorithm 2; docs/references.md says
// where it follows trax): a Q network trained on multi-step TD(λ) targets whose bootstrap V_F
// aggregates n actions sampled from the stored behaviour distribution μ, and an actor trained by
// weighted regression on actions sampled from μ scored by the learned Q.
#ifndef QWR_ALGORITHMS_QWR_QWR_AGENT_H_
#define QWR_ALGORITHMS_QWR_QWR_AGENT_H_

#include <memory>
#include <vector>

#include "algorithms/actor.h"
#include "algorithms/agent.h"
#include "algorithms/nn/q_network.h"
#include "algorithms/qwr/settings.h"
#include "algorithms/weight_stats.h"
#include "core/rng.h"

namespace qwr::algorithms::qwr {

// The actor's coefficients c_ij = μ_ij · min(exp(adv_ij / β), w_max) for B states × n actions
// (column i·n + j), from Q values in reward units; adv_ij = Q_ij − Σ_j μ_ij Q_ij, normalized
// over the batch if enabled; μ_ij = 1/n for sampled actions, μ(a_j) for enumerated ones.
WeightStats ActorCoefficients(const Eigen::Ref<const Matf>& q, const Eigen::Ref<const Matf>& mu,
                              int n, const QwrSettings& s, Eigen::Ref<Matf> coeffs);

class QwrAgent : public Agent {
 public:
  QwrAgent(const QwrSettings& settings, const core::Spaces& spaces, uint64_t seed);

  int dist_param_size() const override { return actor_.dist_size(); }
  DataSchedule schedule() const override;
  void Act(std::span<const double> obs, ActMode mode, std::span<double> action,
           std::span<float> dist_params) override;
  IterationStats Train(replay::ReplayBuffer& buffer, int iteration) override;
  void Save(core::Writer& out) const override;
  void Load(core::Reader& in) override;
  uint64_t ParameterHash() const override;
  bool ParametersFinite() const override;

  // --- the pieces of Train, public for tests and benchmarks

  // draws B slice starts and, for each, T next-state slots (padded with the last real one
  // after an episode end) with n actions each from the stored μ
  void SampleCriticBatch(const replay::ReplayBuffer& buffer);
  // V_F of every slot from the target network, then the TD(λ) target of every slice (reward
  // units), into targets()
  void ComputeTargets(const replay::ReplayBuffer& buffer);
  // one critic update on the sampled batch and its targets; returns the loss
  double UpdateCritic(const replay::ReplayBuffer& buffer);
  // one actor step (sampling included), scored by the critic as of the last Train (or
  // construction / Load); returns the loss
  double ActorStep(const replay::ReplayBuffer& buffer);
  void SyncTarget() { target_.CopyParamsFrom(critic_); }
  // target_cache: V_F of every buffer row from the (just synced) target network, with n
  // actions drawn once per row from its stored μ; ComputeTargets then reads V_F from it until
  // the next sync instead of evaluating the target network per use
  void RefreshTargetCache(const replay::ReplayBuffer& buffer);
  void UpdateNormalizer(const replay::ReplayBuffer& buffer) { normalizer_.Update(buffer); }

  const std::vector<int64_t>& starts() const { return starts_; }
  const std::vector<int>& lengths() const { return lengths_; }
  const std::vector<int64_t>& next_rows() const { return next_rows_; }
  const Matf& next_actions() const { return next_actions_; }
  const Matf& next_mu() const { return next_mu_; }
  const Eigen::VectorXf& targets() const { return targets_; }
  nn::QNetwork<float>& target_network() { return target_; }
  nn::QNetwork<float>& critic() { return critic_; }
  const ObsNormalizer& normalizer() const { return normalizer_; }
  const QwrSettings& settings() const { return s_; }
  bool enumerate() const { return enumerate_; }
  int samples() const { return s_.n_samples; }
  // 1/(1-γ) when Q is in reward units, else 1
  double value_scale() const { return scale_; }

 private:
  QwrSettings s_;
  core::Spaces spaces_;
  bool enumerate_;
  double scale_;
  core::Rng init_rng_, rng_;
  ObsNormalizer normalizer_;
  Actor actor_;
  // critic_eval_ is the critic during the actor phase (the critic is fixed then): a copy with
  // workspaces of its own, so that neither phase reallocates when the batch shape changes
  nn::QNetwork<float> critic_, target_, critic_eval_;
  Optimizer actor_opt_, critic_opt_;

  // critic batch (fixed shapes: no allocation per step)
  std::vector<int64_t> starts_, next_rows_;
  std::vector<int> lengths_;
  Matf obs_, actions_, next_obs_, next_actions_, next_mu_, dq_;
  Eigen::VectorXf v_next_, targets_;
  std::vector<float> q_reward_, rewards_;
  std::unique_ptr<bool[]> terminated_;
  // actor batch
  std::vector<int64_t> actor_rows_;
  Matf actor_obs_, actor_actions_, actor_mu_, q_, coeffs_;
  Matf act_obs_;
  // target cache (settings.target_cache)
  std::vector<float> v_cache_;
  std::vector<int64_t> cache_rows_;
  Matf cache_obs_, cache_actions_, cache_mu_;
  // per-iteration sums of the diagnostics
  double mean_q_ = 0, mean_target_ = 0;
  WeightStats weight_sums_;
};

}  // namespace qwr::algorithms::qwr

#endif  // QWR_ALGORITHMS_QWR_QWR_AGENT_H_
