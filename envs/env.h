// The environment interface. Every environment is a native C++ class behind this interface;
// the registry (envs/registry.h) builds them by name.
//
// Episodes: Reset(seed) starts one (all randomness of the episode flows from `seed`), Step()
// advances it. Reaching the time limit sets `truncated` (never `terminated`): the state after a
// truncation is a real state whose value must be bootstrapped.
#ifndef QWR_ENVS_ENV_H_
#define QWR_ENVS_ENV_H_

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "core/serialize.h"
#include "core/spaces.h"

namespace qwr::envs {

struct EnvSpec {
  std::string name;            // registry name, e.g. "Hopper"
  std::string suite;           // "mujoco", "minatar" or "toy"
  std::vector<int> obs_shape;  // {11}, or {channels, rows, columns} for images
  core::ActionSpace action;
  int time_limit = 1000;  // steps until truncation
  core::Spaces spaces() const { return {obs_shape, action}; }
  bool operator==(const EnvSpec&) const = default;
};

struct StepResult {
  std::span<const double> obs;  // the observation after the step (valid until the next call)
  double reward = 0.0;
  bool terminated = false;  // a true terminal: the value after it is 0
  bool truncated = false;   // the time limit: the value after it is bootstrapped
};

class Env {
 public:
  virtual ~Env() = default;

  const EnvSpec& spec() const { return spec_; }

  // Starts an episode; returns the first observation.
  std::span<const double> Reset(uint64_t seed);
  // One step (a discrete action is one double holding the index). A continuous action may lie
  // outside the box: the loop passes the raw sample by default, as trax and xbpeng do, so every
  // env charges its costs on the action given and clamps what it applies (MuJoCo clamps ctrl
  // to ctrlrange). Stepping after the episode ended is a logic error.
  StepResult Step(std::span<const double> action);

  // Exact mid-episode state, so that a resumed run continues bit for bit.
  void SaveState(core::Writer& out) const;
  void LoadState(core::Reader& in);

  int elapsed_steps() const { return elapsed_; }
  std::span<const double> obs() const { return obs_; }

 protected:
  explicit Env(EnvSpec spec);

  // Implementations write the observation into obs_ (sized from the spec).
  virtual void ResetImpl(uint64_t seed) = 0;
  // Returns {reward, terminated}; truncation is handled here in the base.
  virtual std::pair<double, bool> StepImpl(std::span<const double> action) = 0;
  virtual void SaveImpl(core::Writer& out) const = 0;
  virtual void LoadImpl(core::Reader& in) = 0;

  std::vector<double> obs_;

 private:
  EnvSpec spec_;
  int elapsed_ = 0;
  bool done_ = true;
};

}  // namespace qwr::envs

#endif  // QWR_ENVS_ENV_H_
