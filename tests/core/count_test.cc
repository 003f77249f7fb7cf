// Counts as people write them (issue 24, item 5).
#include "core/count.h"

#include <catch2/catch.hpp>
#include <cstdint>
#include <string>

#include "core/error.h"

namespace qwr::core {
namespace {

// issue 24, item 5
TEST_CASE("ParseCount reads digits, separators, scientific numbers and k/M/G suffixes") {
  constexpr int64_t kMax = INT64_MAX;
  auto count = [](const char* text) { return ParseCount("--steps", text, 1, kMax); };
  CHECK(count("100000") == 100000);
  CHECK(count("100_000") == 100000);
  CHECK(count("1_000_000") == 1000000);
  CHECK(count("1e5") == 100000);
  CHECK(count("1E5") == 100000);
  CHECK(count("2.5e4") == 25000);
  CHECK(count("100k") == 100000);
  CHECK(count("1.5M") == 1500000);
  CHECK(count("2G") == 2000000000);
  CHECK(count("10_0k") == 100000);
  // beyond 2^53 digits stay exact
  CHECK(count("9223372036854775807") == kMax);
  CHECK(ParseCount("--retries", "0", 0, 100) == 0);
  CHECK(ParseCount("--x", "-5", -10, 10) == -5);
  // not counts: each names the flag, the forms and what was given
  for (const char* bad : {"", "_", "1_", "_1", "1__0", "1.5", "1e-3", "k", "1x", "1K", "1m", "inf",
                          "nan", "0x10", "+5", "1e5.5", "1..0", " 1", "1 "}) {
    INFO(bad);
    CHECK_THROWS_WITH(count(bad), Catch::Contains("--steps expects an integer in [1, ") &&
                                      Catch::Contains("100_000, 1e5, 100k") &&
                                      Catch::Contains("got '" + std::string(bad) + "'"));
  }
  // out of range, never wrapped or saturated
  for (const char* big :
       {"99999999999999999999", "1e19", "1e400", "9223372036854775808", "10000000000G"}) {
    INFO(big);
    CHECK_THROWS_WITH(count(big), Catch::Contains("is out of range [1, "));
  }
  CHECK_THROWS_WITH(count("0"), Catch::Contains("--steps 0 is out of range [1, "));
  CHECK_THROWS_WITH(ParseCount("--jobs", "2k", 1, 1024),
                    Catch::Contains("--jobs 2k is out of range [1, 1024]"));
}

}  // namespace
}  // namespace qwr::core
