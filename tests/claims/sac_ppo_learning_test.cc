// SAC and PPO meet the PointMass bar the other agents meet (claims_test.cc): at least 80 % of
// the way from the zero action's return to the reference controller's, SAC (quick) within
// 20,000 env steps and PPO (cleanrl) within 100,000, through harness::Experiment with seed 0
// and the 20 evaluation starts of seed 0. And they train on their own cadence, not the
// harness's iterations.
#include <catch2/catch.hpp>
#include <string>
#include <vector>

#include "common.h"
#include "envs/toy/point_mass.h"

namespace qwr::testing {
namespace {

// the bar: noop + 0.8 (controller - noop), both averaged over the evaluation starts (the same
// computation as claims_test.cc's ReferenceReturns)
double PointMassBar() {
  double controller = 0, noop = 0;
  for (int i = 0; i < 20; ++i) {
    auto env = envs::MakeEnv("PointMass");
    env->Reset(core::Rng::Derive(0, "eval/" + std::to_string(i)).NextU64());
    const auto obs = env->obs();
    controller += envs::PointMass::ControllerReturn({obs[0], obs[1], obs[2], obs[3]}) / 20;
    const double zero[] = {0.0, 0.0};
    for (int t = 0; t < env->spec().time_limit; ++t) noop += env->Step(zero).reward / 20;
  }
  return noop + 0.8 * (controller - noop);
}

double Stat(const harness::IterationResult& it, const std::string& key) {
  for (const auto& [k, v] : it.stats) {
    if (k == key) return v;
  }
  FAIL("no statistic " << key);
  return 0;
}

TEST_CASE("SAC updates once per env step after learning starts, whatever the iteration length") {
  auto e = MakeExperiment("sac", "PointMass",
                          {{"learning_starts", "100"}, {"steps_per_iteration", "150"}}, 0, 450, 1);
  // CleanRL's first update follows step index 101 (env step 102): 49 in the first iteration
  CHECK(Stat(e->RunIteration(), "updates") == 49);
  CHECK(Stat(e->RunIteration(), "updates") == 150);
  CHECK(Stat(e->RunIteration(), "updates") == 150);
}

TEST_CASE("PPO updates once per rollout, across iteration boundaries") {
  auto e = MakeExperiment("ppo", "PointMass",
                          {{"num_steps", "256"},
                           {"num_minibatches", "4"},
                           {"update_epochs", "1"},
                           {"steps_per_iteration", "150"}},
                          0, 600, 1);
  // updates after env steps 256 and 512; iterations end at 150, 300, 450 and 600
  const std::vector<double> expected_updates = {0, 1, 1, 2};
  for (size_t i = 0; i < expected_updates.size(); ++i) {
    const harness::IterationResult it = e->RunIteration();
    INFO("iteration " << i);
    CHECK(Stat(it, "updates") == expected_updates[i]);
    CHECK(Stat(it, "rollout_filled") == double(it.env_steps % 256));
  }
}

double FinalReturn(const std::string& algo, const std::string& preset, int64_t budget) {
  auto e = MakeExperiment(algo, "PointMass", {}, /*seed=*/0, budget, /*eval_episodes=*/20, preset);
  double final_return = 0;
  while (!e->Done()) final_return = e->RunIteration().eval.mean_return;
  return final_return;
}

TEST_CASE("SAC reaches 80 percent of the reference controller's return within 20K steps") {
  CHECK(FinalReturn("sac", "quick", /*budget=*/20000) >= PointMassBar());
}

TEST_CASE("PPO reaches 80 percent of the reference controller's return within 100K steps") {
  auto e = MakeExperiment("ppo", "PointMass", {}, /*seed=*/0, /*budget=*/100000,
                          /*eval_episodes=*/20, "cleanrl");
  double final_return = 0, updates = 0, filled = 0;
  while (!e->Done()) {
    const harness::IterationResult it = e->RunIteration();
    final_return = it.eval.mean_return;
    updates = Stat(it, "updates");  // the run's updates so far
    filled = Stat(it, "rollout_filled");
  }
  CHECK(final_return >= PointMassBar());
  // docs/references.md: CleanRL's 100000 // 2048 = 48 updates (ppo_continuous_action.py:148);
  // ours then collects the last 1,696 steps into a rollout never trained on before the 100K
  // evaluation
  CHECK(updates == 48);
  CHECK(filled == 1696);
}

}  // namespace
}  // namespace qwr::testing
