// The fast batched critic targets against a plain reference: one (state, action) pair at a
// time through a double-precision copy of the target network, F written out again, and the
// TD(λ) target as the explicit weighted sum of n-step returns.
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "algorithms/qwr/qwr_agent.h"
#include "algorithms/replay/replay_buffer.h"

namespace qwr::algorithms::qwr {
namespace {

using replay::ReplayBuffer;

// episodes of random length ending in a terminal or a truncation, then an open episode
void FillBuffer(QwrAgent& agent, ReplayBuffer& buffer, const core::Spaces& spaces, int steps) {
  core::Rng rng(5);
  std::vector<double> obs(spaces.obs_size()), action(spaces.action.size());
  std::vector<float> dist(agent.dist_param_size());
  auto random_obs = [&] {
    for (double& v : obs) v = 2.0 * rng.Normal() + 1.0;
  };
  int done = 0;
  while (done < steps) {
    const int length = 1 + static_cast<int>(rng.UniformInt(8));
    const bool truncated = rng.Bernoulli(0.5);
    for (int k = 0; k < length; ++k, ++done) {
      random_obs();
      agent.Act(obs, ActMode::kExplore, action, dist);
      const bool last = k + 1 == length;
      buffer.AddStep(obs, dist, action, rng.Normal(), last && !truncated, last && truncated);
    }
    if (truncated) {
      random_obs();
      agent.Act(obs, ActMode::kDeterministic, action, dist);
      buffer.AddFinal(obs, dist);
    }
  }
  for (int k = 0; k < 4; ++k) {
    random_obs();
    agent.Act(obs, ActMode::kExplore, action, dist);
    buffer.AddStep(obs, dist, action, rng.Normal(), false, false);
  }
}

// random parameters, so that Q is far from the ±1e-6 head's near-zero start
void Randomize(nn::QNetwork<float>& net, uint64_t seed) {
  core::Rng rng(seed);
  for (auto& block : net.Params()) {
    for (Eigen::Index i = 0; i < block.size; ++i) block.value[i] = float(rng.Uniform(-0.3, 0.3));
  }
}

double ReferenceF(const std::vector<double>& q, const std::vector<double>& p, Aggregate f,
                  double tau) {
  double mean = 0, top = -1e300, lse = 0;
  for (size_t j = 0; j < q.size(); ++j) mean += p[j] * q[j], top = std::max(top, q[j]);
  for (double v : q) lse += std::exp(v / tau) / q.size();
  if (f == Aggregate::kAvg) return mean;
  if (f == Aggregate::kMax) return top;
  return tau * std::log(lse);
}

void CheckTargets(const core::Spaces& spaces, QwrSettings s) {
  QwrAgent agent(s, spaces, /*seed=*/3);
  ReplayBuffer buffer(spaces.obs_size(), spaces.action.size(), agent.dist_param_size(),
                      agent.schedule().capacity);
  FillBuffer(agent, buffer, spaces, /*steps=*/300);
  agent.UpdateNormalizer(buffer);
  Randomize(agent.critic(), 11);
  agent.SyncTarget();
  agent.SampleCriticBatch(buffer);
  agent.ComputeTargets(buffer);

  // the reference network: the target network's parameters in double
  nn::QNetwork<double> ref(agent.target_network().spec());
  auto from = agent.target_network().Params();
  auto to = ref.Params();
  REQUIRE(from.size() == to.size());
  for (size_t b = 0; b < from.size(); ++b) {
    for (Eigen::Index i = 0; i < from[b].size; ++i) to[b].value[i] = from[b].value[i];
  }
  const int t = s.margin, n = s.n_samples;
  Matf obs_f(spaces.obs_size(), 1);
  for (int i = 0; i < s.batch_size; ++i) {
    const int64_t start = agent.starts()[i];
    const int length = agent.lengths()[i];
    // next-state values V_F(s_{k+1}), k < length
    std::vector<double> v(length);
    for (int k = 0; k < length; ++k) {
      const int slot = i * t + k;
      REQUIRE(agent.next_rows()[slot] == start + k + 1);
      const int64_t row = start + k + 1;
      const int64_t rows[] = {row};
      agent.normalizer().Batch(buffer, rows, obs_f);
      const nn::Mat<double> obs = obs_f.cast<double>();
      std::vector<double> q(n), p(n);
      // μ of the enumerated discrete actions, recomputed from the stored logits
      std::vector<double> softmax;
      if (spaces.action.discrete()) {
        double total = 0;
        for (int a = 0; a < spaces.action.n; ++a) {
          softmax.push_back(std::exp(double(buffer.dist(row)[a])));
          total += softmax.back();
        }
        for (double& x : softmax) x /= total;
      }
      for (int j = 0; j < n; ++j) {
        const nn::Mat<double> a = agent.next_actions().col(slot * n + j).cast<double>();
        q[j] = ref.Evaluate(obs, a, 1)(0, 0) * agent.value_scale();
        p[j] = agent.enumerate() ? softmax[static_cast<int>(a(0, 0))] : 1.0 / n;
        if (agent.enumerate()) REQUIRE(a(0, 0) == j);
      }
      v[k] = ReferenceF(q, p, s.aggregate, s.temperature);
    }
    // explicit truncated TD(λ): Σ_t w_t G_t with w_t = (1-λ)λ^(t-1), the last λ^(L-1)
    double target = 0, discounted_rewards = 0;
    for (int k = 0; k < length; ++k) {
      discounted_rewards += std::pow(s.gamma, k) * buffer.reward(start + k);
      const bool terminal = buffer.terminated(start + k);
      const double g = discounted_rewards + (terminal ? 0.0 : std::pow(s.gamma, k + 1) * v[k]);
      const double w = k + 1 < length ? (1 - s.td_lambda) * std::pow(s.td_lambda, k)
                                      : std::pow(s.td_lambda, length - 1);
      target += w * g;
    }
    INFO("slice " << i << " of length " << length);
    CHECK(agent.targets()[i] == Approx(target).epsilon(2e-4).margin(2e-3));
  }
}

QwrSettings Small(Aggregate f, int n) {
  QwrSettings s;
  s.hidden = {24, 24};
  s.batch_size = 64;
  s.n_samples = n;
  s.aggregate = f;
  s.temperature = 5.0;
  return s;
}

TEST_CASE("Batched critic targets equal the plain reference for continuous actions and every F") {
  const core::Spaces spaces{{3}, core::ActionSpace::Box({-1, -1}, {1, 1})};
  for (Aggregate f : {Aggregate::kAvg, Aggregate::kMax, Aggregate::kLogSumExp}) {
    CheckTargets(spaces, Small(f, 4));
  }
}

TEST_CASE("Batched critic targets equal the plain reference for enumerated discrete actions") {
  const core::Spaces spaces{{3}, core::ActionSpace::Discrete(3)};
  for (Aggregate f : {Aggregate::kAvg, Aggregate::kMax, Aggregate::kLogSumExp}) {
    CheckTargets(spaces, Small(f, 3));
  }
}

TEST_CASE("Batched critic targets equal the plain reference for sampled discrete actions") {
  const core::Spaces spaces{{3}, core::ActionSpace::Discrete(3)};
  for (Aggregate f : {Aggregate::kAvg, Aggregate::kMax, Aggregate::kLogSumExp}) {
    CheckTargets(spaces, Small(f, 5));
  }
}

}  // namespace
}  // namespace qwr::algorithms::qwr

namespace qwr::algorithms::qwr {
namespace {

// the value of a named diagnostic
double Stat(const IterationStats& stats, const std::string& key) {
  for (const auto& [k, v] : stats) {
    if (k == key) return v;
  }
  FAIL("no statistic " << key);
  return 0;
}

TEST_CASE("Actor weights are clipped at w_max and only there") {
  const core::Spaces spaces{{3}, core::ActionSpace::Box({-1, -1}, {1, 1})};
  QwrSettings s = Small(Aggregate::kLogSumExp, 4);
  s.n_critic_steps = 5;
  s.n_actor_steps = 5;
  // a tiny beta makes exp(normalized adv / beta) overflow the clip for every positive advantage
  s.beta = 0.01;
  s.w_max = 20;
  QwrAgent clipped(s, spaces, 1);
  ReplayBuffer buffer(3, 2, clipped.dist_param_size(), clipped.schedule().capacity);
  FillBuffer(clipped, buffer, spaces, 300);
  Randomize(clipped.critic(), 4);
  const IterationStats a = clipped.Train(buffer, 0);
  CHECK(Stat(a, "weight_max") == 20.0);
  CHECK(Stat(a, "weight_clipped_fraction") > 0.2);
  CHECK(Stat(a, "weight_clipped_fraction") < 0.8);

  s.w_max = 1e12;
  s.beta = 10.0;
  QwrAgent unclipped(s, spaces, 1);
  Randomize(unclipped.critic(), 4);
  const IterationStats b = unclipped.Train(buffer, 0);
  CHECK(Stat(b, "weight_clipped_fraction") == 0.0);
  CHECK(Stat(b, "weight_max") < 20.0);
}

}  // namespace
}  // namespace qwr::algorithms::qwr

namespace qwr::algorithms::qwr {
namespace {

TEST_CASE("The target cache gives the direct path's targets when actions are enumerated") {
  // enumeration draws no random actions, so cached and direct V_F see the same action sets
  const core::Spaces spaces{{3}, core::ActionSpace::Discrete(3)};
  for (Aggregate f : {Aggregate::kAvg, Aggregate::kMax, Aggregate::kLogSumExp}) {
    QwrSettings s = Small(f, 3);
    QwrAgent filler(s, spaces, /*seed=*/1), direct(s, spaces, /*seed=*/2);
    s.target_cache = true;
    QwrAgent cached(s, spaces, /*seed=*/2);
    ReplayBuffer buffer(3, 1, direct.dist_param_size(), direct.schedule().capacity);
    FillBuffer(filler, buffer, spaces, /*steps=*/300);
    for (QwrAgent* agent : {&direct, &cached}) {
      agent->UpdateNormalizer(buffer);
      Randomize(agent->critic(), 11);
      agent->SyncTarget();
    }
    cached.RefreshTargetCache(buffer);
    direct.SampleCriticBatch(buffer);
    cached.SampleCriticBatch(buffer);
    REQUIRE(direct.starts() == cached.starts());
    direct.ComputeTargets(buffer);
    cached.ComputeTargets(buffer);
    for (int i = 0; i < s.batch_size; ++i) {
      CHECK(cached.targets()[i] == Approx(direct.targets()[i]).epsilon(1e-5).margin(1e-4));
    }
  }
}

}  // namespace
}  // namespace qwr::algorithms::qwr
