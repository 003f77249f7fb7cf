// Properties every environment of the minatar and toy suites must have: finite observations
// under random play, same seed => same trajectory, different seed => a different one, exact
// continuation after SaveState/LoadState, and truncation at the time limit.
#ifndef QWR_TESTS_ENVS_MINATAR_ENV_CHECKS_H_
#define QWR_TESTS_ENVS_MINATAR_ENV_CHECKS_H_

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "core/rng.h"
#include "core/serialize.h"
#include "envs/env.h"

namespace qwr::envs::testing {

using EnvFactory = std::function<std::unique_ptr<Env>()>;

// A uniformly random action of the env's action space.
inline std::vector<double> RandomAction(const Env& env, core::Rng& rng) {
  const core::ActionSpace& space = env.spec().action;
  if (space.discrete()) return {static_cast<double>(rng.UniformInt(space.n))};
  std::vector<double> action(space.low.size());
  for (size_t i = 0; i < action.size(); ++i) action[i] = rng.Uniform(space.low[i], space.high[i]);
  return action;
}

// Everything observable along `steps` random steps (resetting with seed + episode index).
inline std::vector<double> RandomTrajectory(Env& env, uint64_t seed, int steps) {
  core::Rng actions(seed + 1000);
  std::vector<double> out;
  auto record = [&out](std::span<const double> obs) {
    out.insert(out.end(), obs.begin(), obs.end());
  };
  record(env.Reset(seed));
  uint64_t episode = 0;
  for (int t = 0; t < steps; ++t) {
    const StepResult r = env.Step(RandomAction(env, actions));
    record(r.obs);
    out.push_back(r.reward);
    out.push_back(r.terminated ? 1.0 : 0.0);
    out.push_back(r.truncated ? 1.0 : 0.0);
    if (r.terminated || r.truncated) record(env.Reset(seed + 7919 * ++episode));
  }
  return out;
}

// Runs the shared property checks on a fresh env from `make`.
inline void CheckEnvProperties(const EnvFactory& make, int steps = 2000) {
  // finite observations and rewards, of the declared size, over random play
  {
    auto env = make();
    const auto traj = RandomTrajectory(*env, /*seed=*/1, steps);
    for (double v : traj) REQUIRE(std::isfinite(v));
    REQUIRE(static_cast<int>(env->obs().size()) == env->spec().spaces().obs_size());
  }
  // same seed => identical trajectory; different seed => different
  {
    auto a = make();
    auto b = make();
    const auto ta = RandomTrajectory(*a, /*seed=*/5, steps);
    const auto tb = RandomTrajectory(*b, /*seed=*/5, steps);
    CHECK(ta == tb);
    auto c = make();
    const auto tc = RandomTrajectory(*c, /*seed=*/6, steps);
    CHECK(ta != tc);
  }
  // save mid-episode, load into a fresh env, and continue identically
  {
    auto env = make();
    core::Rng actions(/*seed=*/42);
    env->Reset(/*seed=*/11);
    int t = 0;
    for (; t < 7; ++t) {
      const StepResult r = env->Step(RandomAction(*env, actions));
      if (r.terminated || r.truncated) env->Reset(/*seed=*/12 + t);
    }
    core::Writer writer;
    env->SaveState(writer);
    const core::Rng saved_actions = actions;
    const int saved_elapsed = env->elapsed_steps();
    auto continuation = [](Env& e, core::Rng rng) {
      std::vector<double> out;
      for (int k = 0; k < 300; ++k) {
        const StepResult r = e.Step(RandomAction(e, rng));
        out.insert(out.end(), r.obs.begin(), r.obs.end());
        out.push_back(r.reward);
        out.push_back(r.terminated ? 1.0 : 0.0);
        out.push_back(r.truncated ? 1.0 : 0.0);
        if (r.terminated || r.truncated) break;
      }
      return out;
    };
    const auto original = continuation(*env, saved_actions);
    auto fresh = make();
    fresh->Reset(/*seed=*/999);
    core::Reader reader(writer.bytes(), "test");
    fresh->LoadState(reader);
    CHECK(reader.AtEnd());
    CHECK(fresh->elapsed_steps() == saved_elapsed);
    const auto resumed = continuation(*fresh, saved_actions);
    CHECK(original == resumed);
  }
}

// Steps with `policy` (which may also edit the env through a hook) until the episode ends;
// checks that it ends by truncation exactly at the time limit.
inline void CheckTruncation(Env& env, uint64_t seed,
                            const std::function<std::vector<double>(Env&)>& policy) {
  env.Reset(seed);
  const int limit = env.spec().time_limit;
  for (int t = 1; t <= limit; ++t) {
    const StepResult r = env.Step(policy(env));
    REQUIRE_FALSE(r.terminated);
    if (t < limit) {
      REQUIRE_FALSE(r.truncated);
    } else {
      CHECK(r.truncated);
    }
  }
  CHECK(env.elapsed_steps() == limit);
}

}  // namespace qwr::envs::testing

#endif  // QWR_TESTS_ENVS_MINATAR_ENV_CHECKS_H_
