#include "envs/minatar/asterix.h"

#include <catch2/catch.hpp>

#include "tests/envs/env_checks.h"
#include "tests/envs/minatar/minatar_test_util.h"

namespace qwr::envs {
namespace {

using testing::Act;
using testing::Cell;
using testing::NotSticky;

// Puts the player in column 5 of a row with no entity (there is always one by step 40).
void Dodge(Asterix& env) {
  auto& s = env.state();
  for (int slot = 0; slot < 8; ++slot) {
    if (!s.entities[slot].active) {
      s.player_x = 5;
      s.player_y = slot + 1;
      return;
    }
  }
}

TEST_CASE("Asterix spawns at steps 11, 21, 31 and moves entities every 5 steps") {
  for (uint64_t seed = 0; seed < 6; ++seed) {
    Asterix env(NotSticky());
    env.Reset(seed);
    auto& s = env.state();
    std::array<Asterix::Entity, 8> before{};
    for (int t = 1; t <= 40; ++t) {
      Dodge(env);
      before = s.entities;
      REQUIRE_FALSE(Act(env, kNoop).terminated);
      INFO("seed " << seed << " step " << t);
      int spawned = 0, moved = 0, kept = 0;
      for (int i = 0; i < 8; ++i) {
        const auto& e = s.entities[i];
        if (e.active && !before[i].active) {
          ++spawned;
          // it spawned at an edge and moved on the same step (moves fall on 6, 11, 16, ...)
          CHECK(e.x == (e.right ? 1 : 8));
          CHECK(e.y == i + 1);
        } else if (e.active) {
          if (e.x != before[i].x)
            ++moved;
          else
            ++kept;
        }
      }
      CHECK(spawned == (t == 11 || t == 21 || t == 31 ? 1 : 0));
      // the global move timer fires every 5 steps from step 6
      if (t % 5 == 1 && t > 1) {
        CHECK(kept == 0);
      } else {
        CHECK(moved == 0);
      }
    }
    CHECK(s.spawn_timer == 0);  // the fourth spawn is due on step 41
  }
}

TEST_CASE("Asterix collects gold for +1 and ends on an enemy") {
  Asterix env(NotSticky());
  env.Reset(/*seed=*/0);
  auto& s = env.state();
  s.spawn_timer = 1000;
  s.move_timer = 1000;
  s.entities[4] = {/*active=*/true, /*x=*/6, /*y=*/5, /*right=*/false, /*gold=*/true};
  s.entities[5] = {/*active=*/true, /*x=*/6, /*y=*/6, /*right=*/false, /*gold=*/false};
  env.Redraw();
  CHECK(Cell(env, /*channel=*/3, /*row=*/5, /*column=*/6) == 1.0);
  CHECK(Cell(env, /*channel=*/2, /*row=*/5, /*column=*/7) == 1.0);  // trail behind a left mover
  CHECK(Cell(env, /*channel=*/1, /*row=*/6, /*column=*/6) == 1.0);
  StepResult r = Act(env, kRight);
  CHECK(r.reward == 1.0);
  CHECK_FALSE(r.terminated);
  CHECK_FALSE(s.entities[4].active);
  r = Act(env, kDown);
  CHECK(r.terminated);
}

TEST_CASE("Asterix keeps the player within rows 1 to 8") {
  Asterix env(NotSticky());
  env.Reset(/*seed=*/0);
  auto& s = env.state();
  for (int t = 0; t < 6; ++t) {
    s.spawn_timer = 1000;
    Act(env, kUp);
  }
  CHECK(s.player_y == 1);
  for (int t = 0; t < 10; ++t) {
    s.spawn_timer = 1000;
    Act(env, kDown);
  }
  CHECK(s.player_y == 8);
}

TEST_CASE("Asterix truncates at 2000 steps when every entity is turned into gold") {
  Asterix env;
  testing::CheckTruncation(env, /*seed=*/4, [](Env& e) {
    // an entity spawned this step moves at most to column 1 or 8, away from the player
    auto& s = static_cast<Asterix&>(e).state();
    for (auto& entity : s.entities) entity.gold = true;
    s.player_x = 5;
    return std::vector<double>{kNoop};
  });
}

}  // namespace
}  // namespace qwr::envs
