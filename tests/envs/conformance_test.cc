// The conformance suite: every registered environment (envs::EnvNames()) passes the checks of
// tests/envs/env_checks.h — spaces, finite observations over 2000 random steps, same seed ⇒
// identical trajectory, different seed ⇒ different, SaveState/LoadState ⇒ identical
// continuation across episode ends, stepping past an end throws, time limits truncate and never
// terminate, its static info (EnvInfo) is its built spec — and every MuJoCo one the physics
// checks below.
#include <mujoco/mujoco.h>

#include <catch2/catch.hpp>
#include <vector>

#include "core/error.h"
#include "envs/mujoco/mujoco_env.h"
#include "envs/registry.h"
#include "tests/envs/env_checks.h"

namespace qwr::envs {
namespace {

using testing::RandomAction;

testing::EnvFactory Factory(const std::string& name) {
  return [name] { return MakeEnv(name); };
}

// random steps per trajectory: a MuJoCo step costs about a thousand times a MinAtar one, so
// those get the fewest that still cross an episode end (HalfCheetah's only end is its
// 1000-step limit)
int Steps(const std::string& name, int mujoco, int others) {
  return MakeEnv(name)->spec().suite == "mujoco" ? mujoco : others;
}

TEST_CASE("Every registered environment has consistent spaces and finite random rollouts") {
  for (const std::string& name : EnvNames()) {
    INFO(name);
    testing::CheckSpaces(Factory(name), name);
    testing::CheckFinite(Factory(name));
  }
}

TEST_CASE("Every registered environment's static info is the spec of a built instance") {
  for (const std::string& name : EnvNames()) {
    INFO(name);
    CHECK(EnvInfo(name) == MakeEnv(name)->spec());
    CHECK(EnvInfo(name).name == name);
    // with a time limit of its options (the toy envs take none)
    if (!DescribeEnvOptions(name).empty()) {
      const core::Overrides shorter = {{"time_limit", "37"}};
      CHECK(EnvInfo(name, shorter) == MakeEnv(name, shorter)->spec());
      CHECK(EnvInfo(name, shorter).time_limit == 37);
    }
  }
  CHECK_THROWS_AS(EnvInfo("Hoper"), core::UsageError);
  CHECK_THROWS_AS(EnvInfo("Hopper", {{"time_limit", "0"}}), core::UsageError);
  CHECK_THROWS_AS(EnvInfo("PointMass", {{"time_limit", "5"}}), core::UsageError);
}

TEST_CASE("Every registered environment is deterministic given its seeds") {
  for (const std::string& name : EnvNames()) {
    INFO(name);
    testing::CheckDeterminism(Factory(name), Steps(name, /*mujoco=*/300, /*others=*/2000));
  }
}

TEST_CASE("Every registered environment continues identically after SaveState and LoadState") {
  for (const std::string& name : EnvNames()) {
    INFO(name);
    testing::CheckSaveLoad(Factory(name), /*warmup=*/7,
                           Steps(name, /*mujoco=*/1100, /*others=*/3000));
  }
}

TEST_CASE("Every registered environment refuses a step after its episode ended") {
  for (const std::string& name : EnvNames()) {
    INFO(name);
    testing::CheckStepAfterEndThrows(Factory(name));
  }
}

TEST_CASE("Time limits truncate episodes and are never reported as terminals") {
  // envs whose random play reaches the time limit within the budget of this test
  for (const std::string name : {"HalfCheetah", "Freeway", "PointMass", "ChainGrid"}) {
    INFO(name);
    auto env = MakeEnv(name);
    core::Rng actions(/*seed=*/5);
    env->Reset(/*seed=*/5);
    int truncations = 0;
    testing::Continue(*env, actions, 2 * env->spec().time_limit + 1, nullptr, &truncations);
    CHECK(truncations >= 1);
  }
}

// the registered MuJoCo environments, as MujocoEnv
std::vector<std::unique_ptr<Env>> MujocoEnvs() {
  std::vector<std::unique_ptr<Env>> out;
  for (const std::string& name : EnvNames()) {
    auto env = MakeEnv(name);
    if (dynamic_cast<MujocoEnv*>(env.get())) out.push_back(std::move(env));
  }
  return out;
}

TEST_CASE("A MuJoCo env with a different seed starts from a different state") {
  const auto envs = MujocoEnvs();
  CHECK(envs.size() == 4);
  for (const auto& env : envs) {
    INFO(env->spec().name);
    const std::span<const double> a = env->Reset(/*seed=*/1);
    const std::vector<double> first(a.begin(), a.end());
    const std::span<const double> b = env->Reset(/*seed=*/2);
    CHECK(std::vector<double>(b.begin(), b.end()) != first);
  }
}

TEST_CASE("A MuJoCo env loaded from a mid-episode state with contacts continues bit for bit") {
  for (const auto& env_ptr : MujocoEnvs()) {
    auto& env = static_cast<MujocoEnv&>(*env_ptr);
    const std::string name = env.spec().name;
    INFO(name);
    core::Rng rng(/*seed=*/21);
    env.Reset(/*seed=*/4);
    // small actions keep the episode alive past the save point, with the feet on the ground
    for (int t = 0; t < 20; ++t) REQUIRE_FALSE(env.Step(RandomAction(env, rng, 0.3)).terminated);
    CHECK(env.data()->ncon > 0);
    core::Writer writer;
    env.SaveState(writer);
    const core::Rng rng_at_save = rng;
    std::vector<double> original;
    for (int t = 0; t < 100; ++t) {
      const StepResult r = env.Step(RandomAction(env, rng, 0.3));
      testing::Record(r, original);
      if (r.terminated || r.truncated) break;
    }
    auto restored = MakeEnv(name);
    restored->Reset(/*seed=*/999);  // a different episode, overwritten by the load
    core::Reader reader(writer.bytes(), "test");
    restored->LoadState(reader);
    CHECK(reader.AtEnd());
    CHECK(restored->elapsed_steps() == 20);
    core::Rng replay = rng_at_save;
    std::vector<double> continued;
    while (continued.size() < original.size()) {
      testing::Record(restored->Step(RandomAction(*restored, replay, 0.3)), continued);
    }
    CHECK(continued == original);
  }
}

TEST_CASE("A MuJoCo env truncates at its time limit without terminating") {
  for (const auto& env_ptr : MujocoEnvs()) {
    auto& env = static_cast<MujocoEnv&>(*env_ptr);
    INFO(env.spec().name);
    CHECK(env.spec().time_limit == 1000);
    testing::CheckTruncation(env, /*seed=*/0, [](Env& e) {
      // hold the body at its initial pose so that it never becomes unhealthy
      auto& m = static_cast<MujocoEnv&>(e);
      mju_copy(m.data()->qpos, m.model()->qpos0, m.model()->nq);
      mju_zero(m.data()->qvel, m.model()->nv);
      return std::vector<double>(e.spec().action.size(), 0.0);
    });
    CHECK_THROWS_AS(env.Step(std::vector<double>(env.spec().action.size(), 0.0)), std::logic_error);
  }
}

}  // namespace
}  // namespace qwr::envs
