#include "envs/minatar/asterix.h"

#include <algorithm>

#include "core/serialize.h"

namespace qwr::envs {
namespace {

constexpr int kRampInterval = 100;
constexpr int kInitSpawnSpeed = 10;
constexpr int kInitMoveInterval = 5;

}  // namespace

EnvSpec Asterix::Spec(const MinAtarOptions& options) { return MinAtarSpec("Asterix", 4, options); }

Asterix::Asterix(MinAtarOptions options) : MinAtarEnv(Spec(options), options) {}

void Asterix::GameReset() {
  state_ = State{};
  state_.player_x = 5;
  state_.player_y = 5;
  state_.spawn_speed = state_.spawn_timer = kInitSpawnSpeed;
  state_.move_speed = state_.move_timer = kInitMoveInterval;
  state_.ramp_timer = kRampInterval;
  state_.ramp_index = 0;
}

void Asterix::SpawnEntity() {
  // direction and kind are drawn even when no slot is free (the original's draw order)
  const bool right = rng().Uniform() < 0.5;
  const bool gold = rng().Uniform() < 1.0 / 3.0;
  std::array<int, 8> free{};
  int n_free = 0;
  for (int i = 0; i < 8; ++i) {
    if (!state_.entities[i].active) free[n_free++] = i;
  }
  if (n_free == 0) return;
  const int slot = free[rng().UniformInt(n_free)];
  state_.entities[slot] = Entity{true, right ? 0 : 9, slot + 1, right, gold};
}

std::pair<double, bool> Asterix::GameStep(int action) {
  State& s = state_;
  double reward = 0.0;
  bool terminal = false;
  if (s.spawn_timer == 0) {
    SpawnEntity();
    s.spawn_timer = s.spawn_speed;
  }
  if (action == kLeft) s.player_x = std::max(0, s.player_x - 1);
  if (action == kRight) s.player_x = std::min(9, s.player_x + 1);
  if (action == kUp) s.player_y = std::max(1, s.player_y - 1);
  if (action == kDown) s.player_y = std::min(8, s.player_y + 1);

  // touching an entity: gold is collected, an enemy ends the game
  auto collide = [&](Entity& e) {
    if (!e.active || e.x != s.player_x || e.y != s.player_y) return;
    if (e.gold) {
      e.active = false;
      reward += 1.0;
    } else {
      terminal = true;
    }
  };
  for (Entity& e : s.entities) collide(e);
  if (s.move_timer == 0) {
    s.move_timer = s.move_speed;
    for (Entity& e : s.entities) {
      if (!e.active) continue;
      e.x += e.right ? 1 : -1;
      if (e.x < 0 || e.x > 9) {
        e.active = false;
        continue;
      }
      collide(e);
    }
  }
  s.spawn_timer -= 1;
  s.move_timer -= 1;

  // difficulty ramp: one ramp_interval of countdown, one more step, then faster
  if (options().ramping && (s.spawn_speed > 1 || s.move_speed > 1)) {
    if (s.ramp_timer >= 0) {
      s.ramp_timer -= 1;
    } else {
      if (s.move_speed > 1 && s.ramp_index % 2 == 1) s.move_speed -= 1;
      if (s.spawn_speed > 1) s.spawn_speed -= 1;
      s.ramp_index += 1;
      s.ramp_timer = kRampInterval;
    }
  }
  return {reward, terminal};
}

void Asterix::Render() {
  const State& s = state_;
  Mark(/*channel=*/0, s.player_y, s.player_x);
  for (const Entity& e : s.entities) {
    if (!e.active) continue;
    Mark(e.gold ? 3 : 1, e.y, e.x);
    Mark(/*channel=*/2, e.y, e.right ? e.x - 1 : e.x + 1);
  }
}

void Asterix::SaveGame(core::Writer& out) const {
  const State& s = state_;
  out.I64(s.player_x);
  out.I64(s.player_y);
  for (const Entity& e : s.entities) {
    out.U8(e.active ? 1 : 0);
    out.I64(e.x);
    out.I64(e.y);
    out.U8(e.right ? 1 : 0);
    out.U8(e.gold ? 1 : 0);
  }
  for (int v :
       {s.spawn_speed, s.spawn_timer, s.move_speed, s.move_timer, s.ramp_timer, s.ramp_index}) {
    out.I64(v);
  }
}

void Asterix::LoadGame(core::Reader& in) {
  State& s = state_;
  s.player_x = static_cast<int>(in.I64());
  s.player_y = static_cast<int>(in.I64());
  for (Entity& e : s.entities) {
    e.active = in.U8() != 0;
    e.x = static_cast<int>(in.I64());
    e.y = static_cast<int>(in.I64());
    e.right = in.U8() != 0;
    e.gold = in.U8() != 0;
  }
  for (int* v : {&s.spawn_speed, &s.spawn_timer, &s.move_speed, &s.move_timer, &s.ramp_timer,
                 &s.ramp_index}) {
    *v = static_cast<int>(in.I64());
  }
}

}  // namespace qwr::envs
