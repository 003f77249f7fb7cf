#include "envs/mujoco/halfcheetah.h"

#include <limits>

namespace qwr::envs {

EnvSpec HalfCheetah::Spec(const MujocoOptions& options) {
  return EnvSpec{"HalfCheetah",
                 "mujoco",
                 {17},
                 core::ActionSpace::Box(std::vector<double>(6, -1.0), std::vector<double>(6, 1.0)),
                 options.time_limit};
}

HalfCheetah::HalfCheetah(MujocoOptions options)
    : MujocoEnv(Spec(options),
                MujocoConfig{"half_cheetah.xml", /*frame_skip=*/5, options.reset_noise_scale,
                             ResetNoise::kUniformPosNormalVel, /*rne_post_constraint=*/false}) {}

std::pair<double, bool> HalfCheetah::StepImpl(std::span<const double> action) {
  const double forward_reward = kForwardRewardWeight * SimulateForward(action);
  const double ctrl_cost = kCtrlCostWeight * SquaredNorm(action);
  WriteObs();
  return {forward_reward - ctrl_cost, false};
}

void HalfCheetah::WriteObs() { WritePlanarObs(std::numeric_limits<double>::infinity()); }

}  // namespace qwr::envs
