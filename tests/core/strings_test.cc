#include "core/strings.h"

#include <catch2/catch.hpp>
#include <string>

#include "core/error.h"
#include "core/label.h"

namespace qwr::core {
namespace {

TEST_CASE("EditDistance is the Levenshtein distance, ignoring case") {
  // hand-worked: kitten → sitten → sittin → sitting
  CHECK(EditDistance("kitten", "sitting") == 3);
  CHECK(EditDistance("flaw", "lawn") == 2);
  CHECK(EditDistance("", "abc") == 3);
  CHECK(EditDistance("abc", "") == 3);
  CHECK(EditDistance("", "") == 0);
  CHECK(EditDistance("Hopper", "hOPPER") == 0);
  CHECK(EditDistance("ab", "ba") == 2);  // a transposition is two edits
  // symmetric
  CHECK(EditDistance("Walker2d", "walker") == EditDistance("walker", "Walker2d"));
}

TEST_CASE("Nearest picks the closest candidate, the first one on ties, nothing from none") {
  const std::vector<std::string> envs = {"HalfCheetah", "Hopper", "Walker2d"};
  CHECK(Nearest("hoper", envs) == "Hopper");
  CHECK(Nearest("walker", envs) == "Walker2d");
  CHECK(Nearest("xy", {"ab", "cd"}) == "ab");
  CHECK(Nearest("anything", {}).empty());
}

TEST_CASE("Join puts the separator between items only") {
  CHECK(Join({}) == "");
  CHECK(Join({"a"}) == "a");
  CHECK(Join({"a", "b", "c"}) == "a, b, c");
  CHECK(Join({"a", "b"}, "|") == "a|b");
}

TEST_CASE("ThrowUnknown names the kind, the name, the nearest valid one and all valid ones") {
  try {
    ThrowUnknown("environment", "Hoper", {"Hopper", "Humanoid"});
    FAIL("no exception");
  } catch (const UsageError& e) {
    CHECK(std::string(e.what()) ==
          "unknown environment 'Hoper' (did you mean 'Hopper'?); valid: Hopper, Humanoid");
  }
  CHECK_THROWS_WITH(ThrowUnknown("preset", "x", {}), "unknown preset 'x'; valid: ");
}

TEST_CASE("LabelProblem accepts the campaign's labels and names what is wrong with others") {
  for (const char* ok : {"QWR-LSE", "AWR-trax", "AWR (matched)", "x"})
    CHECK(LabelProblem(ok).empty());
  CHECK_THAT(LabelProblem(std::string(101, 'a')), Catch::Contains("101 bytes long"));
  CHECK(LabelProblem(std::string(100, 'a')).empty());
  CHECK_THAT(LabelProblem(" "), Catch::Contains("only spaces"));
  CHECK_THAT(LabelProblem("QWR "), Catch::Contains("ends with a space"));
  CHECK_THAT(LabelProblem("a\nb"), Catch::Contains("control character"));
  CHECK_THAT(LabelProblem("a\x1b[31m"), Catch::Contains("control character"));
}

}  // namespace
}  // namespace qwr::core
