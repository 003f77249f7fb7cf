// After a warm-up, a QWR critic step (SampleCriticBatch + ComputeTargets + UpdateCritic) and an
// actor step allocate nothing: every workspace has its final shape (docs/performance.md,
// allocations). Counted by the replaced allocator of counting_allocator.cc.
#include <catch2/catch.hpp>
#include <memory>
#include <vector>

#include "algorithms/nn/tensor.h"
#include "algorithms/qwr/qwr_agent.h"
#include "algorithms/replay/replay_buffer.h"
#include "core/rng.h"
#include "core/spaces.h"
#include "tests/algorithms/alloc/counting_allocator.h"

namespace qwr::algorithms::qwr {
namespace {

using ::qwr::testing::CountAllocations;

constexpr int kObs = 5;
constexpr int kWarmupSteps = 3;

// a small QWR configuration: every code path of the paper preset, at a test size
QwrSettings SmallSettings(int n_samples) {
  QwrSettings s;
  s.batch_size = 16;
  s.n_samples = n_samples;
  s.margin = 3;
  s.hidden = {16, 16};
  return s;
}

// an agent and a buffer of random steps (4 episodes of 100 steps, each truncated, with its
// final row), the agent warmed up by a few critic and actor steps
struct Setup {
  std::unique_ptr<replay::ReplayBuffer> buffer;
  std::unique_ptr<QwrAgent> agent;
};

Setup MakeSetup(const core::Spaces& spaces, int n_samples) {
  Setup setup;
  setup.agent = std::make_unique<QwrAgent>(SmallSettings(n_samples), spaces, /*seed=*/1);
  const int dist = setup.agent->dist_param_size();
  setup.buffer = std::make_unique<replay::ReplayBuffer>(kObs, spaces.action.size(), dist,
                                                        setup.agent->schedule().capacity);
  core::Rng rng(/*seed=*/2);
  std::vector<double> obs(kObs), action(spaces.action.size());
  std::vector<float> mu(dist);
  auto draw_state = [&] {
    for (double& x : obs) x = rng.Normal();
    for (float& m : mu) m = static_cast<float>(rng.Uniform(-1, 1));
  };
  for (int episode = 0; episode < 4; ++episode) {
    for (int t = 0; t < 100; ++t) {
      draw_state();
      for (double& a : action) {
        a = spaces.action.discrete() ? double(rng.UniformInt(spaces.action.n)) : rng.Uniform(-1, 1);
      }
      setup.buffer->AddStep(obs, mu, action, /*reward=*/rng.Normal(), /*terminated=*/false,
                            /*truncated=*/t == 99);
    }
    draw_state();
    setup.buffer->AddFinal(obs, mu);
    setup.buffer->EndIteration();
  }
  setup.agent->UpdateNormalizer(*setup.buffer);
  setup.agent->SyncTarget();
  for (int i = 0; i < kWarmupSteps; ++i) {
    setup.agent->SampleCriticBatch(*setup.buffer);
    setup.agent->ComputeTargets(*setup.buffer);
    setup.agent->UpdateCritic(*setup.buffer);
  }
  for (int i = 0; i < kWarmupSteps; ++i) setup.agent->ActorStep(*setup.buffer);
  return setup;
}

core::Spaces ContinuousSpaces() {
  return {{kObs}, core::ActionSpace::Box({-1.0, -1.0}, {1.0, 1.0})};
}

core::Spaces DiscreteSpaces() { return {{kObs}, core::ActionSpace::Discrete(3)}; }

int64_t CriticStepAllocations(Setup& setup) {
  return CountAllocations([&] {
    setup.agent->SampleCriticBatch(*setup.buffer);
    setup.agent->ComputeTargets(*setup.buffer);
    setup.agent->UpdateCritic(*setup.buffer);
  });
}

int64_t ActorStepAllocations(Setup& setup) {
  return CountAllocations([&] { setup.agent->ActorStep(*setup.buffer); });
}

TEST_CASE("The counting allocator sees malloc, operator new and Eigen allocations") {
  std::vector<int>* vec = nullptr;
  CHECK(CountAllocations([&] { vec = new std::vector<int>(100); }) == 2);
  delete vec;
  void* raw = nullptr;
  CHECK(CountAllocations([&] { raw = std::malloc(64); }) == 1);
  std::free(raw);
  nn::Mat<float> m;
  CHECK(CountAllocations([&] { m.resize(40, 40); }) == 1);
  // resizing to the same shape keeps the storage
  CHECK(CountAllocations([&] { m.resize(40, 40); }) == 0);
  CHECK(CountAllocations([] {}) == 0);
}

// Train runs all critic steps of an iteration, then all actor steps: in that order every
// workspace keeps its shape from one step to the next.
TEST_CASE("A critic step after a critic step allocates nothing (continuous actions)") {
  Setup setup = MakeSetup(ContinuousSpaces(), /*n_samples=*/4);
  // the first critic step after the warm-up's actor steps resizes the critic's workspaces
  CriticStepAllocations(setup);
  CHECK(CriticStepAllocations(setup) == 0);
  CHECK(CriticStepAllocations(setup) == 0);
}

// The remaining step kinds; each once allocated (distribution temporaries, a softmax vector per
// call, critic workspaces reshaped between the critic and actor phases, parameter views built per
// target sync) until the workspaces were made persistent.
TEST_CASE("A target sync allocates nothing") {
  Setup setup = MakeSetup(ContinuousSpaces(), /*n_samples=*/4);
  CHECK(CountAllocations([&] { setup.agent->SyncTarget(); }) == 0);
}

TEST_CASE("An actor step after an actor step allocates nothing (continuous actions)") {
  Setup setup = MakeSetup(ContinuousSpaces(), /*n_samples=*/4);
  CHECK(ActorStepAllocations(setup) == 0);
  CHECK(ActorStepAllocations(setup) == 0);
}

TEST_CASE("A critic step right after actor steps allocates nothing (continuous actions)") {
  Setup setup = MakeSetup(ContinuousSpaces(), /*n_samples=*/4);
  CHECK(CriticStepAllocations(setup) == 0);
}

TEST_CASE("A critic step after a critic step allocates nothing (discrete actions, enumerated)") {
  Setup setup = MakeSetup(DiscreteSpaces(), /*n_samples=*/3);
  REQUIRE(setup.agent->enumerate());
  CriticStepAllocations(setup);
  CHECK(CriticStepAllocations(setup) == 0);
}

TEST_CASE("An actor step after an actor step allocates nothing (discrete actions, enumerated)") {
  Setup setup = MakeSetup(DiscreteSpaces(), /*n_samples=*/3);
  REQUIRE(setup.agent->enumerate());
  CHECK(ActorStepAllocations(setup) == 0);
}

}  // namespace
}  // namespace qwr::algorithms::qwr
