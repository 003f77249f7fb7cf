#include "algorithms/sac/settings.h"

namespace qwr::algorithms::sac {

const core::ParamSpec<SacSettings>& SacSpec() {
  static const auto* spec = [] {
    using S = SacSettings;
    auto* s = new core::ParamSpec<S>("sac");
    s->Int("steps_per_iteration", &S::steps_per_iteration, 1, 1 << 24,
           "env steps per iteration: how often the harness evaluates and records")
        .Int("replay_steps", &S::replay_steps, 1, 1 << 28, "replay buffer size in steps")
        .Int("learning_starts", &S::learning_starts, 0, 1 << 28,
             "env steps of uniform random actions; one gradient step per env step after")
        .Int("batch_size", &S::batch_size, 1, 1 << 16, "minibatch size")
        .Double("gamma", &S::gamma, 0, 0.99999, "discount")
        .Double("tau", &S::tau, 0, 1, "Polyak coefficient of the target Q networks")
        .Double("policy_lr", &S::policy_lr, 0, 1e3, "actor Adam learning rate")
        .Double("q_lr", &S::q_lr, 0, 1e3, "Q networks' and temperature's Adam learning rate")
        .Int("policy_frequency", &S::policy_frequency, 1, 1 << 16,
             "actor (and temperature) updates every this many steps, this many at a time")
        .Int("target_network_frequency", &S::target_network_frequency, 1, 1 << 16,
             "Polyak target update every this many steps")
        .Double("alpha", &S::alpha, 0, 1e6, "entropy temperature when autotune is false")
        .Bool("autotune", &S::autotune,
              "learn the temperature toward the target entropy -|A| (initial alpha 1)")
        .Double("adam_eps", &S::adam_eps, 0, 1, "eps of every Adam (torch's default 1e-8)")
        .IntList("hidden", &S::hidden, 1, 1 << 14, "hidden layers of the actor and Q networks")
        .Double("log_std_min", &S::log_std_min, -20, 20, "lower bound of the actor's log-std")
        .Double("log_std_max", &S::log_std_max, -20, 20, "upper bound of the actor's log-std");
    return s;
  }();
  return *spec;
}

const std::vector<core::Preset>& SacPresets() {
  static const std::vector<core::Preset> presets = {
      {"cleanrl",
       "CleanRL's sac_continuous_action.py defaults (vwxyzjn/cleanrl fe8d8a0): 2x256 ReLU, batch "
       "256, Adam 3e-4/1e-3, tau 0.005, 5000 random steps, one update per env step",
       {},
       {},
       /*budget_steps=*/100000},
      {"quick",
       "cleanrl at a test and demo size; departures and why: learning_starts 1000 (not 5000: a "
       "20K-step budget would spend a quarter on random actions), hidden 64,64 (not 256,256) "
       "and batch_size 64 (not 256), both to train 20K steps in seconds on one core",
       {{"learning_starts", "1000"}, {"hidden", "64,64"}, {"batch_size", "64"}},
       {},
       /*budget_steps=*/20000},
  };
  return presets;
}

}  // namespace qwr::algorithms::sac
