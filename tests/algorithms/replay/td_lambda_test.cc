#include "algorithms/replay/td_lambda.h"

#include <catch2/catch.hpp>

namespace qwr::algorithms::replay {
namespace {

TEST_CASE("TD(lambda) over a full slice equals the weighted n-step returns worked by hand") {
  const double r[] = {1, 2, 3}, v[] = {10, 20, 30};
  const bool term[] = {false, false, false};
  // G1 = 1 + .9*10 = 10; G2 = 1 + .9*2 + .81*20 = 19; G3 = 1 + 1.8 + .81*3 + .729*30 = 27.1;
  // weights (1-λ), (1-λ)λ, λ^2 with λ = .5: 5 + 4.75 + 6.775
  CHECK(TdLambdaTarget(3, r, term, v, 0.9, 0.5) == Approx(16.525).epsilon(1e-12));
}

TEST_CASE("TD(lambda) bootstraps a terminal inside the slice with zero") {
  const double r[] = {1, 2}, v[] = {10, 999};
  const bool term[] = {false, true};
  // td1 = 2 (terminal); td0 = 1 + .9 * (.5*10 + .5*2)
  CHECK(TdLambdaTarget(2, r, term, v, 0.9, 0.5) == Approx(6.4).epsilon(1e-12));
}

TEST_CASE("TD(lambda) bootstraps a truncation inside the slice from the last real state") {
  const double r[] = {1, 2}, v[] = {10, 50};
  const bool term[] = {false, false};
  // td1 = 2 + .9*50 = 47; td0 = 1 + .9 * (.5*10 + .5*47)
  CHECK(TdLambdaTarget(2, r, term, v, 0.9, 0.5) == Approx(26.65).epsilon(1e-12));
}

TEST_CASE("TD(lambda) with lambda 0 is the one-step target and with lambda 1 the T-step return") {
  const double r[] = {1, 2, 3}, v[] = {10, 20, 30};
  const bool term[] = {false, false, false};
  CHECK(TdLambdaTarget(3, r, term, v, 0.9, 0.0) == Approx(10.0));
  CHECK(TdLambdaTarget(3, r, term, v, 0.9, 1.0) == Approx(27.1));
}

}  // namespace
}  // namespace qwr::algorithms::replay
