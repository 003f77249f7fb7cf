// The base of the MuJoCo locomotion environments (Gym v4 semantics): model loading, frame skip,
// seeded reset noise and exact mid-episode save/load of the simulator state.
//
// Models are MJCF files found at run time in the data folder's models/ (core/data.h:
// $QWR_DATA_DIR, else share/qwr beside the binary).
#ifndef QWR_ENVS_MUJOCO_MUJOCO_ENV_H_
#define QWR_ENVS_MUJOCO_MUJOCO_ENV_H_

#include <mujoco/mujoco.h>

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/params.h"
#include "core/rng.h"
#include "envs/env.h"

namespace qwr::envs {

// How a MujocoEnv perturbs qpos0 / zero qvel at reset (Gym's reset_noise_scale).
enum class ResetNoise {
  kUniform,             // qpos += U(-s, s), qvel += U(-s, s)   (Hopper, Walker2d, Humanoid)
  kUniformPosNormalVel  // qpos += U(-s, s), qvel += s * N(0, 1) (HalfCheetah)
};

// What a concrete environment tells the base.
struct MujocoConfig {
  std::string model_file;  // file name inside the models directory, e.g. "hopper.xml"
  int frame_skip = 1;      // mj_step calls per env step
  double reset_noise_scale = 0.0;
  ResetNoise reset_noise = ResetNoise::kUniform;
  bool rne_post_constraint = false;  // fill cacc / cfrc_int / cfrc_ext after each step
};

// The options a MuJoCo environment is built with (`--env-set`, a sweep entry's env_overrides);
// each environment's defaults are its kDefaultOptions (Gym v4's values).
struct MujocoOptions {
  double reset_noise_scale = 0.0;  // s of the reset noise (ResetNoise)
  int time_limit = 1000;           // steps until truncation
};

// The declared options of the MuJoCo environment `env` whose defaults are `defaults`.
core::ParamSpec<MujocoOptions> MujocoOptionsSpec(const std::string& env, MujocoOptions defaults);

// models/`file` in the data folder (core::FindData); RuntimeError naming every path tried when
// none exists.
std::string FindModelFile(std::string_view file);

class MujocoEnv : public Env {
 public:
  ~MujocoEnv() override;
  MujocoEnv(const MujocoEnv&) = delete;
  MujocoEnv& operator=(const MujocoEnv&) = delete;

  // The compiled model (for tests and benchmarks).
  const mjModel* model() const { return model_; }
  // The simulator data; tests may set a state here (then call mj_forward).
  mjData* data() { return data_; }
  const mjData* data() const { return data_; }
  // mj_step calls per env step.
  int frame_skip() const { return config_.frame_skip; }
  // Seconds per env step: timestep x frame_skip.
  double dt() const { return dt_; }

 protected:
  // Loads the model; RuntimeError if it is missing, fails to compile, or its actuators disagree
  // with the action space of `spec`.
  MujocoEnv(EnvSpec spec, MujocoConfig config);

  // Writes the observation of the current simulator state into obs_.
  virtual void WriteObs() = 0;
  // Called after the reset state is set and mj_forward has run (e.g. to record the first x).
  virtual void AfterReset() {}
  // The environment's own state beyond the simulator's (e.g. the previous centre of mass).
  virtual void SaveExtra(core::Writer& out) const {}
  virtual void LoadExtra(core::Reader& in) {}

  // data->ctrl = action, then frame_skip x mj_step (and mj_rnePostConstraint if configured).
  void Simulate(std::span<const double> action);
  // Simulate(action); returns the root's x velocity over the step, (x_after - x_before) / dt
  // with x = qpos[0] (the planar walkers' forward reward before its weight).
  double SimulateForward(std::span<const double> action);
  // The planar walkers' observation: qpos[1:] then qvel clipped to ±vel_clip (infinity: none).
  void WritePlanarObs(double vel_clip);

  void ResetImpl(uint64_t seed) final;
  void SaveImpl(core::Writer& out) const final;
  void LoadImpl(core::Reader& in) final;

  mjModel* model_ = nullptr;
  mjData* data_ = nullptr;

 private:
  MujocoConfig config_;
  double dt_ = 0.0;
};

// Sum of squares of `v`.
double SquaredNorm(std::span<const double> v);

}  // namespace qwr::envs

#endif  // QWR_ENVS_MUJOCO_MUJOCO_ENV_H_
