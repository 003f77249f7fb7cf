// Building experiments by name for the agent-level tests.
#ifndef QWR_TESTS_CLAIMS_COMMON_H_
#define QWR_TESTS_CLAIMS_COMMON_H_

#include <memory>
#include <string>

#include "algorithms/registry.h"
#include "envs/registry.h"
#include "harness/experiment.h"

namespace qwr::testing {

// Small but complete QWR and AWR settings for runs of seconds. The regression test pins the
// results of runs with them (regression_test.cc): a change here regenerates its values.
inline core::Overrides QwrSmall() {
  return {{"n_critic_steps", "20"},
          {"n_actor_steps", "20"},
          {"update_frequency", "7"},
          {"steps_per_iteration", "150"},
          {"hidden", "16,16"}};
}
inline core::Overrides AwrSmall() {
  return {{"critic_steps", "20"},
          {"actor_steps", "20"},
          {"steps_per_iteration", "150"},
          {"hidden", "16,16"}};
}

inline std::unique_ptr<harness::Experiment> MakeExperiment(
    const std::string& algo, const std::string& env, const core::Overrides& overrides,
    uint64_t seed, int64_t budget, int eval_episodes = 10, const std::string& preset = "quick") {
  const algorithms::AlgoConfig config =
      algorithms::Resolve(algo, preset, env, envs::MakeEnv(env)->spec().suite, overrides);
  return harness::BuildExperiment(config, seed, budget, eval_episodes);
}

}  // namespace qwr::testing

#endif  // QWR_TESTS_CLAIMS_COMMON_H_
