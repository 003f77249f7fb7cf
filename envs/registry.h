// The environment registry: a name → factory table in plain code (envs/registry.cc).
#ifndef QWR_ENVS_REGISTRY_H_
#define QWR_ENVS_REGISTRY_H_

#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "envs/env.h"

namespace qwr::envs {

// Every registered name, in the order `qwr envs` prints them.
std::vector<std::string> EnvNames();

// A new environment; UsageError naming the nearest valid name for an unknown one.
std::unique_ptr<Env> MakeEnv(std::string_view name);

}  // namespace qwr::envs

#endif  // QWR_ENVS_REGISTRY_H_
