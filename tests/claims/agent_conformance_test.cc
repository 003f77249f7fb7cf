// The conformance test every agent passes: same seed ⇒ bit-identical training, different
// seed ⇒ different parameters, save → load ⇒ identical continuation, bad settings ⇒ UsageError;
// an algorithm runs on the action spaces it declares and refuses the others. Every registered
// algorithm has cases here; one without them fails by name.
#include <algorithm>
#include <catch2/catch.hpp>
#include <map>
#include <string>
#include <vector>

#include "common.h"
#include "core/error.h"
#include "core/provenance.h"
#include "envs/registry.h"

namespace qwr::testing {
namespace {

struct Case {
  std::string algo, env;
  core::Overrides overrides;
};

// small but complete configurations of each algorithm: continuous and discrete actions, image
// observations
std::map<std::string, std::vector<Case>> CasesByAlgo() {
  const core::Overrides qwr_small = QwrSmall(), awr_small = AwrSmall();
  core::Overrides awr_learned = awr_small;
  awr_learned.push_back({"learned_std", "true"});
  core::Overrides awr_fourier = awr_small;
  awr_fourier.push_back({"policy_arch", "fourier"});
  awr_fourier.push_back({"fourier_features", "64"});
  // xbpeng's data handling, trax's variant, and the loop's switches
  core::Overrides awr_xbpeng = awr_small;
  awr_xbpeng.insert(awr_xbpeng.end(), {{"normalize_actions", "true"}, {"shuffled_epochs", "true"}});
  core::Overrides awr_trax = awr_small;
  awr_trax.insert(awr_trax.end(), {{"variant", "trax"},
                                   {"replay_iterations", "2"},
                                   {"margin", "2"},
                                   {"update_frequency", "7"},
                                   {"shuffled_epochs", "true"}});
  core::Overrides qwr_loop = qwr_small;
  qwr_loop.insert(
      qwr_loop.end(),
      {{"collect", "episodes"}, {"truncation_as_terminal", "true"}, {"clip_actions", "true"}});
  core::Overrides awr_table = awr_small;
  awr_table.push_back({"policy_arch", "table"});
  // SAC trains on the per-step cadence from step 101; PPO's 256-step rollouts end inside
  // iterations, so a checkpoint falls mid-rollout
  const core::Overrides sac_small = {{"learning_starts", "100"},
                                     {"batch_size", "16"},
                                     {"steps_per_iteration", "150"},
                                     {"hidden", "16,16"}};
  const core::Overrides ppo_small = {{"num_steps", "256"},
                                     {"num_minibatches", "4"},
                                     {"update_epochs", "2"},
                                     {"steps_per_iteration", "150"},
                                     {"hidden", "16,16"}};
  return {{"qwr",
           {{"qwr", "PointMass", qwr_small},
            {"qwr", "ChainGrid", qwr_small},
            {"qwr", "Breakout", qwr_small},
            {"qwr", "PointMass", qwr_loop}}},
          {"awr",
           {{"awr", "PointMass", awr_learned},
            {"awr", "ChainContinuous", awr_fourier},
            {"awr", "Hopper", awr_xbpeng},
            {"awr", "PointMass", awr_trax},
            {"awr", "ChainGrid", awr_table}}},
          {"random", {{"random", "Hopper", {}}}},
          {"sac", {{"sac", "PointMass", sac_small}}},
          {"ppo", {{"ppo", "PointMass", ppo_small}, {"ppo", "Hopper", ppo_small}}}};
}

// the cases of every registered algorithm, in the registry's order
std::vector<Case> Cases() {
  const std::map<std::string, std::vector<Case>> by_algo = CasesByAlgo();
  std::vector<Case> cases;
  for (const std::string& algo : algorithms::AlgoNames()) {
    const auto it = by_algo.find(algo);
    if (it != by_algo.end()) cases.insert(cases.end(), it->second.begin(), it->second.end());
  }
  return cases;
}

TEST_CASE("Every registered algorithm has conformance cases, and every case a registered one") {
  const std::map<std::string, std::vector<Case>> by_algo = CasesByAlgo();
  const std::vector<std::string> names = algorithms::AlgoNames();
  for (const std::string& algo : names) {
    const auto it = by_algo.find(algo);
    if (it == by_algo.end() || it->second.empty()) {
      FAIL_CHECK("algorithm " << algo << " has no case in CasesByAlgo() of this file");
    }
  }
  for (const auto& [algo, cases] : by_algo) {
    INFO(algo);
    CHECK(std::find(names.begin(), names.end(), algo) != names.end());
    for (const Case& c : cases) CHECK(c.algo == algo);
  }
}

struct Outcome {
  uint64_t hash;
  std::vector<double> evals;
};

Outcome Train(const Case& c, uint64_t seed, int iterations) {
  auto e = MakeExperiment(c.algo, c.env, c.overrides, seed, /*budget=*/1 << 20,
                          /*eval_episodes=*/2);
  Outcome out;
  for (int i = 0; i < iterations; ++i) out.evals.push_back(e->RunIteration().eval.mean_return);
  out.hash = e->agent().ParameterHash();
  return out;
}

TEST_CASE("Every agent trains bit-identically from the same seed and differently from another") {
  for (const Case& c : Cases()) {
    INFO(c.algo << " on " << c.env);
    const Outcome a = Train(c, 1, 2), b = Train(c, 1, 2), other = Train(c, 2, 2);
    CHECK(a.hash == b.hash);
    CHECK(a.evals == b.evals);
    if (c.algo != "random") CHECK(a.hash != other.hash);
  }
}

TEST_CASE("Every agent continues identically after save and load mid-run") {
  for (const Case& c : Cases()) {
    INFO(c.algo << " on " << c.env);
    const Outcome straight = Train(c, 3, 3);
    auto first = MakeExperiment(c.algo, c.env, c.overrides, 3, 1 << 20, 2);
    first->RunIteration();
    core::Writer w;
    first->Save(w);
    auto second = MakeExperiment(c.algo, c.env, c.overrides, 3, 1 << 20, 2);
    core::Reader r(w.bytes(), "test");
    second->Load(r);
    CHECK(r.AtEnd());
    std::vector<double> evals = {straight.evals[0]};
    for (int i = 1; i < 3; ++i) evals.push_back(second->RunIteration().eval.mean_return);
    CHECK(evals == straight.evals);
    CHECK(second->agent().ParameterHash() == straight.hash);
  }
}

TEST_CASE("Every algorithm runs on the action spaces it declares and refuses the others") {
  // PointMass has a box, ChainGrid a discrete set; the skip is by the declared capability
  for (const std::string& algo : algorithms::AlgoNames()) {
    const algorithms::AlgoDescription d = algorithms::DescribeAlgo(algo);
    for (const auto& [env, box] : {std::pair{"PointMass", true}, std::pair{"ChainGrid", false}}) {
      INFO(algo << " on " << env);
      const bool declared = box ? d.box_actions : d.discrete_actions;
      if (declared) {
        auto e = MakeExperiment(algo, env, {{"steps_per_iteration", "20"}}, 0, 20, 1);
        CHECK(e->agent().dist_param_size() > 0);
      } else {
        CHECK_THROWS_AS(MakeExperiment(algo, env, {}, 0, 20, 1), core::UsageError);
      }
    }
  }
}

TEST_CASE("Every algorithm rejects unknown parameters and out-of-range values") {
  for (const std::string& algo : algorithms::AlgoNames()) {
    INFO(algo);
    CHECK_THROWS_AS(algorithms::Resolve(algo, "quick", "PointMass", "toy", {{"no_such_key", "1"}}),
                    core::UsageError);
    CHECK_THROWS_AS(
        algorithms::Resolve(algo, "quick", "PointMass", "toy", {{"steps_per_iteration", "0"}}),
        core::UsageError);
    CHECK_THROWS_AS(algorithms::Resolve(algo, "no_such_preset", "PointMass", "toy", {}),
                    core::UsageError);
  }
}

// issue 21: a run's results versions are its core's, its algorithm's and its env suite's; a
// registered name without a version would make every run of it stale
TEST_CASE("Every registered algorithm and env suite has a results version") {
  for (const std::string& algo : algorithms::AlgoNames()) {
    INFO(algo);
    CHECK(core::ComponentResultsVersion(algo) > 0);
  }
  for (const std::string& env : envs::EnvNames()) {
    const std::string suite = envs::MakeEnv(env)->spec().suite;
    INFO(env << " of suite " << suite);
    CHECK(core::ComponentResultsVersion(suite) > 0);
  }
}

}  // namespace
}  // namespace qwr::testing
