// Theorem 2 on the enumerated chain (algorithms/qwr/theorem2.h), as the report computes it: the
// production QWR actor update reaches π* within 0.01 nats, and its chain is the chain of
// envs/toy/chain.h.
#include "algorithms/qwr/theorem2.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <cstddef>

#include "envs/toy/chain.h"

namespace qwr::algorithms::qwr {
namespace {

TEST_CASE("QWR's actor update reaches pi* on the enumerated chain within 0.01 nats") {
  const Theorem2Result r = RunTheorem2();
  REQUIRE(r.kl.size() == static_cast<size_t>(Theorem2Options{}.actor_steps) + 1);
  INFO("KL before " << r.kl.front() << ", after " << r.kl.back());
  CHECK(r.kl.back() <= 0.01);
  CHECK(r.kl.front() > 100 * r.kl.back());
  // π* is not μ: near the goal it goes right almost surely, and π follows it in every state
  CHECK(r.pi_star_right.back() > 0.99);
  for (size_t k = 0; k < r.pi_right.size(); ++k) {
    CHECK(std::abs(r.pi_right[k] - r.pi_star_right[k]) < 0.01);
  }
}

TEST_CASE("Theorem 2's default chain is the toy chain's grid") {
  CHECK(Theorem2Options{}.states == envs::Chain::kGoalIndex);
  CHECK(RunTheorem2().pi_star_right.size() == static_cast<size_t>(envs::Chain::kGoalIndex));
}

}  // namespace
}  // namespace qwr::algorithms::qwr
