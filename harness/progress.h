// Progress output of a long job: one updating line on a terminal, a plain line per update
// otherwise (logs, Slurm, pipes).
#ifndef QWR_HARNESS_PROGRESS_H_
#define QWR_HARNESS_PROGRESS_H_

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>

namespace qwr::harness {

class Progress {
 public:
  // `out` is usually stderr; `tty` decides the style (isatty of out by default).
  explicit Progress(std::FILE* out = stderr, int tty = -1);
  ~Progress();

  // Marks the start of the work: `done` units before it, now. Without it the first Update is
  // the start (and can show no rate).
  void Start(double done);
  // One update: `done` of `total` units, a free-form status text; rate and ETA are computed
  // from the units done since Start (or the first Update).
  void Update(double done, double total, const std::string& unit, const std::string& status);
  // One update whose text the caller made (FormatIterationLine).
  void Line(const std::string& line);
  // Ends the updating line.
  void Finish();
  bool tty() const { return tty_; }

 private:
  std::FILE* out_;
  bool tty_;
  bool line_open_ = false;
  double start_done_ = -1;
  std::chrono::steady_clock::time_point start_;
};

// One iteration of a training run, as its progress line tells it.
struct IterationLine {
  std::string name;        // "qwr-quick Hopper seed 0"
  int64_t iteration = 0;   // iterations done
  int64_t iterations = 0;  // of the budget
  int64_t env_steps = 0, budget_steps = 0;
  double elapsed_seconds = 0;  // since this process started training
  double eta_seconds = NAN;    // NaN: not known yet
  double eval_return = NAN;    // the iteration's evaluation
  double train_return = NAN;   // mean of the training episodes that ended in it; NaN: none did
  double critic_loss = NAN;    // NaN: the agent has no critic loss
  double steps_per_second = 0;
};

// "qwr-quick Hopper seed 0 | iter 3/4 | 1500/2000 steps | 12s elapsed, ETA 4s | eval 216.8 |
// train return 98.1 | critic loss 0.0123 | 2487 steps/s" (a missing number is "-").
std::string FormatIterationLine(const IterationLine& line);

}  // namespace qwr::harness

#endif  // QWR_HARNESS_PROGRESS_H_
