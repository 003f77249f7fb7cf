// Advantage-Weighted Regression (Peng et al. 2019) in the two forms of its reference codes:
// xbpeng/awr (TD(λ) returns over the whole buffer with the current value function, a value
// regression, advantages normalized over the buffer) and trax's AWR trainer with q_value = False
// (1+T-step slices with a target network, advantages normalized per batch). Both then fit the
// BUFFER actions by weighted maximum likelihood with weights min(exp(advantage / β), clip).
#ifndef QWR_ALGORITHMS_AWR_AWR_AGENT_H_
#define QWR_ALGORITHMS_AWR_AWR_AGENT_H_

#include <memory>
#include <optional>
#include <vector>

#include "algorithms/actor.h"
#include "algorithms/agent.h"
#include "algorithms/awr/settings.h"
#include "algorithms/awr/table_policy.h"
#include "algorithms/nn/dense.h"
#include "algorithms/nn/mlp.h"
#include "algorithms/replay/shuffled_epochs.h"
#include "algorithms/weight_stats.h"

namespace qwr::algorithms::awr {

// V(s) = scale · head(body(s)). The reference code's value normalizer starts at mean 0 and
// std 1/(1-γ); we keep that scale fixed.
class ValueNetwork {
 public:
  // Glorot-uniform body; the head Glorot-uniform if head_init is 0, else U(±head_init), bias 0
  // (the same number of draws either way)
  ValueNetwork(const nn::BodySpec& body, double head_init, core::Rng& rng);
  // network units (1 × B)
  const Matf& Forward(const Eigen::Ref<const Matf>& obs);
  void Backward(const Eigen::Ref<const Matf>& obs, const Eigen::Ref<const Matf>& dv);
  nn::ParamList<float> Params();
  nn::ConstParamList<float> Params() const;

 private:
  nn::Body<float> body_;
  nn::Dense<float> head_;
};

class AwrAgent : public Agent {
 public:
  AwrAgent(const AwrSettings& settings, const core::Spaces& spaces, uint64_t seed);

  int dist_param_size() const override { return actor_.dist_size(); }
  DataSchedule schedule() const override;
  void Act(std::span<const double> obs, ActMode mode, std::span<double> action,
           std::span<float> dist_params) override;
  IterationStats Train(replay::ReplayBuffer& buffer, int iteration) override;
  void Save(core::Writer& out) const override;
  void Load(core::Reader& in) override;
  uint64_t ParameterHash() const override;
  bool ParametersFinite() const override;

  // TD(λ) returns R of every buffer row (reward units) with the current value function
  // (public for tests): a terminal bootstraps 0, a truncation V(final row), the newest step of
  // the open episode V(open tail)
  void ComputeReturns(const replay::ReplayBuffer& buffer);
  const std::vector<double>& returns() const { return returns_; }
  const std::vector<double>& values() const { return values_; }
  double value_scale() const { return scale_; }
  // one actor step on buffer rows with precomputed normalized advantages (public for the
  // Theorem 1 test, which supplies its own)
  double ActorStepOn(const replay::ReplayBuffer& buffer, std::span<const int64_t> rows,
                     std::span<const double> normalized_advantages);
  void UpdateNormalizer(const replay::ReplayBuffer& buffer) { normalizer_.Update(buffer); }
  // trax variant: the TD(λ) slice targets (reward units) of batch_size slice starts, with the
  // target network (public for tests; between iterations the target equals the critic, whose
  // values ComputeReturns leaves in values())
  std::vector<float> SliceTargetsOf(const replay::ReplayBuffer& buffer,
                                    std::span<const int64_t> starts);

 private:
  void ComputeValues(const replay::ReplayBuffer& buffer);
  int ScaledSteps(int steps, int64_t new_samples) const;
  IterationStats TrainXbpeng(const replay::ReplayBuffer& buffer, int64_t new_samples);
  IterationStats TrainTrax(const replay::ReplayBuffer& buffer, int64_t new_samples);
  // the valid slice starts of `horizon` steps, for the shuffled-epoch walk
  void CollectEpochRows(const replay::ReplayBuffer& buffer, int horizon);
  // rows_ of minibatch `step` of a phase: uniform with replacement, or xbpeng's walk through
  // shuffled epochs (replay/shuffled_epochs.h)
  void SampleRows(const replay::ReplayBuffer& buffer, int step, int horizon);
  // trax: TD(λ) targets (reward units) of the slices starting at rows_, with the target
  // network's values of their next states
  void SliceTargets(const replay::ReplayBuffer& buffer);
  // the actor phase of TrainXbpeng for policy_arch = table: the exact fit, and the statistics
  IterationStats TrainTable(const replay::ReplayBuffer& buffer, double critic_loss,
                            int critic_steps, double mean_target, double std, double mean_v,
                            double count);

  AwrSettings s_;
  core::Spaces spaces_;
  double scale_;
  core::Rng init_rng_, rng_;
  ObsNormalizer normalizer_;
  Actor actor_;
  std::optional<TablePolicy> table_;  // policy_arch = table: replaces actor_ (unused then)
  ValueNetwork critic_;
  std::unique_ptr<ValueNetwork> target_;  // trax: the target network (== critic_ between phases)
  algorithms::Optimizer actor_opt_, critic_opt_;
  std::vector<double> values_, returns_, advantages_;
  double tail_value_ = 0;
  // minibatch workspaces
  replay::ShuffledEpochs epochs_;
  std::vector<int64_t> rows_, next_rows_;
  std::vector<int> lengths_;
  std::vector<float> targets_, v_next_, slice_rewards_;
  std::unique_ptr<bool[]> slice_terminated_;
  std::vector<double> adv_;
  Matf obs_, actor_obs_, next_obs_, actions_, coeffs_, dv_, act_obs_;
};

}  // namespace qwr::algorithms::awr

#endif  // QWR_ALGORITHMS_AWR_AWR_AGENT_H_
