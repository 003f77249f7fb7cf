// envs/mujoco/halfcheetah.h
//
// HalfCheetah (Gym v4 semantics; models/half_cheetah.xml, 14 kg by settotalmass).
//   observation (17): qpos[1:9] (rootz, rooty, 6 joint angles), qvel (9); no clipping
//   action (6): bthigh, bshin, bfoot, fthigh, fshin, ffoot motors in [-1, 1],
//               gear 120, 90, 60, 120, 60, 30
//   reward: (x_after - x_before) / dt - 0.1 * |a|^2, x = qpos[0],
//           dt = 0.05 (5 x 0.01 s, Euler)
//   terminates: never
//   truncates: 1000 steps
//   reset: qpos = qpos0 + U(-0.1, 0.1), qvel = 0.1 * N(0, 1)
//   differs from v2: none in the maths; v2 under mujoco-py <= 2.1.0 used the approximate
//   capsule inertia (the total is rescaled to 14 kg either way, its distribution differs)
#ifndef QWR_ENVS_MUJOCO_HALFCHEETAH_H_
#define QWR_ENVS_MUJOCO_HALFCHEETAH_H_

#include "envs/mujoco/mujoco_env.h"

namespace qwr::envs {

// The HalfCheetah-v4 running task.
class HalfCheetah : public MujocoEnv {
 public:
  explicit HalfCheetah(MujocoOptions options = kDefaultOptions);
  // the spec of an instance with `options`, without loading the model
  static EnvSpec Spec(const MujocoOptions& options);

  static constexpr double kForwardRewardWeight = 1.0;
  static constexpr double kCtrlCostWeight = 0.1;
  static constexpr double kResetNoiseScale = 0.1;
  // the registry\'s options: Gym\'s reset noise and the 1000-step time limit
  static constexpr MujocoOptions kDefaultOptions{kResetNoiseScale, 1000};

 protected:
  std::pair<double, bool> StepImpl(std::span<const double> action) override;
  void WriteObs() override;
};

}  // namespace qwr::envs

#endif  // QWR_ENVS_MUJOCO_HALFCHEETAH_H_
