#include "envs/mujoco/humanoid.h"

#include <algorithm>

#include "core/serialize.h"

namespace qwr::envs {

EnvSpec Humanoid::Spec(const MujocoOptions& options) {
  return EnvSpec{
      "Humanoid",
      "mujoco",
      {376},
      core::ActionSpace::Box(std::vector<double>(17, -0.4), std::vector<double>(17, 0.4)),
      options.time_limit};
}

Humanoid::Humanoid(MujocoOptions options)
    : MujocoEnv(Spec(options),
                MujocoConfig{"humanoid.xml", /*frame_skip=*/5, options.reset_noise_scale,
                             ResetNoise::kUniform, /*rne_post_constraint=*/true}) {
  for (int b = 0; b < model_->nbody; ++b) total_mass_ += model_->body_mass[b];
}

bool Humanoid::IsHealthy() const {
  const double z = data_->qpos[2];
  return kHealthyZMin < z && z < kHealthyZMax;
}

double Humanoid::MassCenterX() const {
  double sum = 0.0;
  for (int b = 0; b < model_->nbody; ++b) sum += model_->body_mass[b] * data_->xipos[3 * b];
  return sum / total_mass_;
}

std::pair<double, bool> Humanoid::StepImpl(std::span<const double> action) {
  const double x_before = com_x_;
  Simulate(action);
  com_x_ = MassCenterX();
  const double forward_reward = kForwardRewardWeight * (com_x_ - x_before) / dt();
  // gym v4 charges data.ctrl, which holds the action; healthy reward paid even when unhealthy
  const double ctrl_cost = kCtrlCostWeight * SquaredNorm({data_->ctrl, size_t(model_->nu)});
  WriteObs();
  return {forward_reward + kHealthyReward - ctrl_cost, !IsHealthy()};
}

void Humanoid::WriteObs() {
  const int nb = model_->nbody;
  double* out = obs_.data();
  out = std::copy(data_->qpos + 2, data_->qpos + model_->nq, out);
  out = std::copy(data_->qvel, data_->qvel + model_->nv, out);
  out = std::copy(data_->cinert, data_->cinert + 10 * nb, out);
  out = std::copy(data_->cvel, data_->cvel + 6 * nb, out);
  out = std::copy(data_->qfrc_actuator, data_->qfrc_actuator + model_->nv, out);
  std::copy(data_->cfrc_ext, data_->cfrc_ext + 6 * nb, out);
}

void Humanoid::AfterReset() { com_x_ = MassCenterX(); }

void Humanoid::SaveExtra(core::Writer& out) const { out.F64(com_x_); }

void Humanoid::LoadExtra(core::Reader& in) { com_x_ = in.F64(); }

}  // namespace qwr::envs
