// The paper's claim in miniature, end to end through harness::Experiment with fixed seeds:
// on the continuous-start chain (states never repeat) an AWR policy that memorizes its buffer
// clones the behaviour policy, while QWR improves; on the grid chain (states repeat) AWR
// improves too. The gap is optimal return − behaviour return, both computed exactly by the
// chain's dynamic programming (envs/toy/chain.h).
#include <catch2/catch.hpp>

#include "common.h"
#include "envs/toy/chain.h"
#include "envs/toy/point_mass.h"
#include "reports/degenerate_section.h"

namespace qwr::testing {
namespace {

struct Result {
  double final_return = 0;
  double agreement = 0;  // buffer_action_agreement of the last iteration
};

Result RunToBudget(const std::string& algo, const std::string& env,
                   const core::Overrides& overrides, uint64_t seed, int64_t budget) {
  auto e = MakeExperiment(algo, env, overrides, seed, budget, /*eval_episodes=*/20);
  Result r;
  while (!e->Done()) {
    const harness::IterationResult it = e->RunIteration();
    r.final_return = it.eval.mean_return;
    for (const auto& [key, value] : it.stats) {
      if (key == "buffer_action_agreement") r.agreement = value;
    }
  }
  return r;
}

// AWR whose policy memorizes single states: a table over the buffer's distinct observations,
// fitted exactly each iteration (algorithms/awr/table_policy.h), Monte Carlo returns and a
// replay of two iterations; the same overrides as the AWR-memorizing entry of
// sweeps/degenerate.toml and sweeps/quick.toml
const core::Overrides kMemorizingAwr = {
    {"policy_arch", "table"}, {"td_lambda", "1"}, {"replay_steps", "1000"}};

TEST_CASE("On the continuous-start chain a memorizing AWR clones its data while QWR improves") {
  const double behaviour = envs::ChainContinuous::UniformReturn();
  const double gap = envs::ChainContinuous::OptimalReturn() - behaviour;
  const Result awr = RunToBudget("awr", "ChainContinuous", kMemorizingAwr, /*seed=*/0,
                                 /*budget=*/20000);
  CHECK(awr.final_return <= behaviour + reports::kFlatFraction * gap);
  CHECK(awr.agreement >= reports::kCloneAgreement);
  const Result qwr = RunToBudget("qwr", "ChainContinuous", {}, /*seed=*/0, /*budget=*/10000);
  CHECK(qwr.final_return >= behaviour + reports::kImproveFraction * gap);
}

TEST_CASE("On the grid chain, where states repeat, the same memorizing AWR improves") {
  const double behaviour = envs::ChainGrid::UniformReturn();
  const double gap = envs::ChainGrid::OptimalReturn() - behaviour;
  const Result awr = RunToBudget("awr", "ChainGrid", kMemorizingAwr, /*seed=*/0, /*budget=*/20000);
  CHECK(awr.final_return >= behaviour + reports::kImproveFraction * gap);
  // states repeat with both actions: the early fit does not clone the buffer
  const Result early = RunToBudget("awr", "ChainGrid", kMemorizingAwr, /*seed=*/0, /*budget=*/500);
  CHECK(early.agreement < reports::kCloneAgreement);
}

// the reference return on PointMass: its controller (envs/toy/point_mass.h, about -4 per
// episode) and the zero action (about -38.8), averaged over the 20 evaluation starts of seed 0
struct PointMassReference {
  double controller = 0, noop = 0;
};

PointMassReference ReferenceReturns() {
  PointMassReference ref;
  for (int i = 0; i < 20; ++i) {
    auto env = envs::MakeEnv("PointMass");
    env->Reset(core::Rng::Derive(0, "eval/" + std::to_string(i)).NextU64());
    const auto obs = env->obs();
    const envs::PointMass::State start{obs[0], obs[1], obs[2], obs[3]};
    ref.controller += envs::PointMass::ControllerReturn(start) / 20;
    double ret = 0;
    const double zero[] = {0.0, 0.0};
    for (int t = 0; t < env->spec().time_limit; ++t) ret += env->Step(zero).reward;
    ref.noop += ret / 20;
  }
  return ref;
}

// 80 % of the optimal return is measured on the way from the zero action to the controller
TEST_CASE("QWR reaches 80 percent of the reference controller's return on the point mass") {
  const PointMassReference ref = ReferenceReturns();
  const Result qwr = RunToBudget("qwr", "PointMass", {}, /*seed=*/0, /*budget=*/30000);
  CHECK(qwr.final_return >= ref.noop + 0.8 * (ref.controller - ref.noop));
}

TEST_CASE("AWR reaches 80 percent of the reference controller's return on the point mass") {
  // the reference AWR (peng) with a replay of 4,096 steps: with the default 50,000 it regresses
  // toward the mixture of all past behaviour and stalls near -21 (docs/results.md)
  const PointMassReference ref = ReferenceReturns();
  auto e = MakeExperiment("awr", "PointMass", {{"replay_steps", "4096"}}, /*seed=*/0,
                          /*budget=*/40000, /*eval_episodes=*/20, /*preset=*/"peng");
  double final_return = 0;
  while (!e->Done()) final_return = e->RunIteration().eval.mean_return;
  CHECK(final_return >= ref.noop + 0.8 * (ref.controller - ref.noop));
}

}  // namespace
}  // namespace qwr::testing
