// What every MuJoCo env must satisfy: finite observations, determinism by seed, exact
// save/load continuation mid-episode, and the 1000-step limit as a truncation.
#include <mujoco/mujoco.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "core/rng.h"
#include "core/serialize.h"
#include "envs/mujoco/halfcheetah.h"
#include "envs/mujoco/hopper.h"
#include "envs/mujoco/humanoid.h"
#include "envs/mujoco/walker2d.h"

namespace qwr::envs {
namespace {

std::vector<double> RandomAction(const Env& env, core::Rng& rng, double scale = 1.0) {
  const core::ActionSpace& space = env.spec().action;
  std::vector<double> action(space.size());
  for (size_t i = 0; i < action.size(); ++i) {
    action[i] = scale * rng.Uniform(space.low[i], space.high[i]);
  }
  return action;
}

// one step's outputs, copied
struct Record {
  std::vector<double> obs;
  double reward;
  bool terminated, truncated;
  bool operator==(const Record&) const = default;
};

Record Copy(const StepResult& r) {
  return {std::vector<double>(r.obs.begin(), r.obs.end()), r.reward, r.terminated, r.truncated};
}

// `steps` steps of one episode from Reset(seed) with actions from `action_seed`
std::vector<Record> Episode(Env& env, uint64_t seed, uint64_t action_seed, int steps) {
  core::Rng rng(action_seed);
  std::vector<Record> out;
  const std::span<const double> first = env.Reset(seed);
  out.push_back({std::vector<double>(first.begin(), first.end()), 0.0, false, false});
  for (int t = 0; t < steps; ++t) {
    out.push_back(Copy(env.Step(RandomAction(env, rng))));
    if (out.back().terminated || out.back().truncated) break;
  }
  return out;
}

TEMPLATE_TEST_CASE("A MuJoCo env's observations stay finite over 2000 random steps", "",
                   HalfCheetah, Hopper, Walker2d, Humanoid) {
  TestType env;
  core::Rng rng(/*seed=*/5);
  uint64_t seed = 0;
  std::span<const double> obs = env.Reset(seed);
  REQUIRE(static_cast<int>(obs.size()) == env.spec().spaces().obs_size());
  int bad = 0;
  for (int t = 0; t < 2000; ++t) {
    const StepResult r = env.Step(RandomAction(env, rng));
    for (double v : r.obs) bad += !std::isfinite(v);
    bad += !std::isfinite(r.reward);
    if (r.terminated || r.truncated) env.Reset(++seed);
  }
  CHECK(bad == 0);
}

TEMPLATE_TEST_CASE("A MuJoCo env with the same seed and actions repeats its trajectory bit for bit",
                   "", HalfCheetah, Hopper, Walker2d, Humanoid) {
  TestType a, b;
  const std::vector<Record> first = Episode(a, /*seed=*/7, /*action_seed=*/9, /*steps=*/200);
  const std::vector<Record> second = Episode(b, /*seed=*/7, /*action_seed=*/9, /*steps=*/200);
  CHECK(first.size() > 5);
  CHECK(first == second);
  // and the same env object reset again
  CHECK(Episode(a, /*seed=*/7, /*action_seed=*/9, /*steps=*/200) == first);
}

TEMPLATE_TEST_CASE("A MuJoCo env with a different seed starts from a different state", "",
                   HalfCheetah, Hopper, Walker2d, Humanoid) {
  TestType env;
  const std::vector<double> first(env.Reset(/*seed=*/1).begin(), env.Reset(/*seed=*/1).end());
  const std::span<const double> other = env.Reset(/*seed=*/2);
  CHECK(std::vector<double>(other.begin(), other.end()) != first);
  // the trajectories differ too
  TestType a, b;
  CHECK(Episode(a, /*seed=*/1, /*action_seed=*/3, /*steps=*/20) !=
        Episode(b, /*seed=*/2, /*action_seed=*/3, /*steps=*/20));
}

TEMPLATE_TEST_CASE("A MuJoCo env loaded from a mid-episode state continues bit for bit", "",
                   HalfCheetah, Hopper, Walker2d, Humanoid) {
  TestType env;
  core::Rng rng(/*seed=*/21);
  env.Reset(/*seed=*/4);
  // small actions keep the episode alive past the save point, with the feet on the ground
  for (int t = 0; t < 20; ++t) REQUIRE_FALSE(env.Step(RandomAction(env, rng, 0.3)).terminated);
  CHECK(env.data()->ncon > 0);
  core::Writer writer;
  env.SaveState(writer);
  const core::Rng rng_at_save = rng;

  std::vector<Record> original;
  for (int t = 0; t < 100; ++t) {
    original.push_back(Copy(env.Step(RandomAction(env, rng, 0.3))));
    if (original.back().terminated || original.back().truncated) break;
  }

  TestType restored;
  restored.Reset(/*seed=*/999);  // a different episode, overwritten by the load
  core::Reader reader(writer.bytes(), "test");
  restored.LoadState(reader);
  CHECK(reader.AtEnd());
  CHECK(restored.elapsed_steps() == 20);
  core::Rng replay = rng_at_save;
  std::vector<Record> continued;
  for (size_t t = 0; t < original.size(); ++t) {
    continued.push_back(Copy(restored.Step(RandomAction(restored, replay, 0.3))));
  }
  CHECK(continued == original);
}

TEMPLATE_TEST_CASE("A MuJoCo env truncates after 1000 steps without terminating", "", HalfCheetah,
                   Hopper, Walker2d, Humanoid) {
  TestType env;
  env.Reset(/*seed=*/0);
  const std::vector<double> zero(env.spec().action.size(), 0.0);
  int early_ends = 0;
  StepResult last;
  for (int t = 0; t < 1000; ++t) {
    // hold the body at its initial pose so that it never becomes unhealthy
    mju_copy(env.data()->qpos, env.model()->qpos0, env.model()->nq);
    mju_zero(env.data()->qvel, env.model()->nv);
    last = env.Step(zero);
    if (t < 999) early_ends += last.terminated || last.truncated;
  }
  CHECK(early_ends == 0);
  CHECK(last.truncated);
  CHECK_FALSE(last.terminated);
  CHECK(env.elapsed_steps() == 1000);
  CHECK_THROWS_AS(env.Step(zero), std::logic_error);
}

}  // namespace
}  // namespace qwr::envs
