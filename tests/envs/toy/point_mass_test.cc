#include "envs/toy/point_mass.h"

#include <catch2/catch.hpp>
#include <cmath>

#include "core/rng.h"
#include "tests/envs/env_checks.h"

namespace qwr::envs {
namespace {

TEST_CASE("PointMass integrates semi-implicit Euler with damping and pays -|p|") {
  PointMass env;
  CHECK(env.spec().obs_shape == std::vector<int>{4});
  CHECK(env.spec().action.size() == 2);
  CHECK(env.spec().time_limit == 50);
  const auto obs = env.Reset(/*seed=*/3);
  const double x = obs[0], y = obs[1];
  CHECK(obs[2] == 0.0);
  CHECK(obs[3] == 0.0);
  const std::array<double, 2> action = {0.5, -1.0};
  const StepResult r = env.Step(action);
  // v' = 0.95 v + 0.2 a; p' = p + 0.1 v'
  const double vx = 0.2 * 0.5, vy = 0.2 * -1.0;
  CHECK(r.obs[2] == Approx(vx));
  CHECK(r.obs[3] == Approx(vy));
  CHECK(r.obs[0] == Approx(x + 0.1 * vx));
  CHECK(r.obs[1] == Approx(y + 0.1 * vy));
  CHECK(r.reward == Approx(-std::hypot(x + 0.1 * vx, y + 0.1 * vy)));
  CHECK_FALSE(r.terminated);
}

TEST_CASE("PointMass starts uniformly in the square at rest") {
  PointMass env;
  double sum_x = 0.0;
  const int n = 2000;
  for (int seed = 0; seed < n; ++seed) {
    const auto obs = env.Reset(seed);
    REQUIRE(std::abs(obs[0]) <= 1.0);
    REQUIRE(std::abs(obs[1]) <= 1.0);
    sum_x += obs[0];
  }
  // U(-1, 1): mean 0, standard deviation 1 / sqrt(3)
  CHECK(std::abs(sum_x / n) < 5 / std::sqrt(3.0 * n));
}

// The return of `policy` over one episode from the reset of `seed`.
template <typename Policy>
double Rollout(PointMass& env, uint64_t seed, Policy policy) {
  env.Reset(seed);
  double total = 0.0;
  for (;;) {
    const auto action = policy(env.state());
    const StepResult r = env.Step(action);
    total += r.reward;
    if (r.terminated || r.truncated) return total;
  }
}

TEST_CASE("PointMass controller return equals its rollout and beats idle and random play") {
  PointMass env;
  core::Rng rng(/*seed=*/5);
  double controller = 0.0, idle = 0.0, random = 0.0;
  const int episodes = 50;
  for (int e = 0; e < episodes; ++e) {
    env.Reset(e);
    const PointMass::State start = env.state();
    const double reference = PointMass::ControllerReturn(start);
    const double rolled = Rollout(env, e, PointMass::ControllerAction);
    CHECK(rolled == reference);
    controller += rolled;
    idle += Rollout(env, e, [](const PointMass::State&) { return std::array<double, 2>{}; });
    random += Rollout(env, e, [&rng](const PointMass::State&) {
      return std::array<double, 2>{rng.Uniform(-1, 1), rng.Uniform(-1, 1)};
    });
    // standing still costs 50 |p0| at least to first order; the controller far less
    CHECK(reference > -50.0 * std::hypot(start[0], start[1]) * 0.5);
  }
  CHECK(controller > 0.3 * idle);  // returns are negative: at most 30% of the idle cost
  CHECK(controller > random);
}

TEST_CASE("PointMass controller is a local optimum among saturated PD laws") {
  // perturbing either gain by 30% does not improve the mean return over 40 starts
  auto mean_return = [](double kp, double kd) {
    PointMass env;
    double total = 0.0;
    for (int e = 0; e < 40; ++e) {
      env.Reset(e);
      PointMass::State s = env.state();
      for (int t = 0; t < PointMass::kHorizon; ++t) {
        std::array<double, 2> a{};
        for (int axis = 0; axis < 2; ++axis) {
          a[axis] = std::clamp(-kp * s[axis] - kd * s[2 + axis], -1.0, 1.0);
        }
        total += PointMass::Integrate(s, a);
      }
    }
    return total / 40;
  };
  const double base = mean_return(PointMass::kGainP, PointMass::kGainD);
  for (double fp : {0.7, 1.0, 1.3}) {
    for (double fd : {0.7, 1.0, 1.3}) {
      CHECK(mean_return(fp * PointMass::kGainP, fd * PointMass::kGainD) <= base + 0.05);
    }
  }
}

TEST_CASE("PointMass truncates after 50 steps") {
  PointMass env;
  testing::CheckTruncation(env, /*seed=*/1, [](Env& e) {
    const auto a = PointMass::ControllerAction(static_cast<PointMass&>(e).state());
    return std::vector<double>(a.begin(), a.end());
  });
}

}  // namespace
}  // namespace qwr::envs
