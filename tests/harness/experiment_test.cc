// The experiment loop (harness/experiment.h) on its own: the env steps of an iteration by the
// collection mode, the ended episodes it reports, its evaluation, the stored parameter hash,
// and one seed giving one result.
#include "harness/experiment.h"

#include <catch2/catch.hpp>
#include <cstdint>
#include <memory>
#include <string>

#include "algorithms/registry.h"
#include "envs/registry.h"

namespace qwr::harness {
namespace {

// a random-agent experiment on PointMass with `steps` env steps per iteration
std::unique_ptr<Experiment> RandomExperiment(const core::Overrides& overrides, int64_t budget,
                                             uint64_t seed = 1, int eval_episodes = 3) {
  const algorithms::AlgoConfig config =
      algorithms::Resolve("random", "defaults", "PointMass", "toy", overrides);
  return BuildExperiment(config, seed, budget, eval_episodes);
}

int TimeLimit() { return envs::MakeEnv("PointMass")->spec().time_limit; }

TEST_CASE("An iteration collects exactly its steps, and the budget ends the experiment") {
  auto e = RandomExperiment({{"steps_per_iteration", "150"}}, /*budget=*/450);
  int64_t ended = 0;
  for (int i = 0; i < 3; ++i) {
    REQUIRE_FALSE(e->Done());
    const IterationResult r = e->RunIteration();
    CHECK(r.iteration == i);
    CHECK(r.env_steps == 150 * (i + 1));
    CHECK(e->env_steps() == r.env_steps);
    CHECK(e->iteration() == i + 1);
    // ended training episodes: numbered on over the run, ending inside this iteration
    for (const db::EpisodeRecord& ep : r.episodes) {
      CHECK(ep.episode == ended++);
      CHECK(ep.env_steps > 150 * i);
      CHECK(ep.env_steps <= r.env_steps);
      CHECK(ep.length >= 1);
      CHECK(ep.length <= TimeLimit());
      CHECK(ep.truncated == (ep.length == TimeLimit()));
    }
    // the deterministic policy on separate episodes: evaluation steps are not training steps
    CHECK(r.eval.episodes == 3);
    CHECK(r.eval.mean_length >= 1);
  }
  CHECK(e->Done());
  // over three iterations of 150 steps, episodes of at most the time limit must have ended
  CHECK(ended >= 450 / TimeLimit());
}

TEST_CASE("Collecting whole episodes ends every iteration at an episode's end") {
  auto e = RandomExperiment({{"steps_per_iteration", "150"}, {"collect", "episodes"}},
                            /*budget=*/600);
  int64_t before = 0;
  while (!e->Done()) {
    const IterationResult r = e->RunIteration();
    CHECK(r.env_steps - before >= 150);
    REQUIRE_FALSE(r.episodes.empty());
    CHECK(r.episodes.back().env_steps == r.env_steps);
    int64_t lengths = 0;
    for (const db::EpisodeRecord& ep : r.episodes) lengths += ep.length;
    // no episode is carried into the next iteration
    CHECK(lengths == r.env_steps - before);
    before = r.env_steps;
  }
}

TEST_CASE("One seed gives one experiment, and another seed another") {
  const core::Overrides set = {{"steps_per_iteration", "100"}};
  auto a = RandomExperiment(set, 300, /*seed=*/5);
  auto b = RandomExperiment(set, 300, /*seed=*/5);
  auto c = RandomExperiment(set, 300, /*seed=*/6);
  bool differs = false;
  while (!a->Done()) {
    const IterationResult ra = a->RunIteration(), rb = b->RunIteration(), rc = c->RunIteration();
    CHECK(ra.eval.mean_return == rb.eval.mean_return);
    CHECK(ra.episodes.size() == rb.episodes.size());
    for (size_t k = 0; k < ra.episodes.size() && k < rb.episodes.size(); ++k) {
      CHECK(ra.episodes[k].episode_return == rb.episodes[k].episode_return);
    }
    differs = differs || ra.eval.mean_return != rc.eval.mean_return;
  }
  CHECK(differs);
}

TEST_CASE("Evaluate plays the number of episodes asked for, without training steps") {
  auto e = RandomExperiment({{"steps_per_iteration", "100"}}, 200);
  const EvalResult r = e->Evaluate(4);
  CHECK(r.episodes == 4);
  CHECK(r.mean_length >= 1);
  CHECK(r.mean_length <= TimeLimit());
  CHECK(e->env_steps() == 0);
}

TEST_CASE("The stored parameter hash is the hash's top 52 bits, exact in a double") {
  const uint64_t h = 0xfedcba9876543210ull;
  CHECK(ParameterHashStat(h) == static_cast<double>(h >> 12));
  CHECK(ParameterHashStat(0) == 0);
  CHECK(static_cast<uint64_t>(ParameterHashStat(~0ull)) == (~0ull >> 12));
}

}  // namespace
}  // namespace qwr::harness
