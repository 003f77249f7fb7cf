// The cost model of `qwr sweep --deadline` and the campaign's status, and the duration text of
// --deadline.
#include "harness/cost.h"

#include <catch2/catch.hpp>
#include <limits>

#include "core/clock.h"
#include "core/error.h"

namespace qwr::harness {
namespace {

TEST_CASE("durations: units, sums and refusals", "[cost]") {
  CHECK(core::ParseDuration("--deadline", "90") == 90);
  CHECK(core::ParseDuration("--deadline", "45m") == 2700);
  CHECK(core::ParseDuration("--deadline", "2h") == 7200);
  CHECK(core::ParseDuration("--deadline", "1h30m") == 5400);
  CHECK(core::ParseDuration("--deadline", "1.5h") == 5400);
  CHECK(core::ParseDuration("--deadline", "1d") == 86400);
  for (const char* bad : {"", "0", "-5m", "inf", "nan", "2x", "1h30", "h", "0x10"}) {
    INFO(bad);
    CHECK_THROWS_AS(core::ParseDuration("--deadline", bad), core::UsageError);
  }
  CHECK_THROWS_WITH(core::ParseDuration("--deadline", "soon"),
                    Catch::Contains("--deadline 'soon' is not a duration"));
}

TEST_CASE("iterations of a budget follow steps_per_iteration", "[cost]") {
  CHECK(IterationsFor("gamma=0.99\nsteps_per_iteration=1000\n", 100000) == 100);
  // AWR-Peng: 2048 steps per iteration, the last one short
  CHECK(IterationsFor("steps_per_iteration=2048\n", 100000) == 49);
  CHECK(IterationsFor("", 2500) == 3);
  // issue 26, item 10: the largest budget --steps takes rounds up without overflowing
  constexpr int64_t kMax = std::numeric_limits<int64_t>::max();
  CHECK(IterationsFor("steps_per_iteration=500\n", kMax) == kMax / 500 + 1);
  CHECK(IterationsFor("steps_per_iteration=1\n", kMax) == kMax);
  CHECK(IterationsFor("", 3000) == 3);
}

TEST_CASE("the cost model: the recent measured mean, else the stated default", "[cost]") {
  CostModel model;
  CHECK(model.PerIteration("QWR-LSE", "Hopper", "qwr", "paper").seconds_per_iteration == 45);
  CHECK_THAT(model.PerIteration("QWR-LSE", "Hopper", "qwr", "paper").source,
             Catch::StartsWith("default for qwr paper"));
  CHECK(model.PerIteration("x", "Hopper", "qwr", "quick").seconds_per_iteration ==
        kDefaultSecondsPerIteration);
  // 30 old iterations of 100 s, then 20 recent ones of 40 s: only the recent ones count
  for (int i = 0; i < 30; ++i) model.Add("QWR-LSE", "Hopper", /*recorded=*/i, /*seconds=*/100);
  for (int i = 30; i < 50; ++i) model.Add("QWR-LSE", "Hopper", /*recorded=*/i, /*seconds=*/40);
  const CostEstimate e = model.PerIteration("QWR-LSE", "Hopper", "qwr", "paper");
  CHECK(e.seconds_per_iteration == 40);
  CHECK_THAT(e.source, Catch::StartsWith("measured: last 20 iterations"));
  // another env of the same label is not measured
  CHECK(model.PerIteration("QWR-LSE", "Walker2d", "qwr", "paper").seconds_per_iteration == 45);
}

}  // namespace
}  // namespace qwr::harness
