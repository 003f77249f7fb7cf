#include "envs/registry.h"

#include <functional>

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

// One registered environment, its options type erased.
struct Entry {
  std::string name;
  std::function<std::vector<core::ParamInfo>()> describe;
  // canonical text of the non-default options (unprefixed keys), validated
  std::function<std::string(const core::Overrides&)> canonical;
  // the spec of an instance, without building one (no MuJoCo model is loaded)
  std::function<EnvSpec(const core::Overrides&)> info;
  std::function<std::unique_ptr<Env>(const core::Overrides&)> make;
};

// an option error names the environment: "environment option of Breakout: ..."
template <typename S>
S ParseOptions(const std::string& env, const core::ParamSpec<S>& spec,
               const core::Overrides& options) {
  S s = spec.defaults();
  for (const auto& [k, v] : options) {
    if (!spec.Has(k)) core::ThrowUnknown("option of environment " + env, k, spec.Names());
    try {
      spec.Set(s, k, v);
    } catch (const core::UsageError& e) {
      throw core::UsageError("environment " + env + ": " + e.what());
    }
  }
  return s;
}

template <typename T, typename S>
Entry WithOptions(std::string name, core::ParamSpec<S> spec) {
  const auto shared = std::make_shared<const core::ParamSpec<S>>(std::move(spec));
  return {
      name, [shared] { return shared->Describe(); },
      [name, shared](const core::Overrides& o) {
        return shared->Canonical(ParseOptions(name, *shared, o));
      },
      [name, shared](const core::Overrides& o) { return T::Spec(ParseOptions(name, *shared, o)); },
      [name, shared](const core::Overrides& o) {
        return std::unique_ptr<Env>(std::make_unique<T>(ParseOptions(name, *shared, o)));
      }};
}

template <typename T>
Entry MinAtar(std::string name) {
  return WithOptions<T>(name, MinAtarOptionsSpec(name));
}

template <typename T>
Entry Mujoco(std::string name) {
  return WithOptions<T>(name, MujocoOptionsSpec(name, T::kDefaultOptions));
}

// an environment without options refuses every key
template <typename T>
Entry Plain(std::string name) {
  auto refuse = [name](const core::Overrides& o) {
    if (!o.empty()) {
      throw core::UsageError("unknown option of environment " + name + " '" + o.front().first +
                             "'; " + name + " has no options");
    }
  };
  return {name, [] { return std::vector<core::ParamInfo>{}; },
          [refuse](const core::Overrides& o) {
            refuse(o);
            return std::string();
          },
          [refuse](const core::Overrides& o) {
            refuse(o);
            return T::Spec();
          },
          [refuse](const core::Overrides& o) {
            refuse(o);
            return std::unique_ptr<Env>(std::make_unique<T>());
          }};
}

const std::vector<Entry>& Entries() {
  // one line per environment, in the order `qwr envs` prints them
  static const std::vector<Entry> entries = {
      Mujoco<HalfCheetah>("HalfCheetah"),
      Mujoco<Hopper>("Hopper"),
      Mujoco<Walker2d>("Walker2d"),
      Mujoco<Humanoid>("Humanoid"),
      MinAtar<Breakout>("Breakout"),
      MinAtar<Freeway>("Freeway"),
      MinAtar<Seaquest>("Seaquest"),
      MinAtar<Asterix>("Asterix"),
      MinAtar<SpaceInvaders>("SpaceInvaders"),
      Plain<ChainContinuous>("ChainContinuous"),
      Plain<ChainGrid>("ChainGrid"),
      Plain<PointMass>("PointMass"),
  };
  return entries;
}

const Entry& Find(std::string_view name) {
  for (const Entry& e : Entries()) {
    if (name == e.name) return e;
  }
  core::ThrowUnknown("environment", name, EnvNames());
}

}  // namespace

std::vector<std::string> EnvNames() {
  std::vector<std::string> names;
  for (const Entry& e : Entries()) names.push_back(e.name);
  return names;
}

std::vector<core::ParamInfo> DescribeEnvOptions(std::string_view name) {
  return Find(name).describe();
}

std::string EnvOptionsCanonical(std::string_view name, const core::Overrides& options) {
  const std::string text = Find(name).canonical(options);
  // every line gets the prefix
  std::string out;
  size_t at = 0;
  while (at < text.size()) {
    const size_t end = text.find('\n', at);
    out += std::string(core::kEnvOptionPrefix) + text.substr(at, end - at) + "\n";
    at = end + 1;
  }
  return out;
}

core::Overrides EnvOptionsOf(const core::Overrides& settings) {
  core::Overrides out;
  for (const auto& [k, v] : settings) {
    if (k.starts_with(core::kEnvOptionPrefix)) {
      out.emplace_back(k.substr(core::kEnvOptionPrefix.size()), v);
    }
  }
  return out;
}

EnvSpec EnvInfo(std::string_view name, const core::Overrides& options) {
  return Find(name).info(options);
}

std::unique_ptr<Env> MakeEnv(std::string_view name, const core::Overrides& options) {
  return Find(name).make(options);
}

}  // namespace qwr::envs
