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

// issue 24, item 2
TEST_CASE("An iteration's progress line has k/N, elapsed, ETA, eval, train return, critic loss") {
  IterationLine line;
  line.name = "qwr-quick Hopper seed 0";
  line.iteration = 3;
  line.iterations = 100;
  line.env_steps = 3000;
  line.budget_steps = 100000;
  line.elapsed_seconds = 65;
  line.eta_seconds = 3725;
  line.eval_return = 216.84;
  line.train_return = 98.06;
  line.critic_loss = 0.012345;
  line.steps_per_second = 2487.4;
  CHECK(FormatIterationLine(line) ==
        "qwr-quick Hopper seed 0 | iter 3/100 | 3000/100000 steps | 1m05s elapsed, ETA 1h02m | "
        "eval 216.8 | train return 98.1 | critic loss 0.01235 | 2487 steps/s");
  // no episode ended, no critic, no rate yet: dashes and a question mark, never a made-up 0
  line.train_return = NAN;
  line.critic_loss = NAN;
  line.eta_seconds = NAN;
  const std::string text = FormatIterationLine(line);
  CHECK(text.find("ETA ? | ") != std::string::npos);
  CHECK(text.find("train return - | critic loss - | ") != std::string::npos);
}

TEST_CASE("Progress lines are rewritten in place on a terminal and one per update otherwise") {
  const std::string plain = Written(/*tty=*/0, [](Progress& progress) {
    progress.Line("a");
    progress.Line("b");
  });
  CHECK(plain == "a\nb\n");
  const std::string tty = Written(/*tty=*/1, [](Progress& progress) {
    progress.Line("a");
    progress.Line("b");
  });
  CHECK(tty == "\r\033[Ka\r\033[Kb\n");
}

}  // namespace
}  // namespace qwr::harness
