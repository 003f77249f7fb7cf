// Theorem 2 of the paper (appendix A.3), numerically: with states sampled by one policy μ and the
// exact Q_μ, the QWR actor update (no advantage normalization, no weight clipping) converges on
// the buffer's states to π* ∝ μ · exp((Q_μ − V_μ) / β).
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <span>
#include <vector>

#include "algorithms/actor.h"
#include "algorithms/qwr/settings.h"
#include "algorithms/replay/replay_buffer.h"
#include "core/rng.h"
#include "tests/algorithms/theory/qwr_coefficients.h"

namespace qwr::algorithms::theory {
namespace {

constexpr int kStates = 5, kActions = 3;
constexpr double kGamma = 0.9;
constexpr int kEpisodes = 20, kEpisodeLength = 15;

// A random tabular MDP (rewards in [0, 1], random transitions, start state 0) and a random
// behaviour policy μ, with Q_μ by iterated policy evaluation in double precision.
struct TabularProblem {
  double reward[kStates][kActions];
  double next[kStates][kActions][kStates];
  double mu[kStates][kActions];
  double q[kStates][kActions] = {};

  TabularProblem() {
    core::Rng rng(/*seed=*/7);
    for (int s = 0; s < kStates; ++s) {
      double total_mu = 0;
      for (int a = 0; a < kActions; ++a) {
        reward[s][a] = rng.Uniform();
        total_mu += mu[s][a] = std::exp(rng.Uniform(-1.5, 1.5));
        double total = 0;
        for (int t = 0; t < kStates; ++t) total += next[s][a][t] = rng.Uniform();
        for (int t = 0; t < kStates; ++t) next[s][a][t] /= total;
      }
      for (int a = 0; a < kActions; ++a) mu[s][a] /= total_mu;
    }
    // Q ← R + γ P V_μ, a γ-contraction: 1000 sweeps leave an error below 0.9^1000
    for (int sweep = 0; sweep < 1000; ++sweep) {
      double updated[kStates][kActions];
      for (int s = 0; s < kStates; ++s) {
        for (int a = 0; a < kActions; ++a) {
          double ev = 0;
          for (int t = 0; t < kStates; ++t) ev += next[s][a][t] * V(t);
          updated[s][a] = reward[s][a] + kGamma * ev;
        }
      }
      for (int s = 0; s < kStates; ++s) {
        for (int a = 0; a < kActions; ++a) q[s][a] = updated[s][a];
      }
    }
  }

  double V(int s) const {
    double v = 0;
    for (int a = 0; a < kActions; ++a) v += mu[s][a] * q[s][a];
    return v;
  }
};

std::vector<double> OneHot(int s) {
  std::vector<double> x(kStates, 0.0);
  x[s] = 1.0;
  return x;
}

// KL(π* ‖ softmax(logits)) with π* ∝ μ exp((Q − V)/β), V = Σ μ Q, all in double precision
double KlFromOptimum(const double* mu, const double* q, double beta,
                     std::span<const float> logits) {
  const int n = static_cast<int>(logits.size());
  double v = 0, total = 0, top = logits[0], z = 0;
  for (int a = 0; a < n; ++a) v += mu[a] * q[a];
  std::vector<double> target(n);
  for (int a = 0; a < n; ++a) total += target[a] = mu[a] * std::exp((q[a] - v) / beta);
  for (int a = 1; a < n; ++a) top = std::max(top, double(logits[a]));
  for (int a = 0; a < n; ++a) z += std::exp(logits[a] - top);
  double kl = 0;
  for (int a = 0; a < n; ++a) {
    const double pi_star = target[a] / total, log_pi = logits[a] - top - std::log(z);
    kl += pi_star * (std::log(pi_star) - log_pi);
  }
  return kl;
}

TEST_CASE("QWR's actor update with the exact Q of mu converges to the KL-constrained optimum") {
  const TabularProblem p;

  // the buffer: episodes of μ from state 0, one-hot observations, μ stored as log-probabilities
  core::Rng rng(/*seed=*/8);
  replay::ReplayBuffer buffer(kStates, /*action_size=*/1, /*dist_size=*/kActions,
                              replay::Capacity{});
  std::vector<int> state_of_row;
  int visits[kStates] = {};
  for (int e = 0; e < kEpisodes; ++e) {
    int s = 0;
    for (int t = 0; t < kEpisodeLength; ++t) {
      std::vector<float> logits(kActions);
      std::vector<double> probs(kActions), step(kStates);
      for (int a = 0; a < kActions; ++a) {
        logits[a] = static_cast<float>(std::log(p.mu[s][a]));
        probs[a] = p.mu[s][a];
      }
      const int a = rng.Categorical(probs);
      const double action = a;
      for (int u = 0; u < kStates; ++u) step[u] = p.next[s][a][u];
      buffer.AddStep(OneHot(s), logits, {&action, 1}, p.reward[s][a], /*terminated=*/false,
                     /*truncated=*/t + 1 == kEpisodeLength);
      state_of_row.push_back(s);
      ++visits[s];
      s = rng.Categorical(step);
    }
  }
  for (int s = 0; s < kStates; ++s) REQUIRE(visits[s] > 0);  // every state is in the buffer

  // At the level of the Actor: the coefficients come from the exact Q_μ exactly as
  // QwrAgent::ActorStep forms them from the critic (actions enumerated since n = |A|), so this
  // tests the update rule and not the critic. The plain objective: no normalization, no clip.
  qwr::QwrSettings s;
  s.normalize_advantages = false;
  s.w_max = std::numeric_limits<double>::infinity();
  s.beta = 1.0;
  PolicySettings policy;
  policy.arch = PolicyArch::kMlp;
  policy.hidden = {};  // a linear head on one-hot states: a table of logits
  const core::Spaces spaces = {{kStates}, core::ActionSpace::Discrete(kActions)};
  core::Rng init_rng(/*seed=*/9);
  Actor actor(policy, spaces, init_rng);

  const int b = static_cast<int>(buffer.size());
  std::vector<int64_t> rows(b);
  for (int i = 0; i < b; ++i) rows[i] = i;
  Matf obs(kStates, b), actions(1, b * kActions), mu(1, b * kActions), q(1, b * kActions);
  for (int i = 0; i < b; ++i) {
    for (int u = 0; u < kStates; ++u) obs(u, i) = buffer.obs(i)[u];
  }
  actor.SampleFromStored(buffer, rows, kActions, /*enumerate=*/true, rng, actions, mu);
  for (int c = 0; c < b * kActions; ++c) {
    q(0, c) = static_cast<float>(p.q[state_of_row[c / kActions]][static_cast<int>(actions(0, c))]);
  }
  const Matf coeffs = QwrCoefficients(q, mu, kActions, s);
  Optimizer optimizer = Optimizer::Adam(actor.Params(), /*lr=*/1e-2, /*clip=*/0);
  for (int step = 0; step < 3000; ++step) actor.Step(obs, actions, kActions, coeffs, optimizer);

  // KL(π* ‖ π) per state
  double mean_kl = 0;
  for (int st = 0; st < kStates; ++st) {
    Matf x(kStates, 1);
    for (int u = 0; u < kStates; ++u) x(u, 0) = st == u ? 1.0f : 0.0f;
    double action = 0;
    std::vector<float> logits(kActions);
    actor.Act(x, ActMode::kDeterministic, rng, {&action, 1}, logits);
    mean_kl += KlFromOptimum(p.mu[st], p.q[st], s.beta, logits) / kStates;
  }
  INFO("mean KL(pi* || pi) over the states " << mean_kl);
  CHECK(mean_kl < 1e-3);
}

TEST_CASE("QWR's actor update reaches the same optimum when no state repeats") {
  // Theorem 2 holds "whether or not states repeat": 200 unique random states (each seen once,
  // one stored μ and one buffer action each: the state-determines-action buffer of Theorem 1),
  // a memorizing Fourier policy, any Q table (the optimum statement needs no dynamics)
  constexpr int kUnique = 200, kObs = 8, kA = 3;
  core::Rng rng(/*seed=*/12);
  replay::ReplayBuffer buffer(kObs, /*action_size=*/1, /*dist_size=*/kA, replay::Capacity{});
  std::vector<std::vector<double>> mu(kUnique, std::vector<double>(kA)), q = mu;
  for (int i = 0; i < kUnique; ++i) {
    std::vector<double> x(kObs);
    for (double& v : x) v = rng.Normal();
    std::vector<float> logits(kA);
    double total = 0;
    for (int a = 0; a < kA; ++a) {
      logits[a] = static_cast<float>(rng.Uniform(-1, 1));
      total += mu[i][a] = std::exp(double(logits[a]));
      q[i][a] = rng.Uniform(0, 2);
    }
    for (double& m : mu[i]) m /= total;
    const double action = rng.Categorical(mu[i]);
    buffer.AddStep(x, logits, {&action, 1}, /*reward=*/0, /*terminated=*/true,
                   /*truncated=*/false);
  }

  // the Actor-level update of the tabular test, with the true Q
  qwr::QwrSettings s;
  s.normalize_advantages = false;
  s.w_max = std::numeric_limits<double>::infinity();
  s.beta = 1.0;
  PolicySettings policy;
  policy.arch = PolicyArch::kFourier;
  policy.fourier_features = 1024;
  policy.fourier_bandwidth = 10;
  const core::Spaces spaces = {{kObs}, core::ActionSpace::Discrete(kA)};
  core::Rng init_rng(/*seed=*/13);
  Actor actor(policy, spaces, init_rng);
  ObsNormalizer normalizer(spaces, ObsNormOf(s));
  normalizer.Update(buffer);
  std::vector<int64_t> rows(kUnique);
  for (int i = 0; i < kUnique; ++i) rows[i] = i;
  Matf obs(kObs, kUnique), actions(1, kUnique * kA), mu_probs(1, kUnique * kA);
  Matf q_mat(1, kUnique * kA);
  normalizer.Batch(buffer, rows, obs);
  actor.SampleFromStored(buffer, rows, kA, /*enumerate=*/true, rng, actions, mu_probs);
  for (int c = 0; c < kUnique * kA; ++c) {
    q_mat(0, c) = static_cast<float>(q[c / kA][static_cast<int>(actions(0, c))]);
  }
  const Matf coeffs = QwrCoefficients(q_mat, mu_probs, kA, s);
  Optimizer optimizer = Optimizer::Adam(actor.Params(), /*lr=*/1e-2, /*clip=*/0);
  for (int step = 0; step < 500; ++step) actor.Step(obs, actions, kA, coeffs, optimizer);

  double mean_kl = 0;
  for (int i = 0; i < kUnique; ++i) {
    double action = 0;
    std::vector<float> logits(kA);
    actor.Act(obs.col(i), ActMode::kDeterministic, rng, {&action, 1}, logits);
    mean_kl += KlFromOptimum(mu[i].data(), q[i].data(), s.beta, logits) / kUnique;
  }
  INFO("mean KL(pi* || pi) over the unique states " << mean_kl);
  CHECK(mean_kl < 1e-3);
}

}  // namespace
}  // namespace qwr::algorithms::theory
