// Soft Actor-Critic as CleanRL's sac_continuous_action.py runs it (vwxyzjn/cleanrl at
// fe8d8a03c41a7ef5b523e2e354bd01c363e786bb; line numbers below refer to that file): twin Q
// networks with Polyak-averaged targets, a tanh-squashed Gaussian actor with a state-dependent
// log-std bounded to [log_std_min, log_std_max], automatic entropy tuning toward -|A|, uniform
// random actions for the first learning_starts steps, then one gradient step per env step
// (the harness's train cadence, schedule().train_every = 1) with the actor and temperature
// updated policy_frequency times every policy_frequency steps. Continuous actions only.
#ifndef QWR_ALGORITHMS_SAC_SAC_AGENT_H_
#define QWR_ALGORITHMS_SAC_SAC_AGENT_H_

#include <cstdint>
#include <vector>

#include "algorithms/agent.h"
#include "algorithms/nn/dense.h"
#include "algorithms/nn/mlp.h"
#include "algorithms/nn/optimizers.h"
#include "algorithms/sac/settings.h"
#include "core/rng.h"

namespace qwr::algorithms::sac {

using Matf = nn::Mat<float>;

// The tanh-squashed Gaussian of CleanRL's Actor (sac_continuous_action.py:129-151) over a head
// output (2A × B: rows 0..A-1 the mean, A..2A-1 the raw log-std) and noise ξ (A × B):
//   log_std = lo + (hi - lo) (tanh(raw) + 1) / 2,   u = mean + exp(log_std) ξ,
//   y = tanh(u),   a = scale y + bias,
//   log π(a) = Σ_d [log N(u; mean, σ²) - log(scale (1 - y²) + 1e-6)].
struct SquashedGaussian {
  float lo = -5, hi = 2;
  Eigen::VectorXf scale, bias;  // (high - low) / 2 and (high + low) / 2 per dimension

  // Fills log_std, y (A × B), action (A × B) and logp (1 × B).
  void Forward(const Eigen::Ref<const Matf>& head, const Eigen::Ref<const Matf>& xi,
               Eigen::Ref<Matf> log_std, Eigen::Ref<Matf> y, Eigen::Ref<Matf> action,
               Eigen::Ref<Matf> logp) const;
  // Gradient of a loss L(action, logp) through the reparameterized sample (ξ fixed), given
  // dL/daction (A × B) and dL/dlogp (1 × B): dhead (2A × B). The Normal's own log-density
  // contributes 0 to d/dmean and -1 to d/dlog_std (u - mean = σ ξ).
  void Backward(const Eigen::Ref<const Matf>& head, const Eigen::Ref<const Matf>& xi,
                const Eigen::Ref<const Matf>& log_std, const Eigen::Ref<const Matf>& y,
                const Eigen::Ref<const Matf>& daction, const Eigen::Ref<const Matf>& dlogp,
                Eigen::Ref<Matf> dhead) const;
  // The evaluation action scale tanh(mean) + bias (sac_continuous_action.py:150).
  void Mode(const Eigen::Ref<const Matf>& head, Eigen::Ref<Matf> action) const;
};

class SacAgent : public Agent {
 public:
  // UsageError for a discrete action space.
  SacAgent(const SacSettings& settings, const core::Spaces& spaces, uint64_t seed);

  // μ: the actor's mean and log-std before the squashing (2A)
  int dist_param_size() const override { return 2 * action_dim_; }
  DataSchedule schedule() const override;
  void Act(std::span<const double> obs, ActMode mode, std::span<double> action,
           std::span<float> dist_params) override;
  void TrainStep(replay::ReplayBuffer& buffer, int64_t env_steps) override;
  // the means of the iteration's updates
  IterationStats Train(replay::ReplayBuffer& buffer, int iteration) override;
  void Save(core::Writer& out) const override;
  void Load(core::Reader& in) override;
  uint64_t ParameterHash() const override;
  bool ParametersFinite() const override;

  // The pieces of one update, in the order Update runs them (public for the tests and the
  // allocation test): a batch of transitions; the Q step on it; one actor step; one
  // temperature step; the Polyak update of the targets.
  void SampleBatch(const replay::ReplayBuffer& buffer);
  void QStep();
  void ActorStep();
  void TemperatureStep();
  void PolyakUpdate();
  // one whole update at CleanRL's global_step (0-based env step index)
  void Update(const replay::ReplayBuffer& buffer, int64_t global_step);

  double alpha() const { return alpha_; }
  float log_alpha() const { return log_alpha_(0); }
  double target_entropy() const { return target_entropy_; }
  // the temperature loss's gradient d/dlog_alpha of the last TemperatureStep
  double last_alpha_grad() const { return last_alpha_grad_; }
  const SquashedGaussian& squash() const { return squash_; }
  nn::ParamList<float>& q_params() { return q_params_; }
  nn::ParamList<float>& target_params() { return target_params_; }
  const Matf& batch_obs() const { return obs_; }

 private:
  // the actor's head (2A × B) on obs (O × B)
  const Matf& ActorHead(const Eigen::Ref<const Matf>& obs);
  // samples the policy on obs into the policy workspaces; action and logp land in pi_, logp_
  void SamplePolicy(const Eigen::Ref<const Matf>& obs);
  // acting on one observation: the actor's head by a column product (no workspace resizing)
  void ActHead(std::span<const double> obs);

  SacSettings s_;
  core::ActionSpace space_;
  int obs_dim_, action_dim_;
  double target_entropy_;
  core::Rng init_rng_, rng_;
  int64_t acts_ = 0;  // exploring actions taken (CleanRL's global_step when acting)

  nn::Mlp<float> trunk_;   // obs → hidden (ReLU)
  nn::Dense<float> head_;  // hidden → 2A
  nn::Mlp<float> q1_, q2_, q1_target_, q2_target_;
  nn::ParamList<float> actor_params_, q_params_, target_params_;
  Eigen::VectorXf log_alpha_, log_alpha_grad_;
  double alpha_ = 1.0;
  double last_alpha_grad_ = 0;
  nn::Adam<float> actor_opt_, q_opt_, alpha_opt_;
  SquashedGaussian squash_;

  // batch workspaces (fixed shapes after construction)
  std::vector<int64_t> rows_;
  Matf obs_, next_obs_, actions_, rewards_, not_done_;
  Matf q_in_, target_, dq_, xi_, log_std_, y_, pi_, logp_, dlogp_, dhead_, dpi_;
  // acting workspaces
  std::vector<Eigen::VectorXf> act_h_;
  Eigen::VectorXf act_obs_, act_head_;
  Matf act_xi_, act_log_std_, act_y_, act_a_, act_logp_;

  // sums over the iteration's updates
  struct Sums {
    double updates = 0, actor_updates = 0, q_loss = 0, q_value = 0, actor_loss = 0, alpha_loss = 0,
           logp = 0;
  } sums_;
};

}  // namespace qwr::algorithms::sac

#endif  // QWR_ALGORITHMS_SAC_SAC_AGENT_H_
