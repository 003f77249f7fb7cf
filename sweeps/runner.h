// The local runner: runs a plan's cells as child processes, N at a time, with per-cell log
// files, retries, sweep-level progress and clean interruption.
//
// Children run in their own process groups (so a terminal's Ctrl-C reaches only the runner,
// which forwards it) but never outlive the runner: each child asks the kernel for SIGTERM when
// the runner dies (PR_SET_PDEATHSIG), even by SIGKILL, so it checkpoints and stops.
#ifndef QWR_SWEEPS_RUNNER_H_
#define QWR_SWEEPS_RUNNER_H_

#include <cstdio>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "sweeps/plan.h"

namespace qwr::sweeps {

// How to run the cells.
struct RunnerOptions {
  int jobs = 1;     // children running at the same time
  int retries = 0;  // extra attempts for a failed cell (exit code other than 0, 2, 3, 73, 75)
  // one <index>-<label>-<env>-<seed>.log per cell; created if missing. The runner holds a lock on
  // a cell's log while its child runs: a second sweep finds it locked and leaves the cell alone
  std::string log_dir;
  // the argv of a cell's child (argv[0] is looked up on PATH), e.g. {"qwr", "run", ...}
  std::function<std::vector<std::string>(const Cell&)> command;
  // cells for which this returns true are skipped (already done); empty: run every cell
  std::function<bool(const Cell&)> is_done;
  std::FILE* progress = stderr;  // progress and summary; nullptr: silent
  int tty = -1;                  // 1: one updating line, 0: plain lines, -1: isatty(progress)
  double report_every_s = 30.0;  // period of the plain status lines (not on a TTY)
  // with a deadline (unix seconds of `clock`), a cell starts only when `predict` (its wall
  // seconds left) says it ends by then: the first pending cell in plan order that fits starts,
  // the others wait, and those that never fit are "not started"; each finished cell's line
  // gives its predicted and actual time. The children stop themselves at the deadline
  // (RunCommandOptions::stop_at).
  std::optional<double> deadline;
  std::function<double(const Cell&)> predict;
  std::function<double()> clock;  // default: core::WallClock
};

// What happened to one cell.
enum class CellStatus {
  kSkipped,      // done before this sweep started
  kDone,         // exit code 0
  kFailed,       // failed on every attempt, or a usage error (exit 2, never retried)
  kInterrupted,  // exit code 75 or stopped by a forwarded signal: resumable
  kNotStarted,   // the sweep was interrupted before the cell started
  kElsewhere,    // another process trains it (exit code 73, or its log is locked by another
                 // sweep): not a failure, not retried
  kDiverged,     // exit code 3: the run diverged; deterministic, so never retried
};

// "skipped", "done", "failed", "interrupted", "not started", "running elsewhere", "diverged".
std::string_view CellStatusName(CellStatus status);

// The outcome of one cell.
struct CellResult {
  CellStatus status = CellStatus::kNotStarted;
  int attempts = 0;
  int exit_code = 0;     // of the last attempt; 128 + signal when killed by a signal
  double seconds = 0.0;  // wall time of the last attempt
  std::string log_path;
};

// The outcome of a sweep.
struct RunReport {
  std::vector<CellResult> cells;  // by cell position in the vector given to RunCells
  int done = 0, skipped = 0, failed = 0, interrupted = 0, not_started = 0, elsewhere = 0,
      diverged = 0;
  bool stopped_by_signal = false;  // SIGINT/SIGTERM/SIGHUP reached the runner
  // 75 when interrupted (by a signal or a child), else 1 when any cell failed, else 75 when a
  // cell runs elsewhere (unfinished here), else 0 (done, skipped and diverged cells are final)
  int ExitCode() const;
};

// The log file name of a cell: "<index>-<label>-<env>-<seed>.log" with every character outside
// [A-Za-z0-9._-] replaced by '_'.
std::string LogFileName(const Cell& cell);

// Where a cell's `qwr run` child writes.
struct RunCommandOptions {
  std::string qwr_binary;         // path of the qwr binary (e.g. /proc/self/exe resolved)
  std::string db;                 // --db
  std::string sweep;              // --sweep: the sweep's name
  std::string checkpoint_dir;     // --checkpoint-dir; empty: qwr's default
  std::optional<double> stop_at;  // --stop-at (unix seconds): the sweep's deadline
  bool rerun_stale = false;       // --rerun-stale
};

// The argv of `qwr run` for a cell: --algo, --env, --preset (when set), one --set k=v per
// override, --seed, --steps, --db, --label, --sweep, --checkpoint-dir and --stop-at (when set)
// and --rerun-stale (when set).
std::vector<std::string> QwrRunCommand(const Cell& cell, const RunCommandOptions& options);

// Runs the cells; returns when every cell finished or, after SIGINT/SIGTERM (forwarded to the
// children), when every running child exited. The runner's signal dispositions and mask are
// restored before it returns. Throws core::UsageError for bad options.
RunReport RunCells(const std::vector<Cell>& cells, const RunnerOptions& options);

}  // namespace qwr::sweeps

#endif  // QWR_SWEEPS_RUNNER_H_
