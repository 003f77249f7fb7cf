// AWR's value head: U(±value_head_init) as trax's Value (head_init_range, light_mujoco.gin:48),
// or Glorot-uniform at 0 as xbpeng's critic (awr_agent.py:207-208); the rest of the network
// and every later draw are the same either way.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "algorithms/awr/awr_agent.h"
#include "algorithms/replay/replay_buffer.h"

namespace qwr::algorithms::awr {
namespace {

// the largest |V(s)| (reward units) of a fresh agent over a buffer of random observations
double MaxInitialValue(double value_head_init, Variant variant) {
  const core::Spaces spaces{{5}, core::ActionSpace::Box({-1, -1}, {1, 1})};
  AwrSettings s;
  s.variant = variant;
  s.hidden = {32, 32};
  s.value_head_init = value_head_init;
  AwrAgent agent(s, spaces, /*seed=*/4);
  replay::ReplayBuffer buffer(5, 2, agent.dist_param_size(),
                              {replay::Capacity::Kind::kSteps, 1000});
  core::Rng rng(11);
  std::vector<double> obs(5), action(2);
  std::vector<float> dist(agent.dist_param_size());
  for (int k = 0; k < 200; ++k) {
    for (double& v : obs) v = 3 * rng.Normal();
    agent.Act(obs, ActMode::kExplore, action, dist);
    buffer.AddStep(obs, dist, action, /*reward=*/0, /*terminated=*/k % 50 == 49, false);
  }
  agent.UpdateNormalizer(buffer);
  agent.ComputeReturns(buffer);
  double top = 0;
  for (double v : agent.values()) top = std::max(top, std::abs(v));
  return top;
}

TEST_CASE("AWR's value head starts at U(+-value_head_init), Glorot-uniform at 0") {
  for (Variant variant : {Variant::kXbpeng, Variant::kTrax}) {
    INFO("variant " << static_cast<int>(variant));
    // |V| <= scale · Σ_j |w_j| |h_j| <= 100 · 32 · 1e-6 · max h: far below a reward unit
    CHECK(MaxInitialValue(1e-6, variant) < 0.05);
    // Glorot's head (limit sqrt(6 / 33) = 0.43) puts V at O(reward scale 100)
    CHECK(MaxInitialValue(0, variant) > 1.0);
  }
}

TEST_CASE("The value head's init leaves the actor and its exploration draws as they were") {
  const core::Spaces spaces{{5}, core::ActionSpace::Box({-1, -1}, {1, 1})};
  AwrSettings glorot, small;
  small.value_head_init = 1e-6;
  AwrAgent a(glorot, spaces, /*seed=*/8), b(small, spaces, /*seed=*/8);
  // the same actor (drawn first) and the same exploration stream
  const std::vector<double> obs = {0.1, -0.2, 0.3, 0.0, 1.0};
  std::vector<double> action_a(2), action_b(2);
  std::vector<float> dist_a(a.dist_param_size()), dist_b(b.dist_param_size());
  for (int k = 0; k < 5; ++k) {
    a.Act(obs, ActMode::kExplore, action_a, dist_a);
    b.Act(obs, ActMode::kExplore, action_b, dist_b);
    CHECK(action_a == action_b);
  }
  CHECK(a.ParameterHash() != b.ParameterHash());
}

}  // namespace
}  // namespace qwr::algorithms::awr
