// Building experiments by name for the agent-level tests.
#ifndef QWR_TESTS_CLAIMS_COMMON_H_
#define QWR_TESTS_CLAIMS_COMMON_H_

#include <memory>
#include <string>

#include "algorithms/registry.h"
#include "envs/registry.h"
#include "harness/experiment.h"

namespace qwr::testing {

inline std::unique_ptr<harness::Experiment> MakeExperiment(
    const std::string& algo, const std::string& env, const core::Overrides& overrides,
    uint64_t seed, int64_t budget, int eval_episodes = 10, const std::string& preset = "quick") {
  auto train_env = envs::MakeEnv(env);
  const algorithms::AlgoConfig config =
      algorithms::Resolve(algo, preset, env, train_env->spec().suite, overrides);
  auto agent = algorithms::MakeAgent(config, train_env->spec().spaces(), seed);
  return std::make_unique<harness::Experiment>(
      std::move(train_env), envs::MakeEnv(env), std::move(agent),
      harness::ExperimentOptions{seed, budget, eval_episodes});
}

}  // namespace qwr::testing

#endif  // QWR_TESTS_CLAIMS_COMMON_H_
