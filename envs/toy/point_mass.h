// PointMass: a cheap deterministic continuous-control task (spec section 11 of minatar.md,
// design 3, with a continuous force instead of five discrete actions).
//   observation {4}: x, y, vx, vy
//   action Box(2, [-1, 1]): force along x and y (clipped to the box)
//   dynamics: semi-implicit Euler, dt = 0.1, acceleration 2 * force, damping 0.5:
//     v' = v (1 - 0.5 dt) + 2 a dt,  p' = p + v' dt
//   reward: -||p'|| per step (the goal is the origin)
//   start: p ~ U(-1, 1)^2 from the reset seed, v = 0
//   terminates: never; truncates: 50 steps
// Reference controller: the saturated PD law a = clip(-15 p - 4 v, -1, 1) per axis is nearly
// time-optimal (it is within about 1% of the best gains on a grid search over PD laws);
// ControllerReturn gives its return from a start, with the environment's own arithmetic.
#ifndef QWR_ENVS_TOY_POINT_MASS_H_
#define QWR_ENVS_TOY_POINT_MASS_H_

#include <array>
#include <cstdint>
#include <span>
#include <utility>

#include "envs/env.h"

namespace qwr::envs {

class PointMass : public Env {
 public:
  static constexpr double kDt = 0.1;
  static constexpr double kAccel = 2.0;
  static constexpr double kDamping = 0.5;
  static constexpr int kHorizon = 50;
  static constexpr double kGainP = 15.0;
  static constexpr double kGainD = 4.0;

  using State = std::array<double, 4>;  // x, y, vx, vy

  PointMass();
  static EnvSpec Spec();

  // One step of the dynamics from `state` with force `action` (clipped); returns the reward.
  static double Integrate(State& state, std::array<double, 2> action);
  // The reference controller's action for `state`.
  static std::array<double, 2> ControllerAction(const State& state);
  // The reference controller's undiscounted return over the full horizon from `start`.
  static double ControllerReturn(const State& start);

  State& state() { return state_; }
  const State& state() const { return state_; }

 private:
  void ResetImpl(uint64_t seed) override;
  std::pair<double, bool> StepImpl(std::span<const double> action) override;
  void SaveImpl(core::Writer& out) const override;
  void LoadImpl(core::Reader& in) override;

  State state_{};
};

}  // namespace qwr::envs

#endif  // QWR_ENVS_TOY_POINT_MASS_H_
