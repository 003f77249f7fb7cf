#include "harness/progress.h"

#include <fmt/format.h>
#include <unistd.h>

#include <cmath>

#include "core/clock.h"

namespace qwr::harness {

Progress::Progress(std::FILE* out, int tty)
    : out_(out), tty_(tty >= 0 ? tty != 0 : ::isatty(::fileno(out)) != 0) {}

Progress::~Progress() { Finish(); }

void Progress::Start(double done) {
  start_done_ = done;
  start_ = std::chrono::steady_clock::now();
}

void Progress::Update(double done, double total, const std::string& unit,
                      const std::string& status) {
  const auto now = std::chrono::steady_clock::now();
  if (start_done_ < 0) Start(done);
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const double rate = elapsed > 0 ? (done - start_done_) / elapsed : 0;
  const double eta = rate > 0 ? (total - done) / rate : NAN;
  Line(fmt::format("{} | {:.0f}/{:.0f} {} | {:.1f} {}/s | ETA {}", status, done, total, unit, rate,
                   unit, core::FormatDuration(eta)));
}

void Progress::Line(const std::string& line) {
  if (tty_) {
    std::fprintf(out_, "\r\033[K%s", line.c_str());
    line_open_ = true;
  } else {
    std::fprintf(out_, "%s\n", line.c_str());
  }
  std::fflush(out_);
}

std::string FormatIterationLine(const IterationLine& l) {
  // a number or "-"
  auto number = [](double v, const char* format) {
    return std::isfinite(v) ? fmt::format(fmt::runtime(format), v) : std::string("-");
  };
  return fmt::format(
      "{} | iter {}/{} | {}/{} steps | {} elapsed, ETA {} | eval {} | train return {} | critic "
      "loss {} | {:.0f} steps/s",
      l.name, l.iteration, l.iterations, l.env_steps, l.budget_steps,
      core::FormatDuration(l.elapsed_seconds), core::FormatDuration(l.eta_seconds),
      number(l.eval_return, "{:.1f}"), number(l.train_return, "{:.1f}"),
      number(l.critic_loss, "{:.4g}"), l.steps_per_second);
}

void Progress::Finish() {
  if (line_open_) std::fprintf(out_, "\n");
  line_open_ = false;
  std::fflush(out_);
}

}  // namespace qwr::harness
