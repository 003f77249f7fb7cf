#include "envs/mujoco/mujoco_env.h"

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <utility>

#include "core/data.h"
#include "core/error.h"
#include "core/serialize.h"

namespace qwr::envs {

core::ParamSpec<MujocoOptions> MujocoOptionsSpec(const std::string& env, MujocoOptions defaults) {
  using S = MujocoOptions;
  core::ParamSpec<S> spec(env, defaults);
  spec.Double("reset_noise_scale", &S::reset_noise_scale, 0.0, 1.0,
              "scale s of the reset noise on qpos0 and the zero qvel (Gym's reset_noise_scale)")
      .OmitDefault()
      .Int("time_limit", &S::time_limit, 1, 1000000,
           "steps until an episode is truncated (a time-limit end, not a terminal)")
      .OmitDefault();
  return spec;
}

std::string FindModelFile(std::string_view file) {
  return core::FindData("models/" + std::string(file));
}

MujocoEnv::MujocoEnv(EnvSpec spec, MujocoConfig config)
    : Env(std::move(spec)), config_(std::move(config)) {
  const std::string path = FindModelFile(config_.model_file);
  char error[1000] = "";
  model_ = mj_loadXML(path.c_str(), nullptr, error, sizeof(error));
  if (model_ == nullptr) {
    throw core::RuntimeError("cannot load MuJoCo model " + path + ": " + error);
  }
  data_ = mj_makeData(model_);
  dt_ = model_->opt.timestep * config_.frame_skip;

  // the action space of the spec must be the model's actuator ctrlrange
  const core::ActionSpace& action = this->spec().action;
  bool agrees = action.size() == model_->nu;
  for (int i = 0; agrees && i < model_->nu; ++i) {
    agrees = model_->actuator_ctrllimited[i] &&
             model_->actuator_ctrlrange[2 * i] == action.low[i] &&
             model_->actuator_ctrlrange[2 * i + 1] == action.high[i];
  }
  if (!agrees) {
    mj_deleteData(data_);
    mj_deleteModel(model_);
    throw core::RuntimeError(path + ": actuators disagree with the action space " +
                             action.ToString() + " of " + this->spec().name);
  }
}

MujocoEnv::~MujocoEnv() {
  mj_deleteData(data_);
  mj_deleteModel(model_);
}

void MujocoEnv::Simulate(std::span<const double> action) {
  mju_copy(data_->ctrl, action.data(), model_->nu);
  for (int i = 0; i < config_.frame_skip; ++i) mj_step(model_, data_);
  // gym v4 (mujoco_env.py, _step_mujoco_simulation) calls this after the steps
  if (config_.rne_post_constraint) mj_rnePostConstraint(model_, data_);
}

double MujocoEnv::SimulateForward(std::span<const double> action) {
  const double x_before = data_->qpos[0];
  Simulate(action);
  return (data_->qpos[0] - x_before) / dt_;
}

void MujocoEnv::WritePlanarObs(double vel_clip) {
  double* out = std::copy(data_->qpos + 1, data_->qpos + model_->nq, obs_.data());
  for (int i = 0; i < model_->nv; ++i) *out++ = std::clamp(data_->qvel[i], -vel_clip, vel_clip);
}

void MujocoEnv::ResetImpl(uint64_t seed) {
  mj_resetData(model_, data_);
  // gym reset_model: qpos0 + noise (nq draws), then zero qvel + noise (nv draws)
  core::Rng rng(seed);
  const double s = config_.reset_noise_scale;
  for (int i = 0; i < model_->nq; ++i) data_->qpos[i] = model_->qpos0[i] + rng.Uniform(-s, s);
  for (int i = 0; i < model_->nv; ++i) {
    data_->qvel[i] =
        config_.reset_noise == ResetNoise::kUniform ? rng.Uniform(-s, s) : s * rng.Normal();
  }
  // gym set_state runs mj_forward (which leaves cfrc_ext unfilled)
  mj_forward(model_, data_);
  AfterReset();
  WriteObs();
}

namespace {

// The mjData arrays that make up the exact state, with their lengths, in the order SaveImpl
// writes them and LoadImpl reads them; `visit(pointer, count)` is called once for each.
template <typename Data, typename Visit>
void VisitStateArrays(const mjModel& m, Data& d, Visit&& visit) {
  visit(d.qpos, m.nq);
  visit(d.qvel, m.nv);
  visit(d.act, m.na);
  visit(d.qacc_warmstart, m.nv);
  visit(d.ctrl, m.nu);
  visit(d.qfrc_applied, m.nv);
  visit(d.xfrc_applied, 6 * m.nbody);
  visit(d.mocap_pos, 3 * m.nmocap);
  visit(d.mocap_quat, 4 * m.nmocap);
}

}  // namespace

void MujocoEnv::SaveImpl(core::Writer& out) const {
  out.Tag("mujoco");
  out.F64(data_->time);
  VisitStateArrays(
      *model_, *static_cast<const mjData*>(data_),
      [&out](const mjtNum* values, int n) { out.Array(std::span<const mjtNum>(values, n)); });
  SaveExtra(out);
}

void MujocoEnv::LoadImpl(core::Reader& in) {
  in.Tag("mujoco");
  mj_resetData(model_, data_);
  data_->time = in.F64();
  VisitStateArrays(*model_, *data_,
                   [&in](mjtNum* values, int n) { in.ArrayInto(std::span<mjtNum>(values, n)); });
  // make the derived quantities current without disturbing the solver's warm start
  std::vector<mjtNum> warmstart(data_->qacc_warmstart, data_->qacc_warmstart + model_->nv);
  mj_forward(model_, data_);
  mju_copy(data_->qacc_warmstart, warmstart.data(), model_->nv);
  LoadExtra(in);
}

double SquaredNorm(std::span<const double> v) {
  double sum = 0.0;
  for (double x : v) sum += x * x;
  return sum;
}

}  // namespace qwr::envs
