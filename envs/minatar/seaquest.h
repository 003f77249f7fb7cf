// Seaquest (MinAtar v1.0.15, minatar/environments/seaquest.py).
//   observation {10, 10, 10}: 0 sub front, 1 sub back, 2 friendly bullets, 3 trail (the cell
//     behind each fish, enemy sub and diver), 4 enemy bullets, 5 enemy fish, 6 enemy subs,
//     7 oxygen gauge (row 9, columns [0, oxygen * 10 / 200)), 8 diver gauge (row 9, columns
//     [9 - divers, 9)), 9 divers
//   actions Discrete(6): noop, left, up, right, down, fire (cooldown 5 steps)
//   reward: +1 per enemy shot; surfacing with 6 divers pays oxygen * 10 / 200 (integer)
//   terminates: touching a fish, an enemy sub or an enemy bullet; oxygen running out (at 0);
//     surfacing with no diver
//   truncates: 2000 steps (without a cap the episode never ends if the sub stays on row 0)
//   timings: enemies spawn every e_spawn_speed steps (steps 21, 41, ... at first), divers every
//     30; enemies move every move_speed + 1 steps, divers every 6, enemy subs fire every 11
//     steps; each surfacing ramps the difficulty
//   quirks kept from the original: after a full 6-diver rescue the diver count becomes -1; an
//     enemy sub that has just been removed (off the grid or shot) still fires if its shot timer
//     is due; lists are updated in reverse order with Python's remove-first-equal semantics
//   differs from the Python original: the oxygen rule of v1.0.11+ (terminal at oxygen <= 0);
//     random draws come from core::Rng, not numpy
#ifndef QWR_ENVS_MINATAR_SEAQUEST_H_
#define QWR_ENVS_MINATAR_SEAQUEST_H_

#include <vector>

#include "envs/minatar/minatar_env.h"

namespace qwr::envs {

class Seaquest : public MinAtarEnv {
 public:
  // A bullet (friendly or enemy) moving one cell per step.
  struct Bullet {
    int x = 0, y = 0;
    bool right = false;
    bool operator==(const Bullet&) const = default;
  };
  // An enemy fish or a diver: moves when its timer reaches 0.
  struct Mover {
    int x = 0, y = 0;
    bool right = false;
    int timer = 0;
    bool operator==(const Mover&) const = default;
  };
  // An enemy sub: a mover with a shot timer.
  struct Sub {
    int x = 0, y = 0;
    bool right = false;
    int timer = 0;
    int shot_timer = 0;
    bool operator==(const Sub&) const = default;
  };
  // The game state (public so that tests can script scenarios).
  struct State {
    int oxygen = 200;
    int diver_count = 0;
    int sub_x = 5, sub_y = 0;
    bool sub_or = false;  // true = facing right
    std::vector<Bullet> f_bullets, e_bullets;
    std::vector<Mover> e_fish, divers;
    std::vector<Sub> e_subs;
    int e_spawn_speed = 20, e_spawn_timer = 20;
    int d_spawn_timer = 30;
    int move_speed = 5;
    int ramp_index = 0;
    int shot_timer = 0;
    bool surface = true;
  };

  explicit Seaquest(MinAtarOptions options = {});
  // the spec of an instance with `options`
  static EnvSpec Spec(const MinAtarOptions& options);

  State& state() { return state_; }
  const State& state() const { return state_; }

 private:
  void GameReset() override;
  std::pair<double, bool> GameStep(int action) override;
  void Render() override;
  void SaveGame(core::Writer& out) const override;
  void LoadGame(core::Reader& in) override;
  void SpawnEnemy();
  void SpawnDiver();
  double Surface();

  State state_;
};

}  // namespace qwr::envs

#endif  // QWR_ENVS_MINATAR_SEAQUEST_H_
