// PPO's numerics against hand-worked values: GAE over a rollout with an episode end inside it,
// the clipped surrogate's gradient inside, at and beyond the clip (and against central
// differences where it is differentiable), the learning-rate schedule, gym's running mean and
// variance; and the agent's rollout bookkeeping.
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "algorithms/ppo/ppo_agent.h"
#include "algorithms/replay/replay_buffer.h"
#include "core/error.h"
#include "core/spaces.h"

namespace qwr::algorithms::ppo {
namespace {

TEST_CASE("GAE matches a hand-worked rollout with an episode end inside it") {
  // γ = λ = 0.5; step 1 ends its episode; the state after the rollout has V = 4
  const std::vector<float> rewards = {1, 2, 3, 4}, values = {0.5f, 1, 1.5f, 2};
  const std::vector<uint8_t> done = {0, 1, 0, 0};
  std::vector<float> adv(4);
  ComputeGae(rewards, done, values, /*next_value=*/4.0f, /*gamma=*/0.5, /*lambda=*/0.5, adv);
  // t=3: δ = 4 + 0.5·4 - 2 = 4,            A = 4
  // t=2: δ = 3 + 0.5·2 - 1.5 = 2.5,        A = 2.5 + 0.25·4 = 3.5
  // t=1: δ = 2 + 0 - 1 = 1 (episode end),  A = 1
  // t=0: δ = 1 + 0.5·1 - 0.5 = 1,          A = 1 + 0.25·1 = 1.25
  CHECK(adv == std::vector<float>{1.25f, 1.0f, 3.5f, 4.0f});
  // an end at the last step ignores the bootstrap value
  const std::vector<uint8_t> last_done = {0, 0, 0, 1};
  ComputeGae(rewards, last_done, values, /*next_value=*/1000.0f, 0.5, 0.5, adv);
  CHECK(adv[3] == 2.0f);  // 4 - 2
}

TEST_CASE("The clipped surrogate's gradient inside, at and beyond the clip") {
  const double c = 0.2;
  // inside: -A r, gradient -A
  CHECK(ClippedSurrogate(1.1, 2.0, c).loss == Approx(-2.2));
  CHECK(ClippedSurrogate(1.1, 2.0, c).dloss_dratio == -2.0);
  // at the clip both branches agree and clamp passes the gradient: still -A
  CHECK(ClippedSurrogate(1.0 + c, 2.0, c).dloss_dratio == -2.0);
  CHECK(ClippedSurrogate(1.0 - c, -2.0, c).dloss_dratio == 2.0);
  // beyond it in the direction the advantage favours: the clipped branch, gradient 0
  CHECK(ClippedSurrogate(1.3, 2.0, c).loss == Approx(-2.4));
  CHECK(ClippedSurrogate(1.3, 2.0, c).dloss_dratio == 0.0);
  CHECK(ClippedSurrogate(0.7, -2.0, c).dloss_dratio == 0.0);
  // beyond it against the advantage: the unclipped branch keeps its gradient (pessimism)
  CHECK(ClippedSurrogate(1.3, -2.0, c).loss == Approx(2.6));
  CHECK(ClippedSurrogate(1.3, -2.0, c).dloss_dratio == 2.0);
  CHECK(ClippedSurrogate(0.7, 2.0, c).dloss_dratio == -2.0);
  // central differences wherever the loss is differentiable
  for (double ratio : {0.5, 0.7, 0.95, 1.0, 1.1, 1.3, 1.7}) {
    for (double adv : {-1.5, 0.7}) {
      const double h = 1e-6;
      const double numeric =
          (ClippedSurrogate(ratio + h, adv, c).loss - ClippedSurrogate(ratio - h, adv, c).loss) /
          (2 * h);
      INFO("ratio " << ratio << " advantage " << adv);
      CHECK(ClippedSurrogate(ratio, adv, c).dloss_dratio == Approx(numeric).margin(1e-6));
    }
  }
}

TEST_CASE("The learning rate falls linearly over anneal_steps / num_steps updates") {
  PpoSettings s;  // 3e-4, 2048-step rollouts, 100,000 steps: 48 updates
  CHECK(AnnealedLearningRate(s, 1) == 3e-4);
  CHECK(AnnealedLearningRate(s, 2) == Approx(3e-4 * 47.0 / 48.0));
  CHECK(AnnealedLearningRate(s, 48) == Approx(3e-4 / 48.0));
  CHECK(AnnealedLearningRate(s, 49) == 0.0);
  CHECK(AnnealedLearningRate(s, 60) == 0.0);  // never negative past the horizon
  s.anneal_lr = false;
  CHECK(AnnealedLearningRate(s, 30) == 3e-4);
}

TEST_CASE("The running mean and variance treat the prior as 1e-4 samples of mean 0, var 1") {
  RunningMeanStd rms(1);
  const std::vector<double> xs = {1.0, 2.0, 6.0};
  for (double x : xs) {
    const double one[] = {x};
    rms.Update(one);
  }
  const double eps = 1e-4, n = eps + 3;
  const double mean = (1.0 + 2.0 + 6.0) / n;
  double m2 = eps * (1.0 + mean * mean);
  for (double x : xs) m2 += (x - mean) * (x - mean);
  CHECK(rms.count() == Approx(n));
  CHECK(rms.mean(0) == Approx(mean).epsilon(1e-12));
  CHECK(rms.var(0) == Approx(m2 / n).epsilon(1e-12));
}

core::Spaces Box2() { return {{3}, core::ActionSpace::Box({-1.0, -1.0}, {1.0, 1.0})}; }

TEST_CASE("PPO refuses discrete actions and minibatches larger than a rollout") {
  CHECK_THROWS_AS(PpoAgent(PpoSettings{}, core::Spaces{{3}, core::ActionSpace::Discrete(4)}, 0),
                  core::UsageError);
  PpoSettings bad;
  bad.num_steps = 16;
  bad.num_minibatches = 32;
  CHECK_THROWS_AS(PpoAgent(bad, Box2(), 0), core::UsageError);
}

TEST_CASE("PPO updates once per rollout and freezes its statistics in evaluation") {
  PpoSettings s;
  s.num_steps = 32;
  s.num_minibatches = 4;
  s.update_epochs = 2;
  PpoAgent agent(s, Box2(), /*seed=*/5);
  CHECK(agent.schedule().train_every == 32);
  replay::ReplayBuffer buffer(3, 2, agent.dist_param_size(), agent.schedule().capacity);
  core::Rng rng(6);
  std::vector<double> obs(3), action(2);
  std::vector<float> mu(4);
  const uint64_t h0 = agent.ParameterHash();
  for (int t = 1; t <= 32; ++t) {
    for (double& x : obs) x = rng.Normal();
    agent.Act(obs, ActMode::kExplore, action, mu);
    buffer.AddStep(obs, mu, action, rng.Normal(), /*terminated=*/t == 10, /*truncated=*/false);
  }
  CHECK(agent.rollout_filled() == 32);
  CHECK(agent.obs_stats().count() == Approx(32 + 1e-4));
  // evaluation neither counts observations nor records steps
  agent.Act(obs, ActMode::kDeterministic, action, mu);
  CHECK(agent.obs_stats().count() == Approx(32 + 1e-4));
  CHECK(agent.rollout_filled() == 32);
  // the deterministic action is the mean, stored as μ
  CHECK(action[0] == mu[0]);
  buffer.SetOpenTail(obs);
  agent.TrainStep(buffer, 32);
  CHECK(agent.updates() == 1);
  CHECK(agent.rollout_filled() == 0);
  CHECK(agent.ParameterHash() != h0);
  // the bootstrap observation entered the statistics once: the next exploring act skips it
  CHECK(agent.obs_stats().count() == Approx(33 + 1e-4));
  agent.Act(obs, ActMode::kExplore, action, mu);
  CHECK(agent.obs_stats().count() == Approx(33 + 1e-4));
  agent.Act(obs, ActMode::kExplore, action, mu);
  CHECK(agent.obs_stats().count() == Approx(34 + 1e-4));
}

}  // namespace
}  // namespace qwr::algorithms::ppo
