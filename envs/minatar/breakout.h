// Breakout (MinAtar v1.0.15, minatar/environments/breakout.py).
//   observation {4, 10, 10}: 0 paddle (row 9), 1 ball, 2 trail (the ball's previous cell),
//     3 bricks
//   actions Discrete(6): noop, left, up, right, down, fire; only left/right move the paddle
//   reward: +1 per brick broken
//   terminates: the ball reaches row 9 and misses the paddle
//   truncates: 2000 steps
//   randomness: the ball's start side at reset (and sticky actions, probability 0.1)
//   differs from the Python original: none in the rules (including the quirk that a ball
//     striking a brick on the step right after another strike passes into it without breaking
//     it); random draws come from core::Rng, not numpy
#ifndef QWR_ENVS_MINATAR_BREAKOUT_H_
#define QWR_ENVS_MINATAR_BREAKOUT_H_

#include <array>
#include <cstdint>

#include "envs/minatar/minatar_env.h"

namespace qwr::envs {

class Breakout : public MinAtarEnv {
 public:
  // The game state (public so that tests can script scenarios).
  struct State {
    int ball_x = 0, ball_y = 3;
    int ball_dir = 2;  // 0 up-left, 1 up-right, 2 down-right, 3 down-left
    int pos = 4;       // paddle column
    int last_x = 0, last_y = 3;
    bool strike = false;                               // a brick was struck on the previous step
    std::array<std::array<uint8_t, 10>, 10> bricks{};  // [row][column]
  };

  explicit Breakout(MinAtarOptions options = {});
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

#endif  // QWR_ENVS_MINATAR_BREAKOUT_H_
