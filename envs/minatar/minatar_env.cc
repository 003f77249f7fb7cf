#include "envs/minatar/minatar_env.h"

#include <algorithm>
#include <stdexcept>

#include "core/serialize.h"

namespace qwr::envs {

core::ParamSpec<MinAtarOptions> MinAtarOptionsSpec(const std::string& env) {
  using S = MinAtarOptions;
  core::ParamSpec<S> spec(env);
  spec.Double("sticky_prob", &S::sticky_prob, 0.0, 1.0,
              "probability that a step repeats the previous action (sticky actions; 0: none)")
      .OmitDefault()
      .Bool("ramping", &S::ramping,
            "difficulty ramping (Asterix, Seaquest, SpaceInvaders; the others ignore it)")
      .OmitDefault()
      .Int("time_limit", &S::time_limit, 1, 1000000,
           "steps until an episode is truncated (the game's own ends, such as Freeway's, are "
           "terminals)")
      .OmitDefault();
  return spec;
}

EnvSpec MinAtarSpec(std::string name, int channels, const MinAtarOptions& options) {
  return EnvSpec{std::move(name),
                 "minatar",
                 {channels, kMinAtarGrid, kMinAtarGrid},
                 core::ActionSpace::Discrete(kMinAtarActions),
                 options.time_limit};
}

MinAtarEnv::MinAtarEnv(EnvSpec spec, MinAtarOptions options)
    : Env(std::move(spec)), options_(options) {}

void MinAtarEnv::Redraw() {
  std::fill(obs_.begin(), obs_.end(), 0.0);
  Render();
}

void MinAtarEnv::ResetImpl(uint64_t seed) {
  rng_ = core::Rng(seed);
  GameReset();
  Redraw();
}

std::pair<double, bool> MinAtarEnv::StepImpl(std::span<const double> action) {
  const int a = static_cast<int>(action[0]);
  if (a < 0 || a >= kMinAtarActions) {
    throw std::logic_error(spec().name + ": action " + std::to_string(a) + " outside [0, 6)");
  }
  // the sticky draw happens on every step (environment.py, act)
  const bool sticky = rng_.Uniform() < options_.sticky_prob;
  if (!sticky) last_action_ = a;
  const auto result = GameStep(last_action_);
  Redraw();
  return result;
}

void MinAtarEnv::SaveImpl(core::Writer& out) const {
  rng_.Save(out);
  out.I64(last_action_);
  SaveGame(out);
}

void MinAtarEnv::LoadImpl(core::Reader& in) {
  rng_.Load(in);
  last_action_ = static_cast<int>(in.I64());
  LoadGame(in);
}

}  // namespace qwr::envs
