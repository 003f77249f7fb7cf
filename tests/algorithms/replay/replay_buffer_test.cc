#include "algorithms/replay/replay_buffer.h"

#include <algorithm>
#include <catch2/catch.hpp>
#include <map>

namespace qwr::algorithms::replay {
namespace {

// appends a step whose observation and reward are `value`
void Step(ReplayBuffer& b, double value, bool terminated = false, bool truncated = false) {
  const double obs[] = {value};
  const float dist[] = {static_cast<float>(value), 0.5f};
  const double action[] = {-value};
  b.AddStep(obs, dist, action, value, terminated, truncated);
}

void Final(ReplayBuffer& b, double value) {
  const double obs[] = {value};
  const float dist[] = {static_cast<float>(value), 0.5f};
  b.AddFinal(obs, dist);
}

TEST_CASE("ReplayBuffer stores obs, mu, action, reward and end flags per row") {
  ReplayBuffer b(1, 1, 2, {Capacity::Kind::kIterations, 10});
  Step(b, 3.0);
  Step(b, 4.0, /*terminated=*/true);
  REQUIRE(b.size() == 2);
  CHECK(b.obs(1)[0] == 4.0f);
  CHECK(b.dist(0)[0] == 3.0f);
  CHECK(b.dist(0)[1] == 0.5f);
  CHECK(b.action(1)[0] == -4.0f);
  CHECK(b.reward(0) == 3.0f);
  CHECK(b.terminated(1));
  CHECK(!b.truncated(1));
  CHECK(b.num_steps() == 2);
}

TEST_CASE("ReplayBuffer slices stop at episode ends and never need a missing row") {
  ReplayBuffer b(1, 1, 2, {Capacity::Kind::kIterations, 10});
  // episode 1: rows 0..2, terminal at row 2; episode 2: rows 3..4, truncated at 4, final row 5;
  // episode 3 (open): rows 6..8
  Step(b, 0), Step(b, 1), Step(b, 2, /*terminated=*/true);
  Step(b, 3), Step(b, 4, false, /*truncated=*/true), Final(b, 5);
  Step(b, 6), Step(b, 7), Step(b, 8);
  CHECK(b.SliceLength(0, 3) == 3);
  CHECK(b.SliceLength(1, 3) == 2);  // ends at the terminal
  CHECK(b.SliceLength(2, 3) == 1);
  CHECK(b.SliceLength(3, 3) == 2);  // ends at the truncation, bootstraps from the final row
  CHECK(b.SliceLength(5, 3) == 0);  // a final row is not a step
  CHECK(b.SliceLength(6, 2) == 2);  // needs rows 7 and 8
  CHECK(b.SliceLength(6, 3) == 0);  // would need the open tail's row
  CHECK(b.SliceLength(8, 1) == 0);
}

TEST_CASE("ReplayBuffer samples valid slice starts uniformly") {
  ReplayBuffer b(1, 1, 2, {Capacity::Kind::kIterations, 10});
  Step(b, 0), Step(b, 1, false, true), Final(b, 2), Step(b, 3), Step(b, 4), Step(b, 5);
  // valid starts for horizon 2: 0, 1, 3 (4 would need the open tail as a row)
  core::Rng rng(1);
  std::map<int64_t, int> counts;
  constexpr int kDraws = 40000;
  for (int i = 0; i < kDraws; ++i) ++counts[b.SampleStart(rng, 2)];
  CHECK(counts.size() == 3);
  // binomial standard deviation sqrt(n p (1-p)) = 94 for p = 1/3
  for (int64_t row : {0, 1, 3}) CHECK(std::abs(counts[row] - kDraws / 3) < 5 * 94);
}

TEST_CASE("ReplayBuffer keeps the last n iterations, the one just collected included") {
  ReplayBuffer b(1, 1, 2, {Capacity::Kind::kIterations, 2});
  for (int it = 0; it < 4; ++it) {
    for (int i = 0; i < 3; ++i) Step(b, it * 10 + i);
    // what training sees: iterations it-1 and it, as trax's epochs -1 and -2
    b.EvictToCapacity();
    CHECK(b.num_steps() == (it == 0 ? 3 : 6));
    CHECK(b.obs(0)[0] == (it == 0 ? 0.0f : (it - 1) * 10.0f));
    CHECK(b.first_row_of_iteration() == (it == 0 ? 0 : 3));
    b.EndIteration();
  }
  CHECK(b.first_row_of_iteration() == 6);
}

TEST_CASE("ReplayBuffer with 50 iterations of 1000 steps trains on 50,000 steps, not 51,000") {
  ReplayBuffer b(1, 1, 2, {Capacity::Kind::kIterations, 50});
  for (int it = 0; it < 60; ++it) {
    for (int i = 0; i < 1000; ++i) Step(b, it);
    b.EvictToCapacity();
    CHECK(b.num_steps() == std::min(it + 1, 50) * 1000);
    b.EndIteration();
  }
}

TEST_CASE("ReplayBuffer keeps the last n steps, evicting final rows with their episodes") {
  ReplayBuffer b(1, 1, 2, {Capacity::Kind::kSteps, 4});
  Step(b, 0), Step(b, 1, false, true), Final(b, 2), Step(b, 3), Step(b, 4), Step(b, 5);
  b.EvictToCapacity();
  // 5 steps held, capacity 4: row 0 goes; then 1 step row + final
  CHECK(b.num_steps() == 4);
  CHECK(b.obs(0)[0] == 1.0f);
  CHECK(b.first_row_of_iteration() == 0);
  b.EndIteration();
  Step(b, 6);
  b.EvictToCapacity();
  CHECK(b.num_steps() == 4);
  CHECK(b.obs(0)[0] == 3.0f);  // the final row left with its step
  CHECK(b.first_row_of_iteration() == 3);
  b.EndIteration();
}

TEST_CASE("ReplayBuffer with a 50,000-step FIFO trains on at most 50,000 steps (xbpeng)") {
  ReplayBuffer b(1, 1, 2, {Capacity::Kind::kSteps, 50000});
  for (int it = 0; it < 30; ++it) {
    for (int i = 0; i < 2048; ++i) Step(b, it);
    b.EvictToCapacity();
    CHECK(b.num_steps() == std::min<int64_t>((it + 1) * 2048, 50000));
    b.EndIteration();
  }
}

TEST_CASE("ReplayBuffer save and load round-trip every field") {
  ReplayBuffer b(1, 1, 2, {Capacity::Kind::kIterations, 5});
  Step(b, 0), Step(b, 1, false, true), Final(b, 2);
  b.EndIteration();
  Step(b, 3);
  const double tail[] = {9.0};
  b.SetOpenTail(tail);
  core::Writer w;
  b.Save(w);
  ReplayBuffer c(1, 1, 2, {Capacity::Kind::kIterations, 5});
  core::Reader r(w.bytes(), "test");
  c.Load(r);
  core::Writer w2;
  c.Save(w2);
  CHECK(w.bytes() == w2.bytes());
  CHECK(c.has_open_tail());
  CHECK(c.open_tail()[0] == 9.0f);
  ReplayBuffer wrong(2, 1, 2, {Capacity::Kind::kIterations, 5});
  core::Reader r2(w.bytes(), "test");
  CHECK_THROWS(wrong.Load(r2));
}

}  // namespace
}  // namespace qwr::algorithms::replay
