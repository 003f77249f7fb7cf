#include <catch2/catch.hpp>
#include <cmath>

#include "envs/minatar/asterix.h"
#include "envs/minatar/breakout.h"
#include "envs/minatar/freeway.h"
#include "envs/minatar/seaquest.h"
#include "envs/minatar/space_invaders.h"
#include "tests/envs/minatar/minatar_test_util.h"

namespace qwr::envs {
namespace {

using testing::Act;

TEST_CASE("MinAtar games declare 6 actions, {C, 10, 10} observations and a 2000-step limit") {
  const Breakout breakout;
  const Freeway freeway;
  const Seaquest seaquest;
  const Asterix asterix;
  const SpaceInvaders space_invaders;
  const std::pair<const Env*, int> games[] = {
      {&breakout, 4}, {&freeway, 7}, {&seaquest, 10}, {&asterix, 4}, {&space_invaders, 6}};
  for (const auto& [env, channels] : games) {
    INFO(env->spec().name);
    CHECK(env->spec().suite == "minatar");
    CHECK(env->spec().action.discrete());
    CHECK(env->spec().action.n == 6);
    CHECK(env->spec().obs_shape == std::vector<int>{channels, 10, 10});
    CHECK(env->spec().time_limit == 2000);
  }
  CHECK(breakout.options().sticky_prob == 0.1);
  CHECK(breakout.options().ramping);
}

TEST_CASE("MinAtar repeats the previous action with probability 0.1") {
  // alternate two actions: a repeat shows up as an applied action differing from the requested
  // one, unless the previous step was itself a repeat. With p = 0.1 and q = P(the applied
  // action equals the requested one) = (1 - p) + p (1 - q), q = 1 / (1 + p), so the visible
  // fraction is p q = 1 / 11
  Breakout env;
  env.Reset(/*seed=*/17);
  const int steps = 20000;
  int visible = 0;
  for (int t = 0; t < steps; ++t) {
    const int requested = t % 2 == 0 ? kLeft : kRight;
    const StepResult r = Act(env, requested);
    visible += env.last_action() != requested;
    if (r.terminated || r.truncated) env.Reset(/*seed=*/17 + t);
  }
  const double p = 1.0 / 11.0;
  CHECK(std::abs(visible - p * steps) < 5 * std::sqrt(steps * p * (1 - p)));
}

TEST_CASE("MinAtar's last action starts at 0 and survives Reset") {
  // a sticky probability of 1 always repeats the last action
  Breakout env(MinAtarOptions{/*sticky_prob=*/1.0, /*ramping=*/true});
  env.Reset(/*seed=*/0);
  Act(env, kRight);
  CHECK(env.last_action() == kNoop);
  CHECK(env.state().pos == 4);  // the noop was applied
  Breakout free(MinAtarOptions{/*sticky_prob=*/0.0, /*ramping=*/true});
  free.Reset(/*seed=*/0);
  Act(free, kRight);
  CHECK(free.last_action() == kRight);
  free.Reset(/*seed=*/1);
  CHECK(free.last_action() == kRight);
}

}  // namespace
}  // namespace qwr::envs
