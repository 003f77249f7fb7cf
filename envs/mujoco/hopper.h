// envs/mujoco/hopper.h
//
// Hopper (Gym v4 semantics; models/hopper.xml).
//   observation (11): qpos[1:6] (z, torso angle, thigh, leg, foot angles), clip(qvel, -10, 10) (6)
//   action (3): thigh, leg, foot motors in [-1, 1], gear 200
//   reward: dx/dt + 1 (healthy) - 1e-3 * |a|^2, x = qpos[0], dt = 0.008 (4 x 0.002 s, RK4)
//   terminates: unless z > 0.7, -0.2 < angle < 0.2 and every entry of [qpos, qvel][2:] lies in
//               (-100, 100); the healthy reward is still paid on the terminal step (v4 quirk)
//   truncates: 1000 steps
//   reset: qpos = qpos0 + U(-5e-3, 5e-3), qvel = U(-5e-3, 5e-3)
//   differs from v2: none in the maths (v2 also pays the alive bonus on the terminal step); v2
//   under mujoco-py <= 2.1.0 used the approximate capsule inertia (15.27 kg, here 15.82 kg)
#ifndef QWR_ENVS_MUJOCO_HOPPER_H_
#define QWR_ENVS_MUJOCO_HOPPER_H_

#include "envs/mujoco/mujoco_env.h"

namespace qwr::envs {

// The Hopper-v4 one-legged hopping task.
class Hopper : public MujocoEnv {
 public:
  explicit Hopper(MujocoOptions options = kDefaultOptions);
  // the spec of an instance with `options`, without loading the model
  static EnvSpec Spec(const MujocoOptions& options);

  // Gym's is_healthy on the current simulator state.
  bool IsHealthy() const;

  static constexpr double kForwardRewardWeight = 1.0;
  static constexpr double kCtrlCostWeight = 1e-3;
  static constexpr double kHealthyReward = 1.0;
  static constexpr double kHealthyStateMin = -100.0, kHealthyStateMax = 100.0;
  static constexpr double kHealthyZMin = 0.7;  // no upper bound
  static constexpr double kHealthyAngleMin = -0.2, kHealthyAngleMax = 0.2;
  static constexpr double kResetNoiseScale = 5e-3;
  // the registry\'s options: Gym\'s reset noise and the 1000-step time limit
  static constexpr MujocoOptions kDefaultOptions{kResetNoiseScale, 1000};
  static constexpr double kVelocityClip = 10.0;

 protected:
  std::pair<double, bool> StepImpl(std::span<const double> action) override;
  void WriteObs() override;
};

}  // namespace qwr::envs

#endif  // QWR_ENVS_MUJOCO_HOPPER_H_
