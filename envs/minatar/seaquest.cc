#include "envs/minatar/seaquest.h"

#include <algorithm>

#include "core/serialize.h"

namespace qwr::envs {
namespace {

constexpr int kMaxOxygen = 200;
constexpr int kInitSpawnSpeed = 20;
constexpr int kDiverSpawnSpeed = 30;
constexpr int kInitMoveInterval = 5;
constexpr int kShotCoolDown = 5;
constexpr int kEnemyShotInterval = 10;
constexpr int kDiverMoveInterval = 5;
// list capacity reserved up front so that steps do not allocate
constexpr size_t kReserve = 64;

// Python's list.remove(value): erases the first element equal to `value`; returns its index.
template <typename T>
int RemoveFirstEqual(std::vector<T>& list, const T& value) {
  const auto it = std::find(list.begin(), list.end(), value);
  const int index = static_cast<int>(it - list.begin());
  list.erase(it);
  return index;
}

template <typename T>
bool At(const T& e, int x, int y) {
  return e.x == x && e.y == y;
}

int Dir(bool right) { return right ? 1 : -1; }

bool OffGrid(int x) { return x < 0 || x > 9; }

}  // namespace

EnvSpec Seaquest::Spec(const MinAtarOptions& options) {
  return MinAtarSpec("Seaquest", 10, options);
}

Seaquest::Seaquest(MinAtarOptions options) : MinAtarEnv(Spec(options), options) {
  state_.f_bullets.reserve(kReserve);
  state_.e_bullets.reserve(kReserve);
  state_.e_fish.reserve(kReserve);
  state_.divers.reserve(kReserve);
  state_.e_subs.reserve(kReserve);
}

void Seaquest::GameReset() {
  State& s = state_;
  s.oxygen = kMaxOxygen;
  s.diver_count = 0;
  s.sub_x = 5;
  s.sub_y = 0;
  s.sub_or = false;
  s.f_bullets.clear();
  s.e_bullets.clear();
  s.e_fish.clear();
  s.divers.clear();
  s.e_subs.clear();
  s.e_spawn_speed = s.e_spawn_timer = kInitSpawnSpeed;
  s.d_spawn_timer = kDiverSpawnSpeed;
  s.move_speed = kInitMoveInterval;
  s.ramp_index = 0;
  s.shot_timer = 0;
  s.surface = true;
}

void Seaquest::SpawnEnemy() {
  State& s = state_;
  const bool right = rng().Uniform() < 0.5;
  const bool is_sub = rng().Uniform() < 1.0 / 3.0;
  const int x = right ? 0 : 9;
  const int y = 1 + static_cast<int>(rng().UniformInt(8));
  // no spawn into a row holding an enemy that moves the other way
  for (const Sub& e : s.e_subs) {
    if (e.y == y && e.right != right) return;
  }
  for (const Mover& e : s.e_fish) {
    if (e.y == y && e.right != right) return;
  }
  if (is_sub) {
    s.e_subs.push_back(Sub{x, y, right, s.move_speed, kEnemyShotInterval});
  } else {
    s.e_fish.push_back(Mover{x, y, right, s.move_speed});
  }
}

void Seaquest::SpawnDiver() {
  const bool right = rng().Uniform() < 0.5;
  const int y = 1 + static_cast<int>(rng().UniformInt(8));
  state_.divers.push_back(Mover{right ? 0 : 9, y, right, kDiverMoveInterval});
}

double Seaquest::Surface() {
  State& s = state_;
  s.surface = true;
  double reward = 0.0;
  if (s.diver_count == 6) {
    s.diver_count = 0;
    reward = s.oxygen * 10 / kMaxOxygen;
  }
  s.oxygen = kMaxOxygen;
  // the original decrements after a full rescue too, leaving -1 divers
  s.diver_count -= 1;
  if (options().ramping && (s.e_spawn_speed > 1 || s.move_speed > 2)) {
    if (s.move_speed > 2 && s.ramp_index % 2 == 1) s.move_speed -= 1;
    if (s.e_spawn_speed > 1) s.e_spawn_speed -= 1;
    s.ramp_index += 1;
  }
  return reward;
}

// One step of the game, in the order of MinAtar's Env.act (minatar/environments/seaquest.py:62
// at kenjyoung/MinAtar 310c7c38): spawns, the player's action, then bullets, divers, enemy subs,
// enemy bullets, fish and the timers. It stays whole, as the reference's one function is, so
// that the two read side by side.
std::pair<double, bool> Seaquest::GameStep(int action) {
  State& s = state_;
  double reward = 0.0;
  bool terminal = false;
  if (s.e_spawn_timer == 0) {
    SpawnEnemy();
    s.e_spawn_timer = s.e_spawn_speed;
  }
  if (s.d_spawn_timer == 0) {
    SpawnDiver();
    s.d_spawn_timer = kDiverSpawnSpeed;
  }

  // player action (fire during the cooldown does nothing)
  if (action == kFire && s.shot_timer == 0) {
    s.f_bullets.push_back(Bullet{s.sub_x, s.sub_y, s.sub_or});
    s.shot_timer = kShotCoolDown;
  } else if (action == kLeft) {
    s.sub_x = std::max(0, s.sub_x - 1);
    s.sub_or = false;
  } else if (action == kRight) {
    s.sub_x = std::min(9, s.sub_x + 1);
    s.sub_or = true;
  } else if (action == kUp) {
    s.sub_y = std::max(0, s.sub_y - 1);
  } else if (action == kDown) {
    s.sub_y = std::min(8, s.sub_y + 1);
  }

  // every list is walked in reverse by index, removing by value, as Python's
  // `for e in reversed(list): ... list.remove(e)` does

  // friendly bullets: move, then hit a fish (first) or a sub
  for (int i = static_cast<int>(s.f_bullets.size()) - 1; i >= 0; --i) {
    Bullet& b = s.f_bullets[i];
    b.x += Dir(b.right);
    if (OffGrid(b.x)) {
      RemoveFirstEqual(s.f_bullets, Bullet(b));
      continue;
    }
    bool removed = false;
    for (size_t k = 0; k < s.e_fish.size(); ++k) {
      if (At(s.e_fish[k], b.x, b.y)) {
        s.e_fish.erase(s.e_fish.begin() + k);
        RemoveFirstEqual(s.f_bullets, Bullet(b));
        reward += 1.0;
        removed = true;
        break;
      }
    }
    if (removed) continue;
    for (size_t k = 0; k < s.e_subs.size(); ++k) {
      if (At(s.e_subs[k], b.x, b.y)) {
        s.e_subs.erase(s.e_subs.begin() + k);
        RemoveFirstEqual(s.f_bullets, Bullet(b));
        reward += 1.0;
        break;
      }
    }
  }

  // divers: picked up when at the sub (at most 6 aboard), else move every 6 steps
  for (int i = static_cast<int>(s.divers.size()) - 1; i >= 0; --i) {
    Mover& d = s.divers[i];
    if (At(d, s.sub_x, s.sub_y) && s.diver_count < 6) {
      RemoveFirstEqual(s.divers, Mover(d));
      s.diver_count += 1;
    } else if (d.timer == 0) {
      d.timer = kDiverMoveInterval;
      d.x += Dir(d.right);
      if (OffGrid(d.x)) {
        RemoveFirstEqual(s.divers, Mover(d));
      } else if (At(d, s.sub_x, s.sub_y) && s.diver_count < 6) {
        RemoveFirstEqual(s.divers, Mover(d));
        s.diver_count += 1;
      }
    } else {
      d.timer -= 1;
    }
  }

  // enemy subs: collide, move, get shot; then fire, even when just removed (the original)
  for (int i = static_cast<int>(s.e_subs.size()) - 1; i >= 0; --i) {
    int cur = i;
    Sub* sub = &s.e_subs[cur];
    Sub removed_sub;
    // after list.remove the object lives on (in the list if an equal one went instead)
    auto remove_current = [&] {
      removed_sub = *sub;
      const int j = RemoveFirstEqual(s.e_subs, removed_sub);
      if (j == cur) {
        sub = &removed_sub;
      } else {
        cur -= 1;
        sub = &s.e_subs[cur];
      }
    };
    if (At(*sub, s.sub_x, s.sub_y)) terminal = true;
    if (sub->timer == 0) {
      sub->timer = s.move_speed;
      sub->x += Dir(sub->right);
      if (OffGrid(sub->x)) {
        remove_current();
      } else if (At(*sub, s.sub_x, s.sub_y)) {
        terminal = true;
      } else {
        for (size_t k = 0; k < s.f_bullets.size(); ++k) {
          if (At(s.f_bullets[k], sub->x, sub->y)) {
            remove_current();
            s.f_bullets.erase(s.f_bullets.begin() + k);
            reward += 1.0;
            break;
          }
        }
      }
    } else {
      sub->timer -= 1;
    }
    if (sub->shot_timer == 0) {
      sub->shot_timer = kEnemyShotInterval;
      s.e_bullets.push_back(Bullet{sub->x, sub->y, sub->right});
    } else {
      sub->shot_timer -= 1;
    }
  }

  // enemy bullets (including the ones just fired) move every step
  for (int i = static_cast<int>(s.e_bullets.size()) - 1; i >= 0; --i) {
    Bullet& b = s.e_bullets[i];
    if (At(b, s.sub_x, s.sub_y)) terminal = true;
    b.x += Dir(b.right);
    if (OffGrid(b.x)) {
      RemoveFirstEqual(s.e_bullets, Bullet(b));
    } else if (At(b, s.sub_x, s.sub_y)) {
      terminal = true;
    }
  }

  // enemy fish: like subs, without firing
  for (int i = static_cast<int>(s.e_fish.size()) - 1; i >= 0; --i) {
    Mover& f = s.e_fish[i];
    if (At(f, s.sub_x, s.sub_y)) terminal = true;
    if (f.timer == 0) {
      f.timer = s.move_speed;
      f.x += Dir(f.right);
      if (OffGrid(f.x)) {
        RemoveFirstEqual(s.e_fish, Mover(f));
      } else if (At(f, s.sub_x, s.sub_y)) {
        terminal = true;
      } else {
        for (size_t k = 0; k < s.f_bullets.size(); ++k) {
          if (At(s.f_bullets[k], f.x, f.y)) {
            RemoveFirstEqual(s.e_fish, Mover(f));
            s.f_bullets.erase(s.f_bullets.begin() + k);
            reward += 1.0;
            break;
          }
        }
      }
    } else {
      f.timer -= 1;
    }
  }

  if (s.e_spawn_timer > 0) s.e_spawn_timer -= 1;
  if (s.d_spawn_timer > 0) s.d_spawn_timer -= 1;
  if (s.shot_timer > 0) s.shot_timer -= 1;
  if (s.oxygen <= 0) terminal = true;
  // oxygen is used below the surface; surfacing needs a diver and refills it
  if (s.sub_y > 0) {
    s.oxygen -= 1;
    s.surface = false;
  } else if (!s.surface) {
    if (s.diver_count == 0) {
      terminal = true;
    } else {
      reward += Surface();
    }
  }
  return {reward, terminal};
}

void Seaquest::Render() {
  const State& s = state_;
  Mark(/*channel=*/0, s.sub_y, s.sub_x);
  Mark(/*channel=*/1, s.sub_y, s.sub_or ? s.sub_x - 1 : s.sub_x + 1);
  const int oxygen_cells = std::max(0, s.oxygen) * 10 / kMaxOxygen;
  for (int c = 0; c < oxygen_cells; ++c) Mark(/*channel=*/7, /*row=*/9, c);
  for (int c = 9 - s.diver_count; c < 9; ++c) Mark(/*channel=*/8, /*row=*/9, c);
  for (const Bullet& b : s.f_bullets) Mark(/*channel=*/2, b.y, b.x);
  for (const Bullet& b : s.e_bullets) Mark(/*channel=*/4, b.y, b.x);
  for (const Mover& f : s.e_fish) {
    Mark(/*channel=*/5, f.y, f.x);
    Mark(/*channel=*/3, f.y, f.right ? f.x - 1 : f.x + 1);
  }
  for (const Sub& e : s.e_subs) {
    Mark(/*channel=*/6, e.y, e.x);
    Mark(/*channel=*/3, e.y, e.right ? e.x - 1 : e.x + 1);
  }
  for (const Mover& d : s.divers) {
    Mark(/*channel=*/9, d.y, d.x);
    Mark(/*channel=*/3, d.y, d.right ? d.x - 1 : d.x + 1);
  }
}

void Seaquest::SaveGame(core::Writer& out) const {
  const State& s = state_;
  for (int v : {s.oxygen, s.diver_count, s.sub_x, s.sub_y}) out.I64(v);
  out.U8(s.sub_or ? 1 : 0);
  for (const auto* list : {&s.f_bullets, &s.e_bullets}) {
    out.U64(list->size());
    for (const Bullet& b : *list) {
      out.I64(b.x);
      out.I64(b.y);
      out.U8(b.right ? 1 : 0);
    }
  }
  for (const auto* list : {&s.e_fish, &s.divers}) {
    out.U64(list->size());
    for (const Mover& m : *list) {
      out.I64(m.x);
      out.I64(m.y);
      out.U8(m.right ? 1 : 0);
      out.I64(m.timer);
    }
  }
  out.U64(s.e_subs.size());
  for (const Sub& e : s.e_subs) {
    out.I64(e.x);
    out.I64(e.y);
    out.U8(e.right ? 1 : 0);
    out.I64(e.timer);
    out.I64(e.shot_timer);
  }
  for (int v : {s.e_spawn_speed, s.e_spawn_timer, s.d_spawn_timer, s.move_speed, s.ramp_index,
                s.shot_timer}) {
    out.I64(v);
  }
  out.U8(s.surface ? 1 : 0);
}

void Seaquest::LoadGame(core::Reader& in) {
  State& s = state_;
  auto read_int = [&in] { return static_cast<int>(in.I64()); };
  for (int* v : {&s.oxygen, &s.diver_count, &s.sub_x, &s.sub_y}) *v = read_int();
  s.sub_or = in.U8() != 0;
  for (auto* list : {&s.f_bullets, &s.e_bullets}) {
    list->clear();
    const uint64_t n = in.U64();
    for (uint64_t k = 0; k < n; ++k) {
      Bullet b;
      b.x = read_int();
      b.y = read_int();
      b.right = in.U8() != 0;
      list->push_back(b);
    }
  }
  for (auto* list : {&s.e_fish, &s.divers}) {
    list->clear();
    const uint64_t n = in.U64();
    for (uint64_t k = 0; k < n; ++k) {
      Mover m;
      m.x = read_int();
      m.y = read_int();
      m.right = in.U8() != 0;
      m.timer = read_int();
      list->push_back(m);
    }
  }
  s.e_subs.clear();
  const uint64_t n = in.U64();
  for (uint64_t k = 0; k < n; ++k) {
    Sub e;
    e.x = read_int();
    e.y = read_int();
    e.right = in.U8() != 0;
    e.timer = read_int();
    e.shot_timer = read_int();
    s.e_subs.push_back(e);
  }
  for (int* v : {&s.e_spawn_speed, &s.e_spawn_timer, &s.d_spawn_timer, &s.move_speed, &s.ramp_index,
                 &s.shot_timer}) {
    *v = read_int();
  }
  s.surface = in.U8() != 0;
}

}  // namespace qwr::envs
