// Theorem 2 on the enumerated chain: the exact Q_mu, pi*, and the QWR actor update towards it.
#include "algorithms/qwr/theorem2.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <span>

#include "algorithms/actor.h"
#include "algorithms/qwr/qwr_agent.h"
#include "algorithms/replay/replay_buffer.h"
#include "core/rng.h"

namespace qwr::algorithms::qwr {
namespace {

using algorithms::Matf;
// the chain's actions (envs/toy/chain.h: Chain::kLeft, Chain::kRight)
constexpr int kLeft = 0;
constexpr int kRight = 1;

// Q_μ of the chain of `states` indices without time limit: Q(k, right) = 1 at k = states - 1, else
// γ V(k + 1); Q(k, left) = γ V(max(0, k − 1)); V = μ·Q, iterated to the fixed point (a
// γ-contraction)
std::vector<std::array<double, 2>> ChainQ(int states, double gamma, double mu_right) {
  std::vector<std::array<double, 2>> q(states, {0.0, 0.0});
  auto v = [&](int k) { return (1 - mu_right) * q[k][0] + mu_right * q[k][1]; };
  for (int sweep = 0; sweep < 5000; ++sweep) {
    std::vector<std::array<double, 2>> next(states);
    for (int k = 0; k < states; ++k) {
      next[k][kRight] = k + 1 == states ? 1.0 : gamma * v(k + 1);
      next[k][kLeft] = gamma * v(std::max(0, k - 1));
    }
    q = next;
  }
  return q;
}

}  // namespace

Theorem2Result RunTheorem2(const Theorem2Options& o) {
  const int states = o.states;  // indices 0..states-1; index `states` is the terminal goal
  const auto q = ChainQ(states, o.gamma, o.mu_right);
  const double mu[2] = {1 - o.mu_right, o.mu_right};
  Theorem2Result result;
  // π*(a | k) ∝ μ(a) exp((Q − V) / β)
  std::vector<std::array<double, 2>> pi_star(states);
  for (int k = 0; k < states; ++k) {
    const double v = mu[0] * q[k][0] + mu[1] * q[k][1];
    double z = 0;
    for (int a = 0; a < 2; ++a) z += pi_star[k][a] = mu[a] * std::exp((q[k][a] - v) / o.beta);
    for (int a = 0; a < 2; ++a) pi_star[k][a] /= z;
    result.pi_star_right.push_back(pi_star[k][1]);
  }

  // the buffer: every state once, one-hot, with μ stored as log-probabilities
  algorithms::replay::ReplayBuffer buffer(states, /*action_size=*/1, /*dist_size=*/2,
                                          algorithms::replay::Capacity{});
  const std::vector<float> logits = {static_cast<float>(std::log(mu[0])),
                                     static_cast<float>(std::log(mu[1]))};
  for (int k = 0; k < states; ++k) {
    std::vector<double> x(states, 0.0);
    x[k] = 1.0;
    const double action = kRight;
    buffer.AddStep(x, logits, {&action, 1}, /*reward=*/0, /*terminated=*/true,
                   /*truncated=*/false);
  }

  // QWR's actor update with the exact Q in place of the critic (actions enumerated: n = |A|)
  algorithms::qwr::QwrSettings s;
  s.normalize_advantages = false;
  s.w_max = std::numeric_limits<double>::infinity();
  s.beta = o.beta;
  algorithms::PolicySettings policy;
  policy.arch = algorithms::PolicyArch::kMlp;
  policy.hidden = {};  // a linear head on one-hot states: a table of logits
  const core::Spaces spaces = {{states}, core::ActionSpace::Discrete(2)};
  core::Rng init_rng(o.seed), rng(o.seed + 1);
  algorithms::Actor actor(policy, spaces, init_rng);
  std::vector<int64_t> rows(states);
  for (int k = 0; k < states; ++k) rows[k] = k;
  Matf obs(states, states), actions(1, 2 * states), mu_probs(1, 2 * states), qv(1, 2 * states),
      coeffs(1, 2 * states);
  for (int k = 0; k < states; ++k) {
    for (int u = 0; u < states; ++u) obs(u, k) = buffer.obs(k)[u];
  }
  actor.SampleFromStored(buffer, rows, /*n=*/2, /*enumerate=*/true, rng, actions, mu_probs);
  for (int c = 0; c < 2 * states; ++c) {
    qv(0, c) = static_cast<float>(q[c / 2][static_cast<int>(actions(0, c))]);
  }
  algorithms::qwr::ActorCoefficients(qv, mu_probs, /*n=*/2, s, coeffs);
  algorithms::Optimizer optimizer =
      algorithms::Optimizer::Adam(actor.Params(), o.actor_lr, /*clip=*/0);

  auto mean_kl = [&](bool record_pi) {
    double kl = 0;
    for (int k = 0; k < states; ++k) {
      double action = 0;
      std::vector<float> out(2);
      actor.Act(obs.col(k), algorithms::ActMode::kDeterministic, rng, {&action, 1}, out);
      const double top = std::max(out[0], out[1]);
      const double log_z = top + std::log(std::exp(out[0] - top) + std::exp(out[1] - top));
      for (int a = 0; a < 2; ++a) {
        kl += pi_star[k][a] * (std::log(pi_star[k][a]) - (out[a] - log_z)) / states;
      }
      if (record_pi) result.pi_right.push_back(std::exp(out[1] - log_z));
    }
    return kl;
  };
  result.kl.push_back(mean_kl(false));
  for (int step = 1; step <= o.actor_steps; ++step) {
    actor.Step(obs, actions, /*n=*/2, coeffs, optimizer);
    result.kl.push_back(mean_kl(step == o.actor_steps));
  }
  return result;
}

}  // namespace qwr::algorithms::qwr
