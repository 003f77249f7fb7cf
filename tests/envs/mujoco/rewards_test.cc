// Rewards, observations and termination of the MuJoCo envs recomputed from the simulator state
// with the formulas of the spec comments on top of envs/mujoco/*.h, independently of the env code.
#include <mujoco/mujoco.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <vector>

#include "core/rng.h"
#include "envs/mujoco/halfcheetah.h"
#include "envs/mujoco/hopper.h"
#include "envs/mujoco/humanoid.h"
#include "envs/mujoco/walker2d.h"

namespace qwr::envs {
namespace {

std::vector<double> RandomAction(const Env& env, core::Rng& rng) {
  const core::ActionSpace& space = env.spec().action;
  std::vector<double> action(space.size());
  for (size_t i = 0; i < action.size(); ++i) action[i] = rng.Uniform(space.low[i], space.high[i]);
  return action;
}

double SumSquares(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x * x;
  return s;
}

double Clip10(double v) { return std::min(10.0, std::max(-10.0, v)); }

// runs `steps` random steps (resetting at episode ends) and calls check(before_x, action, result)
template <typename E, typename XFn, typename CheckFn>
void RunAndCheck(E& env, int steps, XFn x_of, CheckFn check) {
  core::Rng rng(/*seed=*/11);
  uint64_t seed = 100;
  env.Reset(seed);
  for (int t = 0; t < steps; ++t) {
    const double x_before = x_of(env);
    const std::vector<double> action = RandomAction(env, rng);
    const StepResult result = env.Step(action);
    check(x_before, action, result);
    if (result.terminated || result.truncated) env.Reset(++seed);
  }
}

TEST_CASE("HalfCheetah's reward is dx/dt - 0.1 |a|^2 and its obs is qpos[1:], qvel") {
  HalfCheetah env;
  const double dt = 0.05;
  RunAndCheck(
      env, /*steps=*/300, [](HalfCheetah& e) { return e.data()->qpos[0]; },
      [&](double x_before, const std::vector<double>& a, const StepResult& r) {
        const mjData* d = env.data();
        CHECK(r.reward ==
              Approx((d->qpos[0] - x_before) / dt - 0.1 * SumSquares(a)).epsilon(1e-12));
        CHECK_FALSE(r.terminated);
        REQUIRE(r.obs.size() == 17);
        for (int i = 0; i < 8; ++i) CHECK(r.obs[i] == d->qpos[i + 1]);
        for (int i = 0; i < 9; ++i) CHECK(r.obs[8 + i] == d->qvel[i]);
      });
}

TEST_CASE("Hopper's reward is dx/dt + 1 - 1e-3 |a|^2, paid also on the terminal step") {
  Hopper env;
  const double dt = 0.008;
  int terminals = 0;
  RunAndCheck(
      env, /*steps=*/300, [](Hopper& e) { return e.data()->qpos[0]; },
      [&](double x_before, const std::vector<double>& a, const StepResult& r) {
        const mjData* d = env.data();
        CHECK(r.reward ==
              Approx((d->qpos[0] - x_before) / dt + 1.0 - 1e-3 * SumSquares(a)).epsilon(1e-12));
        bool healthy = d->qpos[1] > 0.7 && d->qpos[2] > -0.2 && d->qpos[2] < 0.2;
        for (int i = 2; i < 6; ++i) healthy = healthy && std::abs(d->qpos[i]) < 100;
        for (int i = 0; i < 6; ++i) healthy = healthy && std::abs(d->qvel[i]) < 100;
        CHECK(r.terminated == !healthy);
        terminals += r.terminated;
        REQUIRE(r.obs.size() == 11);
        for (int i = 0; i < 5; ++i) CHECK(r.obs[i] == d->qpos[i + 1]);
        for (int i = 0; i < 6; ++i) CHECK(r.obs[5 + i] == Clip10(d->qvel[i]));
      });
  CHECK(terminals > 0);  // random actions do make it fall
}

TEST_CASE("Walker2d's reward is dx/dt + 1 - 1e-3 |a|^2, paid also on the terminal step") {
  Walker2d env;
  const double dt = 0.008;
  int terminals = 0;
  RunAndCheck(
      env, /*steps=*/300, [](Walker2d& e) { return e.data()->qpos[0]; },
      [&](double x_before, const std::vector<double>& a, const StepResult& r) {
        const mjData* d = env.data();
        CHECK(r.reward ==
              Approx((d->qpos[0] - x_before) / dt + 1.0 - 1e-3 * SumSquares(a)).epsilon(1e-12));
        const bool healthy =
            d->qpos[1] > 0.8 && d->qpos[1] < 2.0 && d->qpos[2] > -1.0 && d->qpos[2] < 1.0;
        CHECK(r.terminated == !healthy);
        terminals += r.terminated;
        REQUIRE(r.obs.size() == 17);
        for (int i = 0; i < 8; ++i) CHECK(r.obs[i] == d->qpos[i + 1]);
        for (int i = 0; i < 9; ++i) CHECK(r.obs[8 + i] == Clip10(d->qvel[i]));
      });
  CHECK(terminals > 0);
}

// x of the mass-weighted mean of the body inertial frames
double ComX(const mjModel* m, const mjData* d) {
  double mass = 0, moment = 0;
  for (int b = 0; b < m->nbody; ++b) {
    mass += m->body_mass[b];
    moment += m->body_mass[b] * d->xipos[3 * b];
  }
  return moment / mass;
}

TEST_CASE("Humanoid's reward is 5 + 1.25 dx_com/dt - 0.1 |ctrl|^2 with no contact cost") {
  Humanoid env;
  const double dt = 0.015;
  int terminals = 0;
  bool saw_contact_force = false;
  RunAndCheck(
      env, /*steps=*/200, [](Humanoid& e) { return ComX(e.model(), e.data()); },
      [&](double x_before, const std::vector<double>& a, const StepResult& r) {
        const mjModel* m = env.model();
        const mjData* d = env.data();
        CHECK(
            r.reward ==
            Approx(5.0 + 1.25 * (ComX(m, d) - x_before) / dt - 0.1 * SumSquares(a)).epsilon(1e-12));
        CHECK(r.terminated == !(d->qpos[2] > 1.0 && d->qpos[2] < 2.0));
        terminals += r.terminated;
        REQUIRE(r.obs.size() == 376);
        // qpos[2:] 22, qvel 23, cinert 140, cvel 84, qfrc_actuator 23, cfrc_ext 84
        std::vector<double> expected;
        const auto append = [&expected](const mjtNum* values, int n) {
          for (int i = 0; i < n; ++i) expected.push_back(values[i]);
        };
        append(d->qpos + 2, 22);
        append(d->qvel, 23);
        append(d->cinert, 140);
        append(d->cvel, 84);
        append(d->qfrc_actuator, 23);
        append(d->cfrc_ext, 84);
        REQUIRE(expected.size() == 376);
        for (int i = 0; i < 376; ++i) CHECK(r.obs[i] == expected[i]);
        for (int i = 292; i < 376; ++i) saw_contact_force = saw_contact_force || r.obs[i] != 0.0;
      });
  CHECK(terminals > 0);
  CHECK(saw_contact_force);  // cfrc_ext is filled by mj_rnePostConstraint after the step
}

// sets qpos[index] (after a reset) and returns IsHealthy()
template <typename E>
bool HealthyWithQpos(E& env, int index, double value) {
  env.Reset(/*seed=*/1);
  env.data()->qpos[index] = value;
  return env.IsHealthy();
}

template <typename E>
bool HealthyWithQvel(E& env, int index, double value) {
  env.Reset(/*seed=*/1);
  env.data()->qvel[index] = value;
  return env.IsHealthy();
}

constexpr double kEps = 1e-9;

TEST_CASE("Hopper is healthy exactly for z > 0.7, |angle| < 0.2 and |state[2:]| < 100") {
  Hopper env;
  CHECK(HealthyWithQpos(env, 1, 0.7 + kEps));
  CHECK_FALSE(HealthyWithQpos(env, 1, 0.7));
  CHECK_FALSE(HealthyWithQpos(env, 1, 0.7 - kEps));
  CHECK(HealthyWithQpos(env, 1, 150.0));  // z has no upper bound and is not in state[2:]
  CHECK(HealthyWithQpos(env, 2, 0.2 - kEps));
  CHECK_FALSE(HealthyWithQpos(env, 2, 0.2 + kEps));
  CHECK(HealthyWithQpos(env, 2, -0.2 + kEps));
  CHECK_FALSE(HealthyWithQpos(env, 2, -0.2 - kEps));
  CHECK(HealthyWithQpos(env, 0, 1000.0));  // x is not in state[2:]
  CHECK(HealthyWithQpos(env, 4, 100.0 - kEps));
  CHECK_FALSE(HealthyWithQpos(env, 4, 100.0 + kEps));
  CHECK(HealthyWithQvel(env, 0, -100.0 + kEps));  // qvel[0] is in state[2:]
  CHECK_FALSE(HealthyWithQvel(env, 0, -100.0 - kEps));
  CHECK_FALSE(HealthyWithQvel(env, 5, 100.0 + kEps));
}

TEST_CASE("Walker2d is healthy exactly for 0.8 < z < 2 and -1 < angle < 1") {
  Walker2d env;
  CHECK(HealthyWithQpos(env, 1, 0.8 + kEps));
  CHECK_FALSE(HealthyWithQpos(env, 1, 0.8 - kEps));
  CHECK(HealthyWithQpos(env, 1, 2.0 - kEps));
  CHECK_FALSE(HealthyWithQpos(env, 1, 2.0 + kEps));
  CHECK(HealthyWithQpos(env, 2, 1.0 - kEps));
  CHECK_FALSE(HealthyWithQpos(env, 2, 1.0 + kEps));
  CHECK(HealthyWithQpos(env, 2, -1.0 + kEps));
  CHECK_FALSE(HealthyWithQpos(env, 2, -1.0 - kEps));
  CHECK(HealthyWithQvel(env, 3, 1000.0));  // no state-range check
}

TEST_CASE("Humanoid is healthy exactly for 1 < z < 2") {
  Humanoid env;
  CHECK(HealthyWithQpos(env, 2, 1.0 + kEps));
  CHECK_FALSE(HealthyWithQpos(env, 2, 1.0 - kEps));
  CHECK(HealthyWithQpos(env, 2, 2.0 - kEps));
  CHECK_FALSE(HealthyWithQpos(env, 2, 2.0 + kEps));
}

// sets a resting state with qpos[index] = value, steps once with zero action
template <typename E>
StepResult StepFrom(E& env, int index, double value) {
  env.Reset(/*seed=*/1);
  mjData* d = env.data();
  mju_copy(d->qpos, env.model()->qpos0, env.model()->nq);
  mju_zero(d->qvel, env.model()->nv);
  d->qpos[index] = value;
  mj_forward(env.model(), d);
  return env.Step(std::vector<double>(env.spec().action.size(), 0.0));
}

TEST_CASE("A step ending outside the healthy range terminates and still pays the healthy reward") {
  SECTION("Hopper") {
    Hopper env;
    CHECK_FALSE(StepFrom(env, /*index=*/2, 0.15).terminated);
    const double x_before = env.model()->qpos0[0];
    StepResult r = StepFrom(env, /*index=*/2, 0.25);
    CHECK(r.terminated);
    CHECK_FALSE(r.truncated);
    CHECK(r.reward == Approx((env.data()->qpos[0] - x_before) / 0.008 + 1.0).epsilon(1e-12));
    CHECK(StepFrom(env, /*index=*/1, 0.5).terminated);
  }
  SECTION("Walker2d") {
    Walker2d env;
    CHECK_FALSE(StepFrom(env, /*index=*/2, 0.9).terminated);
    const double x_before = env.model()->qpos0[0];
    StepResult r = StepFrom(env, /*index=*/2, 1.1);
    CHECK(r.terminated);
    CHECK(r.reward == Approx((env.data()->qpos[0] - x_before) / 0.008 + 1.0).epsilon(1e-12));
    CHECK(StepFrom(env, /*index=*/1, 2.3).terminated);
  }
  SECTION("Humanoid") {
    Humanoid env;
    CHECK_FALSE(StepFrom(env, /*index=*/2, 1.4).terminated);
    CHECK(StepFrom(env, /*index=*/2, 0.9).terminated);
    CHECK(StepFrom(env, /*index=*/2, 2.1).terminated);
  }
}

TEST_CASE("Reset noise follows gym: HalfCheetah uniform 0.1 on qpos, others within their scale") {
  // HalfCheetah: |qpos - qpos0| < 0.1 and the qvel noise is Gaussian (some |v| > 0.1 over seeds)
  HalfCheetah cheetah;
  bool gaussian_tail = false;
  for (uint64_t seed = 0; seed < 20; ++seed) {
    cheetah.Reset(seed);
    for (int i = 0; i < 9; ++i) {
      CHECK(std::abs(cheetah.data()->qpos[i] - cheetah.model()->qpos0[i]) < 0.1);
      gaussian_tail = gaussian_tail || std::abs(cheetah.data()->qvel[i]) > 0.1;
    }
  }
  CHECK(gaussian_tail);
  Hopper hopper;
  hopper.Reset(/*seed=*/3);
  for (int i = 0; i < 6; ++i) {
    CHECK(std::abs(hopper.data()->qpos[i] - hopper.model()->qpos0[i]) < 5e-3);
    CHECK(std::abs(hopper.data()->qvel[i]) < 5e-3);
  }
  CHECK(hopper.model()->qpos0[1] == 1.25);  // rootz ref: qpos[1] is the torso height
  Humanoid humanoid;
  humanoid.Reset(/*seed=*/3);
  const double qpos0[7] = {0, 0, 1.4, 1, 0, 0, 0};
  for (int i = 0; i < 7; ++i) CHECK(humanoid.model()->qpos0[i] == qpos0[i]);
  for (int i = 0; i < 24; ++i) {
    CHECK(std::abs(humanoid.data()->qpos[i] - humanoid.model()->qpos0[i]) < 1e-2);
  }
  // cfrc_ext is not filled by the mj_forward of the reset
  for (int i = 292; i < 376; ++i) CHECK(humanoid.obs()[i] == 0.0);
}

}  // namespace
}  // namespace qwr::envs
