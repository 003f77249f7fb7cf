// The memorizing table policy of AWR (algorithms/awr/table_policy.h): its fit against the
// hand-worked weighted frequencies, the nearest-neighbour rule for unseen observations, the
// state-determines-action clone and exact checkpoints.
#include "algorithms/awr/table_policy.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "algorithms/awr/awr_agent.h"
#include "algorithms/replay/replay_buffer.h"
#include "core/error.h"
#include "core/rng.h"

namespace qwr::algorithms::awr {
namespace {

// rows: (x, action, weight); one-dimensional observations, two actions
struct Row {
  double x;
  int action;
  double weight;
};

struct Fitted {
  replay::ReplayBuffer buffer{/*obs_size=*/1, /*action_size=*/1, /*dist_size=*/2,
                              replay::Capacity{}};
  ObsNormalizer normalizer{core::Spaces{{1}, core::ActionSpace::Discrete(2)}, ObsNormSettings{}};
  TablePolicy table{/*obs_size=*/1, /*actions=*/2};
  std::vector<double> weights;

  explicit Fitted(const std::vector<Row>& rows) {
    const std::vector<float> mu = {0.0f, 0.0f};
    for (const Row& r : rows) {
      const double obs = r.x, action = r.action;
      buffer.AddStep({&obs, 1}, mu, {&action, 1}, /*reward=*/0, /*terminated=*/true,
                     /*truncated=*/false);
      weights.push_back(r.weight);
    }
    normalizer.Update(buffer);
    table.Fit(buffer, weights, normalizer);
  }

  std::vector<float> Logits(double x) const {
    const std::vector<float> raw = {static_cast<float>(x)};
    Matf norm(1, 1);
    const std::vector<double> obs = {x};
    normalizer.One(obs, norm);
    std::vector<float> logits(2);
    table.Logits(raw, norm, logits);
    return logits;
  }
};

TEST_CASE("The table's fit is the weighted action frequency per observation, with the prior") {
  // x = 0.5: left with weights 1 and 2, right with weight 3; x = 0.9: right with weight 0.25
  const Fitted f({{0.5, 0, 1.0}, {0.9, 1, 0.25}, {0.5, 1, 3.0}, {0.5, 0, 2.0}});
  CHECK(f.table.size() == 2);
  const double prior = TablePolicy::kPriorWeight;
  // W(left) = 3, W(right) = 3, W = 6: (3 + prior / 2) / (6 + prior) each
  const std::vector<float> a = f.Logits(0.5);
  CHECK(a[0] == Approx(std::log((3 + prior / 2) / (6 + prior))));
  CHECK(a[1] == Approx(std::log((3 + prior / 2) / (6 + prior))));
  // one action only: (0.25 + prior / 2) / (0.25 + prior) for it, (prior / 2) / (0.25 + prior)
  const std::vector<float> b = f.Logits(0.9);
  CHECK(b[1] == Approx(std::log((0.25 + prior / 2) / (0.25 + prior))));
  CHECK(b[0] == Approx(std::log((prior / 2) / (0.25 + prior))));
}

TEST_CASE("Where every state has one action the table's mode is the buffer action") {
  // Theorem 1's premise: unique states, actions against their weights (bad actions weigh least)
  core::Rng rng(/*seed=*/5);
  std::vector<Row> rows;
  for (int i = 0; i < 300; ++i) {
    const int a = static_cast<int>(rng.UniformInt(2));
    rows.push_back({rng.Uniform(), a, a == 1 ? 20.0 : std::exp(-3.0)});
  }
  const Fitted f(rows);
  CHECK(f.table.size() == 300);
  std::vector<int64_t> all(300);
  for (int i = 0; i < 300; ++i) all[i] = i;
  CHECK(f.table.FitOnBuffer(f.buffer, all).agreement == 1.0);
}

TEST_CASE("An unseen observation takes the row of the nearest stored one") {
  const Fitted f({{0.1, 0, 1.0}, {0.5, 1, 1.0}, {0.9, 0, 1.0}});
  CHECK(f.Logits(0.28) == f.Logits(0.1));
  CHECK(f.Logits(0.32) == f.Logits(0.5));
  CHECK(f.Logits(5.0) == f.Logits(0.9));
  CHECK(f.Logits(0.1)[0] > f.Logits(0.1)[1]);
  // empty: uniform
  TablePolicy empty(/*obs_size=*/1, /*actions=*/2);
  std::vector<float> logits(2, 7.0f);
  const std::vector<float> raw = {0.3f};
  empty.Logits(raw, Matf::Zero(1, 1), logits);
  CHECK(logits == std::vector<float>{0.0f, 0.0f});
}

TEST_CASE("A saved table loads to the same table") {
  const Fitted f({{0.1, 0, 1.0}, {0.5, 1, 2.0}, {0.5, 0, 1.0}});
  core::Writer out;
  f.table.Save(out);
  TablePolicy loaded(/*obs_size=*/1, /*actions=*/2);
  core::Reader in(out.bytes(), "test");
  loaded.Load(in);
  CHECK(in.AtEnd());
  CHECK(loaded.ParameterHash() == f.table.ParameterHash());
  CHECK(loaded.size() == f.table.size());
  const std::vector<float> raw = {0.5f};
  Matf norm(1, 1);
  norm(0, 0) = 0.0f;
  std::vector<float> a(2), b(2);
  loaded.Logits(raw, norm, a);
  f.table.Logits(raw, norm, b);
  CHECK(a == b);
}

TEST_CASE("policy_arch = table needs discrete actions") {
  AwrSettings s;
  s.policy_arch = PolicyArch::kTable;
  const core::Spaces box = {{2}, core::ActionSpace::Box({-1}, {1})};
  CHECK_THROWS_AS(AwrAgent(s, box, /*seed=*/0), core::UsageError);
}

}  // namespace
}  // namespace qwr::algorithms::awr
