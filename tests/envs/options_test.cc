// Environment options (issue 24, item 6): every registered environment's declared options are at
// their defaults when built without any, an option given at its default adds nothing to the
// canonical text, and a non-default one takes effect (MinAtar's time limit and sticky actions,
// MuJoCo's reset noise and time limit). Bad keys and values are refused naming the environment.
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "core/error.h"
#include "envs/minatar/minatar_env.h"
#include "envs/mujoco/mujoco_env.h"
#include "envs/registry.h"

namespace qwr::envs {
namespace {

// the observation after Reset(seed)
std::vector<double> FirstObs(Env& env, uint64_t seed) {
  const std::span<const double> obs = env.Reset(seed);
  return {obs.begin(), obs.end()};
}

TEST_CASE("Every option given at its default is left out of the canonical text") {
  for (const std::string& name : EnvNames()) {
    INFO(name);
    core::Overrides defaults;
    for (const core::ParamInfo& p : DescribeEnvOptions(name)) {
      defaults.emplace_back(p.name, p.default_value);
    }
    CHECK(EnvOptionsCanonical(name, {}).empty());
    CHECK(EnvOptionsCanonical(name, defaults).empty());
    // the declared defaults are what the registry builds without options
    const auto plain = MakeEnv(name);
    const auto with_defaults = MakeEnv(name, defaults);
    CHECK(plain->spec().time_limit == with_defaults->spec().time_limit);
    CHECK(FirstObs(*plain, 11) == FirstObs(*with_defaults, 11));
  }
  // MuJoCo and MinAtar environments declare a time limit; the toy ones declare nothing
  CHECK(DescribeEnvOptions("Hopper").size() == 2);
  CHECK(DescribeEnvOptions("Breakout").size() == 3);
  CHECK(DescribeEnvOptions("PointMass").empty());
}

TEST_CASE("A non-default option is one prefixed canonical line, parsed back by EnvOptionsOf") {
  const std::string text =
      EnvOptionsCanonical("Breakout", {{"time_limit", "50"}, {"sticky_prob", "0.10"}});
  CHECK(text == "env.time_limit=50\n");
  CHECK(EnvOptionsCanonical("Hopper", {{"time_limit", "500"}, {"reset_noise_scale", "0.02"}}) ==
        "env.reset_noise_scale=0.02\nenv.time_limit=500\n");
  const core::Overrides settings = {{"gamma", "0.99"}, {"env.time_limit", "50"}, {"lr", "1"}};
  CHECK(EnvOptionsOf(settings) == core::Overrides{{"time_limit", "50"}});
}

TEST_CASE("MinAtar's time_limit truncates episodes at that many steps") {
  // Freeway ends by itself only after 2500 steps: every episode of time_limit=50 is truncated
  const auto env = MakeEnv("Freeway", {{"time_limit", "50"}});
  CHECK(env->spec().time_limit == 50);
  const std::vector<double> up = {2.0};
  for (uint64_t seed = 0; seed < 3; ++seed) {
    env->Reset(seed);
    int steps = 0;
    StepResult r;
    do {
      r = env->Step(up);
      ++steps;
    } while (!r.terminated && !r.truncated);
    CHECK(steps == 50);
    CHECK(r.truncated);
    CHECK_FALSE(r.terminated);
  }
}

TEST_CASE("MinAtar's sticky_prob sets how often the previous action repeats") {
  // sticky_prob=0 applies every action; sticky_prob=1 keeps the first action (0) forever
  // (Freeway: no episode ends within the 100 steps)
  const auto never = MakeEnv("Freeway", {{"sticky_prob", "0"}});
  const auto always = MakeEnv("Freeway", {{"sticky_prob", "1"}});
  never->Reset(3);
  always->Reset(3);
  for (int i = 0; i < 100; ++i) {
    const std::vector<double> a = {static_cast<double>(i % 2 ? kUp : kDown)};
    never->Step(a);
    always->Step(a);
    CHECK(static_cast<const MinAtarEnv&>(*never).last_action() == static_cast<int>(a[0]));
    CHECK(static_cast<const MinAtarEnv&>(*always).last_action() == kNoop);
  }
}

TEST_CASE("MuJoCo's reset_noise_scale changes the initial state: at 0 it is qpos0 at rest") {
  const auto none = MakeEnv("Hopper", {{"reset_noise_scale", "0"}});
  const auto plain = MakeEnv("Hopper");
  const auto large = MakeEnv("Hopper", {{"reset_noise_scale", "0.1"}});
  const std::vector<double> at_rest = FirstObs(*none, 5);
  // no noise: every seed starts at qpos0[1:] with zero velocity
  CHECK(FirstObs(*none, 6) == at_rest);
  const auto& model = *static_cast<const MujocoEnv&>(*none).model();
  for (int i = 1; i < model.nq; ++i) CHECK(at_rest[i - 1] == model.qpos0[i]);
  for (int i = model.nq - 1; i < static_cast<int>(at_rest.size()); ++i) CHECK(at_rest[i] == 0.0);
  // the default noise (5e-3) and a larger one move the start, the larger one further
  const std::vector<double> small_start = FirstObs(*plain, 5);
  const std::vector<double> large_start = FirstObs(*large, 5);
  double small_dist = 0, large_dist = 0;
  for (size_t i = 0; i < at_rest.size(); ++i) {
    small_dist += std::abs(small_start[i] - at_rest[i]);
    large_dist += std::abs(large_start[i] - at_rest[i]);
  }
  CHECK(small_dist > 0);
  CHECK(large_dist > 10 * small_dist);
  CHECK(MakeEnv("Hopper", {{"time_limit", "7"}})->spec().time_limit == 7);
}

TEST_CASE("Bad environment options are refused naming the key, the environment and what is valid") {
  CHECK_THROWS_WITH(MakeEnv("Breakout", {{"time_limt", "50"}}),
                    "unknown option of environment Breakout 'time_limt' (did you mean "
                    "'time_limit'?); valid: sticky_prob, ramping, time_limit");
  CHECK_THROWS_WITH(EnvOptionsCanonical("Hopper", {{"reset_noise_scale", "2"}}),
                    "environment Hopper: parameter 'reset_noise_scale' = 2 is out of range [0, 1]");
  CHECK_THROWS_WITH(EnvOptionsCanonical("Freeway", {{"time_limit", "x"}}),
                    Catch::StartsWith("environment Freeway: parameter 'time_limit' expects an "
                                      "integer in [1, 1000000]"));
  CHECK_THROWS_WITH(MakeEnv("PointMass", {{"time_limit", "5"}}),
                    Catch::Contains("PointMass has no options"));
  CHECK_THROWS_AS(MakeEnv("Hopper", {{"sticky_prob", "0"}}), core::UsageError);
}

}  // namespace
}  // namespace qwr::envs
