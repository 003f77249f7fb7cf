// The environment registry: a name → (options spec, factory) table in plain code
// (envs/registry.cc).
#ifndef QWR_ENVS_REGISTRY_H_
#define QWR_ENVS_REGISTRY_H_

#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "core/params.h"
#include "envs/env.h"

namespace qwr::envs {

// Every registered name, in the order `qwr envs` prints them.
std::vector<std::string> EnvNames();

// The declared options of an environment (`qwr envs NAME`); empty for one without options.
// UsageError naming the nearest valid name for an unknown environment.
std::vector<core::ParamInfo> DescribeEnvOptions(std::string_view name);

// The canonical text of `options` for environment `name`: one "env.key=value" line
// (core::kEnvOptionPrefix) per option not at its default, in declaration order; "" when all are
// at their defaults. UsageError naming the option, the environment and the valid keys, choices
// or range for an unknown key or a bad value.
std::string EnvOptionsCanonical(std::string_view name, const core::Overrides& options);

// The environment options among canonical settings assignments, their prefix removed.
core::Overrides EnvOptionsOf(const core::Overrides& settings);

// The spec (suite, spaces, time limit) an environment built with `options` has, from the
// registry alone: nothing is built and no model file is read. Errors as MakeEnv.
EnvSpec EnvInfo(std::string_view name, const core::Overrides& options = {});

// A new environment built with `options` (unprefixed keys); UsageError naming the nearest valid
// name for an unknown one, and as EnvOptionsCanonical for bad options.
std::unique_ptr<Env> MakeEnv(std::string_view name, const core::Overrides& options = {});

}  // namespace qwr::envs

#endif  // QWR_ENVS_REGISTRY_H_
