// PPO hyperparameters as CleanRL's ppo_continuous_action.py runs them (vwxyzjn/cleanrl at
// fe8d8a03c41a7ef5b523e2e354bd01c363e786bb, cleanrl/ppo_continuous_action.py:42-77 and its
// wrappers :94-100), spec and presets.
#ifndef QWR_ALGORITHMS_PPO_SETTINGS_H_
#define QWR_ALGORITHMS_PPO_SETTINGS_H_

#include <vector>

#include "core/params.h"

namespace qwr::algorithms::ppo {

// Defaults are CleanRL's Args with total_timesteps = the paper's 100K budget (anneal_steps).
struct PpoSettings {
  int steps_per_iteration = 1000;      // env steps between evaluations (not a CleanRL knob)
  int num_steps = 2048;                // rollout length: one update per num_steps env steps
  int anneal_steps = 100000;           // total_timesteps of the learning-rate schedule
  bool anneal_lr = true;               // lr = (1 - (k - 1) / (anneal_steps / num_steps)) · lr0
  double learning_rate = 3e-4;         // learning_rate
  double gamma = 0.99;                 // gamma (also of the reward scaling)
  double gae_lambda = 0.95;            // gae_lambda
  int num_minibatches = 32;            // num_minibatches
  int update_epochs = 10;              // update_epochs
  bool norm_adv = true;                // normalize advantages per minibatch
  double clip_coef = 0.2;              // surrogate and value clipping
  bool clip_vloss = true;              // clipped value loss
  double ent_coef = 0.0;               // entropy coefficient
  double vf_coef = 0.5;                // value coefficient
  double max_grad_norm = 0.5;          // global gradient-norm clip
  double adam_eps = 1e-5;              // Adam eps
  std::vector<int> hidden = {64, 64};  // tanh hidden layers of the actor mean and the critic
  bool normalize_obs = true;           // NormalizeObservation + clip to ±obs_clip
  double obs_clip = 10;                // TransformObservation clip
  bool normalize_reward = true;        // NormalizeReward (discounted-return scaling) + clip
  double reward_clip = 10;             // TransformReward clip
};

const core::ParamSpec<PpoSettings>& PpoSpec();
const std::vector<core::Preset>& PpoPresets();

}  // namespace qwr::algorithms::ppo

#endif  // QWR_ALGORITHMS_PPO_SETTINGS_H_
