#include "sweeps/runner.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <chrono>
#include <filesystem>
#include <map>
#include <set>
#include <thread>

#include "test_util.h"

namespace qwr::sweeps {
namespace {

namespace fs = std::filesystem;
using testing::Lines;
using testing::Slurp;
using testing::TempDir;

std::vector<Cell> MakeCells(int n) {
  std::vector<Cell> cells;
  for (int i = 0; i < n; ++i) {
    Cell c;
    c.index = i;
    c.label = "L/" + std::to_string(i % 2);
    c.env = "Env";
    c.seed = static_cast<uint64_t>(i);
    c.run_id = "run" + std::to_string(i);
    cells.push_back(c);
  }
  return cells;
}

// a child running `script` with $1 = the cell index and $2 = the work folder
RunnerOptions ShellOptions(const TempDir& dir, const std::string& script, int jobs) {
  RunnerOptions o;
  o.jobs = jobs;
  o.log_dir = dir / "logs";
  o.progress = nullptr;
  o.command = [script, work = dir.str()](const Cell& c) {
    return std::vector<std::string>{"/bin/sh", "-c", script, "sh", std::to_string(c.index), work};
  };
  return o;
}

bool Exists(const std::string& path) { return fs::exists(path); }

// the process group ids of every live (non-zombie) process
std::set<int> LiveProcessGroups() {
  std::set<int> groups;
  for (const auto& entry : fs::directory_iterator("/proc")) {
    const std::string name = entry.path().filename().string();
    if (name.empty() || !std::all_of(name.begin(), name.end(), ::isdigit)) continue;
    const std::string stat = Slurp(entry.path().string() + "/stat");
    const size_t close = stat.rfind(')');
    if (close == std::string::npos) continue;
    char state = 0;
    int ppid = 0, pgrp = 0;
    if (std::sscanf(stat.c_str() + close + 1, " %c %d %d", &state, &ppid, &pgrp) != 3) continue;
    if (state != 'Z' && state != 'X') groups.insert(pgrp);
  }
  return groups;
}

void WaitForLines(const std::string& path, size_t n, double timeout_s) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (Lines(Slurp(path)).size() < n && std::chrono::steady_clock::now() < end) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

TEST_CASE("The runner keeps N children running at a time and finishes every cell") {
  TempDir dir("jobs");
  fs::create_directories(dir / "running");
  // each child marks itself running, records how many are running, works, and unmarks itself
  const std::string script =
      "touch \"$2/running/$1\"; ls \"$2/running\" | wc -l > \"$2/count.$1\"; sleep 0.3; "
      "rm \"$2/running/$1\"; touch \"$2/done.$1\"";
  const RunReport report = RunCells(MakeCells(6), ShellOptions(dir, script, /*jobs=*/2));
  int max_running = 0;
  for (int i = 0; i < 6; ++i) {
    CHECK(Exists(dir / ("done." + std::to_string(i))));
    max_running = std::max(max_running, std::stoi(Slurp(dir / ("count." + std::to_string(i)))));
  }
  CHECK(max_running == 2);
  CHECK(report.done == 6);
  CHECK(report.ExitCode() == 0);
  for (const CellResult& r : report.cells) CHECK(r.status == CellStatus::kDone);
}

TEST_CASE("Each cell's output goes to a sanitized log file named after the cell") {
  TempDir dir("logs");
  const std::vector<Cell> cells = MakeCells(2);
  CHECK(LogFileName(cells[1]) == "1-L_1-Env-1.log");
  const RunReport report =
      RunCells(cells, ShellOptions(dir, "echo out-$1; echo err-$1 >&2", /*jobs=*/1));
  REQUIRE(report.done == 2);
  const std::string log = Slurp(dir / "logs/1-L_1-Env-1.log");
  CHECK_THAT(log,
             Catch::Contains("out-1") && Catch::Contains("err-1") && Catch::Contains("attempt 1"));
  CHECK(report.cells[1].log_path == dir / "logs/1-L_1-Env-1.log");
}

TEST_CASE("A failing cell is retried up to the limit and reported while the others complete") {
  TempDir dir("retry");
  // cell 1 always fails, cell 2 fails once then succeeds
  const std::string script =
      "echo try >> \"$2/tries.$1\"; "
      "if [ \"$1\" = 1 ]; then exit 1; fi; "
      "if [ \"$1\" = 2 ] && [ $(wc -l < \"$2/tries.$1\") -lt 2 ]; then exit 4; fi; "
      "touch \"$2/done.$1\"";
  RunnerOptions options = ShellOptions(dir, script, /*jobs=*/2);
  options.retries = 2;
  const RunReport report = RunCells(MakeCells(4), options);
  CHECK(Lines(Slurp(dir / "tries.1")).size() == 3);  // 1 + retries attempts
  CHECK(Lines(Slurp(dir / "tries.2")).size() == 2);
  CHECK(report.cells[1].status == CellStatus::kFailed);
  CHECK(report.cells[1].attempts == 3);
  CHECK(report.cells[1].exit_code == 1);
  CHECK(report.cells[2].status == CellStatus::kDone);
  CHECK(report.cells[2].attempts == 2);
  for (int i : {0, 2, 3}) CHECK(Exists(dir / ("done." + std::to_string(i))));
  CHECK(report.done == 3);
  CHECK(report.failed == 1);
  CHECK(report.ExitCode() == 1);
  // every attempt appends to the one log
  const std::string log = Slurp(report.cells[1].log_path);
  CHECK_THAT(log, Catch::Contains("attempt 1") && Catch::Contains("attempt 3"));
}

TEST_CASE("A usage error (exit 2) is not retried") {
  TempDir dir("usage");
  RunnerOptions options = ShellOptions(dir, "echo try >> \"$2/tries\"; exit 2", /*jobs=*/1);
  options.retries = 3;
  const RunReport report = RunCells(MakeCells(1), options);
  CHECK(Lines(Slurp(dir / "tries")).size() == 1);
  CHECK(report.cells[0].status == CellStatus::kFailed);
  CHECK(report.ExitCode() == 1);
}

TEST_CASE("Cells the done predicate accepts are skipped") {
  TempDir dir("skip");
  RunnerOptions options = ShellOptions(dir, "touch \"$2/ran.$1\"", /*jobs=*/2);
  options.is_done = [](const Cell& c) { return c.index % 2 == 0; };
  const RunReport report = RunCells(MakeCells(5), options);
  for (int i = 0; i < 5; ++i) CHECK(Exists(dir / ("ran." + std::to_string(i))) == (i % 2 == 1));
  CHECK(report.skipped == 3);
  CHECK(report.done == 2);
  CHECK(report.cells[0].status == CellStatus::kSkipped);
  CHECK(report.ExitCode() == 0);
}

// an idempotent, resumable fake cell: skips when done, else records its pid once its signal
// trap is set (the point a test may signal it) and works until released ("$2/go" for every
// cell, "$2/go.<cell>" for one), then records completion once. On SIGTERM/SIGINT it stops its
// work, waits for it to end (so nothing of the cell holds its log) and exits 75 (interrupted).
const char* kResumableCell =
    "if [ -e \"$2/done.$1\" ]; then exit 0; fi; "
    "trap 'kill $s 2>/dev/null; wait $s; echo $1 >> \"$2/interrupted\"; exit 75' TERM INT; "
    "echo $$ >> \"$2/pids\"; "
    "until [ -e \"$2/go\" ] || [ -e \"$2/go.$1\" ]; do sleep 0.05 & s=$!; wait $s; done; "
    "echo $1 >> \"$2/completions\"; touch \"$2/done.$1\"";

TEST_CASE("A SIGKILLed sweep leaves no children running and a re-run finishes each cell once") {
  TempDir dir("kill");
  const std::vector<Cell> cells = MakeCells(6);
  RunnerOptions options = ShellOptions(dir, kResumableCell, /*jobs=*/2);
  options.is_done = [&dir](const Cell& c) {
    return fs::exists(dir / ("done." + std::to_string(c.index)));
  };

  // the sweep runs in a process of its own, killed once the second pair of cells is working:
  // cells 0 and 1 are released from the start, 2 and 3 work until killed
  testing::Spit(dir / "go.0", "");
  testing::Spit(dir / "go.1", "");
  const pid_t sweep = ::fork();
  REQUIRE(sweep >= 0);
  if (sweep == 0) ::_exit(RunCells(cells, options).ExitCode());
  WaitForLines(dir / "completions", 2, /*timeout_s=*/60);
  WaitForLines(dir / "pids", 4, /*timeout_s=*/60);
  REQUIRE(Lines(Slurp(dir / "pids")).size() == 4);
  REQUIRE(::kill(sweep, SIGKILL) == 0);
  int status = 0;
  REQUIRE(::waitpid(sweep, &status, 0) == sweep);
  CHECK(WIFSIGNALED(status));

  // the orphans got SIGTERM from the kernel and stop: no process of their groups stays alive
  std::set<int> groups;
  for (const std::string& line : Lines(Slurp(dir / "pids"))) groups.insert(std::stoi(line));
  REQUIRE(groups.size() == 4);
  bool alive = true;
  for (int wait = 0; wait < 600 && alive; ++wait) {
    const std::set<int> live = LiveProcessGroups();
    alive = std::any_of(groups.begin(), groups.end(), [&](int g) { return live.count(g) > 0; });
    if (alive) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  CHECK_FALSE(alive);
  // the two released cells completed, the two working ones were interrupted
  const size_t completed = Lines(Slurp(dir / "completions")).size();
  CHECK(completed == 2);
  CHECK(Lines(Slurp(dir / "interrupted")).size() == 2);

  // the re-run skips the two finished cells and runs the rest to completion, each exactly once
  testing::Spit(dir / "go", "");
  const RunReport report = RunCells(cells, options);
  CHECK(report.skipped == static_cast<int>(completed));
  CHECK(report.done == 6 - static_cast<int>(completed));
  CHECK(report.ExitCode() == 0);
  std::map<std::string, int> completions;
  for (const std::string& line : Lines(Slurp(dir / "completions"))) ++completions[line];
  CHECK(completions.size() == 6);
  for (const auto& [cell, n] : completions) {
    INFO("cell " << cell);
    CHECK(n == 1);
  }
}

TEST_CASE("SIGINT to the sweep is forwarded: children exit 75 and the sweep reports interrupted") {
  TempDir dir("sigint");
  const std::vector<Cell> cells = MakeCells(5);
  RunnerOptions options = ShellOptions(dir, kResumableCell, /*jobs=*/2);
  options.is_done = [&dir](const Cell& c) {
    return fs::exists(dir / ("done." + std::to_string(c.index)));
  };

  // the sweep process writes its report's counts before exiting with its exit code
  const pid_t sweep = ::fork();
  REQUIRE(sweep >= 0);
  if (sweep == 0) {
    const RunReport r = RunCells(cells, options);
    testing::Spit(dir / "report",
                  fmt::format("{} {} {} {} {}\n", r.done, r.interrupted, r.not_started, r.failed,
                              static_cast<int>(r.stopped_by_signal)));
    ::_exit(r.ExitCode());
  }
  // both running cells have their trap set and work until signalled
  WaitForLines(dir / "pids", 2, /*timeout_s=*/60);
  REQUIRE(Lines(Slurp(dir / "pids")).size() == 2);
  REQUIRE(::kill(sweep, SIGINT) == 0);
  int status = 0;
  REQUIRE(::waitpid(sweep, &status, 0) == sweep);
  REQUIRE(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 75);
  // done, interrupted, not started, failed, stopped by a signal
  CHECK(Slurp(dir / "report") == "0 2 3 0 1\n");
  CHECK(Lines(Slurp(dir / "interrupted")).size() == 2);

  // re-running the same sweep (its cells released now) continues and completes
  testing::Spit(dir / "go", "");
  const RunReport report = RunCells(cells, options);
  CHECK(report.done == 5);
  CHECK(report.ExitCode() == 0);
}

TEST_CASE("The runner restores its signal mask and rejects bad options") {
  TempDir dir("opts");
  sigset_t before, after;
  pthread_sigmask(SIG_SETMASK, nullptr, &before);
  RunCells(MakeCells(1), ShellOptions(dir, "true", /*jobs=*/1));
  pthread_sigmask(SIG_SETMASK, nullptr, &after);
  for (int s : {SIGINT, SIGTERM, SIGCHLD, SIGHUP}) {
    CHECK(sigismember(&before, s) == sigismember(&after, s));
  }
  CHECK_THROWS_AS(RunCells(MakeCells(1), ShellOptions(dir, "true", /*jobs=*/0)), core::UsageError);
}

TEST_CASE("Progress goes out as plain lines with counts and a summary when not on a TTY") {
  TempDir dir("progress");
  RunnerOptions options = ShellOptions(dir, "exit $(( $1 == 1 ))", /*jobs=*/1);
  std::FILE* out = std::fopen((dir / "progress").c_str(), "w");
  REQUIRE(out != nullptr);
  options.progress = out;
  options.tty = 0;
  const RunReport report = RunCells(MakeCells(3), options);
  std::fclose(out);
  const std::string text = Slurp(dir / "progress");
  CHECK(report.ExitCode() == 1);
  CHECK_THAT(text, Catch::Contains("sweep: 3 cells, 0 already done, 3 to run with 1 job"));
  CHECK_THAT(text, Catch::Contains("cell 1 (L/1, Env, seed 1) FAILED with exit code 1"));
  CHECK_THAT(text, Catch::Contains(": 2 done, 0 skipped (already done), 1 failed"));
  CHECK(text.find('\r') == std::string::npos);
}

TEST_CASE("On a TTY progress is one line redrawn in place") {
  TempDir dir("tty");
  RunnerOptions options = ShellOptions(dir, "sleep 0.6", /*jobs=*/1);
  std::FILE* out = std::fopen((dir / "progress").c_str(), "w");
  REQUIRE(out != nullptr);
  options.progress = out;
  options.tty = 1;
  RunCells(MakeCells(2), options);
  std::fclose(out);
  const std::string text = Slurp(dir / "progress");
  // the status line is redrawn after a carriage return and a clear-line escape
  CHECK_THAT(text, Catch::Contains("\r\033[Ksweep: 0/2 done (0 skipped), 1 running"));
  CHECK_THAT(text, Catch::Contains("ETA"));
}

TEST_CASE("Off a TTY a status line is printed periodically") {
  TempDir dir("periodic");
  RunnerOptions options = ShellOptions(dir, "sleep 0.5", /*jobs=*/1);
  std::FILE* out = std::fopen((dir / "progress").c_str(), "w");
  REQUIRE(out != nullptr);
  options.progress = out;
  options.tty = 0;
  options.report_every_s = 0.2;
  RunCells(MakeCells(2), options);
  std::fclose(out);
  CHECK_THAT(Slurp(dir / "progress"), Catch::Contains("sweep: 1/2 done (0 skipped), 1 running"));
}

TEST_CASE("A cell becomes a qwr run command line with its overrides as --set flags") {
  Cell c;
  c.label = "QWR-LSE";
  c.algo = "qwr";
  c.preset = "quick";
  c.overrides = {{"aggregate", "lse"}, {"temperature", "0.5"}};
  c.env = "Hopper";
  c.seed = 3;
  c.budget_steps = 10000;
  const std::vector<std::string> expected = {"/bin/qwr",
                                             "run",
                                             "--algo",
                                             "qwr",
                                             "--env",
                                             "Hopper",
                                             "--preset",
                                             "quick",
                                             "--set",
                                             "aggregate=lse",
                                             "--set",
                                             "temperature=0.5",
                                             "--seed",
                                             "3",
                                             "--steps",
                                             "10000",
                                             "--db",
                                             "r.sqlite",
                                             "--label",
                                             "QWR-LSE",
                                             "--sweep",
                                             "quick",
                                             "--checkpoint-dir",
                                             "ck"};
  RunCommandOptions options;
  options.qwr_binary = "/bin/qwr";
  options.db = "r.sqlite";
  options.sweep = "quick";
  options.checkpoint_dir = "ck";
  CHECK(QwrRunCommand(c, options) == expected);
  // environment options follow the overrides as --env-set flags (issue 24)
  Cell with_env = c;
  with_env.env_overrides = {{"reset_noise_scale", "0.1"}};
  std::vector<std::string> env_expected = expected;
  env_expected.insert(env_expected.begin() + 12, {"--env-set", "reset_noise_scale=0.1"});
  CHECK(QwrRunCommand(with_env, options) == env_expected);
  // a sweep with --rerun-stale passes it on (issue 21)
  RunCommandOptions rerun = options;
  rerun.rerun_stale = true;
  std::vector<std::string> with_flag = expected;
  with_flag.push_back("--rerun-stale");
  CHECK(QwrRunCommand(c, rerun) == with_flag);
  // a sweep with a deadline gives each run its stop time (issue 21)
  RunCommandOptions deadline = options;
  deadline.stop_at = 1800000000.25;
  std::vector<std::string> with_stop = expected;
  with_stop.insert(with_stop.end(), {"--stop-at", "1800000000.250"});
  CHECK(QwrRunCommand(c, deadline) == with_stop);
  // an empty preset is the declared defaults, never qwr run's own default preset (issue 22)
  c.preset.clear();
  options.checkpoint_dir.clear();
  const auto no_preset = QwrRunCommand(c, options);
  const auto flag = std::find(no_preset.begin(), no_preset.end(), "--preset");
  REQUIRE(flag != no_preset.end());
  CHECK(*(flag + 1) == "defaults");
  CHECK(no_preset.back() == "quick");
}

TEST_CASE("A cell running elsewhere (exit 73) or diverged (exit 3) is neither failed nor retried") {
  TempDir dir("elsewhere");
  RunnerOptions options = ShellOptions(
      dir, "echo try >> \"$2/tries$1\"; if [ $1 = 0 ]; then exit 73; fi; exit 3", /*jobs=*/1);
  options.retries = 3;
  const RunReport report = RunCells(MakeCells(2), options);
  CHECK(Lines(Slurp(dir / "tries0")).size() == 1);
  CHECK(Lines(Slurp(dir / "tries1")).size() == 1);
  CHECK(report.cells[0].status == CellStatus::kElsewhere);
  CHECK(report.cells[1].status == CellStatus::kDiverged);
  CHECK(report.failed == 0);
  CHECK(report.elsewhere == 1);
  CHECK(report.diverged == 1);
  // the sweep is not complete here (a cell trains elsewhere), but nothing failed
  CHECK(report.ExitCode() == 75);
  CHECK(CellStatusName(CellStatus::kElsewhere) == "running elsewhere");
}

TEST_CASE("A cell whose log another sweep holds locked is left to that sweep, log untouched") {
  TempDir dir("locked");
  RunnerOptions options = ShellOptions(dir, "echo ran >> \"$2/ran$1\"", /*jobs=*/2);
  const std::vector<Cell> cells = MakeCells(2);
  fs::create_directories(options.log_dir);
  const std::string log = (fs::path(options.log_dir) / LogFileName(cells[0])).string();
  const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  REQUIRE(fd >= 0);
  REQUIRE(::flock(fd, LOCK_EX | LOCK_NB) == 0);
  const RunReport report = RunCells(cells, options);
  ::close(fd);
  CHECK(report.cells[0].status == CellStatus::kElsewhere);
  CHECK(report.cells[1].status == CellStatus::kDone);
  CHECK_FALSE(Exists(dir / "ran0"));
  CHECK(Exists(dir / "ran1"));
  CHECK(Slurp(log).empty());
}

}  // namespace
}  // namespace qwr::sweeps
