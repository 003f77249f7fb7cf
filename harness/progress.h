// Progress output of a long job: one updating line on a terminal, a plain line per update
// otherwise (logs, Slurm, pipes).
#ifndef QWR_HARNESS_PROGRESS_H_
#define QWR_HARNESS_PROGRESS_H_

#include <chrono>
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

// "1h02m", "3m05s", "12s".
std::string FormatDuration(double seconds);

}  // namespace qwr::harness

#endif  // QWR_HARNESS_PROGRESS_H_
