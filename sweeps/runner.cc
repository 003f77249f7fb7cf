#include "sweeps/runner.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <pthread.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <ctime>
#include <deque>
#include <filesystem>
#include <map>
#include <set>

#include "core/clock.h"
#include "core/error.h"
#include "core/interrupt.h"
#include "core/params.h"
#include "core/strings.h"
#include "sweeps/child_process.h"

namespace qwr::sweeps {
namespace {

using Clock = std::chrono::steady_clock;

// one running child
struct Running {
  size_t cell = 0;  // position in the cells vector
  pid_t pid = 0;
  Clock::time_point started;
};

class Runner {
 public:
  Runner(const std::vector<Cell>& cells, const RunnerOptions& options)
      : cells_(cells), options_(options), report_() {
    report_.cells.resize(cells.size());
    tty_ = options.tty >= 0 ? options.tty == 1
                            : (options.progress != nullptr && ::isatty(::fileno(options.progress)));
  }

  RunReport Run() {
    if (options_.jobs < 1) throw core::UsageError("--jobs must be at least 1");
    if (options_.retries < 0) throw core::UsageError("--retries must not be negative");
    if (!options_.command) throw core::UsageError("the runner needs a command builder");
    std::error_code ec;
    std::filesystem::create_directories(options_.log_dir, ec);
    if (ec) {
      throw core::RuntimeError(
          fmt::format("cannot create log folder '{}': {}", options_.log_dir, ec.message()));
    }

    // cells already done are skipped; the rest queue up in plan order
    for (size_t i = 0; i < cells_.size(); ++i) {
      report_.cells[i].log_path =
          (std::filesystem::path(options_.log_dir) / LogFileName(cells_[i])).string();
      if (options_.is_done && options_.is_done(cells_[i])) {
        report_.cells[i].status = CellStatus::kSkipped;
        ++report_.skipped;
      } else {
        pending_.push_back(i);
      }
    }
    Print(fmt::format("sweep: {} cells, {} already done, {} to run with {} job{}; logs in {}\n",
                      cells_.size(), report_.skipped, pending_.size(), options_.jobs,
                      options_.jobs == 1 ? "" : "s", options_.log_dir));

    // the runner takes SIGINT/SIGTERM/SIGHUP/SIGCHLD synchronously while it runs
    sigset_t wanted;
    sigemptyset(&wanted);
    for (int s : {SIGINT, SIGTERM, SIGHUP, SIGCHLD}) sigaddset(&wanted, s);
    sigset_t old_mask;
    pthread_sigmask(SIG_BLOCK, &wanted, &old_mask);
    start_ = Clock::now();
    // a stop that reached the process before the runner took the signals over
    if (core::StopRequested()) OnStopSignal(core::StopSignal() > 0 ? core::StopSignal() : SIGTERM);
    try {
      Loop(wanted);
    } catch (...) {
      // never leave children behind: stop them, wait, then report the error
      Forward(SIGTERM);
      while (!running_.empty()) Reap(/*block=*/true);
      Drain(wanted);
      pthread_sigmask(SIG_SETMASK, &old_mask, nullptr);
      throw;
    }
    Drain(wanted);
    pthread_sigmask(SIG_SETMASK, &old_mask, nullptr);

    for (size_t i : pending_) {
      report_.cells[i].status = CellStatus::kNotStarted;
      ++report_.not_started;
    }
    Summary();
    return report_;
  }

 private:
  void Loop(const sigset_t& wanted) {
    auto last_plain = Clock::now();
    while (true) {
      // fill free slots unless stopping: the first pending cell that fits before the deadline
      while (!stopping_ && static_cast<int>(running_.size()) < options_.jobs) {
        const auto next =
            std::find_if(pending_.begin(), pending_.end(), [&](size_t i) { return Fits(i); });
        if (next == pending_.end()) break;
        const size_t i = *next;
        pending_.erase(next);
        Launch(i);  // may find the cell running elsewhere and not start it
      }
      if (running_.empty() && (pending_.empty() || stopping_ || !AnyFits())) break;
      if (tty_) StatusLine();

      // wait for a child to end, a signal, or the next progress tick
      timespec timeout{0, 250 * 1000 * 1000};
      const int sig = sigtimedwait(&wanted, nullptr, &timeout);
      if (sig == SIGINT || sig == SIGTERM || sig == SIGHUP) OnStopSignal(sig);
      Reap(/*block=*/false);
      if (!tty_ && options_.report_every_s > 0 &&
          std::chrono::duration<double>(Clock::now() - last_plain).count() >=
              options_.report_every_s) {
        last_plain = Clock::now();
        Print(StatusText() + "\n");
      }
    }
    if (tty_ && options_.progress != nullptr) std::fputs("\r\033[K", options_.progress);
  }

  double ClockNow() const { return options_.clock ? options_.clock() : core::WallClock(); }

  double Predicted(size_t i) {
    auto [it, fresh] = predicted_.try_emplace(i, 0.0);
    if (fresh && options_.predict) it->second = options_.predict(cells_[i]);
    return it->second;
  }

  // whether cell i may start now: no deadline, or predicted to end by it (said once per cell)
  bool Fits(size_t i) {
    if (!options_.deadline) return true;
    const double left = *options_.deadline - ClockNow();
    if (Predicted(i) <= left) return true;
    if (told_unfit_.insert(i).second) {
      const Cell& c = cells_[i];
      Event(fmt::format(
          "cell {} ({}, {}, seed {}) is predicted to take {}, {} before the "
          "deadline: not started",
          c.index, core::TerminalSafe(c.label), c.env, c.seed, core::FormatDuration(Predicted(i)),
          core::FormatDuration(std::max(0.0, left))));
    }
    return false;
  }

  bool AnyFits() {
    return std::any_of(pending_.begin(), pending_.end(), [&](size_t i) { return Fits(i); });
  }

  void OnStopSignal(int sig) {
    ++signals_;
    report_.stopped_by_signal = true;
    stopping_ = true;
    // the first two signals are forwarded as they came (children checkpoint and exit 75); a
    // third one kills
    const int forward = signals_ >= 3 ? SIGKILL : (sig == SIGHUP ? SIGTERM : sig);
    Event(fmt::format("sweep: {} received; {} {} running cell{}{}", strsignal(sig),
                      forward == SIGKILL ? "killing" : "stopping", running_.size(),
                      running_.size() == 1 ? "" : "s",
                      forward == SIGKILL ? "" : " (they checkpoint; signal twice more to kill)"));
    Forward(forward);
  }

  void Forward(int sig) {
    for (const Running& r : running_) {
      // the child leads its own process group; fall back to the pid before it has set it up
      if (::kill(-r.pid, sig) != 0) ::kill(r.pid, sig);
    }
  }

  void Launch(size_t i) {
    const Cell& cell = cells_[i];
    CellResult& result = report_.cells[i];
    const std::vector<std::string> argv = options_.command(cell);
    if (argv.empty()) throw core::UsageError("the command builder returned an empty command");
    ++result.attempts;

    const int log =
        ::open(result.log_path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
    if (log < 0) {
      throw core::RuntimeError(
          fmt::format("cannot open log '{}': {}", result.log_path, std::strerror(errno)));
    }
    // the lock lives as long as the child's copies of the descriptor: while another sweep's
    // child runs this cell, its log is locked and the cell is left to it
    if (::flock(log, LOCK_EX | LOCK_NB) != 0) {
      const int err = errno;
      ::close(log);
      if (err != EWOULDBLOCK) {
        throw core::RuntimeError(
            fmt::format("cannot lock log '{}': {}", result.log_path, std::strerror(err)));
      }
      result.status = CellStatus::kElsewhere;
      ++report_.elsewhere;
      Event(fmt::format(
          "cell {} ({}, {}, seed {}) is running elsewhere (another sweep holds "
          "its log {}); left to it",
          cell.index, core::TerminalSafe(cell.label), cell.env, cell.seed, result.log_path));
      return;
    }
    internal::WriteAll(
        log, fmt::format("=== {} cell {} ({}, {}, seed {}, run {}) attempt {}\n$ {}\n",
                         core::FormatLocalTime(std::time(nullptr), "%Y-%m-%d %H:%M:%S"), cell.index,
                         cell.label, cell.env, cell.seed, cell.run_id, result.attempts,
                         internal::CommandLine(argv)));
    pid_t pid = 0;
    try {
      pid = internal::SpawnLogged(argv, log);
    } catch (...) {
      ::close(log);
      throw;
    }
    ::close(log);  // the child holds the log (and its lock) now
    running_.push_back({i, pid, Clock::now()});
  }

  // collects finished children; blocks for one when `block` is set
  void Reap(bool block) {
    for (size_t k = 0; k < running_.size();) {
      int status = 0;
      const pid_t got = ::waitpid(running_[k].pid, &status, block && k == 0 ? 0 : WNOHANG);
      if (got == 0 || (got < 0 && errno == EINTR)) {
        ++k;
        continue;
      }
      const Running r = running_[k];
      running_.erase(running_.begin() + static_cast<long>(k));
      const int code = got < 0             ? internal::kExecFailedCode
                       : WIFEXITED(status) ? WEXITSTATUS(status)
                                           : 128 + WTERMSIG(status);
      Finish(r, code, got > 0 && WIFSIGNALED(status));
      if (block) return;
    }
  }

  void Finish(const Running& r, int code, bool signaled) {
    const Cell& cell = cells_[r.cell];
    CellResult& result = report_.cells[r.cell];
    result.exit_code = code;
    result.seconds = std::chrono::duration<double>(Clock::now() - r.started).count();
    std::string name = fmt::format("cell {} ({}, {}, seed {})", cell.index,
                                   core::TerminalSafe(cell.label), cell.env, cell.seed);
    if (options_.predict) {
      name += fmt::format(" [predicted {}, actual {}]", core::FormatDuration(Predicted(r.cell)),
                          core::FormatDuration(result.seconds));
    }
    if (code == 0) {
      result.status = CellStatus::kDone;
      ++report_.done;
      done_seconds_ += result.seconds;
      Event(fmt::format("{} done in {}", name, core::FormatDuration(result.seconds)));
    } else if (code == core::kExitBusy) {
      result.status = CellStatus::kElsewhere;
      ++report_.elsewhere;
      Event(fmt::format("{} is running elsewhere (another trainer holds it); left to it; log: {}",
                        name, result.log_path));
    } else if (code == core::kExitDiverged) {
      result.status = CellStatus::kDiverged;
      ++report_.diverged;
      Event(
          fmt::format("{} diverged (deterministic: not retried); log: {}", name, result.log_path));
    } else if (code == core::kExitInterrupted || (signaled && stopping_)) {
      result.status = CellStatus::kInterrupted;
      ++report_.interrupted;
      Event(fmt::format("{} interrupted after {} (resumes on the next run)", name,
                        core::FormatDuration(result.seconds)));
    } else if (code != core::kExitUsage && result.attempts <= options_.retries && !stopping_) {
      Event(fmt::format("{} failed with exit code {} (attempt {} of {}); retrying; log: {}", name,
                        code, result.attempts, options_.retries + 1, result.log_path));
      pending_.push_back(r.cell);
    } else {
      result.status = CellStatus::kFailed;
      ++report_.failed;
      Event(fmt::format("{} FAILED with exit code {} after {} attempt{}; log: {}", name, code,
                        result.attempts, result.attempts == 1 ? "" : "s", result.log_path));
    }
  }

  // takes signals still pending before the old mask returns, so none is lost or fires late
  void Drain(const sigset_t& wanted) {
    timespec zero{0, 0};
    while (true) {
      const int sig = sigtimedwait(&wanted, nullptr, &zero);
      if (sig < 0) break;
      if (sig != SIGCHLD) report_.stopped_by_signal = true;
    }
  }

  std::string StatusText() const {
    const size_t total = cells_.size();
    const double elapsed = std::chrono::duration<double>(Clock::now() - start_).count();
    std::string eta = "--";
    if (report_.done > 0) {
      // remaining work at the mean duration of the cells done so far, spread over the jobs
      const double mean = done_seconds_ / report_.done;
      double remaining = static_cast<double>(pending_.size()) * mean;
      for (const Running& r : running_) {
        remaining +=
            std::max(0.0, mean - std::chrono::duration<double>(Clock::now() - r.started).count());
      }
      eta = core::FormatDuration(remaining / options_.jobs);
    }
    return fmt::format(
        "sweep: {}/{} done ({} skipped), {} running, {} failed, {} interrupted, "
        "elapsed {}, ETA {}",
        report_.done + report_.skipped, total, report_.skipped, running_.size(), report_.failed,
        report_.interrupted, core::FormatDuration(elapsed), eta);
  }

  void StatusLine() {
    if (options_.progress == nullptr) return;
    std::fputs(("\r\033[K" + StatusText()).c_str(), options_.progress);
    std::fflush(options_.progress);
  }

  // a line that stays: on a TTY it replaces the status line, which is redrawn afterwards
  void Event(const std::string& line) {
    if (options_.progress == nullptr) return;
    if (tty_) std::fputs("\r\033[K", options_.progress);
    Print(line + "\n");
  }

  void Print(const std::string& text) {
    if (options_.progress == nullptr) return;
    std::fputs(text.c_str(), options_.progress);
    std::fflush(options_.progress);
  }

  void Summary() {
    const double elapsed = std::chrono::duration<double>(Clock::now() - start_).count();
    std::string text = fmt::format(
        "sweep finished in {}: {} done, {} skipped (already done), {} failed, {} diverged, {} "
        "interrupted, {} running elsewhere, {} not started\n",
        core::FormatDuration(elapsed), report_.done, report_.skipped, report_.failed,
        report_.diverged, report_.interrupted, report_.elsewhere, report_.not_started);
    for (size_t i = 0; i < cells_.size(); ++i) {
      const CellResult& r = report_.cells[i];
      if (r.status != CellStatus::kFailed && r.status != CellStatus::kDiverged &&
          r.status != CellStatus::kElsewhere) {
        continue;
      }
      text += fmt::format("  {}: cell {} ({}, {}, seed {}), exit code {}, log {}\n",
                          CellStatusName(r.status), cells_[i].index,
                          core::TerminalSafe(cells_[i].label), cells_[i].env, cells_[i].seed,
                          r.exit_code, r.log_path);
    }
    if (report_.elsewhere > 0) {
      text += "cells running elsewhere are left to the process that trains them\n";
    }
    if (report_.ExitCode() == core::kExitInterrupted) {
      text += "sweep interrupted: run the same command again to continue\n";
    }
    Print(text);
  }

  const std::vector<Cell>& cells_;
  const RunnerOptions& options_;
  RunReport report_;
  bool tty_ = false;
  bool stopping_ = false;
  int signals_ = 0;
  std::deque<size_t> pending_;
  std::vector<Running> running_;
  Clock::time_point start_;
  double done_seconds_ = 0.0;
  std::map<size_t, double> predicted_;  // predicted wall seconds by cell position
  std::set<size_t> told_unfit_;
};

}  // namespace

int RunReport::ExitCode() const {
  if (stopped_by_signal || interrupted > 0 || not_started > 0) return core::kExitInterrupted;
  if (failed > 0) return 1;
  return elsewhere > 0 ? core::kExitInterrupted : 0;
}

std::string_view CellStatusName(CellStatus status) {
  switch (status) {
    case CellStatus::kSkipped:
      return "skipped";
    case CellStatus::kDone:
      return "done";
    case CellStatus::kFailed:
      return "failed";
    case CellStatus::kInterrupted:
      return "interrupted";
    case CellStatus::kNotStarted:
      return "not started";
    case CellStatus::kElsewhere:
      return "running elsewhere";
    case CellStatus::kDiverged:
      return "diverged";
  }
  return "failed";
}

std::string LogFileName(const Cell& cell) {
  std::string name = fmt::format("{}-{}-{}-{}", cell.index, cell.label, cell.env, cell.seed);
  for (char& c : name) {
    const bool ok = std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-';
    if (!ok) c = '_';
  }
  return name + ".log";
}

std::vector<std::string> QwrRunCommand(const Cell& cell, const RunCommandOptions& options) {
  std::vector<std::string> argv = {options.qwr_binary, "run",   "--algo",
                                   cell.algo,          "--env", cell.env};
  // an empty preset (a hand-made cell) is the declared defaults, as in a sweep file, never
  // qwr run's own default
  const std::string preset = cell.preset.empty() ? std::string(core::kDefaultsPreset) : cell.preset;
  argv.insert(argv.end(), {"--preset", preset});
  for (const auto& [k, v] : cell.overrides) argv.insert(argv.end(), {"--set", k + "=" + v});
  for (const auto& [k, v] : cell.env_overrides) {
    argv.insert(argv.end(), {"--env-set", k + "=" + v});
  }
  argv.insert(argv.end(),
              {"--seed", std::to_string(cell.seed), "--steps", std::to_string(cell.budget_steps),
               "--db", options.db, "--label", cell.label, "--sweep", options.sweep});
  if (!options.checkpoint_dir.empty()) {
    argv.insert(argv.end(), {"--checkpoint-dir", options.checkpoint_dir});
  }
  if (options.stop_at)
    argv.insert(argv.end(), {"--stop-at", fmt::format("{:.3f}", *options.stop_at)});
  if (options.rerun_stale) argv.push_back("--rerun-stale");
  return argv;
}

RunReport RunCells(const std::vector<Cell>& cells, const RunnerOptions& options) {
  return Runner(cells, options).Run();
}

}  // namespace qwr::sweeps
