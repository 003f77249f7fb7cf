// The algorithm registry: a name → (settings spec, presets, factory) table in plain code
// (algorithms/registry.cc).
#ifndef QWR_ALGORITHMS_REGISTRY_H_
#define QWR_ALGORITHMS_REGISTRY_H_

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "algorithms/agent.h"
#include "core/params.h"
#include "core/spaces.h"

namespace qwr::algorithms {

// What `qwr algos NAME` prints.
struct AlgoDescription {
  std::string name;
  std::string doc;
  std::vector<core::ParamInfo> params;
  // the algorithm's own presets, then core::kDefaultsPreset (the declared defaults)
  std::vector<core::Preset> presets;
  // the action spaces the algorithm is defined for (MakeAgent refuses the others)
  bool box_actions = true, discrete_actions = true;
};

// A fully resolved configuration: defaults → preset → per-env preset → overrides.
struct AlgoConfig {
  std::string algo, preset, env, suite;
  // canonical key=value text of every parameter (run-id input); the environment's options not
  // at their defaults follow as env.key=value lines (harness::ResolveRun adds them)
  std::string settings;
  int64_t default_budget = 0;  // the preset's budget in env steps
};

std::vector<std::string> AlgoNames();
AlgoDescription DescribeAlgo(const std::string& name);

// UsageError for an unknown algorithm, preset or key (naming the nearest valid one) and for
// out-of-range values.
AlgoConfig Resolve(const std::string& algo, const std::string& preset, const std::string& env,
                   const std::string& suite, const core::Overrides& overrides);

// UsageError (naming the algorithm, the environment and its action space) unless `algo`
// declares `action`'s kind; MakeAgent checks the same.
void CheckActionSpace(const std::string& algo, const std::string& env,
                      const core::ActionSpace& action);

// A new agent for `spaces`; all its randomness derives from `seed`. UsageError (naming the
// algorithm and the space) for an action space the algorithm does not declare.
std::unique_ptr<Agent> MakeAgent(const AlgoConfig& config, const core::Spaces& spaces,
                                 uint64_t seed);

// Parses canonical key=value lines back into overrides.
core::Overrides ParseCanonical(const std::string& settings);

}  // namespace qwr::algorithms

#endif  // QWR_ALGORITHMS_REGISTRY_H_
