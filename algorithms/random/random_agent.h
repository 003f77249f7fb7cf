// The uniform random agent: the baseline of score normalization and the behaviour policy of
// the state-determines-action experiment. It samples uniformly in both modes (its evaluation
// is random by definition), from its own "agent" stream.
#ifndef QWR_ALGORITHMS_RANDOM_RANDOM_AGENT_H_
#define QWR_ALGORITHMS_RANDOM_RANDOM_AGENT_H_

#include "algorithms/agent.h"
#include "core/params.h"
#include "core/rng.h"

namespace qwr::algorithms::random {

struct RandomSettings {
  int steps_per_iteration = 1000;  // env steps per iteration (one evaluation each)
};

const core::ParamSpec<RandomSettings>& RandomSpec();
const std::vector<core::Preset>& RandomPresets();

class RandomAgent : public Agent {
 public:
  RandomAgent(const RandomSettings& settings, const core::Spaces& spaces, uint64_t seed);

  // μ: the uniform distribution's bounds (box) or uniform logits (discrete)
  int dist_param_size() const override;
  DataSchedule schedule() const override;
  void Act(std::span<const double> obs, ActMode mode, std::span<double> action,
           std::span<float> dist_params) override;
  IterationStats Train(replay::ReplayBuffer& buffer, int iteration) override;
  void Save(core::Writer& out) const override;
  void Load(core::Reader& in) override;
  uint64_t ParameterHash() const override;
  bool ParametersFinite() const override { return true; }

 private:
  RandomSettings settings_;
  core::Spaces spaces_;
  core::Rng rng_;
};

}  // namespace qwr::algorithms::random

#endif  // QWR_ALGORITHMS_RANDOM_RANDOM_AGENT_H_
