// Space Invaders (MinAtar v1.0.15, minatar/environments/space_invaders.py).
//   observation {6, 10, 10}: 0 cannon (row 9), 1 aliens, 2 aliens if they move left,
//     3 aliens if they move right, 4 friendly bullets, 5 enemy bullets
//   actions Discrete(6): noop, left, up, right, down, fire; up/down are noops; fire works
//     with a cooldown of 5 steps and takes precedence over moving
//   reward: +1 per alien shot
//   terminates: an alien or an enemy bullet reaches the cannon, or the aliens reach row 9
//     while turning
//   truncates: 2000 steps
//   timings: the aliens first move at step 13 and then every min(#aliens, interval) steps
//     (interval 12, lowered by ramping per cleared wave down to 6); the lowest alien of the
//     column nearest the cannon fires every 10 steps, first at step 11
//   randomness: none apart from sticky actions
//   differs from the Python original: none in the rules
#ifndef QWR_ENVS_MINATAR_SPACE_INVADERS_H_
#define QWR_ENVS_MINATAR_SPACE_INVADERS_H_

#include <array>
#include <cstdint>

#include "envs/minatar/minatar_env.h"

namespace qwr::envs {

class SpaceInvaders : public MinAtarEnv {
 public:
  using Map = std::array<std::array<uint8_t, 10>, 10>;  // [row][column]
  // The game state (public so that tests can script scenarios).
  struct State {
    int pos = 5;  // cannon column
    Map f_bullets{}, e_bullets{}, aliens{};
    int alien_dir = -1;
    int enemy_move_interval = 12;
    int alien_move_timer = 12;
    int alien_shot_timer = 10;
    int ramp_index = 0;
    int shot_timer = 0;
  };

  explicit SpaceInvaders(MinAtarOptions options = {});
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

  State state_;
};

}  // namespace qwr::envs

#endif  // QWR_ENVS_MINATAR_SPACE_INVADERS_H_
