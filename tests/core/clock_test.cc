// The readable forms of durations and times (core/clock.h).
#include "core/clock.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <ctime>
#include <string>

namespace qwr::core {
namespace {

TEST_CASE("FormatDuration prints hours and minutes, minutes and seconds, or seconds") {
  CHECK(FormatDuration(3725) == "1h02m");
  CHECK(FormatDuration(185) == "3m05s");
  CHECK(FormatDuration(60) == "1m00s");
  CHECK(FormatDuration(59.4) == "59s");
  // issue 26, item 10: beyond a long's seconds (2^63 iterations of a minute), whole hours
  CHECK(FormatDuration(3.6e20) == "100000000000000000h");
  CHECK(FormatDuration(3.6e15) == "1000000000000h");
  CHECK(FormatDuration(0) == "0s");
  CHECK(FormatDuration(-1) == "?");
  CHECK(FormatDuration(NAN) == "?");
  CHECK(FormatDuration(INFINITY) == "?");
}

TEST_CASE("FormatLocalTime writes a time by its format, as strftime does") {
  const std::time_t t = 1797585902;
  std::tm tm{};
  localtime_r(&t, &tm);
  char expected[64];
  std::strftime(expected, sizeof(expected), "%Y-%m-%d %H:%M:%S", &tm);
  CHECK(FormatLocalTime(t, "%Y-%m-%d %H:%M:%S") == expected);
  CHECK(FormatLocalTime(t, "%Y").size() == 4);
  CHECK(FormatLocalTime(t, "").empty());
}

}  // namespace
}  // namespace qwr::core
