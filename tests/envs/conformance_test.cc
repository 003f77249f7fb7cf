// The conformance test every registered environment passes: spaces, finite observations over
// 2000 random steps, same seed ⇒ identical trajectory, different seed ⇒ different,
// SaveState/LoadState mid-episode ⇒ identical continuation, time limits truncate and never
// terminate.
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "core/rng.h"
#include "envs/registry.h"

namespace qwr::envs {
namespace {

std::vector<double> RandomAction(const core::ActionSpace& space, core::Rng& rng) {
  if (space.discrete()) return {static_cast<double>(rng.UniformInt(space.n))};
  std::vector<double> a(space.size());
  for (int d = 0; d < space.size(); ++d) a[d] = rng.Uniform(space.low[d], space.high[d]);
  return a;
}

// observations and rewards of `steps` random steps (resetting at episode ends)
std::vector<double> Rollout(Env& env, uint64_t seed, int steps, bool* all_finite = nullptr,
                            int* truncations = nullptr) {
  core::Rng rng(seed);
  std::vector<double> trace;
  std::span<const double> obs = env.Reset(rng.NextU64());
  for (int i = 0; i < steps; ++i) {
    const StepResult r = env.Step(RandomAction(env.spec().action, rng));
    trace.insert(trace.end(), r.obs.begin(), r.obs.end());
    trace.push_back(r.reward);
    if (all_finite) {
      for (double v : r.obs) *all_finite = *all_finite && std::isfinite(v);
      *all_finite = *all_finite && std::isfinite(r.reward);
    }
    if (r.truncated) {
      CHECK(!r.terminated);
      CHECK(env.elapsed_steps() == env.spec().time_limit);
      if (truncations) ++*truncations;
    }
    if (r.terminated || r.truncated) obs = env.Reset(rng.NextU64());
  }
  return trace;
}

TEST_CASE("Every registered environment has consistent spaces and finite random rollouts") {
  for (const std::string& name : EnvNames()) {
    INFO(name);
    auto env = MakeEnv(name);
    const EnvSpec& spec = env->spec();
    CHECK(spec.name == name);
    CHECK(spec.time_limit > 0);
    CHECK(env->Reset(1).size() == static_cast<size_t>(spec.spaces().obs_size()));
    if (spec.action.discrete()) {
      CHECK(spec.action.n > 1);
    } else {
      CHECK(spec.action.low.size() == spec.action.high.size());
      for (size_t d = 0; d < spec.action.low.size(); ++d) {
        CHECK(spec.action.low[d] < spec.action.high[d]);
      }
    }
    bool finite = true;
    Rollout(*env, 7, 2000, &finite);
    CHECK(finite);
  }
}

TEST_CASE("Every registered environment is deterministic given its seeds") {
  for (const std::string& name : EnvNames()) {
    INFO(name);
    auto a = MakeEnv(name), b = MakeEnv(name), c = MakeEnv(name);
    CHECK(Rollout(*a, 3, 300) == Rollout(*b, 3, 300));
    CHECK(Rollout(*a, 3, 300) != Rollout(*c, 4, 300));
  }
}

TEST_CASE("Every registered environment continues identically after SaveState and LoadState") {
  for (const std::string& name : EnvNames()) {
    INFO(name);
    auto env = MakeEnv(name);
    core::Rng rng(9);
    env->Reset(11);
    // into the episode, then save
    for (int i = 0; i < 5; ++i) {
      if (env->Step(RandomAction(env->spec().action, rng)).terminated) env->Reset(12);
    }
    core::Writer w;
    env->SaveState(w);
    const core::Rng saved_rng = rng;
    auto copy = MakeEnv(name);
    copy->Reset(99);
    core::Reader r(w.bytes(), name);
    copy->LoadState(r);
    core::Rng copy_rng = saved_rng;
    for (int i = 0; i < 30; ++i) {
      const StepResult x = env->Step(RandomAction(env->spec().action, rng));
      const std::vector<double> xo(x.obs.begin(), x.obs.end());
      const StepResult y = copy->Step(RandomAction(copy->spec().action, copy_rng));
      const std::vector<double> yo(y.obs.begin(), y.obs.end());
      REQUIRE(xo == yo);
      REQUIRE(x.reward == y.reward);
      REQUIRE(x.terminated == y.terminated);
      if (x.terminated || x.truncated) break;
    }
  }
}

TEST_CASE("Time limits truncate episodes and are never reported as terminals") {
  // envs whose random play reaches the time limit within the budget of this test
  for (const std::string name : {"HalfCheetah", "Freeway", "PointMass", "ChainGrid"}) {
    INFO(name);
    auto env = MakeEnv(name);
    int truncations = 0;
    Rollout(*env, 5, 2 * env->spec().time_limit + 1, nullptr, &truncations);
    CHECK(truncations >= 1);
  }
}

}  // namespace
}  // namespace qwr::envs
