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

namespace {

struct Entry {
  const char* name;
  std::unique_ptr<Env> (*make)();
};

template <typename T>
std::unique_ptr<Env> Make() {
  return std::make_unique<T>();
}

// one line per environment, in the order `qwr envs` prints them
constexpr Entry kEnvs[] = {
    {"HalfCheetah", Make<HalfCheetah>},     {"Hopper", Make<Hopper>},
    {"Walker2d", Make<Walker2d>},           {"Humanoid", Make<Humanoid>},
    {"Breakout", Make<Breakout>},           {"Freeway", Make<Freeway>},
    {"Seaquest", Make<Seaquest>},           {"Asterix", Make<Asterix>},
    {"SpaceInvaders", Make<SpaceInvaders>}, {"ChainContinuous", Make<ChainContinuous>},
    {"ChainGrid", Make<ChainGrid>},         {"PointMass", Make<PointMass>},
};

}  // namespace

std::vector<std::string> EnvNames() {
  std::vector<std::string> names;
  for (const Entry& e : kEnvs) names.emplace_back(e.name);
  return names;
}

std::unique_ptr<Env> MakeEnv(std::string_view name) {
  for (const Entry& e : kEnvs) {
    if (name == e.name) return e.make();
  }
  core::ThrowUnknown("environment", name, EnvNames());
}

}  // namespace qwr::envs
