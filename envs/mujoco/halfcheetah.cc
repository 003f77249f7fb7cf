#include "envs/mujoco/halfcheetah.h"

#include <algorithm>

namespace qwr::envs {

HalfCheetah::HalfCheetah()
    : MujocoEnv(
          EnvSpec{"HalfCheetah",
                  "mujoco",
                  {17},
                  core::ActionSpace::Box(std::vector<double>(6, -1.0), std::vector<double>(6, 1.0)),
                  /*time_limit=*/1000},
          MujocoConfig{"half_cheetah.xml", /*frame_skip=*/5, kResetNoiseScale,
                       ResetNoise::kUniformPosNormalVel, /*rne_post_constraint=*/false}) {}

std::pair<double, bool> HalfCheetah::StepImpl(std::span<const double> action) {
  const double x_before = data_->qpos[0];
  Simulate(action);
  const double x_after = data_->qpos[0];
  const double forward_reward = kForwardRewardWeight * (x_after - x_before) / dt();
  const double ctrl_cost = kCtrlCostWeight * SquaredNorm(action);
  WriteObs();
  return {forward_reward - ctrl_cost, false};
}

void HalfCheetah::WriteObs() {
  double* out = obs_.data();
  out = std::copy(data_->qpos + 1, data_->qpos + model_->nq, out);
  std::copy(data_->qvel, data_->qvel + model_->nv, out);
}

}  // namespace qwr::envs
