#include "algorithms/awr/settings.h"

namespace qwr::algorithms::awr {
namespace {

core::Overrides Join(core::Overrides a, const core::Overrides& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

}  // namespace

const core::ParamSpec<AwrSettings>& AwrSpec() {
  static const auto* spec = [] {
    using S = AwrSettings;
    auto* s = new core::ParamSpec<S>("awr");
    s->Int("steps_per_iteration", &S::steps_per_iteration, 1, 1 << 24,
           "env steps collected per iteration (samples_per_iter)")
        .Int("replay_steps", &S::replay_steps, 1, 1 << 28, "FIFO replay buffer size in steps")
        .Enum("variant", &S::variant, {{"xbpeng", Variant::kXbpeng}, {"trax", Variant::kTrax}},
              "xbpeng: TD(lambda) returns of the whole buffer, advantages normalized over it; "
              "trax: 1+T-step slices with a target network, advantages normalized per batch")
        .OmitDefault()
        .Int("replay_iterations", &S::replay_iterations, 0, 100000,
             "if > 0, the buffer keeps the last this many iterations instead of replay_steps")
        .OmitDefault()
        .Bool("shuffled_epochs", &S::shuffled_epochs,
              "minibatches walk shuffled epochs of the buffer without replacement (xbpeng "
              "awr_agent.py:255-316); false samples with replacement")
        .OmitDefault()
        .Int("margin", &S::margin, 1, 100, "trax variant: horizon T of the TD(lambda) slices")
        .OmitDefault()
        .Int("update_frequency", &S::update_frequency, 1, 1 << 24,
             "trax variant: critic steps between target-network syncs")
        .OmitDefault()
        .Int("critic_steps", &S::critic_steps, 0, 1 << 24,
             "critic minibatch steps per iteration (per 2048 new samples if scaled)")
        .Int("actor_steps", &S::actor_steps, 0, 1 << 24,
             "actor minibatch steps per iteration (per 2048 new samples if scaled)")
        .Bool("scale_steps_with_data", &S::scale_steps_with_data,
              "scale the step counts by new_samples / 2048 (reference code)")
        .Int("batch_size", &S::batch_size, 1, 1 << 16, "critic and actor minibatch size")
        .Double("critic_lr", &S::critic_lr, 0, 1e3, "critic step size")
        .Double("actor_lr", &S::actor_lr, 0, 1e3, "actor step size")
        .Enum("optimizer", &S::optimizer, {{"sgd", Optimizer::kSgd}, {"adam", Optimizer::kAdam}},
              "optimizer of both networks: SGD with momentum (reference) or Adam")
        .Double("momentum", &S::momentum, 0, 1, "SGD momentum")
        .Double("grad_clip", &S::grad_clip, 0, 1e12, "global gradient-norm clip (0: off)")
        .Double("gamma", &S::gamma, 0, 0.99999, "discount")
        .Double("td_lambda", &S::td_lambda, 0, 1, "lambda of the TD(lambda) returns")
        .Double("beta", &S::beta, 1e-6, 1e6, "temperature on normalized advantages")
        .Double("weight_clip", &S::w_max, 0, 1e12, "clip of the advantage weights")
        .Double("action_bound_penalty", &S::action_bound_penalty, 0, 1e6,
                "weight of the penalty on Gaussian means outside the action bounds")
        .Double("value_head_init", &S::value_head_init, 0, 1e3,
                "value head weights ~ U(+-value_head_init), bias 0 (trax's head_init_range, "
                "light_mujoco.gin:48); 0: Glorot-uniform (xbpeng awr_agent.py:207-208)")
        .OmitDefault()
        .IntList("hidden", &S::hidden, 1, 1 << 14, "hidden layer sizes of actor and critic")
        .Int("normalizer_samples", &S::normalizer_samples, 0, 1 << 30,
             "observations fed to the running normalizer before it freezes");
    DeclareObsNormParams(*s);
    DeclarePolicyParams(*s, /*table=*/true);
    return s;
  }();
  return *spec;
}

const std::vector<core::Preset>& AwrPresets() {
  // per-environment reference values (awr_configs.py)
  auto peng_env = [](const char* actor_lr) {
    return core::Overrides{{"actor_lr", actor_lr}, {"policy_std", "0.4"}, {"critic_steps", "200"}};
  };
  // xbpeng's data handling in every environment: box-normalized actions (rl_agent.py:214-228)
  // and minibatches over shuffled epochs (awr_agent.py:255-316)
  // QWR's paper budget and machinery (light_mujoco.gin), shared by `trax` and `matched`: no
  // bound penalty (QWR and trax's AWR have none) and the value head at U(±1e-6)
  // (light_mujoco.gin:48, as QWR's Q head)
  const core::Overrides paper_machinery = {{"steps_per_iteration", "1000"},
                                           {"critic_steps", "3000"},
                                           {"actor_steps", "3000"},
                                           {"scale_steps_with_data", "false"},
                                           {"batch_size", "256"},
                                           {"optimizer", "adam"},
                                           {"critic_lr", "5e-4"},
                                           {"actor_lr", "1e-4"},
                                           {"grad_clip", "50"},
                                           {"hidden", "256,256"},
                                           {"policy_std", "0.4"},
                                           {"action_bound_penalty", "0"},
                                           {"value_head_init", "1e-6"}};
  const core::Overrides peng_all = {{"normalize_actions", "true"}, {"shuffled_epochs", "true"}};
  static const std::vector<core::Preset> presets = {
      {"peng",
       "follows xbpeng/awr (awr_configs.py, per environment; MinAtar and toys use the default "
       "column): SGD with momentum, 2048 steps per iteration, 50K-step FIFO, whole-buffer "
       "TD(lambda) returns, box-normalized actions, shuffled-epoch minibatches, bound penalty 10",
       peng_all,
       {{"HalfCheetah", peng_env("5e-5")},
        {"Hopper", peng_env("1e-4")},
        {"Walker2d", peng_env("2.5e-5")},
        {"Humanoid", peng_env("1e-5")}},
       /*budget_steps=*/100000},
      {"trax",
       "follows trax's AWR trainer at c0beb392 with q_value = False (light_mujoco.gin's values): "
       "1000 steps per iteration, the last 50 iterations, 3000 critic / 3000 actor steps, "
       "1+3-step TD(0.95) slices with a target network synced every 100 critic steps, "
       "advantages normalized per batch, beta 1, w_max 20, Adam 5e-4/1e-4 with clip 50, 2x256, "
       "std 0.4, value head U(+-1e-6), no bound penalty",
       Join(paper_machinery, {{"variant", "trax"},
                              {"replay_iterations", "50"},
                              {"margin", "3"},
                              {"update_frequency", "100"}}),
       {{"minatar", {{"hidden", "128"}}}},
       /*budget_steps=*/100000},
      {"matched",
       "AWR in xbpeng's form (whole-buffer returns) with QWR's paper budget and machinery: 2x256 "
       "networks, Adam 5e-4/1e-4 with clip 50, batch 256, 1000 steps and 3000 critic / 3000 "
       "actor steps per iteration, 50K replay, std 0.4, value head U(+-1e-6), no bound penalty; "
       "departs from xbpeng in the optimizer, budget, sizes, head and penalty, so that only the "
       "critic and its targets differ from QWR",
       Join(paper_machinery, {{"replay_steps", "50000"}}),
       {{"minatar", {{"hidden", "128"}}}},
       /*budget_steps=*/100000},
      {"quick",
       "matched at a test and demo budget: 10 iterations of 1000 steps, 300 critic and 300 "
       "actor steps, 2x64 networks, batch 64, value head U(+-1e-6), no bound penalty",
       {{"steps_per_iteration", "1000"},
        {"replay_steps", "50000"},
        {"critic_steps", "300"},
        {"actor_steps", "300"},
        {"scale_steps_with_data", "false"},
        {"batch_size", "64"},
        {"optimizer", "adam"},
        {"critic_lr", "1e-3"},
        {"actor_lr", "1e-3"},
        {"grad_clip", "50"},
        {"hidden", "64,64"},
        {"policy_std", "0.4"},
        {"action_bound_penalty", "0"},
        {"value_head_init", "1e-6"}},
       {{"minatar", {{"hidden", "64"}}}, {"toy", {{"steps_per_iteration", "500"}}}},
       /*budget_steps=*/10000},
  };
  return presets;
}

}  // namespace qwr::algorithms::awr
