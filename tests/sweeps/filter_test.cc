#include "sweeps/filter.h"

#include <catch2/catch.hpp>
#include <string>

#include "core/error.h"
#include "tests/sweeps/test_util.h"

namespace qwr::sweeps {
namespace {

// 3 labels (one with a grid value) x 2 envs x 2 seeds
Plan ThreeLabels() {
  Plan plan;
  plan.name = "t";
  int index = 0;
  for (const std::string label : {"QWR-LSE", "AWR-trax", "QWR-LSE temperature=0.5"}) {
    for (const std::string env : {"Hopper", "Walker2d"}) {
      for (uint64_t seed : {0, 1}) {
        Cell c;
        c.index = index++;
        c.label = label;
        c.algo = label.rfind("QWR", 0) == 0 ? "qwr" : "awr";
        c.preset = "paper";
        c.env = env;
        c.seed = seed;
        c.run_id = "id" + std::to_string(c.index);
        plan.cells.push_back(c);
      }
    }
  }
  return plan;
}

TEST_CASE(
    "A cell filter (--only) keeps the cells every filter accepts, in plan order with their "
    "indices") {
  const Plan plan = ThreeLabels();
  const Plan hopper_awr =
      FilterPlan(plan, {ParseCellFilter("label=AWR-trax,QWR-LSE"), ParseCellFilter("env=Hopper")});
  // QWR-LSE matches its grid variant too (the entry label)
  REQUIRE(hopper_awr.cells.size() == 6);
  for (const Cell& c : hopper_awr.cells) CHECK(c.env == "Hopper");
  CHECK(hopper_awr.cells[0].index == 0);
  CHECK(hopper_awr.cells[2].index == 4);
  CHECK(hopper_awr.cells[2].label == "AWR-trax");
  const Plan exact = FilterPlan(
      plan, {ParseCellFilter("label=QWR-LSE temperature=0.5"), ParseCellFilter("seed=1")});
  REQUIRE(exact.cells.size() == 2);
  CHECK(exact.cells[0].index == 9);
  CHECK(FilterPlan(plan, {}).cells.size() == plan.cells.size());
  CHECK(FilterPlan(plan, {ParseCellFilter("algo=awr")}).cells.size() == 4);
  CHECK(DescribeFilters({ParseCellFilter("label=A,B"), ParseCellFilter("env=Hopper")}) ==
        "label in {A, B}; env in {Hopper}");
}

TEST_CASE("A cell filter (--only) refuses unknown keys, empty values and values no cell has") {
  const Plan plan = ThreeLabels();
  CHECK_THROWS_AS(ParseCellFilter("lable=QWR-LSE"), core::UsageError);
  CHECK_THROWS_AS(ParseCellFilter("label"), core::UsageError);
  CHECK_THROWS_AS(ParseCellFilter("label=A,,B"), core::UsageError);
  try {
    FilterPlan(plan, {ParseCellFilter("env=Hoper")});
    FAIL("a value no cell has was accepted");
  } catch (const core::UsageError& e) {
    CHECK_THAT(e.what(), Catch::Contains("Hoper") && Catch::Contains("Hopper, Walker2d"));
  }
}

}  // namespace
}  // namespace qwr::sweeps
