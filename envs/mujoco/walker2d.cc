#include "envs/mujoco/walker2d.h"

#include <algorithm>

namespace qwr::envs {

EnvSpec Walker2d::Spec(const MujocoOptions& options) {
  return EnvSpec{"Walker2d",
                 "mujoco",
                 {17},
                 core::ActionSpace::Box(std::vector<double>(6, -1.0), std::vector<double>(6, 1.0)),
                 options.time_limit};
}

Walker2d::Walker2d(MujocoOptions options)
    : MujocoEnv(Spec(options), MujocoConfig{"walker2d.xml", /*frame_skip=*/4,
                                            options.reset_noise_scale, ResetNoise::kUniform,
                                            /*rne_post_constraint=*/false}) {}

bool Walker2d::IsHealthy() const {
  const double z = data_->qpos[1];
  const double angle = data_->qpos[2];
  const bool healthy_z = kHealthyZMin < z && z < kHealthyZMax;
  const bool healthy_angle = kHealthyAngleMin < angle && angle < kHealthyAngleMax;
  return healthy_z && healthy_angle;
}

std::pair<double, bool> Walker2d::StepImpl(std::span<const double> action) {
  const double forward_reward = kForwardRewardWeight * SimulateForward(action);
  // gym v4: healthy_reward = float(is_healthy or terminate_when_unhealthy) * 1.0, always paid
  const double ctrl_cost = kCtrlCostWeight * SquaredNorm(action);
  WriteObs();
  return {forward_reward + kHealthyReward - ctrl_cost, !IsHealthy()};
}

void Walker2d::WriteObs() { WritePlanarObs(kVelocityClip); }

}  // namespace qwr::envs
