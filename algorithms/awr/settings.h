// AWR hyperparameters (Peng et al. 2019 and xbpeng/awr; docs/references.md), spec and presets.
#ifndef QWR_ALGORITHMS_AWR_SETTINGS_H_
#define QWR_ALGORITHMS_AWR_SETTINGS_H_

#include <vector>

#include "algorithms/policy_settings.h"
#include "core/params.h"

namespace qwr::algorithms::awr {

enum class Optimizer { kSgd, kAdam };

// Which reference's AWR the agent runs.
enum class Variant {
  // xbpeng/awr: TD(λ) returns of the whole buffer with the current V once per phase, advantages
  // normalized over the buffer (awr_agent.py)
  kXbpeng,
  // trax's AWR trainer with q_value = False (actor_critic.py at c0beb392): 1+T-step slices whose
  // TD(λ) targets and advantages use a target network synced every update_frequency critic
  // steps, advantages normalized per batch
  kTrax,
};

// AWR hyperparameters; defaults are the reference code's default column (`peng` adds the
// per-environment values).
struct AwrSettings {
  Variant variant = Variant::kXbpeng;  // xbpeng (whole-buffer returns) or trax (slices)
  int steps_per_iteration = 2048;      // samples_per_iter
  int replay_steps = 50000;            // FIFO replay buffer size in steps
  int replay_iterations = 0;           // > 0: keep the last this many iterations instead (trax)
  bool shuffled_epochs = false;        // minibatches walk shuffled epochs of the buffer (xbpeng)
  int margin = 3;                      // trax: horizon T of the TD(lambda) slices
  int update_frequency = 100;          // trax: critic steps between target-network syncs
  int critic_steps = 500;              // critic minibatch steps per 2048 new samples
  int actor_steps = 1000;              // actor minibatch steps per 2048 new samples
  bool scale_steps_with_data = true;   // steps = ceil(steps * new_samples / 2048) (reference code)
  int batch_size = 256;                // critic and actor minibatch
  double critic_lr = 0.01;             // critic_stepsize
  double actor_lr = 5e-5;              // actor_stepsize
  Optimizer optimizer = Optimizer::kSgd;  // SGD with momentum (reference) or Adam (matched)
  double momentum = 0.9;                  // SGD momentum
  double grad_clip = 0;                   // global gradient-norm clip (0: off; matched uses 50)
  double gamma = 0.99;                    // discount
  double td_lambda = 0.95;                // lambda of the TD(lambda) returns
  double beta = 1.0;                      // temperature on normalized advantages
  double w_max = 20;                      // clip of the advantage weights (key weight_clip)
  double action_bound_penalty = 10;       // weight of the penalty on Gaussian means outside the box
  double value_head_init = 0;             // value head U(±this); 0: Glorot-uniform (xbpeng)
  std::vector<int> hidden = {128, 64};    // hidden layers of the actor and critic
  int normalizer_samples = 300000;        // observations fed to the running normalizer, then frozen
  ObsNorm obs_normalizer = ObsNorm::kAuto;  // running for vectors, none for images (MinAtar)
  double obs_clip = 10;                     // clip of the normalized observations
  double obs_std_floor = 0.01;              // lower bound of the normalizer's std (xbpeng)
  // actor parameterization (see policy_settings.h)
  double policy_std = 0.2;                    // action_std (fixed, non-trainable in the reference)
  bool learned_std = false;                   // learn a state-independent log-std instead
  PolicyArch policy_arch = PolicyArch::kMlp;  // mlp or fourier
  int fourier_features = 1024;                // fourier: number of features
  double fourier_bandwidth = 10.0;            // fourier: std of the projection
  bool normalize_actions = false;             // Gaussian in box-normalized units (xbpeng)
};

const core::ParamSpec<AwrSettings>& AwrSpec();
const std::vector<core::Preset>& AwrPresets();

}  // namespace qwr::algorithms::awr

#endif  // QWR_ALGORITHMS_AWR_SETTINGS_H_
