#include "core/spaces.h"

#include <catch2/catch.hpp>

namespace qwr::core {
namespace {

TEST_CASE("A box action space has one double per dimension and prints its common bounds") {
  const ActionSpace box = ActionSpace::Box({-1, -1, -1}, {1, 1, 1});
  CHECK_FALSE(box.discrete());
  CHECK(box.size() == 3);
  CHECK(box.n == 0);
  CHECK(box.ToString() == "Box(3, [-1, 1])");
  CHECK(ActionSpace::Box({-0.4, -0.4}, {0.25, 0.25}).ToString() == "Box(2, [-0.4, 0.25])");
}

TEST_CASE("A box whose dimensions differ in their bounds prints only its dimension") {
  CHECK(ActionSpace::Box({-1, -2}, {1, 1}).ToString() == "Box(2)");
  CHECK(ActionSpace::Box({-1, -1}, {1, 2}).ToString() == "Box(2)");
  CHECK(ActionSpace::Box({}, {}).ToString() == "Box(0)");
  CHECK(ActionSpace::Box({}, {}).size() == 0);
}

TEST_CASE("A discrete action space travels as one double and prints its count") {
  const ActionSpace d = ActionSpace::Discrete(6);
  CHECK(d.discrete());
  CHECK(d.size() == 1);
  CHECK(d.n == 6);
  CHECK(d.low.empty());
  CHECK(d.ToString() == "Discrete(6)");
}

TEST_CASE("The observation size is the product of the observation shape") {
  CHECK(Spaces{{11}, ActionSpace::Discrete(2)}.obs_size() == 11);
  CHECK(Spaces{{4, 10, 10}, ActionSpace::Discrete(3)}.obs_size() == 400);
  CHECK(Spaces{{}, ActionSpace::Discrete(3)}.obs_size() == 1);  // a scalar
}

}  // namespace
}  // namespace qwr::core
