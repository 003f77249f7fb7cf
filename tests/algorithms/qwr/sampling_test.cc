// Sampling a' ~ μ(·|s') rebuilds the stored distribution: its moments match the stored
// parameters, and enumeration yields every action with its μ probability.
#include <catch2/catch.hpp>
#include <cmath>

#include "algorithms/actor.h"

namespace qwr::algorithms {
namespace {

TEST_CASE("Samples from a stored Gaussian mu have its mean and fixed std") {
  const core::Spaces spaces{{2}, core::ActionSpace::Box({-1, -1}, {1, 1})};
  core::Rng init(1), rng(2);
  PolicySettings settings;
  settings.std = 0.4;
  Actor actor(settings, spaces, init);
  replay::ReplayBuffer buffer(2, 2, actor.dist_size(), {});
  const double obs[] = {0, 0}, action[] = {0, 0};
  const float mu[] = {0.3f, -0.7f};
  buffer.AddStep(obs, mu, action, 0, false, false);
  constexpr int kSamples = 40000;
  Matf out(2, kSamples), probs(1, kSamples);
  const int64_t rows[] = {0};
  actor.SampleFromStored(buffer, rows, kSamples, false, rng, out, probs);
  for (int d = 0; d < 2; ++d) {
    const double mean = out.row(d).cast<double>().mean();
    const double var = (out.row(d).cast<double>().array() - mean).square().mean();
    // 5 standard errors: 0.4/sqrt(N) for the mean, 0.16·sqrt(2/N) for the variance
    CHECK(std::abs(mean - mu[d]) < 5 * 0.4 / std::sqrt(kSamples));
    CHECK(std::abs(var - 0.16) < 5 * 0.16 * std::sqrt(2.0 / kSamples));
  }
  CHECK(probs(0, 0) == Approx(1.0 / kSamples));
}

TEST_CASE("Samples from a stored learned-std Gaussian use the stored log-std") {
  const core::Spaces spaces{{1}, core::ActionSpace::Box({-1}, {1})};
  core::Rng init(1), rng(3);
  PolicySettings settings;
  settings.learned_std = true;
  Actor actor(settings, spaces, init);
  REQUIRE(actor.dist_size() == 2);
  replay::ReplayBuffer buffer(1, 1, 2, {});
  const double obs[] = {0}, action[] = {0};
  const float mu[] = {0.1f, static_cast<float>(std::log(0.05))};
  buffer.AddStep(obs, mu, action, 0, false, false);
  constexpr int kSamples = 40000;
  Matf out(1, kSamples), probs(1, kSamples);
  const int64_t rows[] = {0};
  actor.SampleFromStored(buffer, rows, kSamples, false, rng, out, probs);
  const double mean = out.cast<double>().mean();
  const double std = std::sqrt((out.cast<double>().array() - mean).square().mean());
  CHECK(std::abs(std - 0.05) < 5 * 0.05 / std::sqrt(2.0 * kSamples));
}

TEST_CASE("Categorical samples follow the stored logits and enumeration gives exact mu") {
  const core::Spaces spaces{{1}, core::ActionSpace::Discrete(3)};
  core::Rng init(1), rng(4);
  Actor actor(PolicySettings{}, spaces, init);
  replay::ReplayBuffer buffer(1, 1, 3, {});
  const double obs[] = {0}, action[] = {0};
  const float logits[] = {0.0f, 1.0f, 2.0f};
  buffer.AddStep(obs, logits, action, 0, false, false);
  const double z = 1 + std::exp(1.0) + std::exp(2.0);
  const double p[] = {1 / z, std::exp(1.0) / z, std::exp(2.0) / z};
  constexpr int kSamples = 60000;
  Matf out(1, kSamples), probs(1, kSamples);
  const int64_t rows[] = {0};
  actor.SampleFromStored(buffer, rows, kSamples, false, rng, out, probs);
  for (int k = 0; k < 3; ++k) {
    const double freq = (out.array() == float(k)).cast<double>().mean();
    CHECK(std::abs(freq - p[k]) < 5 * std::sqrt(p[k] * (1 - p[k]) / kSamples));
  }
  Matf all(1, 3), mu(1, 3);
  actor.SampleFromStored(buffer, rows, 3, /*enumerate=*/true, rng, all, mu);
  for (int k = 0; k < 3; ++k) {
    CHECK(all(0, k) == k);
    CHECK(mu(0, k) == Approx(p[k]).epsilon(1e-6));
  }
}

}  // namespace
}  // namespace qwr::algorithms
