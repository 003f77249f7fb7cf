// After a warm-up, a whole SAC update (batch sampling, the Q step, the delayed actor and
// temperature steps, the Polyak update) and an action between updates allocate nothing: every
// workspace keeps its shape, and acting uses its own column workspaces (issue 16's acceptance).
#include <catch2/catch.hpp>
#include <memory>
#include <vector>

#include "algorithms/replay/replay_buffer.h"
#include "algorithms/sac/sac_agent.h"
#include "core/rng.h"
#include "core/spaces.h"
#include "tests/algorithms/alloc/counting_allocator.h"

namespace qwr::algorithms::sac {
namespace {

using ::qwr::testing::CountAllocations;

TEST_CASE("A SAC update and an action between updates allocate nothing") {
  SacSettings s;
  s.hidden = {16, 16};
  s.batch_size = 16;
  s.learning_starts = 0;
  const core::Spaces spaces{{5}, core::ActionSpace::Box({-1.0, -1.0}, {1.0, 1.0})};
  SacAgent agent(s, spaces, /*seed=*/1);
  replay::ReplayBuffer buffer(5, 2, agent.dist_param_size(), agent.schedule().capacity);
  core::Rng rng(2);
  std::vector<double> obs(5), action(2);
  std::vector<float> mu(agent.dist_param_size());
  for (int t = 0; t < 300; ++t) {
    for (double& x : obs) x = rng.Normal();
    agent.Act(obs, ActMode::kExplore, action, mu);
    buffer.AddStep(obs, mu, action, rng.Normal(), /*terminated=*/t % 50 == 49,
                   /*truncated=*/t % 70 == 69);
    if (t % 70 == 69) buffer.AddFinal(obs, mu);
  }
  buffer.SetOpenTail(obs);
  // warm-up: both parities of the step index (actor updates on even steps)
  for (int64_t step = 1; step <= 4; ++step) agent.Update(buffer, step);
  CHECK(CountAllocations([&] { agent.Update(buffer, 5); }) == 0);
  CHECK(CountAllocations([&] { agent.Update(buffer, 6); }) == 0);
  CHECK(CountAllocations([&] { agent.Act(obs, ActMode::kExplore, action, mu); }) == 0);
  CHECK(CountAllocations([&] { agent.Act(obs, ActMode::kDeterministic, action, mu); }) == 0);
  CHECK(CountAllocations([&] { agent.Update(buffer, 8); }) == 0);
}

}  // namespace
}  // namespace qwr::algorithms::sac
