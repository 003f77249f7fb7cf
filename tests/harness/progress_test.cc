#include "harness/progress.h"

#include <catch2/catch.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <string>
#include <thread>

namespace qwr::harness {
namespace {

// everything a Progress on a temporary file (styled by `tty`) wrote while `use` ran and when
// it was destroyed
std::string Written(int tty, const std::function<void(Progress&)>& use) {
  std::FILE* file = std::tmpfile();
  REQUIRE(file != nullptr);
  {
    Progress progress(file, tty);
    use(progress);
  }
  std::fflush(file);
  std::rewind(file);
  std::string out;
  for (int c; (c = std::fgetc(file)) != EOF;) out.push_back(static_cast<char>(c));
  std::fclose(file);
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
  const std::string out = Written(/*tty=*/0, [](Progress& progress) {
    CHECK_FALSE(progress.tty());
    // the first update starts the clock: no rate yet, so no ETA
    progress.Update(/*done=*/0, /*total=*/10, "cells", "sweep");
    progress.Finish();
  });
  CHECK(out == "sweep | 0/10 cells | 0.0 cells/s | ETA ?\n");
}

TEST_CASE("Progress on a terminal rewrites one line and ends it once") {
  // the destructor finishes the line
  const std::string out = Written(/*tty=*/1, [](Progress& progress) {
    CHECK(progress.tty());
    progress.Update(/*done=*/3, /*total=*/10, "steps", "run");
  });
  CHECK(out == "\r\033[Krun | 3/10 steps | 0.0 steps/s | ETA ?\n");
}

TEST_CASE("After Start the first progress line has a rate and an ETA") {
  const std::string out = Written(/*tty=*/0, [](Progress& progress) {
    progress.Start(/*done=*/0);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    progress.Update(/*done=*/500, /*total=*/1000, "steps", "run");
  });
  CHECK(out.find("500/1000 steps") != std::string::npos);
  CHECK(out.find(" 0.0 steps/s") == std::string::npos);
  CHECK(out.find("ETA ?") == std::string::npos);
}

TEST_CASE("Without Start the first update is the start and shows no rate yet") {
  const std::string out = Written(/*tty=*/0, [](Progress& progress) {
    progress.Update(/*done=*/500, /*total=*/1000, "steps", "run");
  });
  CHECK(out.find("0.0 steps/s | ETA ?") != std::string::npos);
}

}  // namespace
}  // namespace qwr::harness
