// envs/mujoco/humanoid.h
//
// Humanoid (Gym v4 semantics; models/humanoid.xml).
//   observation (376): qpos[2:24] (22, without x, y), qvel (23), cinert (14 x 10),
//                      cvel (14 x 6), qfrc_actuator (23), cfrc_ext (14 x 6); no clipping
//   action (17): abdomen y, z, x, right hip x, z, y, knee, left hip x, z, y, knee, right
//                shoulder1, 2, elbow, left shoulder1, 2, elbow motors in [-0.4, 0.4]
//   reward: 5 (healthy) + 1.25 * dx_com/dt - 0.1 * |ctrl|^2, x_com = mass-weighted mean of
//           xipos (as left in mjData by the last mj_step), dt = 0.015 (5 x 0.003 s, RK4, PGS)
//   terminates: unless 1.0 < qpos[2] < 2.0; the healthy reward is still paid on the terminal
//               step (v4 quirk)
//   truncates: 1000 steps
//   reset: qpos = qpos0 + U(-1e-2, 1e-2) (quaternion not renormalized), qvel = U(-1e-2, 1e-2);
//          cfrc_ext is 0 in the first observation (mj_forward does not fill it)
//   differs from v2: v2 subtracts a contact cost min(5e-7 * |cfrc_ext|^2, 10), but under
//   mujoco-py 2.x cfrc_ext was never computed, so that cost and the 84 cfrc_ext observations were
//   0; here (v4) cfrc_ext is real (mj_rnePostConstraint after each step) and there is no contact
//   cost. v2 under mujoco-py <= 2.1.0 also used the approximate capsule inertia.
#ifndef QWR_ENVS_MUJOCO_HUMANOID_H_
#define QWR_ENVS_MUJOCO_HUMANOID_H_

#include "envs/mujoco/mujoco_env.h"

namespace qwr::envs {

// The Humanoid-v4 running task.
class Humanoid : public MujocoEnv {
 public:
  explicit Humanoid(MujocoOptions options = kDefaultOptions);
  // the spec of an instance with `options`, without loading the model
  static EnvSpec Spec(const MujocoOptions& options);

  // Gym's is_healthy on the current simulator state.
  bool IsHealthy() const;
  // Gym's mass_center(): x of the mass-weighted mean of data->xipos.
  double MassCenterX() const;

  static constexpr double kForwardRewardWeight = 1.25;
  static constexpr double kCtrlCostWeight = 0.1;
  static constexpr double kHealthyReward = 5.0;
  static constexpr double kHealthyZMin = 1.0, kHealthyZMax = 2.0;
  static constexpr double kResetNoiseScale = 1e-2;
  // the registry\'s options: Gym\'s reset noise and the 1000-step time limit
  static constexpr MujocoOptions kDefaultOptions{kResetNoiseScale, 1000};

 protected:
  std::pair<double, bool> StepImpl(std::span<const double> action) override;
  void WriteObs() override;
  void AfterReset() override;
  void SaveExtra(core::Writer& out) const override;
  void LoadExtra(core::Reader& in) override;

 private:
  double com_x_ = 0.0;  // MassCenterX() after the last reset or step (the next x_before)
  double total_mass_ = 0.0;
};

}  // namespace qwr::envs

#endif  // QWR_ENVS_MUJOCO_HUMANOID_H_
