// Freeway (MinAtar v1.0.15, minatar/environments/freeway.py).
//   observation {7, 10, 10}: 0 chicken (column 4), 1 cars, 2..6 trails of cars with speed
//     1..5 (the cell behind the car, wrapping), so the channel gives the speed and the trail
//     the direction
//   actions Discrete(6): noop, left, up, right, down, fire; only up/down move the chicken,
//     at most once every 3 steps
//   reward: +1 each time the chicken reaches row 0 (it then returns to row 9 and the car
//     speeds are redrawn); a car hit only sends it back to row 9
//   terminates: at step 2501, the game's own end (terminate_timer 2500 going below 0), as in
//     the original (freeway.py:84-87)
//   truncates: MinAtarOptions::time_limit steps (2000 by default, the training cap, which
//     comes first; a time_limit above 2501 lets the terminal happen)
//   car timers: a car with |speed| s moves every s + 1 steps
//   differs from the Python original: random draws come from core::Rng, not numpy
#ifndef QWR_ENVS_MINATAR_FREEWAY_H_
#define QWR_ENVS_MINATAR_FREEWAY_H_

#include <array>

#include "envs/minatar/minatar_env.h"

namespace qwr::envs {

class Freeway : public MinAtarEnv {
 public:
  // The game's length: the original's terminate_timer of 2500 ends it on step 2501.
  static constexpr int kEpisodeSteps = 2501;

  // A car: row y = index + 1, signed speed (|speed| in 1..5, sign = direction).
  struct Car {
    int x = 0, y = 0, timer = 0, speed = 1;
  };
  // The game state (public so that tests can script scenarios).
  struct State {
    std::array<Car, 8> cars{};
    int pos = 9;  // chicken row
    int move_timer = 3;
    int terminate_timer = 2500;
  };

  explicit Freeway(MinAtarOptions options = {});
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
  void RandomizeCars(bool initialize);

  State state_;
};

}  // namespace qwr::envs

#endif  // QWR_ENVS_MINATAR_FREEWAY_H_
