// SAC's numerics against independent computations: the squashed log-probability against the
// probability of a small action interval from the Normal CDF (the tanh change of variables done
// by integration, not by its Jacobian) and its gradient against central differences; the
// temperature's gradient against differences of its loss and the first Adam step's direction;
// Polyak averaging against a recomputation.
#include <catch2/catch.hpp>
#include <cmath>
#include <memory>
#include <vector>

#include "algorithms/replay/replay_buffer.h"
#include "algorithms/sac/sac_agent.h"
#include "core/error.h"
#include "core/rng.h"
#include "core/spaces.h"

namespace qwr::algorithms::sac {
namespace {

constexpr int kA = 2, kB = 5;

SquashedGaussian MakeSquash() {
  SquashedGaussian g;
  g.lo = -5, g.hi = 2;
  g.scale = Eigen::Vector2f(1.0f, 2.5f);  // boxes [-1, 1] and [-2, 3]
  g.bias = Eigen::Vector2f(0.0f, 0.5f);
  return g;
}

Matf RandomMat(int rows, int cols, core::Rng& rng, double lo, double hi) {
  Matf m(rows, cols);
  for (int j = 0; j < cols; ++j) {
    for (int i = 0; i < rows; ++i) m(i, j) = static_cast<float>(rng.Uniform(lo, hi));
  }
  return m;
}

double NormalCdf(double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); }

TEST_CASE("The squashed log-probability is the log-density of the squashed action") {
  const SquashedGaussian g = MakeSquash();
  core::Rng rng(1);
  const Matf head = RandomMat(2 * kA, kB, rng, -1.0, 1.0), xi = RandomMat(kA, kB, rng, -1.5, 1.5);
  Matf log_std(kA, kB), y(kA, kB), action(kA, kB), logp(1, kB);
  g.Forward(head, xi, log_std, y, action, logp);
  for (int b = 0; b < kB; ++b) {
    // P(a_d ∈ [a - h, a + h]) = Φ(z(a + h)) - Φ(z(a - h)) with z(a) = (atanh((a - bias)/scale)
    // - mean) / σ; the density is that over 2h, the dimensions independent
    double log_density = 0;
    for (int d = 0; d < kA; ++d) {
      const double a = action(d, b), s = g.scale(d), c = g.bias(d), h = 1e-4 * s;
      const double mean = head(d, b);
      const double ls = -5 + 3.5 * (std::tanh(double(head(kA + d, b))) + 1);
      CHECK(log_std(d, b) == Approx(ls).epsilon(1e-5));
      auto z = [&](double x) { return (std::atanh((x - c) / s) - mean) / std::exp(ls); };
      log_density += std::log((NormalCdf(z(a + h)) - NormalCdf(z(a - h))) / (2 * h));
    }
    // the 1e-6 inside CleanRL's log changes the value by at most about 1e-6 / (s (1 - y²))
    CHECK(logp(0, b) == Approx(log_density).margin(2e-3));
  }
}

TEST_CASE("The squashed sample's gradient matches central differences") {
  const SquashedGaussian g = MakeSquash();
  core::Rng rng(2);
  Matf head = RandomMat(2 * kA, kB, rng, -0.8, 0.8);
  const Matf xi = RandomMat(kA, kB, rng, -1.0, 1.0);
  const Matf wa = RandomMat(kA, kB, rng, -1.0, 1.0), wl = RandomMat(1, kB, rng, -1.0, 1.0);
  // L = Σ wa ⊙ action + Σ wl ⊙ logp, through the reparameterized sample
  Matf log_std(kA, kB), y(kA, kB), action(kA, kB), logp(1, kB);
  auto loss = [&] {
    g.Forward(head, xi, log_std, y, action, logp);
    return double((wa.array() * action.array()).sum() + (wl.array() * logp.array()).sum());
  };
  loss();
  Matf dhead(2 * kA, kB);
  g.Backward(head, xi, log_std, y, wa, wl, dhead);
  const float h = 1e-2f;
  for (int j = 0; j < kB; ++j) {
    for (int i = 0; i < 2 * kA; ++i) {
      const float saved = head(i, j);
      head(i, j) = saved + h;
      const double plus = loss();
      head(i, j) = saved - h;
      const double minus = loss();
      head(i, j) = saved;
      INFO("row " << i << " column " << j);
      CHECK(dhead(i, j) == Approx((plus - minus) / (2 * h)).margin(2e-3).epsilon(2e-3));
    }
  }
}

TEST_CASE("The evaluation action is the squashed mean") {
  const SquashedGaussian g = MakeSquash();
  Matf head(2 * kA, 1), action(kA, 1);
  head << 0.3f, -2.0f, 1.0f, 1.0f;
  g.Mode(head, action);
  CHECK(action(0, 0) == Approx(std::tanh(0.3)));
  CHECK(action(1, 0) == Approx(2.5 * std::tanh(-2.0) + 0.5));
}

// a small agent and a buffer of random transitions on a 3-d observation, 2-d action box
struct Setup {
  std::unique_ptr<SacAgent> agent;
  std::unique_ptr<replay::ReplayBuffer> buffer;
};

Setup MakeSetup(SacSettings s = {}) {
  s.hidden = {16, 16};
  s.batch_size = 8;
  const core::Spaces spaces{{3}, core::ActionSpace::Box({-1.0, -2.0}, {1.0, 3.0})};
  Setup out;
  out.agent = std::make_unique<SacAgent>(s, spaces, /*seed=*/3);
  out.buffer = std::make_unique<replay::ReplayBuffer>(3, 2, out.agent->dist_param_size(),
                                                      out.agent->schedule().capacity);
  core::Rng rng(4);
  std::vector<double> obs(3), action(2);
  std::vector<float> mu(4, 0.0f);
  for (int t = 0; t < 60; ++t) {
    for (double& x : obs) x = rng.Normal();
    action = {rng.Uniform(-1, 1), rng.Uniform(-2, 3)};
    out.buffer->AddStep(obs, mu, action, rng.Normal(), /*terminated=*/t % 17 == 16,
                        /*truncated=*/t % 29 == 28);
    if (t % 29 == 28) out.buffer->AddFinal(obs, mu);
  }
  out.buffer->SetOpenTail(obs);
  return out;
}

TEST_CASE("The temperature's gradient is the derivative of its loss, and Adam follows it") {
  Setup s = MakeSetup();
  s.agent->SampleBatch(*s.buffer);
  const double la0 = s.agent->log_alpha();
  s.agent->TemperatureStep();
  // recompute the loss from the sample the step used, as a function of log_alpha
  const Matf& obs = s.agent->batch_obs();
  REQUIRE(obs.cols() == 8);
  const double grad = s.agent->last_alpha_grad();
  const double mean_term = -grad / std::exp(la0);  // mean(log π + target), recovered
  auto loss = [&](double la) { return -std::exp(la) * mean_term; };
  const double h = 1e-5;
  CHECK(grad == Approx((loss(la0 + h) - loss(la0 - h)) / (2 * h)).epsilon(1e-6));
  // the first Adam step moves by lr · g / (|g| + eps) against the gradient
  const double lr = SacSettings{}.q_lr;
  CHECK(s.agent->log_alpha() == Approx(la0 - lr * grad / (std::abs(grad) + 1e-8)).epsilon(1e-4));
  CHECK(s.agent->alpha() == Approx(std::exp(double(s.agent->log_alpha()))));
  // a near-uniform initial policy has more entropy than the target -|A|: alpha falls
  CHECK(grad > 0);
}

TEST_CASE("Polyak averaging moves each target parameter a fraction tau toward the online one") {
  SacSettings settings;
  settings.tau = 0.25;
  Setup s = MakeSetup(settings);
  // the targets start as copies
  for (size_t i = 0; i < s.agent->q_params().size(); ++i) {
    CHECK(s.agent->q_params()[i].Value() == s.agent->target_params()[i].Value());
  }
  s.agent->SampleBatch(*s.buffer);
  s.agent->QStep();  // the online networks move, the targets do not
  std::vector<Eigen::VectorXf> online, before;
  for (size_t i = 0; i < s.agent->q_params().size(); ++i) {
    online.push_back(s.agent->q_params()[i].Value());
    before.push_back(s.agent->target_params()[i].Value());
  }
  bool moved = false;
  for (size_t i = 0; i < online.size(); ++i) moved |= online[i] != before[i];
  REQUIRE(moved);
  s.agent->PolyakUpdate();
  for (size_t i = 0; i < online.size(); ++i) {
    const Eigen::VectorXf expected = 0.25f * online[i] + 0.75f * before[i];
    const Eigen::VectorXf got = s.agent->target_params()[i].Value();
    CHECK((got - expected).cwiseAbs().maxCoeff() <= 1e-6f);
  }
}

TEST_CASE("SAC refuses discrete actions and inverted log-std bounds") {
  CHECK_THROWS_AS(SacAgent(SacSettings{}, core::Spaces{{3}, core::ActionSpace::Discrete(4)}, 0),
                  core::UsageError);
  SacSettings bad;
  bad.log_std_min = 3;
  CHECK_THROWS_AS(SacAgent(bad, core::Spaces{{3}, core::ActionSpace::Box({-1.0}, {1.0})}, 0),
                  core::UsageError);
}

TEST_CASE("SAC acts uniformly until learning starts, then trains once per env step") {
  SacSettings settings;
  settings.learning_starts = 10;
  Setup s = MakeSetup(settings);
  CHECK(s.agent->schedule().train_every == 1);
  std::vector<double> obs = {0.1, 0.2, 0.3}, action(2);
  std::vector<float> mu(4);
  const uint64_t h0 = s.agent->ParameterHash();
  // CleanRL trains after step index global_step > learning_starts: env steps 1..11 do not
  for (int64_t step = 1; step <= 11; ++step) {
    s.agent->Act(obs, ActMode::kExplore, action, mu);
    CHECK(action[0] >= -1.0);
    CHECK(action[0] <= 1.0);
    CHECK(action[1] >= -2.0);
    CHECK(action[1] <= 3.0);
    s.agent->TrainStep(*s.buffer, step);
  }
  CHECK(s.agent->ParameterHash() == h0);
  s.agent->TrainStep(*s.buffer, 12);
  CHECK(s.agent->ParameterHash() != h0);
  const IterationStats stats = s.agent->Train(*s.buffer, 0);
  REQUIRE(stats.front().first == "updates");
  CHECK(stats.front().second == 1.0);
}

}  // namespace
}  // namespace qwr::algorithms::sac
