#include "envs/minatar/breakout.h"

#include <catch2/catch.hpp>

#include "tests/envs/env_checks.h"
#include "tests/envs/minatar/minatar_test_util.h"

namespace qwr::envs {
namespace {

using testing::Act;
using testing::Cell;
using testing::ChannelCount;
using testing::NotSticky;

TEST_CASE("Breakout resets with 30 bricks, the paddle at 4 and the ball at row 3 on a side") {
  bool saw_left = false, saw_right = false;
  for (uint64_t seed = 0; seed < 20; ++seed) {
    Breakout env(NotSticky());
    env.Reset(seed);
    const auto& s = env.state();
    CHECK(s.ball_y == 3);
    CHECK(((s.ball_x == 0 && s.ball_dir == 2) || (s.ball_x == 9 && s.ball_dir == 3)));
    saw_left = saw_left || s.ball_x == 0;
    saw_right = saw_right || s.ball_x == 9;
    CHECK(ChannelCount(env, /*channel=*/3) == 30);
    CHECK(Cell(env, /*channel=*/0, /*row=*/9, /*column=*/4) == 1.0);
    CHECK(Cell(env, /*channel=*/1, /*row=*/3, s.ball_x) == 1.0);
    CHECK(Cell(env, /*channel=*/2, /*row=*/3, s.ball_x) == 1.0);
  }
  CHECK(saw_left);
  CHECK(saw_right);
}

TEST_CASE("Breakout with noop loses on step 6 from the left start and bounces from the right") {
  // left start: the ball reaches (6, 9) with the paddle at 4; right start: it comes down on
  // column 4 above the paddle and reflects
  for (uint64_t seed = 0; seed < 10; ++seed) {
    Breakout env(NotSticky());
    env.Reset(seed);
    const bool left = env.state().ball_x == 0;
    for (int t = 1; t <= 5; ++t) REQUIRE_FALSE(Act(env, kNoop).terminated);
    const StepResult r = Act(env, kNoop);
    CHECK(r.terminated == left);
    CHECK(r.reward == 0.0);
    if (!left) {
      CHECK(env.state().ball_x == 3);
      CHECK(env.state().ball_y == 8);
      CHECK(env.state().ball_dir == 0);
    }
  }
}

TEST_CASE("Breakout's paddle reflects the ball above it and reverses it on its corner") {
  Breakout env(NotSticky());
  env.Reset(/*seed=*/0);
  auto& s = env.state();
  // the ball was above the paddle: vertical reflection
  s.ball_x = 4, s.ball_y = 8, s.ball_dir = 2, s.pos = 4;
  StepResult r = Act(env, kNoop);
  CHECK_FALSE(r.terminated);
  CHECK(s.ball_x == 5);
  CHECK(s.ball_y == 8);
  CHECK(s.ball_dir == 1);
  // the ball lands on the paddle's cell from the side: both directions reverse
  s.ball_x = 3, s.ball_y = 8, s.ball_dir = 2, s.pos = 4;
  r = Act(env, kNoop);
  CHECK_FALSE(r.terminated);
  CHECK(s.ball_x == 4);
  CHECK(s.ball_y == 8);
  CHECK(s.ball_dir == 0);
  // a miss ends the episode
  s.ball_x = 0, s.ball_y = 8, s.ball_dir = 2, s.pos = 9;
  r = Act(env, kNoop);
  CHECK(r.terminated);
}

TEST_CASE("Breakout's ball passes into a brick struck on the step right after a strike") {
  Breakout env(NotSticky());
  env.Reset(/*seed=*/0);
  auto& s = env.state();
  for (auto& row : s.bricks) row.fill(0);
  s.bricks[4][3] = 1;
  s.bricks[6][2] = 1;
  s.ball_x = 4, s.ball_y = 5, s.ball_dir = 0, s.pos = 9;
  // step 1: up-left into the brick at (3, 4): broken, ball stays in row 5, now down-left
  StepResult r = Act(env, kNoop);
  CHECK(r.reward == 1.0);
  CHECK(s.bricks[4][3] == 0);
  CHECK(s.ball_x == 3);
  CHECK(s.ball_y == 5);
  CHECK(s.ball_dir == 3);
  CHECK(s.strike);
  // step 2: down-left into the brick at (2, 6) right after a strike: no reward, the brick
  // stays and the ball enters its cell without reflecting
  r = Act(env, kNoop);
  CHECK(r.reward == 0.0);
  CHECK(s.bricks[6][2] == 1);
  CHECK(s.ball_x == 2);
  CHECK(s.ball_y == 6);
  CHECK(s.ball_dir == 3);
  CHECK(s.strike);
  CHECK(Cell(env, /*channel=*/1, /*row=*/6, /*column=*/2) == 1.0);
  CHECK(Cell(env, /*channel=*/3, /*row=*/6, /*column=*/2) == 1.0);
  // step 3: free cell, the strike flag clears
  r = Act(env, kNoop);
  CHECK(s.ball_x == 1);
  CHECK(s.ball_y == 7);
  CHECK_FALSE(s.strike);
}

TEST_CASE("Breakout refills the bricks when the ball reaches row 9 with none left") {
  Breakout env(NotSticky());
  env.Reset(/*seed=*/0);
  auto& s = env.state();
  for (auto& row : s.bricks) row.fill(0);
  s.ball_x = 4, s.ball_y = 8, s.ball_dir = 2, s.pos = 4;
  Act(env, kNoop);
  CHECK(ChannelCount(env, /*channel=*/3) == 30);
  for (int c = 0; c < 10; ++c) CHECK(s.bricks[1][c] == 1);
}

TEST_CASE("Breakout truncates at 2000 steps when the paddle follows the ball") {
  Breakout env(NotSticky());
  testing::CheckTruncation(env, /*seed=*/3, [](Env& e) {
    // move under the ball's next column
    const auto& s = static_cast<Breakout&>(e).state();
    const int dx = (s.ball_dir == 1 || s.ball_dir == 2) ? 1 : -1;
    const int target = std::clamp(s.ball_x + dx, 0, 9);
    const int a = target < s.pos ? kLeft : target > s.pos ? kRight : kNoop;
    return std::vector<double>{static_cast<double>(a)};
  });
}

}  // namespace
}  // namespace qwr::envs
