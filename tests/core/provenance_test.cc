// Results versions per component (issue 21): the stored forms and what they stand for.
#include "core/provenance.h"

#include <catch2/catch.hpp>
#include <set>
#include <string>

namespace qwr::core {
namespace {

TEST_CASE("A stored results_version maps to per-component versions") {
  const ResultsVersions current = CurrentResultsVersions("qwr", "mujoco");
  CHECK(current.Text() == "core:3,qwr:3,mujoco:3");
  // older code: one number for every component; none at all: every component at 1
  CHECK(StoredResultsVersions(std::string("3"), "qwr", "mujoco") == current);
  CHECK(StoredResultsVersions(std::string("2"), "qwr", "mujoco").Text() == "core:2,qwr:2,mujoco:2");
  CHECK(StoredResultsVersions(std::nullopt, "qwr", "mujoco").Text() == "core:1,qwr:1,mujoco:1");
  // the per-component form, in any order, with components of other runs ignored
  CHECK(StoredResultsVersions(std::string("mujoco:3,core:3,awr:1,qwr:3"), "qwr", "mujoco") ==
        current);
  CHECK(StaleComponents(current, current).empty());
  CHECK(
      StaleComponents(StoredResultsVersions(std::string("core:3,qwr:2,mujoco:3"), "qwr", "mujoco"),
                      current) == "qwr 2 (this binary computes 3)");
  // a component the list lacks, or an unreadable value, is stale
  CHECK_FALSE(
      StaleComponents(StoredResultsVersions(std::string("core:3,qwr:3"), "qwr", "mujoco"), current)
          .empty());
  CHECK_FALSE(
      StaleComponents(StoredResultsVersions(std::string("93core:3"), "qwr", "mujoco"), current)
          .empty());
  const ResultsVersions junk = StoredResultsVersions(std::string("3x"), "qwr", "mujoco");
  CHECK(junk.unreadable == "3x");
  CHECK_THAT(StaleComponents(junk, current), Catch::Contains("unreadable"));
}

TEST_CASE("Every component has a version and no algorithm is named like a suite") {
  std::set<std::string> names = {"core"};
  for (const ComponentVersion& c : kComponentResultsVersions) {
    CHECK(c.version > 0);
    CHECK(names.insert(c.component).second);
    CHECK(ComponentResultsVersion(c.component) == c.version);
  }
  CHECK(ComponentResultsVersion("core") == kCoreResultsVersion);
  CHECK(ComponentResultsVersion("no-such-algorithm") == 0);
}

TEST_CASE("ProvenanceField reads one key of key=value lines") {
  const std::string text = "results_version=core:3,qwr:3,toy:3\ncode_version=abc\r\nx=1=2\n";
  CHECK(ProvenanceField(text, "results_version") == "core:3,qwr:3,toy:3");
  CHECK(ProvenanceField(text, "code_version") == "abc");
  CHECK(ProvenanceField(text, "x") == "1=2");
  CHECK_FALSE(ProvenanceField(text, "results").has_value());
}

}  // namespace
}  // namespace qwr::core
