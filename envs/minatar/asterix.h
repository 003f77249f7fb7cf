// Asterix (MinAtar v1.0.15, minatar/environments/asterix.py).
//   observation {4, 10, 10}: 0 player, 1 enemies, 2 trail (the cell behind each entity),
//     3 gold
//   actions Discrete(6): noop, left, up, right, down, fire; fire is a noop; the player's row
//     is clamped to [1, 8]
//   reward: +1 per gold collected
//   terminates: the player touches an enemy
//   truncates: 2000 steps
//   timings: an entity spawns every spawn_speed steps (steps 11, 21, 31, ... at first) in a
//     random free row 1..8 from a random side, gold with probability 1/3; entities move every
//     move_speed steps (5 at first); ramping lowers both about every 102 steps
//   differs from the Python original: none in the rules; random draws come from core::Rng
#ifndef QWR_ENVS_MINATAR_ASTERIX_H_
#define QWR_ENVS_MINATAR_ASTERIX_H_

#include <array>

#include "envs/minatar/minatar_env.h"

namespace qwr::envs {

class Asterix : public MinAtarEnv {
 public:
  // Slot i of the entity table lives in row i + 1.
  struct Entity {
    bool active = false;
    int x = 0, y = 0;
    bool right = false;  // moves right (spawned at x = 0)
    bool gold = false;
  };
  // The game state (public so that tests can script scenarios).
  struct State {
    int player_x = 5, player_y = 5;
    std::array<Entity, 8> entities{};
    int spawn_speed = 10, spawn_timer = 10;
    int move_speed = 5, move_timer = 5;
    int ramp_timer = 100, ramp_index = 0;
  };

  explicit Asterix(MinAtarOptions options = {});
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
  void SpawnEntity();

  State state_;
};

}  // namespace qwr::envs

#endif  // QWR_ENVS_MINATAR_ASTERIX_H_
