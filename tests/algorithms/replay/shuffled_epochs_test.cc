#include "algorithms/replay/shuffled_epochs.h"

#include <catch2/catch.hpp>
#include <map>
#include <vector>

namespace qwr::algorithms::replay {
namespace {

TEST_CASE("Shuffled epochs give every row once per epoch, as xbpeng's minibatches") {
  // xbpeng awr_agent.py:255-316 with N = 10 rows and B = 4: reshuffle every ceil(10/4) = 3
  // steps; steps 0-2 take positions 0..11 mod 10 of one order, so rows 0 and 1 of it twice
  ShuffledEpochs epochs;
  for (int64_t r = 100; r < 110; ++r) epochs.mutable_rows().push_back(r);
  core::Rng rng(/*seed=*/5);
  std::vector<int64_t> batch(4);
  for (int epoch = 0; epoch < 50; ++epoch) {
    std::map<int64_t, int> seen;
    for (int step = 3 * epoch; step < 3 * epoch + 3; ++step) {
      epochs.Fill(step, rng, batch);
      for (int64_t r : batch) ++seen[r];
    }
    // 12 draws over 10 rows: every row at least once, two rows twice
    REQUIRE(seen.size() == 10);
    int twice = 0;
    for (const auto& [row, count] : seen) {
      CHECK(row >= 100);
      CHECK(row < 110);
      CHECK(count <= 2);
      twice += count == 2;
    }
    CHECK(twice == 2);
  }
}

TEST_CASE("Shuffled epochs with one step per epoch never repeat a row within a batch") {
  ShuffledEpochs epochs;
  for (int64_t r = 0; r < 8; ++r) epochs.mutable_rows().push_back(r);
  core::Rng rng(/*seed=*/6);
  std::vector<int64_t> batch(8);
  for (int step = 0; step < 20; ++step) {
    epochs.Fill(step, rng, batch);
    std::map<int64_t, int> seen;
    for (int64_t r : batch) ++seen[r];
    CHECK(seen.size() == 8);
  }
  ShuffledEpochs empty;
  CHECK_THROWS(empty.Fill(0, rng, batch));
}

}  // namespace
}  // namespace qwr::algorithms::replay
