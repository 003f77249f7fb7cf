// Theorem 1 of the paper (appendix A.2), numerically: on a state-determines-action buffer AWR's
// actor update clones the buffer, bad actions included, and with a learned-std Gaussian it drives
// σ → 0; QWR's actor update on the same buffer, given the true Q, improves on it.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "algorithms/actor.h"
#include "algorithms/awr/awr_agent.h"
#include "algorithms/qwr/settings.h"
#include "algorithms/replay/replay_buffer.h"
#include "core/rng.h"
#include "tests/algorithms/theory/qwr_coefficients.h"

namespace qwr::algorithms::theory {
namespace {

constexpr int kStates = 200;      // unique states, one buffer action each
constexpr int kObs = 8;           // random Gaussian observations: distinct, far apart
constexpr int kActorSteps = 500;  // full-batch steps of the discrete tests
constexpr double kActorLr = 1e-2;

// the normalized (mean 0, std 1 over the buffer, +1e-5 as AWR does) version of `adv`
std::vector<double> Normalized(const std::vector<double>& adv) {
  double mean = 0, sq = 0;
  for (double a : adv) mean += a / adv.size();
  for (double a : adv) sq += (a - mean) * (a - mean) / adv.size();
  std::vector<double> out;
  for (double a : adv) out.push_back((a - mean) / (std::sqrt(sq) + 1e-5));
  return out;
}

std::vector<int64_t> AllRows() {
  std::vector<int64_t> rows(kStates);
  for (int i = 0; i < kStates; ++i) rows[i] = i;
  return rows;
}

// Two actions, Q(s, good) = 1 and Q(s, bad) = 0, the good action drawn per state; μ uniform
// (stored logits 0, 0); the buffer action is the bad one in 3 of every 5 states.
struct DiscreteProblem {
  replay::ReplayBuffer buffer{kObs, /*action_size=*/1, /*dist_size=*/2, replay::Capacity{}};
  std::vector<std::vector<double>> obs;
  std::vector<int> good, buffer_action;
  std::vector<double> q_buffer;  // Q(s, buffer action)

  DiscreteProblem() {
    core::Rng rng(/*seed=*/11);
    const std::vector<float> mu_logits = {0.0f, 0.0f};
    for (int i = 0; i < kStates; ++i) {
      std::vector<double> x(kObs);
      for (double& v : x) v = rng.Normal();
      const int g = static_cast<int>(rng.UniformInt(2));
      const int a = i % 5 < 3 ? 1 - g : g;
      obs.push_back(x);
      good.push_back(g);
      buffer_action.push_back(a);
      q_buffer.push_back(a == g ? 1.0 : 0.0);
      const double action = a;
      buffer.AddStep(x, mu_logits, {&action, 1}, /*reward=*/q_buffer.back(),
                     /*terminated=*/true, /*truncated=*/false);
    }
  }

  // V(s) = E_μ Q(s, ·) with μ uniform over {good, bad}
  double V(int /*state*/) const { return 0.5 * 1.0 + 0.5 * 0.0; }
};

core::Spaces DiscreteSpaces() { return {{kObs}, core::ActionSpace::Discrete(2)}; }

TEST_CASE("AWR clones a state-determines-action buffer even where its actions are bad") {
  const DiscreteProblem p;
  std::vector<double> adv(kStates);
  int negative = 0;
  for (int i = 0; i < kStates; ++i) {
    adv[i] = p.q_buffer[i] - p.V(i);
    negative += adv[i] < 0;
  }
  REQUIRE(negative * 2 >= kStates);  // at least half the buffer actions are bad
  const std::vector<double> adv_norm = Normalized(adv);

  // a memorizing policy: 1024 random Fourier features, bandwidth 10 on normalized observations
  awr::AwrSettings s;
  s.optimizer = awr::Optimizer::kAdam;
  s.actor_lr = kActorLr;
  s.policy_arch = PolicyArch::kFourier;
  s.fourier_features = 1024;
  s.fourier_bandwidth = 10;
  awr::AwrAgent agent(s, DiscreteSpaces(), /*seed=*/3);
  agent.UpdateNormalizer(p.buffer);
  const std::vector<int64_t> rows = AllRows();
  for (int step = 0; step < kActorSteps; ++step) agent.ActorStepOn(p.buffer, rows, adv_norm);

  int agree = 0, agree_negative = 0;
  for (int i = 0; i < kStates; ++i) {
    double action = -1;
    std::vector<float> dist(2);
    agent.Act(p.obs[i], ActMode::kDeterministic, {&action, 1}, dist);
    const bool same = static_cast<int>(action) == p.buffer_action[i];
    agree += same;
    agree_negative += same && adv[i] < 0;
  }
  const double agreement = double(agree) / kStates;
  const double agreement_negative = double(agree_negative) / negative;
  INFO("AWR agreement " << agreement << ", on negative-advantage states " << agreement_negative);
  CHECK(agreement >= 0.99);
  CHECK(agreement_negative >= 0.99);
}

TEST_CASE("QWR's actor update with the true Q picks the better action where the buffer's is bad") {
  // At the level of the Actor: the coefficients come from the true Q exactly as
  // QwrAgent::ActorStep forms them from the critic (enumerated actions, μ-weighted V̂, batch
  // advantage normalization, w_max 20, β 1: the paper preset), so this tests the update rule and
  // not the critic. The critic could not supply this Q: the buffer shows one action per state.
  const DiscreteProblem p;
  const qwr::QwrSettings s;  // paper defaults for β, w_max, normalization
  PolicySettings policy;
  policy.arch = PolicyArch::kFourier;
  policy.fourier_features = 1024;
  policy.fourier_bandwidth = 10;
  core::Rng init_rng(/*seed=*/3), rng(/*seed=*/4);
  Actor actor(policy, DiscreteSpaces(), init_rng);
  ObsNormalizer normalizer(DiscreteSpaces(), ObsNormOf(s));
  normalizer.Update(p.buffer);
  const std::vector<int64_t> rows = AllRows();
  Matf obs(kObs, kStates), actions(1, 2 * kStates), mu(1, 2 * kStates), q(1, 2 * kStates);
  normalizer.Batch(p.buffer, rows, obs);
  actor.SampleFromStored(p.buffer, rows, /*n=*/2, /*enumerate=*/true, rng, actions, mu);
  for (int c = 0; c < 2 * kStates; ++c) {
    q(0, c) = static_cast<int>(actions(0, c)) == p.good[c / 2] ? 1.0f : 0.0f;
  }
  const Matf coeffs = QwrCoefficients(q, mu, /*n=*/2, s);
  Optimizer optimizer = Optimizer::Adam(actor.Params(), kActorLr, /*clip=*/0);
  for (int step = 0; step < kActorSteps; ++step)
    actor.Step(obs, actions, /*n=*/2, coeffs, optimizer);

  int negative = 0, better = 0;
  for (int i = 0; i < kStates; ++i) {
    if (p.q_buffer[i] - p.V(i) >= 0) continue;
    ++negative;
    double action = -1;
    std::vector<float> dist(2);
    actor.Act(obs.col(i), ActMode::kDeterministic, rng, {&action, 1}, dist);
    better += static_cast<int>(action) == p.good[i];
  }
  REQUIRE(negative * 2 >= kStates);
  const double fraction = double(better) / negative;
  INFO("QWR picks the higher-Q action in " << fraction << " of negative-advantage states");
  CHECK(fraction >= 0.90);
}

TEST_CASE("AWR drives a learned Gaussian std down monotonically on a unique-state buffer") {
  // continuous actions in [-1, 1]; μ = N(0, 0.5²) stored with every step; Q(s, a) = −(a − g(s))²
  // with a per-state optimum g, so V(s) = E_μ Q = −(g² + 0.5²) and adv = Q(s, a) − V(s)
  constexpr double kMuStd = 0.5;
  core::Rng rng(/*seed=*/21);
  replay::ReplayBuffer buffer(kObs, /*action_size=*/1, /*dist_size=*/2, replay::Capacity{});
  std::vector<double> adv;
  const std::vector<float> mu = {0.0f, static_cast<float>(std::log(kMuStd))};
  for (int i = 0; i < kStates; ++i) {
    std::vector<double> x(kObs);
    for (double& v : x) v = rng.Normal();
    const double g = rng.Uniform(-0.9, 0.9);
    const double a = std::clamp(kMuStd * rng.Normal(), -0.95, 0.95);
    adv.push_back(-(a - g) * (a - g) + (g * g + kMuStd * kMuStd));
    buffer.AddStep(x, mu, {&a, 1}, /*reward=*/0, /*terminated=*/true, /*truncated=*/false);
  }
  const std::vector<double> adv_norm = Normalized(adv);

  // initial σ = 1 (log σ = 0), above the spread of the buffer actions around any fitted mean
  awr::AwrSettings s;
  s.optimizer = awr::Optimizer::kAdam;
  s.actor_lr = kActorLr;
  s.learned_std = true;
  s.policy_std = 1.0;
  s.policy_arch = PolicyArch::kFourier;
  s.fourier_features = 1024;
  s.fourier_bandwidth = 10;
  const core::Spaces spaces = {{kObs}, core::ActionSpace::Box({-1}, {1})};
  awr::AwrAgent agent(s, spaces, /*seed=*/5);
  agent.UpdateNormalizer(buffer);
  const std::vector<int64_t> rows = AllRows();
  const std::vector<double> probe(kObs, 0.0);
  auto log_std = [&] {
    double action = 0;
    std::vector<float> dist(2);
    agent.Act(probe, ActMode::kDeterministic, {&action, 1}, dist);
    return double(dist[1]);
  };

  // σ → 0 is the optimum, but a fixed-learning-rate Adam jitters the fitted means by about
  // the learning rate per step, which floors σ near e^-5 here: 600 steps stay above that floor
  constexpr int kSteps = 600, kCheckEvery = 50;
  const double initial = log_std();
  double previous = initial;
  bool monotone = true;
  for (int step = 1; step <= kSteps; ++step) {
    agent.ActorStepOn(buffer, rows, adv_norm);
    if (step % kCheckEvery != 0) continue;
    const double now = log_std();
    INFO("step " << step << ": log std " << now);
    monotone = monotone && now < previous;
    CHECK(now < previous);
    previous = now;
  }
  INFO("log std drop " << initial - previous);
  CHECK(monotone);
  CHECK(initial - previous >= 3.0);
}

}  // namespace
}  // namespace qwr::algorithms::theory
