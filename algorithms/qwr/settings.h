// QWR hyperparameters, their declared spec and the presets.
#ifndef QWR_ALGORITHMS_QWR_SETTINGS_H_
#define QWR_ALGORITHMS_QWR_SETTINGS_H_

#include <vector>

#include "algorithms/policy_settings.h"
#include "core/params.h"

namespace qwr::algorithms::qwr {

// Arithmetic of the target network's evaluation: fp32, or bf16 operands with fp32 accumulation
// (algorithms/nn/gemm.h; fp32 master weights, every other network fp32).
enum class Precision { kFp32, kBf16 };

// F over the sampled next-state Q values of the critic target.
enum class Aggregate { kAvg, kMax, kLogSumExp };

// QWR hyperparameters; defaults are the `paper` preset (appendix A.1 and the trax code at
// commit c0beb392; see docs/references.md).
struct QwrSettings {
  int steps_per_iteration = 1000;               // env steps collected per iteration
  int n_replay_epochs = 50;                     // the buffer holds the last this many iterations
  int n_critic_steps = 3000;                    // critic updates per iteration
  int update_frequency = 100;                   // critic steps between hard target-network syncs
  int n_actor_steps = 3000;                     // actor updates per iteration
  int n_samples = 8;                            // actions drawn from the stored mu per state (k)
  int margin = 3;                               // multi-step horizon T of the TD(lambda) targets
  double td_lambda = 0.95;                      // lambda of the TD(lambda) targets
  double gamma = 0.99;                          // discount
  int batch_size = 256;                         // states per critic and actor step
  double critic_lr = 5e-4;                      // Adam learning rate of the critic
  double actor_lr = 1e-4;                       // Adam learning rate of the actor
  double grad_clip = 50;                        // global gradient-norm clip of both optimizers
  Aggregate aggregate = Aggregate::kLogSumExp;  // F of the critic target
  double temperature = 1.0;              // tau of the log-sum-exp aggregate (on reward-unit Q)
  double beta = 1.0;                     // temperature of the advantage weights
  double w_max = 20;                     // clip of the advantage weights
  bool normalize_advantages = true;      // (adv - mean) / (std + 1e-5) over the batch (trax)
  bool scale_value_targets = true;       // Q in reward units: network output times 1/(1-gamma)
  std::vector<int> hidden = {256, 256};  // hidden layers of the actor and critic bodies
  int inject_width = 0;  // width H of the Q network's action injection (0: the last hidden width)
  int normalizer_samples = 300000;  // observations fed to the running normalizer, then frozen
  ObsNorm obs_normalizer = ObsNorm::kAuto;  // running for vectors, none for images (MinAtar)
  double obs_clip = 10;                     // clip of the normalized observations
  double obs_std_floor = 0.01;              // lower bound of the normalizer's std (xbpeng)
  bool target_cache = false;                // compute V_F of buffer states once per target sync
  Precision precision = Precision::kFp32;   // target-network evaluation: fp32 or bf16
  // actor parameterization (see policy_settings.h)
  double policy_std = 0.4;                    // Gaussian std, fixed in the paper (trax)
  bool learned_std = false;                   // learn a state-independent log-std instead
  PolicyArch policy_arch = PolicyArch::kMlp;  // mlp or fourier
  int fourier_features = 1024;                // fourier: number of features
  double fourier_bandwidth = 10.0;            // fourier: std of the projection
  bool normalize_actions = false;             // Gaussian in box-normalized units (xbpeng)
};

const core::ParamSpec<QwrSettings>& QwrSpec();
const std::vector<core::Preset>& QwrPresets();

}  // namespace qwr::algorithms::qwr

#endif  // QWR_ALGORITHMS_QWR_SETTINGS_H_
