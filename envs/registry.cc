#include "envs/registry.h"

#include "core/strings.h"
#include "envs/minatar/asterix.h"
#include "envs/minatar/breakout.h"
#include "envs/minatar/freeway.h"
#include "envs/minatar/seaquest.h"
#include "envs/minatar/space_invaders.h"
#include "envs/mujoco/halfcheetah.h"
#include "envs/mujoco/hopper.h"
#include "envs/mujoco/humanoid.h"
#include "envs/mujoco/walker2d.h"
#include "envs/toy/chain.h"
#include "envs/toy/point_mass.h"

namespace qwr::envs {

std::vector<std::string> EnvNames() {
  return {"HalfCheetah", "Hopper",  "Walker2d",      "Humanoid",        "Breakout",  "Freeway",
          "Seaquest",    "Asterix", "SpaceInvaders", "ChainContinuous", "ChainGrid", "PointMass"};
}

std::unique_ptr<Env> MakeEnv(std::string_view name) {
  // one line per environment, in the order of EnvNames()
  if (name == "HalfCheetah") return std::make_unique<HalfCheetah>();
  if (name == "Hopper") return std::make_unique<Hopper>();
  if (name == "Walker2d") return std::make_unique<Walker2d>();
  if (name == "Humanoid") return std::make_unique<Humanoid>();
  if (name == "Breakout") return std::make_unique<Breakout>();
  if (name == "Freeway") return std::make_unique<Freeway>();
  if (name == "Seaquest") return std::make_unique<Seaquest>();
  if (name == "Asterix") return std::make_unique<Asterix>();
  if (name == "SpaceInvaders") return std::make_unique<SpaceInvaders>();
  if (name == "ChainContinuous") return std::make_unique<ChainContinuous>();
  if (name == "ChainGrid") return std::make_unique<ChainGrid>();
  if (name == "PointMass") return std::make_unique<PointMass>();
  core::ThrowUnknown("environment", name, EnvNames());
}

}  // namespace qwr::envs
