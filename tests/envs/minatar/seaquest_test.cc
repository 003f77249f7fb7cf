#include "envs/minatar/seaquest.h"

#include <catch2/catch.hpp>

#include "tests/envs/env_checks.h"
#include "tests/envs/minatar/minatar_test_util.h"

namespace qwr::envs {
namespace {

using testing::Act;
using testing::Cell;
using testing::ChannelCount;
using testing::NotSticky;

int Enemies(const Seaquest& env) {
  return static_cast<int>(env.state().e_fish.size() + env.state().e_subs.size());
}

TEST_CASE("Seaquest spawns enemies at steps 21, 41, 61 and divers at 31, 61") {
  bool saw_second_enemy = false;
  for (uint64_t seed = 0; seed < 8; ++seed) {
    Seaquest env(NotSticky());
    env.Reset(seed);
    // on the surface nothing can reach the sub and no oxygen is used
    for (int t = 1; t <= 61; ++t) {
      const int before = Enemies(env);
      REQUIRE_FALSE(Act(env, kNoop).terminated);
      INFO("seed " << seed << " step " << t);
      const bool spawn_step = t == 21 || t == 41 || t == 61;
      // the spawn timer is reset to 20 on a spawn step and then decremented
      CHECK(env.state().e_spawn_timer == (t < 21 ? 20 - t : spawn_step ? 19 : 19 - (t - 1) % 20));
      if (t == 21) CHECK(Enemies(env) == 1);
      if (!spawn_step) CHECK(Enemies(env) <= before);
      if (t == 41 && Enemies(env) == 2) saw_second_enemy = true;
      const int divers = static_cast<int>(env.state().divers.size());
      if (t == 61) CHECK(divers == 2);
      if (t == 31) CHECK(divers == 1);
      if (t < 31) CHECK(divers == 0);
    }
  }
  CHECK(saw_second_enemy);
}

TEST_CASE("Seaquest's diver count becomes -1 after a full rescue, and -1 still allows surfacing") {
  Seaquest env(NotSticky());
  env.Reset(/*seed=*/0);
  auto& s = env.state();
  s.e_spawn_timer = s.d_spawn_timer = 1000;
  s.sub_y = 1;
  s.surface = false;
  s.diver_count = 6;
  s.oxygen = 150;
  env.Redraw();
  CHECK(ChannelCount(env, /*channel=*/8) == 6);  // diver gauge: row 9, columns 3..8
  CHECK(Cell(env, /*channel=*/8, /*row=*/9, /*column=*/3) == 1.0);
  CHECK(ChannelCount(env, /*channel=*/7) == 7);  // oxygen gauge: 150 * 10 / 200 = 7 cells
  StepResult r = Act(env, kUp);
  // full rescue: reward oxygen * 10 / 200 = 7 (integer division), then the count drops to -1
  CHECK_FALSE(r.terminated);
  CHECK(r.reward == 7.0);
  CHECK(s.diver_count == -1);
  CHECK(s.oxygen == 200);
  CHECK(s.ramp_index == 1);
  CHECK(s.e_spawn_speed == 19);
  CHECK(ChannelCount(env, /*channel=*/8) == 0);
  CHECK(ChannelCount(env, /*channel=*/7) == 10);
  // dive and surface again: a count of -1 is not 0, so this is not a terminal
  Act(env, kDown);
  r = Act(env, kUp);
  CHECK_FALSE(r.terminated);
  CHECK(r.reward == 0.0);
  CHECK(s.diver_count == -2);
}

TEST_CASE("Seaquest ends when surfacing with no diver") {
  Seaquest env(NotSticky());
  env.Reset(/*seed=*/0);
  CHECK_FALSE(Act(env, kDown).terminated);
  CHECK(Act(env, kUp).terminated);
}

TEST_CASE("Seaquest surfacing with some divers refills oxygen and drops one diver") {
  Seaquest env(NotSticky());
  env.Reset(/*seed=*/0);
  auto& s = env.state();
  s.e_spawn_timer = s.d_spawn_timer = 1000;
  s.sub_y = 1;
  s.surface = false;
  s.diver_count = 3;
  s.oxygen = 20;
  const StepResult r = Act(env, kUp);
  CHECK_FALSE(r.terminated);
  CHECK(r.reward == 0.0);
  CHECK(s.diver_count == 2);
  CHECK(s.oxygen == 200);
}

TEST_CASE("Seaquest ends when the oxygen runs out on step 201 under water") {
  Seaquest env(NotSticky());
  env.Reset(/*seed=*/0);
  auto& s = env.state();
  Act(env, kDown);  // step 1: oxygen 199
  for (int t = 2; t <= 201; ++t) {
    s.e_spawn_timer = s.d_spawn_timer = 1000;
    const StepResult r = Act(env, kNoop);
    INFO("step " << t);
    REQUIRE(r.terminated == (t == 201));
  }
  CHECK(ChannelCount(env, /*channel=*/7) == 0);
}

TEST_CASE("Seaquest's enemy sub fires even on the step it is shot") {
  Seaquest env(NotSticky());
  env.Reset(/*seed=*/0);
  auto& s = env.state();
  s.e_spawn_timer = s.d_spawn_timer = 1000;
  // the friendly bullet moves from 5 to 4; the sub then moves from 3 onto it and is removed
  s.f_bullets = {{/*x=*/5, /*y=*/5, /*right=*/false}};
  s.e_subs = {{/*x=*/3, /*y=*/5, /*right=*/true, /*timer=*/0, /*shot_timer=*/0}};
  const StepResult r = Act(env, kNoop);
  CHECK(r.reward == 1.0);
  CHECK(s.e_subs.empty());
  CHECK(s.f_bullets.empty());
  // its bullet, fired from (4, 5), moved one cell right in the same step
  REQUIRE(s.e_bullets.size() == 1);
  CHECK(s.e_bullets[0].x == 5);
  CHECK(s.e_bullets[0].y == 5);
  CHECK(Cell(env, /*channel=*/4, /*row=*/5, /*column=*/5) == 1.0);
}

TEST_CASE("Seaquest's enemy subs move every 6 steps and fire every 11") {
  Seaquest env(NotSticky());
  env.Reset(/*seed=*/0);
  auto& s = env.state();
  // a sub as spawned (timer = move_speed 5, shot timer 10) at the left edge of row 4
  s.e_subs = {{/*x=*/0, /*y=*/4, /*right=*/true, /*timer=*/5, /*shot_timer=*/10}};
  for (int t = 1; t <= 33; ++t) {
    s.e_spawn_timer = s.d_spawn_timer = 1000;
    const int bullets_before = static_cast<int>(s.e_bullets.size());
    Act(env, kNoop);
    INFO("step " << t);
    REQUIRE(s.e_subs.size() == 1);
    CHECK(s.e_subs[0].x == t / 6);
    // older bullets leave the grid on steps 19 and 30 only, so a shot raises the count
    const bool fired = static_cast<int>(s.e_bullets.size()) > bullets_before;
    CHECK(fired == (t % 11 == 0));
    if (fired) CHECK(s.e_bullets.back().x == s.e_subs[0].x + 1);
  }
}

TEST_CASE("Seaquest's friendly bullet kills a fish and scores") {
  Seaquest env(NotSticky());
  env.Reset(/*seed=*/0);
  auto& s = env.state();
  s.e_spawn_timer = s.d_spawn_timer = 1000;
  s.sub_x = 5, s.sub_y = 3, s.sub_or = true;
  s.surface = false;
  s.e_fish = {{/*x=*/7, /*y=*/3, /*right=*/false, /*timer=*/100}};
  CHECK(Act(env, kFire).reward == 0.0);  // bullet fired at 5, moves to 6
  CHECK(s.shot_timer == 4);
  const StepResult r = Act(env, kFire);  // cooldown: no new bullet; the bullet reaches 7
  CHECK(r.reward == 1.0);
  CHECK(s.e_fish.empty());
  CHECK(s.f_bullets.empty());
}

TEST_CASE("Seaquest truncates at 2000 steps when the sub stays on the surface") {
  Seaquest env;
  testing::CheckTruncation(env, /*seed=*/2, [](Env&) { return std::vector<double>{kNoop}; });
}

}  // namespace
}  // namespace qwr::envs
