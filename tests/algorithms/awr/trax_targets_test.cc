// AWR's trax variant: the critic's targets over 1+T-step slices against the explicit weighted
// sum of n-step returns (trax advantages.py td_lambda with margin T), with the values of an
// independent whole-buffer pass of the same network.
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "algorithms/awr/awr_agent.h"
#include "algorithms/replay/replay_buffer.h"

namespace qwr::algorithms::awr {
namespace {

using replay::ReplayBuffer;

TEST_CASE("The trax variant's slice targets are trax's TD(lambda) over 1+T steps") {
  const core::Spaces spaces{{3}, core::ActionSpace::Box({-1, -1}, {1, 1})};
  AwrSettings s;
  s.variant = Variant::kTrax;
  s.batch_size = 64;
  s.margin = 3;
  s.td_lambda = 0.9;
  s.gamma = 0.97;
  s.hidden = {8};
  AwrAgent agent(s, spaces, /*seed=*/2);
  ReplayBuffer buffer(3, 2, agent.dist_param_size(), {replay::Capacity::Kind::kIterations, 5});
  // episodes of 1..6 steps ending in a terminal or a truncation (with its final row)
  core::Rng rng(9);
  std::vector<double> obs(3), action(2);
  std::vector<float> dist(agent.dist_param_size());
  for (int episode = 0; episode < 40; ++episode) {
    const int length = 1 + static_cast<int>(rng.UniformInt(6));
    const bool truncated = rng.Bernoulli(0.5);
    for (int k = 0; k < length; ++k) {
      for (double& v : obs) v = rng.Normal();
      agent.Act(obs, ActMode::kExplore, action, dist);
      const bool last = k + 1 == length;
      buffer.AddStep(obs, dist, action, rng.Normal(), last && !truncated, last && truncated);
    }
    if (truncated) {
      for (double& v : obs) v = rng.Normal();
      buffer.AddFinal(obs, dist);
    }
  }
  agent.UpdateNormalizer(buffer);
  agent.ComputeReturns(buffer);  // values() of every row with the critic (== target)
  const std::vector<double> v = agent.values();

  std::vector<int64_t> starts(s.batch_size);
  for (int64_t& start : starts) start = buffer.SampleStart(rng, s.margin);
  const std::vector<float> got = agent.SliceTargetsOf(buffer, starts);
  const double g = s.gamma, l = s.td_lambda;
  for (int i = 0; i < s.batch_size; ++i) {
    const int64_t t0 = starts[i];
    // the slice stops after an episode end; L = its length
    int length = 0;
    while (length < s.margin) {
      ++length;
      if (buffer.terminated(t0 + length - 1) || buffer.truncated(t0 + length - 1)) break;
    }
    // n-step return G_n = Σ_{k<n} γ^k r_k + γ^n V(s_n) (0 after a terminal), for n = 1..L;
    // TD(λ) = Σ_{n<L} (1-λ) λ^(n-1) G_n + λ^(L-1) G_L
    double target = 0, discounted = 0;
    for (int n = 1; n <= length; ++n) {
      discounted += std::pow(g, n - 1) * buffer.reward(t0 + n - 1);
      const bool terminal = buffer.terminated(t0 + n - 1);
      const double gn = discounted + (terminal ? 0.0 : std::pow(g, n) * v[t0 + n]);
      target += (n < length ? (1 - l) * std::pow(l, n - 1) : std::pow(l, n - 1)) * gn;
    }
    INFO("slice " << i << " at row " << t0 << ", length " << length);
    CHECK(got[i] == Approx(target).epsilon(1e-4).margin(1e-4));
  }
}

}  // namespace
}  // namespace qwr::algorithms::awr
