#include "envs/mujoco/hopper.h"

#include <algorithm>

namespace qwr::envs {

EnvSpec Hopper::Spec(const MujocoOptions& options) {
  return EnvSpec{"Hopper",
                 "mujoco",
                 {11},
                 core::ActionSpace::Box(std::vector<double>(3, -1.0), std::vector<double>(3, 1.0)),
                 options.time_limit};
}

Hopper::Hopper(MujocoOptions options)
    : MujocoEnv(Spec(options), MujocoConfig{"hopper.xml", /*frame_skip=*/4,
                                            options.reset_noise_scale, ResetNoise::kUniform,
                                            /*rne_post_constraint=*/false}) {}

bool Hopper::IsHealthy() const {
  const double z = data_->qpos[1];
  const double angle = data_->qpos[2];
  // state_vector()[2:] = qpos[2:] followed by qvel; comparisons are false for NaN
  const auto in_range = [](double v) { return kHealthyStateMin < v && v < kHealthyStateMax; };
  const bool healthy_state = std::all_of(data_->qpos + 2, data_->qpos + model_->nq, in_range) &&
                             std::all_of(data_->qvel, data_->qvel + model_->nv, in_range);
  const bool healthy_z = kHealthyZMin < z;
  const bool healthy_angle = kHealthyAngleMin < angle && angle < kHealthyAngleMax;
  return healthy_state && healthy_z && healthy_angle;
}

std::pair<double, bool> Hopper::StepImpl(std::span<const double> action) {
  const double forward_reward = kForwardRewardWeight * SimulateForward(action);
  // gym v4: healthy_reward = float(is_healthy or terminate_when_unhealthy) * 1.0, always paid
  const double ctrl_cost = kCtrlCostWeight * SquaredNorm(action);
  WriteObs();
  return {forward_reward + kHealthyReward - ctrl_cost, !IsHealthy()};
}

void Hopper::WriteObs() { WritePlanarObs(kVelocityClip); }

}  // namespace qwr::envs
