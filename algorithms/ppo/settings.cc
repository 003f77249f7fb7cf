#include "algorithms/ppo/settings.h"

namespace qwr::algorithms::ppo {

const core::ParamSpec<PpoSettings>& PpoSpec() {
  static const auto* spec = [] {
    using S = PpoSettings;
    auto* s = new core::ParamSpec<S>("ppo");
    s->Int("steps_per_iteration", &S::steps_per_iteration, 1, 1 << 24,
           "env steps per iteration: how often the harness evaluates and records")
        .Int("num_steps", &S::num_steps, 2, 1 << 24,
             "rollout length; one update (epochs x minibatches) per rollout")
        .Int("anneal_steps", &S::anneal_steps, 1, 1 << 30,
             "CleanRL's total_timesteps: the lr falls linearly over anneal_steps / num_steps "
             "updates (a setting, not the budget, so extending a run never rewrites its past)")
        .Bool("anneal_lr", &S::anneal_lr, "anneal the learning rate linearly to 0")
        .Double("learning_rate", &S::learning_rate, 0, 1e3, "Adam learning rate (initial)")
        .Double("gamma", &S::gamma, 0, 0.99999, "discount (GAE and reward scaling)")
        .Double("gae_lambda", &S::gae_lambda, 0, 1, "lambda of GAE")
        .Int("num_minibatches", &S::num_minibatches, 1, 1 << 20,
             "minibatches per epoch (minibatch = num_steps / num_minibatches)")
        .Int("update_epochs", &S::update_epochs, 0, 1 << 16, "epochs over each rollout")
        .Bool("norm_adv", &S::norm_adv, "normalize advantages per minibatch")
        .Double("clip_coef", &S::clip_coef, 0, 1e3, "ratio clip of the surrogate (and values)")
        .Bool("clip_vloss", &S::clip_vloss, "clip the value loss around the rollout's values")
        .Double("ent_coef", &S::ent_coef, 0, 1e3, "entropy bonus coefficient")
        .Double("vf_coef", &S::vf_coef, 0, 1e3, "value loss coefficient")
        .Double("max_grad_norm", &S::max_grad_norm, 0, 1e12, "global gradient-norm clip (0: off)")
        .Double("adam_eps", &S::adam_eps, 0, 1, "Adam eps")
        .IntList("hidden", &S::hidden, 1, 1 << 14, "tanh hidden layers of actor and critic")
        .Bool("normalize_obs", &S::normalize_obs,
              "running observation normalization (gym NormalizeObservation), frozen in "
              "evaluation")
        .Double("obs_clip", &S::obs_clip, 0, 1e12, "clip of normalized observations")
        .Bool("normalize_reward", &S::normalize_reward,
              "scale rewards by the std of the discounted return (gym NormalizeReward)")
        .Double("reward_clip", &S::reward_clip, 0, 1e12, "clip of scaled rewards");
    return s;
  }();
  return *spec;
}

const std::vector<core::Preset>& PpoPresets() {
  static const std::vector<core::Preset> presets = {
      {"cleanrl",
       "CleanRL's ppo_continuous_action.py defaults (vwxyzjn/cleanrl fe8d8a0) with "
       "total_timesteps = the 100K budget: 2048-step rollouts, 10 epochs x 32 minibatches, "
       "clip 0.2, 64x64 tanh, Adam 3e-4 annealed; actions clipped to the box before the env",
       {{"clip_actions", "true"}},
       {},
       /*budget_steps=*/100000},
      {"quick",
       "cleanrl at half the budget for tests and demos; departures and why: num_steps 1024 "
       "(not 2048) and anneal_steps 50000 (not 100000), so that the 50K-step budget still "
       "makes 48 annealed updates",
       {{"num_steps", "1024"}, {"anneal_steps", "50000"}, {"clip_actions", "true"}},
       {},
       /*budget_steps=*/50000},
  };
  return presets;
}

}  // namespace qwr::algorithms::ppo
