#include "envs/toy/point_mass.h"

#include <algorithm>
#include <cmath>

#include "core/rng.h"
#include "core/serialize.h"

namespace qwr::envs {

EnvSpec PointMass::Spec() {
  return EnvSpec{
      "PointMass", "toy", {4}, core::ActionSpace::Box({-1.0, -1.0}, {1.0, 1.0}), kHorizon};
}

PointMass::PointMass() : Env(Spec()) {}

double PointMass::Integrate(State& state, std::array<double, 2> action) {
  for (int axis = 0; axis < 2; ++axis) {
    const double force = std::clamp(action[axis], -1.0, 1.0);
    double& v = state[2 + axis];
    v = v * (1.0 - kDamping * kDt) + kAccel * force * kDt;
    state[axis] += v * kDt;
  }
  return -std::hypot(state[0], state[1]);
}

std::array<double, 2> PointMass::ControllerAction(const State& state) {
  std::array<double, 2> action{};
  for (int axis = 0; axis < 2; ++axis) {
    action[axis] = std::clamp(-kGainP * state[axis] - kGainD * state[2 + axis], -1.0, 1.0);
  }
  return action;
}

double PointMass::ControllerReturn(const State& start) {
  State state = start;
  double total = 0.0;
  for (int t = 0; t < kHorizon; ++t) total += Integrate(state, ControllerAction(state));
  return total;
}

void PointMass::ResetImpl(uint64_t seed) {
  core::Rng rng(seed);
  state_[0] = rng.Uniform(-1.0, 1.0);
  state_[1] = rng.Uniform(-1.0, 1.0);
  state_[2] = 0.0;
  state_[3] = 0.0;
  std::copy(state_.begin(), state_.end(), obs_.begin());
}

std::pair<double, bool> PointMass::StepImpl(std::span<const double> action) {
  const double reward = Integrate(state_, {action[0], action[1]});
  std::copy(state_.begin(), state_.end(), obs_.begin());
  return {reward, false};
}

void PointMass::SaveImpl(core::Writer& out) const { out.Array(std::span<const double>(state_)); }

void PointMass::LoadImpl(core::Reader& in) { in.ArrayInto(std::span<double>(state_)); }

}  // namespace qwr::envs
