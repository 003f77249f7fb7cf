#include "harness/progress.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <string>

namespace qwr::harness {
namespace {

// everything written to `file` so far
std::string Contents(std::FILE* file) {
  std::fflush(file);
  std::rewind(file);
  std::string out;
  for (int c; (c = std::fgetc(file)) != EOF;) out.push_back(static_cast<char>(c));
  return out;
}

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

TEST_CASE("Progress off a terminal writes one plain line per update") {
  std::FILE* file = std::tmpfile();
  REQUIRE(file != nullptr);
  {
    Progress progress(file, /*tty=*/0);
    CHECK_FALSE(progress.tty());
    // the first update starts the clock: no rate yet, so no ETA
    progress.Update(/*done=*/0, /*total=*/10, "cells", "sweep");
    progress.Finish();
  }
  CHECK(Contents(file) == "sweep | 0/10 cells | 0.0 cells/s | ETA ?\n");
  std::fclose(file);
}

TEST_CASE("Progress on a terminal rewrites one line and ends it once") {
  std::FILE* file = std::tmpfile();
  REQUIRE(file != nullptr);
  {
    Progress progress(file, /*tty=*/1);
    CHECK(progress.tty());
    progress.Update(/*done=*/3, /*total=*/10, "steps", "run");
  }  // the destructor finishes the line
  const std::string out = Contents(file);
  CHECK(out == "\r\033[Krun | 3/10 steps | 0.0 steps/s | ETA ?\n");
  std::fclose(file);
}

}  // namespace
}  // namespace qwr::harness
