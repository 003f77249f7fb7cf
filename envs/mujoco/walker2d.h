// envs/mujoco/walker2d.h
//
// Walker2d (Gym v4 semantics; models/walker2d.xml).
//   observation (17): qpos[1:9] (z, torso angle, 6 joint angles), clip(qvel, -10, 10) (9)
//   action (6): right thigh, leg, foot, left thigh, leg, foot motors in [-1, 1], gear 100
//   reward: dx/dt + 1 (healthy) - 1e-3 * |a|^2, x = qpos[0], dt = 0.008 (4 x 0.002 s, RK4)
//   terminates: unless 0.8 < z < 2.0 and -1 < angle < 1 (no state-range check); the healthy
//               reward is still paid on the terminal step (v4 quirk)
//   truncates: 1000 steps
//   reset: qpos = qpos0 + U(-5e-3, 5e-3), qvel = U(-5e-3, 5e-3)
//   differs from v2: none in the maths; v2 under mujoco-py <= 2.1.0 used the approximate
//   capsule inertia; the right foot has friction 0.9 and the left 1.9 (v5 makes both 1.9)
#ifndef QWR_ENVS_MUJOCO_WALKER2D_H_
#define QWR_ENVS_MUJOCO_WALKER2D_H_

#include "envs/mujoco/mujoco_env.h"

namespace qwr::envs {

// The Walker2d-v4 two-legged walking task.
class Walker2d : public MujocoEnv {
 public:
  explicit Walker2d(MujocoOptions options = kDefaultOptions);
  // the spec of an instance with `options`, without loading the model
  static EnvSpec Spec(const MujocoOptions& options);

  // Gym's is_healthy on the current simulator state.
  bool IsHealthy() const;

  static constexpr double kForwardRewardWeight = 1.0;
  static constexpr double kCtrlCostWeight = 1e-3;
  static constexpr double kHealthyReward = 1.0;
  static constexpr double kHealthyZMin = 0.8, kHealthyZMax = 2.0;
  static constexpr double kHealthyAngleMin = -1.0, kHealthyAngleMax = 1.0;
  static constexpr double kResetNoiseScale = 5e-3;
  // the registry\'s options: Gym\'s reset noise and the 1000-step time limit
  static constexpr MujocoOptions kDefaultOptions{kResetNoiseScale, 1000};
  static constexpr double kVelocityClip = 10.0;

 protected:
  std::pair<double, bool> StepImpl(std::span<const double> action) override;
  void WriteObs() override;
};

}  // namespace qwr::envs

#endif  // QWR_ENVS_MUJOCO_WALKER2D_H_
