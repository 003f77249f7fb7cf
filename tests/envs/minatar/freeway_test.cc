#include "envs/minatar/freeway.h"

#include <catch2/catch.hpp>
#include <cstdlib>

#include "tests/envs/minatar/minatar_test_util.h"

namespace qwr::envs {
namespace {

using testing::Act;
using testing::Cell;
using testing::NotSticky;

TEST_CASE("Freeway is truncated by the 2000-step training cap") {
  Freeway env;  // the registry default, sticky actions included
  core::Rng actions(/*seed=*/3);
  env.Reset(/*seed=*/1);
  for (int t = 1; t <= 2000; ++t) {
    const StepResult r = Act(env, static_cast<int>(actions.UniformInt(6)));
    REQUIRE_FALSE(r.terminated);
    REQUIRE(r.truncated == (t == 2000));
  }
  CHECK(env.spec().time_limit == 2000);
}

TEST_CASE("Freeway's own end at step 2501 is a terminal, as in the original") {
  // freeway.py:84-87: terminate_timer starts at 2500 and the game is terminal below 0
  MinAtarOptions options;
  options.time_limit = 3000;
  Freeway env(options);
  core::Rng actions(/*seed=*/3);
  env.Reset(/*seed=*/1);
  double total = 0.0;
  for (int t = 1; t <= Freeway::kEpisodeSteps; ++t) {
    const StepResult r = Act(env, static_cast<int>(actions.UniformInt(6)));
    total += r.reward;
    REQUIRE(r.terminated == (t == 2501));
    REQUIRE_FALSE(r.truncated);
  }
  CHECK(env.spec().time_limit == 3000);
  CHECK(total >= 0.0);
}

TEST_CASE("Freeway cars with speed s move every s + 1 steps") {
  Freeway env(NotSticky());
  env.Reset(/*seed=*/0);
  auto& s = env.state();
  // speeds 1..5 and -1..-3 on the eight rows, timers as at reset (|speed|), all at column 0
  const int speeds[8] = {1, 2, 3, 4, 5, -1, -2, -3};
  for (int i = 0; i < 8; ++i) {
    s.cars[i].x = 0;
    s.cars[i].speed = speeds[i];
    s.cars[i].timer = std::abs(speeds[i]);
  }
  int moves[8] = {};
  int prev_x[8] = {};
  for (int t = 1; t <= 60; ++t) {
    Act(env, kNoop);
    for (int i = 0; i < 8; ++i) {
      const bool moved = s.cars[i].x != prev_x[i];
      const int period = std::abs(speeds[i]) + 1;
      INFO("car " << i << " step " << t);
      CHECK(moved == (t % period == 0));
      if (moved) {
        // one cell in the direction of the speed, wrapping 0 <-> 9
        CHECK(s.cars[i].x == (prev_x[i] + (speeds[i] > 0 ? 1 : 9)) % 10);
        ++moves[i];
      }
      prev_x[i] = s.cars[i].x;
    }
  }
  CHECK(moves[0] == 30);  // s = 1: every 2 steps
  CHECK(moves[2] == 15);  // s = 3: every 4 steps
}

TEST_CASE("Freeway's chicken moves every 3 steps and scores at row 0") {
  Freeway env(NotSticky());
  env.Reset(/*seed=*/0);
  auto& s = env.state();
  // park the cars at column 0 for the whole test
  for (auto& car : s.cars) {
    car.x = 0;
    car.timer = 1000;
  }
  // move_timer starts at 3: 'up' takes effect at steps 4, 7, 10, ...; 9 moves reach row 0 at 28
  double total = 0.0;
  for (int t = 1; t <= 28; ++t) {
    const StepResult r = Act(env, kUp);
    total += r.reward;
    const int moves = t >= 4 ? (t - 4) / 3 + 1 : 0;
    if (t < 28) {
      INFO("step " << t);
      CHECK(s.pos == 9 - moves);
      CHECK(r.reward == 0.0);
    } else {
      CHECK(r.reward == 1.0);
      CHECK(s.pos == 9);
      CHECK(Cell(env, /*channel=*/0, /*row=*/9, /*column=*/4) == 1.0);
    }
  }
  CHECK(total == 1.0);
}

TEST_CASE("Freeway sends the chicken back to row 9 when a car hits it") {
  Freeway env(NotSticky());
  env.Reset(/*seed=*/0);
  auto& s = env.state();
  for (auto& car : s.cars) car.timer = 1000;
  s.pos = 5;
  // the car of row 5 (index 4) moves onto column 4 this step
  s.cars[4].x = 3;
  s.cars[4].speed = 2;
  s.cars[4].timer = 0;
  const StepResult r = Act(env, kNoop);
  CHECK(s.pos == 9);
  CHECK(r.reward == 0.0);
  CHECK_FALSE(r.terminated);
}

TEST_CASE("Freeway marks each car's trail in its speed channel behind it") {
  Freeway env(NotSticky());
  env.Reset(/*seed=*/0);
  auto& s = env.state();
  s.cars[0].x = 0;
  s.cars[0].speed = 3;  // moving right: trail at column 9 (wrapped), channel 1 + 3
  s.cars[1].x = 5;
  s.cars[1].speed = -5;  // moving left: trail at column 6, channel 1 + 5
  env.Redraw();
  CHECK(Cell(env, /*channel=*/1, /*row=*/1, /*column=*/0) == 1.0);
  CHECK(Cell(env, /*channel=*/4, /*row=*/1, /*column=*/9) == 1.0);
  CHECK(Cell(env, /*channel=*/1, /*row=*/2, /*column=*/5) == 1.0);
  CHECK(Cell(env, /*channel=*/6, /*row=*/2, /*column=*/6) == 1.0);
}

}  // namespace
}  // namespace qwr::envs
