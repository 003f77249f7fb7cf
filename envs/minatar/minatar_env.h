// The shared machinery of the MinAtar games (Young & Tian 2019, kenjyoung/MinAtar v1.0.15):
// sticky actions, the one random stream per environment, and the {C, 10, 10} observation.
//
// Sticky actions follow minatar/environment.py: before every step one uniform draw decides
// whether the previous action is repeated (probability 0.1 by default); `last_action` starts at
// 0 when the environment is constructed and is not reset by Reset(). The sticky draws and the
// game's own randomness share one core::Rng, seeded by Reset's seed.
#ifndef QWR_ENVS_MINATAR_MINATAR_ENV_H_
#define QWR_ENVS_MINATAR_MINATAR_ENV_H_

#include <cstdint>
#include <span>
#include <string>
#include <utility>

#include "core/params.h"
#include "core/rng.h"
#include "envs/env.h"

namespace qwr::envs {

// The six MinAtar actions; indices follow MinAtar's action_map ['n','l','u','r','d','f'].
enum MinAtarAction : int { kNoop = 0, kLeft = 1, kUp = 2, kRight = 3, kDown = 4, kFire = 5 };

inline constexpr int kMinAtarActions = 6;
inline constexpr int kMinAtarGrid = 10;
inline constexpr int kMinAtarTimeLimit = 2000;

// Construction options; the defaults are the registry's (the project's choices).
struct MinAtarOptions {
  double sticky_prob = 0.1;  // probability of repeating the previous action
  bool ramping = true;       // difficulty ramping (Asterix, Seaquest, SpaceInvaders)
  // the training cap: episodes are truncated after this many steps (the games' own ends, such
  // as Freeway's at step 2501, are terminals)
  int time_limit = kMinAtarTimeLimit;
};

// The declared options of the MinAtar game `env` (`--env-set`, a sweep entry's env_overrides),
// with MinAtarOptions' defaults.
core::ParamSpec<MinAtarOptions> MinAtarOptionsSpec(const std::string& env);

// Base class of the five games: subclasses implement the game, this class the common protocol.
class MinAtarEnv : public Env {
 public:
  // The action actually applied in the last step (after the sticky draw).
  int last_action() const { return last_action_; }
  const MinAtarOptions& options() const { return options_; }

  // Rewrites the observation from the game state (for tests that edit the state directly).
  void Redraw();

 protected:
  // `spec` from MinAtarSpec
  MinAtarEnv(EnvSpec spec, MinAtarOptions options);

  // Starts a new game; may draw from rng().
  virtual void GameReset() = 0;
  // One game step with a resolved action in [0, 6); returns {reward, terminal}.
  virtual std::pair<double, bool> GameStep(int action) = 0;
  // Marks the game state into the (already zeroed) observation with Mark().
  virtual void Render() = 0;
  virtual void SaveGame(core::Writer& out) const = 0;
  virtual void LoadGame(core::Reader& in) = 0;

  core::Rng& rng() { return rng_; }
  // Sets observation cell [channel][row][column] to 1; cells outside the grid are ignored.
  void Mark(int channel, int row, int column) {
    if (row < 0 || row >= kMinAtarGrid || column < 0 || column >= kMinAtarGrid) return;
    obs_[(channel * kMinAtarGrid + row) * kMinAtarGrid + column] = 1.0;
  }

 private:
  void ResetImpl(uint64_t seed) final;
  std::pair<double, bool> StepImpl(std::span<const double> action) final;
  void SaveImpl(core::Writer& out) const final;
  void LoadImpl(core::Reader& in) final;

  MinAtarOptions options_;
  core::Rng rng_;
  int last_action_ = 0;
};

// The spec of a MinAtar game: `channels` 10×10 grids, the six actions, the options' time limit.
EnvSpec MinAtarSpec(std::string name, int channels, const MinAtarOptions& options);

}  // namespace qwr::envs

#endif  // QWR_ENVS_MINATAR_MINATAR_ENV_H_
