#include "envs/minatar/space_invaders.h"

#include <catch2/catch.hpp>

#include "tests/envs/env_checks.h"
#include "tests/envs/minatar/minatar_test_util.h"

namespace qwr::envs {
namespace {

using testing::Act;
using testing::Cell;
using testing::ChannelCount;
using testing::NotSticky;

// Columns [first, last] holding aliens, from the alien map.
std::pair<int, int> AlienColumns(const SpaceInvaders::State& s) {
  int first = 10, last = -1;
  for (int r = 0; r < 10; ++r) {
    for (int c = 0; c < 10; ++c) {
      if (s.aliens[r][c] != 0) {
        first = std::min(first, c);
        last = std::max(last, c);
      }
    }
  }
  return {first, last};
}

TEST_CASE("SpaceInvaders' aliens first move on step 13, then after 12 more steps") {
  SpaceInvaders env(NotSticky());
  env.Reset(/*seed=*/0);
  CHECK(ChannelCount(env, /*channel=*/1) == 24);
  CHECK(ChannelCount(env, /*channel=*/2) == 24);  // moving left at first
  for (int t = 1; t <= 25; ++t) {
    auto& s = env.state();
    s.e_bullets = {};  // keep the cannon alive
    Act(env, kNoop);
    INFO("step " << t);
    const auto [first, last] = AlienColumns(s);
    const int shift = t < 13 ? 0 : t < 25 ? 1 : 2;
    CHECK(first == 2 - shift);
    CHECK(last == 7 - shift);
  }
}

TEST_CASE("SpaceInvaders' aliens turn and descend at the edge") {
  SpaceInvaders env(NotSticky());
  env.Reset(/*seed=*/0);
  auto& s = env.state();
  // aliens in columns 0..5 moving left, about to move
  s.aliens = {};
  for (int r = 0; r <= 3; ++r) {
    for (int c = 0; c <= 5; ++c) s.aliens[r][c] = 1;
  }
  s.alien_move_timer = 0;
  s.alien_shot_timer = 100;
  Act(env, kNoop);
  CHECK(s.alien_dir == 1);
  CHECK(s.aliens[0][0] == 0);
  CHECK(s.aliens[4][0] == 1);
  CHECK(s.aliens[1][5] == 1);
  CHECK(Cell(env, /*channel=*/3, /*row=*/4, /*column=*/0) == 1.0);
  CHECK(ChannelCount(env, /*channel=*/2) == 0);
}

TEST_CASE("SpaceInvaders' first enemy shot falls on step 11 and hits a still cannon on 17") {
  // the lowest alien of column 5 (row 3) fires on step 11; the bullet falls a row per step
  SpaceInvaders env(NotSticky());
  env.Reset(/*seed=*/0);
  for (int t = 1; t <= 17; ++t) {
    const StepResult r = Act(env, kNoop);
    INFO("step " << t);
    if (t < 11) CHECK(ChannelCount(env, /*channel=*/5) == 0);
    if (t >= 11) CHECK(Cell(env, /*channel=*/5, /*row=*/3 + (t - 11), /*column=*/5) == 1.0);
    CHECK(r.terminated == (t == 17));
  }
}

TEST_CASE("SpaceInvaders fires from the column nearest the cannon, lower column on a tie") {
  SpaceInvaders env(NotSticky());
  env.Reset(/*seed=*/0);
  auto& s = env.state();
  s.aliens = {};
  s.aliens[2][3] = 1;
  s.aliens[1][7] = 1;
  s.aliens[0][7] = 1;
  s.pos = 5;
  s.alien_move_timer = 100;
  s.alien_shot_timer = 0;
  Act(env, kNoop);
  CHECK(s.e_bullets[2][3] == 1);
  CHECK(s.e_bullets[1][7] == 0);
  s.pos = 6;
  s.alien_shot_timer = 0;
  Act(env, kNoop);
  CHECK(s.e_bullets[1][7] == 1);  // the lowest alien of column 7
}

TEST_CASE("SpaceInvaders' cannon shot kills the alien above it on step 6") {
  SpaceInvaders env(NotSticky());
  env.Reset(/*seed=*/0);
  // fired from row 9 on step 1, the bullet is in row 8 after it, and in row 3 on step 6
  StepResult r = Act(env, kFire);
  CHECK(Cell(env, /*channel=*/4, /*row=*/8, /*column=*/5) == 1.0);
  CHECK(env.state().shot_timer == 4);
  for (int t = 2; t <= 5; ++t) CHECK(Act(env, kFire).reward == 0.0);  // in cooldown
  r = Act(env, kNoop);
  CHECK(r.reward == 1.0);
  CHECK(env.state().aliens[3][5] == 0);
  CHECK(ChannelCount(env, /*channel=*/1) == 23);
  CHECK(ChannelCount(env, /*channel=*/4) == 0);
}

TEST_CASE("SpaceInvaders refills a cleared wave and ramps its speed") {
  SpaceInvaders env(NotSticky());
  env.Reset(/*seed=*/0);
  auto& s = env.state();
  s.aliens = {};
  s.aliens[3][5] = 1;
  s.f_bullets[4][5] = 1;
  s.alien_move_timer = 100;
  const StepResult r = Act(env, kNoop);
  CHECK(r.reward == 1.0);
  CHECK(ChannelCount(env, /*channel=*/1) == 24);
  CHECK(s.enemy_move_interval == 11);
  CHECK(s.ramp_index == 1);
}

TEST_CASE("SpaceInvaders truncates at 2000 steps when the threats are removed") {
  SpaceInvaders env;
  core::Rng actions(/*seed=*/9);
  testing::CheckTruncation(env, /*seed=*/1, [&actions](Env& e) {
    auto& s = static_cast<SpaceInvaders&>(e).state();
    s.e_bullets = {};
    for (int r = 6; r < 10; ++r) s.aliens[r].fill(0);
    return std::vector<double>{static_cast<double>(actions.UniformInt(6))};
  });
}

}  // namespace
}  // namespace qwr::envs
