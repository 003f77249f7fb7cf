#include "envs/toy/chain.h"

#include <array>
#include <catch2/catch.hpp>
#include <cmath>

#include "core/rng.h"
#include "tests/envs/env_checks.h"

namespace qwr::envs {
namespace {

StepResult Move(Env& env, int a) {
  const std::array<double, 1> action = {static_cast<double>(a)};
  return env.Step(action);
}

TEST_CASE("ChainGrid starts on the grid and moves by 0.05, staying put at 0") {
  ChainGrid env;
  CHECK(env.spec().obs_shape == std::vector<int>{1});
  CHECK(env.spec().action.n == 2);
  CHECK(env.spec().time_limit == 50);
  // every start is a grid point 0.05 k0, k0 in 0..19, each about equally often
  std::array<int, Chain::kGoalIndex> bins{};
  const int n = 4000;
  for (int seed = 0; seed < n; ++seed) {
    const double x0 = env.Reset(seed)[0];
    REQUIRE(env.offset() == 0.0);
    REQUIRE(env.index() >= 0);
    REQUIRE(env.index() < Chain::kGoalIndex);
    REQUIRE(x0 == Chain::kStep * env.index());
    ++bins[env.index()];
  }
  const double p = 1.0 / Chain::kGoalIndex;
  for (int b : bins) CHECK(std::abs(b - n * p) < 5 * std::sqrt(n * p * (1 - p)));
  // the same grid point is the same observation, bit for bit, in every episode
  uint64_t seed = 0;
  while (env.Reset(seed), env.index() != 3) ++seed;
  const double start = env.obs()[0];
  CHECK(start == Approx(0.15).margin(1e-12));
  CHECK(Move(env, Chain::kRight).obs[0] == Approx(0.20).margin(1e-12));
  CHECK(Move(env, Chain::kLeft).obs[0] == start);
  for (int t = 0; t < 5; ++t) Move(env, Chain::kLeft);
  CHECK(env.obs()[0] == 0.0);
  CHECK(env.index() == 0);
  CHECK(Move(env, Chain::kRight).obs[0] == Approx(0.05).margin(1e-12));
}

TEST_CASE("ChainContinuous observes the position and the time") {
  ChainContinuous env;
  CHECK(env.spec().obs_shape == std::vector<int>{2});
  CHECK(env.Reset(/*seed=*/3)[1] == 0.0);
  const double x0 = env.obs()[0];
  const StepResult r = Move(env, Chain::kRight);
  CHECK(r.obs[0] == Approx(x0 + 0.05).margin(1e-12));
  CHECK(r.obs[1] == Approx(1.0 / 50));
  CHECK(Move(env, Chain::kLeft).obs[1] == Approx(2.0 / 50));
}

TEST_CASE("ChainGrid pays 1 and terminates on the right step that reaches 1") {
  ChainGrid env;
  for (uint64_t seed : {0, 1, 2, 3}) {
    env.Reset(seed);
    const int needed = Chain::kGoalIndex - env.index();
    for (int t = 1; t <= needed; ++t) {
      const StepResult r = Move(env, Chain::kRight);
      INFO("seed " << seed << " step " << t);
      CHECK(r.reward == (t == needed ? 1.0 : 0.0));
      CHECK(r.terminated == (t == needed));
      CHECK_FALSE(r.truncated);
    }
    CHECK(env.obs()[0] == 1.0);
  }
}

TEST_CASE("Chains truncate after 50 steps without reaching the goal") {
  for (int which = 0; which < 2; ++which) {
    std::unique_ptr<Env> env;
    if (which == 0)
      env = std::make_unique<ChainGrid>();
    else
      env = std::make_unique<ChainContinuous>();
    testing::CheckTruncation(*env, /*seed=*/3, [](Env&) {
      return std::vector<double>{static_cast<double>(Chain::kLeft)};
    });
  }
}

TEST_CASE("ChainContinuous draws x0 uniformly below 0.3 and needs 20 - floor(x0 / 0.05) steps") {
  ChainContinuous env;
  std::array<int, 6> bins{};
  double sum = 0.0;
  const int n = 6000;
  for (int seed = 0; seed < n; ++seed) {
    const double x0 = env.Reset(seed)[0];
    REQUIRE(x0 >= 0.0);
    REQUIRE(x0 < 0.3);
    sum += x0;
    ++bins[static_cast<int>(x0 / 0.05)];
    if (seed < 300) {
      // the goal index is reached after exactly 20 - k0 right steps
      const int k0 = env.index();
      CHECK(std::abs(x0 - (0.05 * k0 + env.offset())) < 1e-12);
      const int needed = 20 - k0;
      for (int t = 1; t <= needed; ++t) {
        const StepResult r = Move(env, Chain::kRight);
        REQUIRE(r.terminated == (t == needed));
        if (t < needed) CHECK(r.obs[0] == Approx(x0 + 0.05 * t).margin(1e-9));
      }
    }
  }
  // U(0, 0.3): mean 0.15, standard error 0.3 / sqrt(12 n)
  CHECK(std::abs(sum / n - 0.15) < 5 * 0.3 / std::sqrt(12.0 * n));
  for (int b : bins) CHECK(std::abs(b - n / 6.0) < 5 * std::sqrt(n * (1.0 / 6) * (5.0 / 6)));
  // the states never repeat across episodes
  const double first = env.Reset(/*seed=*/1)[0];
  const double second = env.Reset(/*seed=*/2)[0];
  CHECK(first != second);
}

TEST_CASE("Chain optimal returns match the shortest path to the goal") {
  // undiscounted: the goal is always reachable within 50 steps; discounted: gamma^(steps - 1)
  CHECK(ChainGrid::OptimalReturn() == 1.0);
  CHECK(ChainContinuous::OptimalReturn() == 1.0);
  const double gamma = 0.9;
  double grid = 0.0;
  for (int k0 = 0; k0 < 20; ++k0) grid += std::pow(gamma, 19 - k0) / 20.0;
  CHECK(ChainGrid::OptimalReturn(gamma) == Approx(grid));
  double expected = 0.0;
  for (int k0 = 0; k0 < 6; ++k0) expected += std::pow(gamma, 19 - k0) / 6.0;
  CHECK(ChainContinuous::OptimalReturn(gamma) == Approx(expected));
}

// Monte Carlo return of the uniform-random policy on `env`, with its standard error.
std::pair<double, double> RandomPolicyReturn(Env& env, int episodes, double gamma) {
  core::Rng rng(/*seed=*/123);
  double sum = 0.0, sum_sq = 0.0;
  for (int e = 0; e < episodes; ++e) {
    env.Reset(/*seed=*/1000 + e);
    double ret = 0.0, discount = 1.0;
    for (;;) {
      const StepResult r = Move(env, static_cast<int>(rng.UniformInt(2)));
      ret += discount * r.reward;
      discount *= gamma;
      if (r.terminated || r.truncated) break;
    }
    sum += ret;
    sum_sq += ret * ret;
  }
  const double mean = sum / episodes;
  const double var = sum_sq / episodes - mean * mean;
  return {mean, std::sqrt(var / episodes)};
}

TEST_CASE("Chain uniform-policy returns from dynamic programming match Monte Carlo") {
  const int episodes = 40000;
  for (double gamma : {1.0, 0.95}) {
    ChainGrid grid;
    const auto [grid_mc, grid_se] = RandomPolicyReturn(grid, episodes, gamma);
    INFO("gamma " << gamma << " grid DP " << ChainGrid::UniformReturn(gamma) << " MC " << grid_mc);
    CHECK(std::abs(ChainGrid::UniformReturn(gamma) - grid_mc) < 4 * grid_se + 1e-9);
    ChainContinuous cont;
    const auto [cont_mc, cont_se] = RandomPolicyReturn(cont, episodes, gamma);
    INFO("continuous DP " << ChainContinuous::UniformReturn(gamma) << " MC " << cont_mc);
    CHECK(std::abs(ChainContinuous::UniformReturn(gamma) - cont_mc) < 4 * cont_se + 1e-9);
  }
  // the random policy rarely reaches the goal: far below the optimum of 1
  CHECK(ChainGrid::UniformReturn() < 0.5);
  CHECK(ChainContinuous::UniformReturn() > 0.0);
}

}  // namespace
}  // namespace qwr::envs
