#include "algorithms/qwr/aggregate.h"

#include <catch2/catch.hpp>

namespace qwr::algorithms::qwr {
namespace {

TEST_CASE("F on known inputs: avg weights by p, max is the maximum, lse is tau log mean exp") {
  const double x[] = {1.0, 2.0, 4.0}, p[] = {0.5, 0.25, 0.25};
  CHECK(AggregateValues(x, p, 3, Aggregate::kAvg, 1.0) == Approx(0.5 + 0.5 + 1.0));
  CHECK(AggregateValues(x, p, 3, Aggregate::kMax, 1.0) == 4.0);
  // log((e^1 + e^2 + e^4) / 3) with tau = 1
  CHECK(AggregateValues(x, p, 3, Aggregate::kLogSumExp, 1.0) ==
        Approx(std::log((std::exp(1.0) + std::exp(2.0) + std::exp(4.0)) / 3)));
}

TEST_CASE("LSE tends to the unweighted mean as tau grows and to the max as tau shrinks") {
  const double x[] = {-3.0, 0.5, 2.0, 7.0}, p[] = {0.25, 0.25, 0.25, 0.25};
  CHECK(AggregateValues(x, p, 4, Aggregate::kLogSumExp, 1e6) == Approx(6.5 / 4).epsilon(1e-5));
  CHECK(AggregateValues(x, p, 4, Aggregate::kLogSumExp, 1e-4) == Approx(7.0).epsilon(1e-3));
  // monotone in tau between the two limits
  double previous = 7.0;
  for (double tau : {0.1, 1.0, 10.0, 100.0}) {
    const double v = AggregateValues(x, p, 4, Aggregate::kLogSumExp, tau);
    CHECK(v < previous);
    CHECK(v > 6.5 / 4);
    previous = v;
  }
}

TEST_CASE("LSE is stable for reward-unit Q values of a thousand") {
  const float x[] = {1000.0f, 1001.0f}, p[] = {0.5f, 0.5f};
  const float v = AggregateValues(x, p, 2, Aggregate::kLogSumExp, 1.0);
  CHECK(std::isfinite(v));
  CHECK(v == Approx(1001.0 + std::log((std::exp(-1.0) + 1.0) / 2)).epsilon(1e-6));
}

}  // namespace
}  // namespace qwr::algorithms::qwr
