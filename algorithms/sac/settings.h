// SAC hyperparameters as CleanRL's sac_continuous_action.py runs them (vwxyzjn/cleanrl at
// fe8d8a03c41a7ef5b523e2e354bd01c363e786bb, cleanrl/sac_continuous_action.py:38-66), spec and
// presets.
#ifndef QWR_ALGORITHMS_SAC_SETTINGS_H_
#define QWR_ALGORITHMS_SAC_SETTINGS_H_

#include <vector>

#include "core/params.h"

namespace qwr::algorithms::sac {

// Defaults are CleanRL's Args (the `cleanrl` preset adds nothing).
struct SacSettings {
  int steps_per_iteration = 1000;        // env steps between evaluations (not a CleanRL knob)
  int replay_steps = 1000000;            // buffer_size (the buffer never holds more than the run)
  int learning_starts = 5000;            // uniform random actions before, training after
  int batch_size = 256;                  // batch_size
  double gamma = 0.99;                   // gamma
  double tau = 0.005;                    // target smoothing coefficient
  double policy_lr = 3e-4;               // policy_lr
  double q_lr = 1e-3;                    // q_lr (also the temperature's)
  int policy_frequency = 2;              // actor updates every this many steps, this many at once
  int target_network_frequency = 1;      // Polyak update every this many steps
  double alpha = 0.2;                    // fixed temperature when autotune is off
  bool autotune = true;                  // learn log(alpha) toward the target entropy -|A|
  double adam_eps = 1e-8;                // torch.optim.Adam's default eps
  std::vector<int> hidden = {256, 256};  // hidden layers of the actor and both Q networks
  double log_std_min = -5;               // LOG_STD_MIN
  double log_std_max = 2;                // LOG_STD_MAX
};

const core::ParamSpec<SacSettings>& SacSpec();
const std::vector<core::Preset>& SacPresets();

}  // namespace qwr::algorithms::sac

#endif  // QWR_ALGORITHMS_SAC_SETTINGS_H_
