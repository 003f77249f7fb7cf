#include "envs/minatar/space_invaders.h"

#include <algorithm>
#include <cstdlib>

#include "core/serialize.h"

namespace qwr::envs {
namespace {

using Map = SpaceInvaders::Map;

constexpr int kShotCoolDown = 5;
constexpr int kEnemyMoveInterval = 12;
constexpr int kEnemyShotInterval = 10;

// np.roll along rows: row r receives row r - shift (cyclically)
void RollRows(Map& m, int shift) {
  const Map old = m;
  for (int r = 0; r < 10; ++r) m[r] = old[((r - shift) % 10 + 10) % 10];
}

// np.roll along columns
void RollColumns(Map& m, int shift) {
  const Map old = m;
  for (int r = 0; r < 10; ++r) {
    for (int c = 0; c < 10; ++c) m[r][c] = old[r][((c - shift) % 10 + 10) % 10];
  }
}

int Count(const Map& m) {
  int n = 0;
  for (const auto& row : m) {
    for (uint8_t v : row) n += v != 0;
  }
  return n;
}

bool ColumnAny(const Map& m, int c) {
  for (const auto& row : m) {
    if (row[c] != 0) return true;
  }
  return false;
}

void FillAliens(Map& m) {
  for (int r = 0; r <= 3; ++r) {
    for (int c = 2; c <= 7; ++c) m[r][c] = 1;
  }
}

}  // namespace

EnvSpec SpaceInvaders::Spec(const MinAtarOptions& options) {
  return MinAtarSpec("SpaceInvaders", 6, options);
}

SpaceInvaders::SpaceInvaders(MinAtarOptions options) : MinAtarEnv(Spec(options), options) {}

void SpaceInvaders::GameReset() {
  state_ = State{};
  state_.pos = 5;
  FillAliens(state_.aliens);
  state_.alien_dir = -1;
  state_.enemy_move_interval = kEnemyMoveInterval;
  state_.alien_move_timer = kEnemyMoveInterval;
  state_.alien_shot_timer = kEnemyShotInterval;
  state_.ramp_index = 0;
  state_.shot_timer = 0;
}

std::pair<double, bool> SpaceInvaders::GameStep(int action) {
  State& s = state_;
  double reward = 0.0;
  bool terminal = false;
  if (action == kFire && s.shot_timer == 0) {
    s.f_bullets[9][s.pos] = 1;
    s.shot_timer = kShotCoolDown;
  } else if (action == kLeft) {
    s.pos = std::max(0, s.pos - 1);
  } else if (action == kRight) {
    s.pos = std::min(9, s.pos + 1);
  }

  // bullets: friendly ones rise (leaving at the top), enemy ones fall
  RollRows(s.f_bullets, -1);
  s.f_bullets[9].fill(0);
  RollRows(s.e_bullets, 1);
  s.e_bullets[0].fill(0);
  if (s.e_bullets[9][s.pos] != 0) terminal = true;

  // aliens: step sideways, or turn and descend at an edge
  if (s.aliens[9][s.pos] != 0) terminal = true;
  if (s.alien_move_timer == 0) {
    s.alien_move_timer = std::min(Count(s.aliens), s.enemy_move_interval);
    if ((ColumnAny(s.aliens, 0) && s.alien_dir < 0) ||
        (ColumnAny(s.aliens, 9) && s.alien_dir > 0)) {
      s.alien_dir = -s.alien_dir;
      for (uint8_t v : s.aliens[9]) terminal = terminal || v != 0;
      RollRows(s.aliens, 1);
    } else {
      RollColumns(s.aliens, s.alien_dir);
    }
    if (s.aliens[9][s.pos] != 0) terminal = true;
  }

  // the lowest alien of the column nearest the cannon fires (ties: the lower column index)
  if (s.alien_shot_timer == 0) {
    s.alien_shot_timer = kEnemyShotInterval;
    bool fired = false;
    for (int d = 0; d < 10 && !fired; ++d) {
      for (int c : {s.pos - d, s.pos + d}) {
        if (fired || c < 0 || c > 9 || !ColumnAny(s.aliens, c)) continue;
        for (int r = 9; r >= 0; --r) {
          if (s.aliens[r][c] != 0) {
            s.e_bullets[r][c] = 1;
            break;
          }
        }
        fired = true;
      }
    }
  }

  // kills: cells holding both an alien and a friendly bullet
  for (int r = 0; r < 10; ++r) {
    for (int c = 0; c < 10; ++c) {
      if (s.aliens[r][c] != 0 && s.f_bullets[r][c] != 0) {
        reward += 1.0;
        s.aliens[r][c] = 0;
        s.f_bullets[r][c] = 0;
      }
    }
  }

  if (s.shot_timer > 0) s.shot_timer -= 1;
  s.alien_move_timer -= 1;
  s.alien_shot_timer -= 1;
  // a cleared wave comes back, faster when ramping
  if (Count(s.aliens) == 0) {
    if (s.enemy_move_interval > 6 && options().ramping) {
      s.enemy_move_interval -= 1;
      s.ramp_index += 1;
    }
    FillAliens(s.aliens);
  }
  return {reward, terminal};
}

void SpaceInvaders::Render() {
  const State& s = state_;
  Mark(/*channel=*/0, /*row=*/9, s.pos);
  for (int r = 0; r < 10; ++r) {
    for (int c = 0; c < 10; ++c) {
      if (s.aliens[r][c] != 0) {
        Mark(/*channel=*/1, r, c);
        Mark(s.alien_dir < 0 ? 2 : 3, r, c);
      }
      if (s.f_bullets[r][c] != 0) Mark(/*channel=*/4, r, c);
      if (s.e_bullets[r][c] != 0) Mark(/*channel=*/5, r, c);
    }
  }
}

void SpaceInvaders::SaveGame(core::Writer& out) const {
  const State& s = state_;
  out.I64(s.pos);
  for (const Map* m : {&s.f_bullets, &s.e_bullets, &s.aliens}) {
    for (const auto& row : *m) out.Array(std::span<const uint8_t>(row));
  }
  for (int v : {s.alien_dir, s.enemy_move_interval, s.alien_move_timer, s.alien_shot_timer,
                s.ramp_index, s.shot_timer}) {
    out.I64(v);
  }
}

void SpaceInvaders::LoadGame(core::Reader& in) {
  State& s = state_;
  s.pos = static_cast<int>(in.I64());
  for (Map* m : {&s.f_bullets, &s.e_bullets, &s.aliens}) {
    for (auto& row : *m) in.ArrayInto(std::span<uint8_t>(row));
  }
  for (int* v : {&s.alien_dir, &s.enemy_move_interval, &s.alien_move_timer, &s.alien_shot_timer,
                 &s.ramp_index, &s.shot_timer}) {
    *v = static_cast<int>(in.I64());
  }
}

}  // namespace qwr::envs
