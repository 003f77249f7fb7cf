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
