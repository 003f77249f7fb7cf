#include "algorithms/qwr/settings.h"

namespace qwr::algorithms::qwr {

const core::ParamSpec<QwrSettings>& QwrSpec() {
  static const auto* spec = [] {
    using S = QwrSettings;
    auto* s = new core::ParamSpec<S>("qwr");
    s->Int("steps_per_iteration", &S::steps_per_iteration, 1, 1 << 24,
           "env steps collected per iteration")
        .Int("n_replay_epochs", &S::n_replay_epochs, 1, 100000,
             "the replay buffer holds the last this many iterations")
        .Int("n_critic_steps", &S::n_critic_steps, 0, 1 << 24, "critic updates per iteration")
        .Int("update_frequency", &S::update_frequency, 1, 1 << 24,
             "critic steps between hard target-network syncs")
        .Int("n_actor_steps", &S::n_actor_steps, 0, 1 << 24, "actor updates per iteration")
        .Int("n_samples", &S::n_samples, 1, 1024,
             "actions sampled from the stored mu per state (= |A| enumerates discrete actions)")
        .Int("margin", &S::margin, 1, 100, "multi-step horizon T of the TD(lambda) targets")
        .Double("td_lambda", &S::td_lambda, 0, 1, "lambda of the TD(lambda) targets")
        .Double("gamma", &S::gamma, 0, 0.99999, "discount")
        .Int("batch_size", &S::batch_size, 1, 1 << 16, "states per critic and actor step")
        .Double("critic_lr", &S::critic_lr, 0, 1, "Adam learning rate of the critic")
        .Double("actor_lr", &S::actor_lr, 0, 1, "Adam learning rate of the actor")
        .Double("grad_clip", &S::grad_clip, 0, 1e12,
                "global gradient-norm clip of both optimizers (0: off)")
        .Enum("aggregate", &S::aggregate,
              {{"avg", Aggregate::kAvg}, {"max", Aggregate::kMax}, {"lse", Aggregate::kLogSumExp}},
              "F over the sampled next-state Q values (QWR-AVG / QWR-MAX / QWR-LSE)")
        .Double("temperature", &S::temperature, 1e-6, 1e6,
                "tau of the log-sum-exp aggregate, on reward-unit Q values")
        .Double("beta", &S::beta, 1e-6, 1e6, "temperature of the advantage weights")
        .Double("w_max", &S::w_max, 0, 1e12, "clip of the advantage weights")
        .Bool("normalize_advantages", &S::normalize_advantages,
              "normalize advantages over the batch before the exponent (trax)")
        .Bool("scale_value_targets", &S::scale_value_targets,
              "Q network output times 1/(1-gamma), so that Q is in reward units (trax)")
        .IntList("hidden", &S::hidden, 1, 1 << 14,
                 "hidden layer sizes of the actor and critic bodies (MLP; Dense after the conv "
                 "body for images)")
        .Int("inject_width", &S::inject_width, 0, 1 << 14,
             "width of the Q network's action injection and hidden layer (0: the last hidden "
             "width; trax's inject_actions_dim)")
        .OmitDefault()
        .Int("normalizer_samples", &S::normalizer_samples, 0, 1 << 30,
             "observations fed to the running normalizer before it freezes")
        .Bool("target_cache", &S::target_cache,
              "compute V_F of each buffer state once per target sync (not in the paper)")
        .Enum("precision", &S::precision, {{"fp32", Precision::kFp32}, {"bf16", Precision::kBf16}},
              "target-network evaluation: fp32, or bf16 operands with fp32 accumulation (needs "
              "the default libxsmm build; not in the paper)")
        .OmitDefault();
    DeclareObsNormParams(*s);
    DeclarePolicyParams(*s);
    return s;
  }();
  return *spec;
}

const std::vector<core::Preset>& QwrPresets() {
  static const std::vector<core::Preset> presets = {
      {"paper",
       "follows trax at c0beb392 (light_mujoco.gin, the paper's appendix A.1): 100 iterations of "
       "1000 steps, the last 50 iterations, 3000 critic and 3000 actor steps, k=8, T=3, LSE "
       "tau=1, 2x256; MinAtar: MinAtar's conv net with 128 units, k=|A|=6 enumerated, action "
       "injection 256, raw frames (no normalizer). Departs from trax: truncations bootstrap "
       "(truncation_as_terminal=false) and an open episode continues into the next iteration "
       "(collect=steps); both are switches",
       {},
       {{"minatar", {{"hidden", "128"}, {"n_samples", "6"}, {"inject_width", "256"}}}},
       /*budget_steps=*/100000},
      {"quick",
       "the same algorithm at a test and demo budget: 10 iterations of 1000 steps, 300 critic "
       "and 300 actor steps, 2x64 networks, batch 64",
       {{"n_critic_steps", "300"},
        {"update_frequency", "50"},
        {"n_actor_steps", "300"},
        {"batch_size", "64"},
        {"hidden", "64,64"},
        {"n_samples", "4"},
        {"critic_lr", "1e-3"},
        {"actor_lr", "1e-3"}},
       {{"minatar", {{"hidden", "64"}, {"n_samples", "6"}}},
        {"toy", {{"steps_per_iteration", "500"}, {"n_samples", "2"}}}},
       /*budget_steps=*/10000},
  };
  return presets;
}

}  // namespace qwr::algorithms::qwr
