// Proximal Policy Optimization as CleanRL's ppo_continuous_action.py runs it (vwxyzjn/cleanrl at
// fe8d8a03c41a7ef5b523e2e354bd01c363e786bb; line numbers below refer to that file, gym wrappers
// to gymnasium 0.29.1, which it pins): num_steps-step rollouts (the harness's train cadence,
// schedule().train_every = num_steps), GAE(λ), update_epochs epochs of num_minibatches shuffled
// minibatches of the clipped surrogate with a clipped value loss, one Adam over separate tanh
// actor-mean and critic MLPs with orthogonal initialization and a state-independent log-std,
// global gradient-norm clipping and a linearly annealed learning rate. The env wrappers become
// agent state: observations are normalized by running statistics (frozen in evaluation) and
// clipped, rewards are divided by the running std of the discounted return and clipped; the
// harness stores the env's raw rewards and returns. Actions are sampled unclipped (the
// log-probabilities use the sample); the harness clips them to the box before the env, as
// gym's ClipAction does. Continuous actions only.
//
// Departure: gym's NormalizeObservation also counts the last observation of every episode,
// which no agent acts on and the harness does not show the agent; our statistics skip it.
#ifndef QWR_ALGORITHMS_PPO_PPO_AGENT_H_
#define QWR_ALGORITHMS_PPO_PPO_AGENT_H_

#include <cstdint>
#include <span>
#include <vector>

#include "algorithms/agent.h"
#include "algorithms/nn/mlp.h"
#include "algorithms/nn/optimizers.h"
#include "algorithms/ppo/settings.h"
#include "core/rng.h"

namespace qwr::algorithms::ppo {

using Matf = nn::Mat<float>;

// gym's RunningMeanStd (gymnasium/wrappers/normalize.py): mean 0, var 1, count 1e-4, merged
// with each sample by the parallel-variance formula (a single sample has variance 0).
class RunningMeanStd {
 public:
  explicit RunningMeanStd(int dim = 1);
  void Update(std::span<const double> x);
  double mean(int i) const { return mean_[i]; }
  double var(int i) const { return var_[i]; }
  double count() const { return count_; }
  void Save(core::Writer& out) const;
  void Load(core::Reader& in);

 private:
  std::vector<double> mean_, var_;
  double count_ = 1e-4;
};

// GAE over one rollout (ppo_continuous_action.py:232-246): done[t] is the end (termination or
// truncation) of step t, next_value V of the state after the last step:
//   δ_t = r_t + γ V_{t+1} (1 - done_t) - V_t,  A_t = δ_t + γ λ (1 - done_t) A_{t+1}.
void ComputeGae(std::span<const float> rewards, std::span<const uint8_t> done,
                std::span<const float> values, float next_value, double gamma, double lambda,
                std::span<float> advantages);

// The clipped surrogate of one sample, loss = max(-A r, -A clip(r, 1 - c, 1 + c))
// (:280-282), and its derivative in r with torch's conventions: clamp passes the gradient on
// [1 - c, 1 + c] including the ends, max splits it evenly on a tie.
struct Surrogate {
  double loss = 0, dloss_dratio = 0;
};
Surrogate ClippedSurrogate(double ratio, double advantage, double clip);

// The learning rate of update k (1-based) of anneal_steps / num_steps (:201-205), never below 0.
double AnnealedLearningRate(const PpoSettings& s, int64_t update);

class PpoAgent : public Agent {
 public:
  // UsageError for a discrete action space or minibatches larger than a rollout.
  PpoAgent(const PpoSettings& settings, const core::Spaces& spaces, uint64_t seed);

  // μ: the Gaussian mean and the log-std (2A)
  int dist_param_size() const override { return 2 * action_dim_; }
  DataSchedule schedule() const override;
  void Act(std::span<const double> obs, ActMode mode, std::span<double> action,
           std::span<float> dist_params) override;
  // the update on the rollout that ends at env step `env_steps`
  void TrainStep(replay::ReplayBuffer& buffer, int64_t env_steps) override;
  // the latest update's statistics
  IterationStats Train(replay::ReplayBuffer& buffer, int iteration) override;
  void Save(core::Writer& out) const override;
  void Load(core::Reader& in) override;
  uint64_t ParameterHash() const override;
  bool ParametersFinite() const override;

  int64_t updates() const { return updates_; }
  int rollout_filled() const { return filled_; }
  const RunningMeanStd& obs_stats() const { return obs_rms_; }

 private:
  // normalized, clipped observation into act_obs_ (updating the statistics if `update`)
  void NormalizeInto(std::span<const double> obs, bool update);
  // actor mean (act_mean_) and, if `value`, the critic (returned) on act_obs_
  float ActForward(bool value);
  void Minibatch(std::span<const int> idx);

  PpoSettings s_;
  int obs_dim_, action_dim_;
  core::Rng init_rng_, rng_;
  nn::Mlp<float> actor_, critic_;
  Eigen::VectorXf log_std_, log_std_grad_;
  nn::ParamList<float> params_;
  nn::Adam<float> opt_;
  RunningMeanStd obs_rms_, ret_rms_;
  double ret_acc_ = 0;         // NormalizeReward's discounted return
  bool tail_counted_ = false;  // the next observation already entered obs_rms_ (at a rollout end)
  int64_t updates_ = 0;

  // the rollout, as the agent saw it (normalized observations) and acted
  int filled_ = 0;
  Matf r_obs_, r_act_;
  std::vector<float> r_logp_, r_value_;
  // update workspaces
  std::vector<float> rewards_, adv_, returns_;
  std::vector<uint8_t> done_;
  std::vector<int> perm_;
  Matf mb_obs_, mb_act_, logp_, dlogp_, dmean_, dv_;
  Eigen::VectorXf dls_;
  std::vector<float> mb_adv_;
  // acting workspaces
  Eigen::VectorXf act_obs_, act_mean_, act_value_;
  std::vector<double> tail_scratch_;
  std::vector<Eigen::VectorXf> act_h_;
  Matf act_a_, act_lp_;

  // sums over the latest update's minibatches, and its statistics
  struct Sums {
    double minibatches = 0, pg_loss = 0, v_loss = 0, entropy = 0, approx_kl = 0, clipfrac = 0;
  } sums_;
  IterationStats last_;
};

}  // namespace qwr::algorithms::ppo

#endif  // QWR_ALGORITHMS_PPO_PPO_AGENT_H_
