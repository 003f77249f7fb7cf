// The environment conformance library (the shape of open_spiel's tests/basic_tests.h): checks
// that every environment must pass, each taking a factory of fresh instances. The suite in
// tests/envs/conformance_test.cc runs them over every registered name (envs::EnvNames()), so a
// new environment is covered by registering it; per-env tests call CheckTruncation with a
// policy that keeps their env alive up to its time limit.
#ifndef QWR_TESTS_ENVS_ENV_CHECKS_H_
#define QWR_TESTS_ENVS_ENV_CHECKS_H_

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <functional>
#include <memory>
#include <stdexcept>
#include <vector>

#include "core/rng.h"
#include "core/serialize.h"
#include "envs/env.h"

namespace qwr::envs::testing {

using EnvFactory = std::function<std::unique_ptr<Env>()>;

// A uniformly random action of the env's action space, scaled by `scale` (continuous only).
inline std::vector<double> RandomAction(const Env& env, core::Rng& rng, double scale = 1.0) {
  const core::ActionSpace& space = env.spec().action;
  if (space.discrete()) return {static_cast<double>(rng.UniformInt(space.n))};
  std::vector<double> action(space.low.size());
  for (size_t i = 0; i < action.size(); ++i) {
    action[i] = scale * rng.Uniform(space.low[i], space.high[i]);
  }
  return action;
}

// Everything observable of one step: observation, reward and both end flags.
inline void Record(const StepResult& r, std::vector<double>& out) {
  out.insert(out.end(), r.obs.begin(), r.obs.end());
  out.push_back(r.reward);
  out.push_back(r.terminated ? 1.0 : 0.0);
  out.push_back(r.truncated ? 1.0 : 0.0);
}

// `steps` random steps from `actions`, resetting at every episode end with seeds drawn from
// `actions`: everything observable, the reset observations included. Counts the episode ends
// in `ends` and the truncations among them in `truncations`.
inline std::vector<double> Continue(Env& env, core::Rng& actions, int steps, int* ends = nullptr,
                                    int* truncations = nullptr) {
  std::vector<double> out;
  for (int t = 0; t < steps; ++t) {
    const StepResult r = env.Step(RandomAction(env, actions));
    Record(r, out);
    if (r.truncated) {
      CHECK_FALSE(r.terminated);
      CHECK(env.elapsed_steps() == env.spec().time_limit);
      if (truncations) ++*truncations;
    }
    if (r.terminated || r.truncated) {
      if (ends) ++*ends;
      const std::span<const double> obs = env.Reset(actions.NextU64());
      out.insert(out.end(), obs.begin(), obs.end());
    }
  }
  return out;
}

// `steps` random steps from Reset(seed), actions from seed + 1000.
inline std::vector<double> RandomTrajectory(Env& env, uint64_t seed, int steps) {
  core::Rng actions(seed + 1000);
  const std::span<const double> first = env.Reset(seed);
  std::vector<double> out(first.begin(), first.end());
  const std::vector<double> rest = Continue(env, actions, steps);
  out.insert(out.end(), rest.begin(), rest.end());
  return out;
}

// The spec names the env, has a time limit and well-formed spaces; Reset returns an
// observation of the declared size.
inline void CheckSpaces(const EnvFactory& make, const std::string& name) {
  auto env = make();
  const EnvSpec& spec = env->spec();
  CHECK(spec.name == name);
  CHECK(spec.time_limit > 0);
  CHECK(env->Reset(1).size() == static_cast<size_t>(spec.spaces().obs_size()));
  if (spec.action.discrete()) {
    CHECK(spec.action.n > 1);
  } else {
    REQUIRE(spec.action.low.size() == spec.action.high.size());
    for (size_t d = 0; d < spec.action.low.size(); ++d) {
      CHECK(spec.action.low[d] < spec.action.high[d]);
    }
  }
}

// Observations and rewards stay finite and of the declared size over random play.
inline void CheckFinite(const EnvFactory& make, int steps = 2000) {
  auto env = make();
  const auto traj = RandomTrajectory(*env, /*seed=*/1, steps);
  int bad = 0;
  for (double v : traj) bad += !std::isfinite(v);
  CHECK(bad == 0);
  CHECK(static_cast<int>(env->obs().size()) == env->spec().spaces().obs_size());
}

// Same seed ⇒ identical trajectory (in a fresh instance and in the same one reset again);
// different seed ⇒ a different one.
inline void CheckDeterminism(const EnvFactory& make, int steps = 2000) {
  auto a = make(), b = make(), c = make();
  const auto ta = RandomTrajectory(*a, /*seed=*/5, steps);
  CHECK(ta == RandomTrajectory(*b, /*seed=*/5, steps));
  CHECK(ta == RandomTrajectory(*a, /*seed=*/5, steps));
  CHECK(ta != RandomTrajectory(*c, /*seed=*/6, steps));
}

// Saved after `warmup` random steps, loaded into a fresh env that had started another episode:
// the next `steps` random steps, across episode ends and the resets after them, are identical.
inline void CheckSaveLoad(const EnvFactory& make, int warmup = 7, int steps = 3000) {
  auto env = make();
  core::Rng actions(/*seed=*/42);
  env->Reset(/*seed=*/11);
  for (int t = 0; t < warmup; ++t) {
    const StepResult r = env->Step(RandomAction(*env, actions));
    if (r.terminated || r.truncated) env->Reset(/*seed=*/12 + t);
  }
  core::Writer writer;
  env->SaveState(writer);
  const core::Rng saved_actions = actions;
  const int saved_elapsed = env->elapsed_steps();
  int ends = 0;
  const auto original = Continue(*env, actions, steps, &ends);
  CHECK(ends >= 1);

  auto fresh = make();
  fresh->Reset(/*seed=*/999);
  core::Reader reader(writer.bytes(), "test");
  fresh->LoadState(reader);
  CHECK(reader.AtEnd());
  CHECK(fresh->elapsed_steps() == saved_elapsed);
  core::Rng replay = saved_actions;
  CHECK(Continue(*fresh, replay, steps) == original);
}

// Random play until the first episode end; stepping past it is a logic error.
inline void CheckStepAfterEndThrows(const EnvFactory& make) {
  auto env = make();
  core::Rng actions(/*seed=*/3);
  env->Reset(/*seed=*/3);
  for (int t = 0; t <= env->spec().time_limit; ++t) {
    const StepResult r = env->Step(RandomAction(*env, actions));
    if (r.terminated || r.truncated) break;
  }
  CHECK_THROWS_AS(env->Step(RandomAction(*env, actions)), std::logic_error);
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

#endif  // QWR_TESTS_ENVS_ENV_CHECKS_H_
