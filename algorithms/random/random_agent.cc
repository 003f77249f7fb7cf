#include "algorithms/random/random_agent.h"

#include "core/hash.h"

namespace qwr::algorithms::random {

const core::ParamSpec<RandomSettings>& RandomSpec() {
  static const auto* spec = [] {
    auto* s = new core::ParamSpec<RandomSettings>("random");
    s->Int("steps_per_iteration", &RandomSettings::steps_per_iteration, 1, 1 << 24,
           "env steps per iteration (one evaluation after each)");
    return s;
  }();
  return *spec;
}

const std::vector<core::Preset>& RandomPresets() {
  static const std::vector<core::Preset> presets = {
      {"paper", "uniform actions, 100K steps", {}, {}, /*budget_steps=*/100000},
      {"quick",
       "uniform actions, 10K steps",
       {},
       {{"toy", {{"steps_per_iteration", "500"}}}},
       /*budget_steps=*/10000},
  };
  return presets;
}

RandomAgent::RandomAgent(const RandomSettings& settings, const core::Spaces& spaces, uint64_t seed)
    : settings_(settings), spaces_(spaces), rng_(core::Rng::Derive(seed, "agent")) {}

int RandomAgent::dist_param_size() const {
  return spaces_.action.discrete() ? spaces_.action.n : 2 * spaces_.action.size();
}

DataSchedule RandomAgent::schedule() const {
  return {settings_.steps_per_iteration, {replay::Capacity::Kind::kSteps, 1}};
}

void RandomAgent::Act(std::span<const double> obs, ActMode mode, std::span<double> action,
                      std::span<float> dist_params) {
  const core::ActionSpace& a = spaces_.action;
  if (a.discrete()) {
    action[0] = static_cast<double>(rng_.UniformInt(a.n));
    for (int i = 0; i < a.n; ++i) dist_params[i] = 0.0f;
    return;
  }
  for (int d = 0; d < a.size(); ++d) {
    action[d] = rng_.Uniform(a.low[d], a.high[d]);
    dist_params[2 * d] = static_cast<float>(a.low[d]);
    dist_params[2 * d + 1] = static_cast<float>(a.high[d]);
  }
}

IterationStats RandomAgent::Train(replay::ReplayBuffer& buffer, int iteration) { return {}; }

void RandomAgent::Save(core::Writer& out) const {
  out.Tag("random_agent");
  rng_.Save(out);
}

void RandomAgent::Load(core::Reader& in) {
  in.Tag("random_agent");
  rng_.Load(in);
}

uint64_t RandomAgent::ParameterHash() const { return core::Hash64("random"); }

}  // namespace qwr::algorithms::random
