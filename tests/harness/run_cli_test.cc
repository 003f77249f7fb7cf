// Acceptance tests of `qwr run`: the real binary is spawned, killed and signalled, and
// the database and checkpoint files it leaves are read back directly.
//
// "Bit-identical parameters" is checked on the checkpoint file: its experiment state (networks,
// optimizers, normalizer, replay buffer, every Rng, the env mid-episode, counters) must be the
// same bytes, after the header that holds the run's wall and CPU seconds. The evals,
// iteration_stats (all but the time/ keys), episodes and iterations tables are compared exactly,
// doubles by their bits.
#include <fcntl.h>
#include <pthread.h>
#include <signal.h>
#include <spawn.h>
#include <sqlite3.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <bit>
#include <catch2/catch.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "core/hash.h"
#include "core/process.h"
#include "core/provenance.h"
#include "core/rng.h"
#include "core/serialize.h"
#include "db/store.h"
#include "harness/run.h"
#include "tests/temp_dir.h"

extern char** environ;

namespace qwr::harness {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

constexpr int kExitInterrupted = 75;
// no child may take longer than this; a hung child fails the test instead of hanging it
constexpr double kChildTimeoutSeconds = 120;

using qwr::testing::TempDir;

// A spawned `qwr` whose stdout and stderr go to files.
struct Child {
  pid_t pid = -1;
  std::string out_path, err_path;
};

// How a child ended.
struct Outcome {
  int exit_code = -1;  // -1 if killed by a signal
  int signal = 0;
  std::string out, err;
};

std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string Joined(const std::vector<std::string>& args) {
  std::string out = "qwr";
  for (const auto& a : args) out += " " + a;
  return out;
}

// Starts `qwr args...`; `name` names its output files in `dir`.
Child Spawn(const std::vector<std::string>& args, const TempDir& dir, const std::string& name) {
  Child child{-1, dir / (name + ".out"), dir / (name + ".err")};
  std::vector<std::string> argv_store = {QWR_BINARY};
  argv_store.insert(argv_store.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : argv_store) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, child.out_path.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&actions, 2, child.err_path.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  const int rc = posix_spawn(&child.pid, QWR_BINARY, &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) throw std::runtime_error("posix_spawn failed for " + Joined(args));
  return child;
}

// Waits for the child (killing it after kChildTimeoutSeconds) and collects its output.
Outcome Wait(const Child& child) {
  const auto deadline = Clock::now() + std::chrono::duration<double>(kChildTimeoutSeconds);
  int status = 0;
  bool timed_out = false;
  while (true) {
    const pid_t r = waitpid(child.pid, &status, WNOHANG);
    if (r == child.pid) break;
    if (r < 0) throw std::runtime_error("waitpid failed");
    if (Clock::now() > deadline && !timed_out) {
      timed_out = true;
      kill(child.pid, SIGKILL);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  Outcome o;
  if (WIFEXITED(status)) o.exit_code = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) o.signal = WTERMSIG(status);
  o.out = Slurp(child.out_path);
  o.err = Slurp(child.err_path);
  if (timed_out) o.err += "\n[test: killed after the timeout]";
  return o;
}

int runs_spawned = 0;

// Runs `qwr args...` to completion.
Outcome RunQwr(const std::vector<std::string>& args, const TempDir& dir) {
  return Wait(Spawn(args, dir, "run" + std::to_string(runs_spawned++)));
}

// The small QWR configuration every resume test uses: ChainGrid's quick preset collects 500
// steps per iteration, so `steps` / 500 iterations.
// critic and actor steps per iteration: enough that an iteration lasts tens of milliseconds on
// an idle machine, so that a signal sent "within an iteration" finds the run still training
constexpr int kTrainSteps = 200;

std::vector<std::string> QwrArgs(const std::string& db, int64_t steps, uint64_t seed = 7) {
  return {"run",
          "--algo",
          "qwr",
          "--env",
          "ChainGrid",
          "--preset",
          "quick",
          "--set",
          "n_critic_steps=" + std::to_string(kTrainSteps),
          "--set",
          "n_actor_steps=" + std::to_string(kTrainSteps),
          "--seed",
          std::to_string(seed),
          "--db",
          db,
          "--steps",
          std::to_string(steps),
          "--eval-episodes",
          "3",
          "--quiet"};
}

// `args` and then `more`.
std::vector<std::string> With(std::vector<std::string> args, const std::vector<std::string>& more) {
  args.insert(args.end(), more.begin(), more.end());
  return args;
}

// `args` without --quiet: with the start line and the progress lines.
std::vector<std::string> Loud(std::vector<std::string> args) {
  std::erase(args, std::string("--quiet"));
  return args;
}

// The run id the CLI derives for QwrArgs (budget excluded).
std::string QwrRunId(uint64_t seed = 7) {
  RunOptions o;
  o.algo = "qwr";
  o.env = "ChainGrid";
  o.preset = "quick";
  o.overrides = {{"n_critic_steps", std::to_string(kTrainSteps)},
                 {"n_actor_steps", std::to_string(kTrainSteps)}};
  o.seed = seed;
  return ResolveRun(o).run_id;
}

std::string CheckpointOf(const std::string& db, const std::string& run_id) {
  return db + ".checkpoints/" + run_id + ".ckpt";
}

// The experiment state of a checkpoint: the payload (harness::CheckpointPayload checks its
// envelope and checksum) after the run id, code and results versions, wall and CPU seconds, the
// GEMM backend, the staged section (which must be empty: nothing is staged once a run is
// done) and, from format 6, the stored rows it belongs with (their digest covers wall and
// recorded times, which differ between equal runs).
std::string CheckpointState(const std::string& path) {
  uint64_t format = 0;
  const std::string payload = CheckpointPayload(core::ReadFile(path), path, &format);
  core::Reader in(payload, path);
  const std::string run_id = in.Str();
  const std::string version = in.Str();
  const std::string results_versions = in.Str();
  in.F64();
  in.F64();
  const std::string backend = in.Str();
  in.Tag("staged");
  CHECK(in.I64() == 0);
  CHECK(in.U64() == 0);
  const size_t rows = format >= 6 ? (8 + 4) + 16 : 0;
  const size_t header = (8 + run_id.size()) + (8 + version.size()) + (8 + results_versions.size()) +
                        16 + (8 + backend.size()) + (8 + 6) + 16 + rows;
  REQUIRE(payload.size() > header);
  return payload.substr(header);
}

// A checkpoint file around `payload` (what the harness writes: magic, format, checksum).
std::string CheckpointFile(const std::string& payload, uint64_t format = 6) {
  core::Writer out;
  out.Tag("qwr-checkpoint");
  out.U64(format);
  out.U64(core::Hash64(payload));
  out.Str(payload);
  return out.bytes();
}

std::string Bits(double v) { return std::to_string(std::bit_cast<uint64_t>(v)); }

// Every training result of a run as text, doubles by their bits; wall and CPU times excluded.
struct RunResults {
  std::vector<std::string> evals, stats, episodes, iterations;
  std::string state;  // the checkpoint's experiment state
  bool operator==(const RunResults&) const = default;
};

RunResults ReadResults(const std::string& db, const std::string& run_id) {
  db::StoreOptions existing;
  existing.create_if_missing = false;
  db::Store store = db::Store::Open(db, existing);
  RunResults r;
  for (const auto& e : store.Evals(run_id)) {
    r.evals.push_back(std::to_string(e.iteration) + " " + std::to_string(e.env_steps) + " " +
                      Bits(e.mean_return) + " " + Bits(e.std_return) + " " +
                      std::to_string(e.episodes));
  }
  for (const auto& s : store.IterationStats(run_id)) {
    if (s.key.rfind("time/", 0) == 0) continue;
    r.stats.push_back(std::to_string(s.iteration) + " " + std::to_string(s.env_steps) + " " +
                      s.key + " " + Bits(s.value));
  }
  for (const auto& e : store.Episodes(run_id)) {
    r.episodes.push_back(std::to_string(e.iteration) + " " + std::to_string(e.episode) + " " +
                         std::to_string(e.env_steps) + " " + Bits(e.episode_return) + " " +
                         std::to_string(e.length));
  }
  for (const auto& i : store.Iterations(run_id)) {
    r.iterations.push_back(std::to_string(i.iteration) + " " + std::to_string(i.env_steps));
  }
  // the checkpoint the run last wrote, wherever that is
  r.state = CheckpointState(store.GetRun(run_id)->checkpoint_path);
  return r;
}

void RequireSame(const RunResults& a, const RunResults& b) {
  CHECK(a.evals == b.evals);
  CHECK(a.stats == b.stats);
  CHECK(a.episodes == b.episodes);
  CHECK(a.iterations == b.iterations);
  // not CHECK(a.state == b.state): a mismatch would print megabytes
  const bool same_state = a.state == b.state;
  CHECK(same_state);
}

std::optional<db::RunRecord> ReadRun(const std::string& db, const std::string& run_id) {
  try {
    db::StoreOptions existing;
    existing.create_if_missing = false;
    existing.busy_timeout_seconds = 5;
    return db::Store::Open(db, existing).GetRun(run_id);
  } catch (const std::exception&) {
    return std::nullopt;  // not created yet
  }
}

// Polls the database until `done(run)` holds or the child exits; false if it exited first.
template <typename Pred>
bool WaitForRun(const Child& child, const std::string& db, const std::string& run_id, Pred done) {
  const auto deadline = Clock::now() + std::chrono::duration<double>(kChildTimeoutSeconds);
  while (Clock::now() < deadline) {
    if (const auto run = ReadRun(db, run_id); run && done(*run)) return true;
    // exited (not reaped: Wait collects it)
    siginfo_t info{};
    if (waitid(P_PID, child.pid, &info, WEXITED | WNOHANG | WNOWAIT) == 0 && info.si_pid != 0) {
      // it may have got there between the read above and its exit
      const auto last = ReadRun(db, run_id);
      return last && done(*last);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return false;
}

// True if nobody holds the database's write lock (a stopped process must not hold it, or the
// others would wait for it).
bool WriteLockFree(const std::string& db) {
  sqlite3* raw = nullptr;
  if (sqlite3_open(db.c_str(), &raw) != SQLITE_OK) {
    sqlite3_close(raw);
    return false;
  }
  sqlite3_busy_timeout(raw, 200);
  const bool free = sqlite3_exec(raw, "BEGIN IMMEDIATE", nullptr, nullptr, nullptr) == SQLITE_OK;
  if (free) sqlite3_exec(raw, "ROLLBACK", nullptr, nullptr, nullptr);
  sqlite3_close(raw);
  return free;
}

// How long a frozen child runs between two looks at its database: much shorter than one
// iteration (tens of milliseconds of training, kTrainSteps), so that it moves by at most one
// iteration between looks, whatever the load.
constexpr int kRunWindowMs = 3;

// The iterations the database holds for the run, -1 while it cannot tell (no file, no row, busy).
// One connection for many looks: a look costs a query, not an open.
int64_t IterationsNow(sqlite3*& raw, const std::string& db, const std::string& run_id) {
  if (raw == nullptr) {
    if (sqlite3_open_v2(db.c_str(), &raw, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) {
      sqlite3_close(raw);
      raw = nullptr;
      return -1;
    }
    sqlite3_busy_timeout(raw, 200);
  }
  sqlite3_stmt* stmt = nullptr;
  int64_t iterations = -1;
  if (sqlite3_prepare_v2(raw, "SELECT iterations FROM runs WHERE run_id = ?", -1, &stmt, nullptr) ==
          SQLITE_OK &&
      sqlite3_bind_text(stmt, 1, run_id.c_str(), -1, SQLITE_TRANSIENT) == SQLITE_OK &&
      sqlite3_step(stmt) == SQLITE_ROW) {
    iterations = sqlite3_column_int64(stmt, 0);
  }
  sqlite3_finalize(stmt);
  return iterations;
}

// Freezes the child (SIGSTOP) once the database shows at least `iterations` iterations, after a
// further `delay_ms` of running (or as soon as it commits one more), at a moment it holds no
// write lock, and returns the run as the database holds it then. Nothing of the run moves until
// SIGCONT, so a signal sent now lands at this point: inside an iteration, with the rest of the
// budget left. Nullopt if the child exited first (Wait collects it).
std::optional<db::RunRecord> FreezeAfter(const Child& child, const std::string& db,
                                         const std::string& run_id, int iterations, int delay_ms) {
  const auto deadline = Clock::now() + std::chrono::duration<double>(kChildTimeoutSeconds);
  sqlite3* raw = nullptr;
  std::optional<int64_t> reached;  // the iterations when the wait for the delay began
  double ran_ms = 0;
  std::optional<db::RunRecord> frozen;
  while (Clock::now() < deadline) {
    if (kill(child.pid, SIGSTOP) != 0) break;
    siginfo_t info{};
    if (waitid(P_PID, child.pid, &info, WSTOPPED | WEXITED | WNOWAIT) != 0 ||
        info.si_code != CLD_STOPPED) {
      break;
    }
    const int64_t now = IterationsNow(raw, db, run_id);
    if (now >= iterations) {
      if (!reached) reached = now;
      if ((ran_ms >= delay_ms || now > *reached) && WriteLockFree(db)) {
        frozen = ReadRun(db, run_id);
        break;
      }
    }
    const auto resumed = Clock::now();
    if (kill(child.pid, SIGCONT) != 0) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(kRunWindowMs));
    if (reached) {
      ran_ms += std::chrono::duration<double, std::milli>(Clock::now() - resumed).count();
    }
  }
  sqlite3_close(raw);
  return frozen;
}

// The seed of the random kill points: $QWR_TEST_KILL_SEED replays a failure.
uint64_t KillSeed() {
  if (const char* s = std::getenv("QWR_TEST_KILL_SEED")) return std::strtoull(s, nullptr, 10);
  return std::random_device{}();
}

// A delay of up to one iteration of the reference run in `db`, in milliseconds.
int DelayWithinIteration(core::Rng& rng, const std::string& db, const std::string& run_id) {
  db::StoreOptions existing;
  existing.create_if_missing = false;
  const auto iterations = db::Store::Open(db, existing).Iterations(run_id);
  REQUIRE(!iterations.empty());
  const double per_iteration = iterations.back().wall_seconds / iterations.size();
  return static_cast<int>(rng.Uniform() * per_iteration * 1000);
}

}  // namespace

TEST_CASE("A sweep cell's options give an empty preset the declared defaults, a named one as is",
          "[harness]") {
  const core::Overrides set = {{"batch_size", "32"}};
  const core::Overrides env_set = {};
  const RunOptions plain = CellRunOptions("qwr", "", set, env_set, "Hopper", 7);
  CHECK(plain.preset == core::kDefaultsPreset);
  CHECK(plain.algo == "qwr");
  CHECK(plain.env == "Hopper");
  CHECK(plain.seed == 7);
  CHECK(plain.overrides == set);
  // the same run as `qwr run --preset defaults`
  RunOptions by_hand;
  by_hand.algo = "qwr";
  by_hand.preset = std::string(core::kDefaultsPreset);
  by_hand.overrides = set;
  by_hand.env = "Hopper";
  by_hand.seed = 7;
  CHECK(ResolveRun(plain).run_id == ResolveRun(by_hand).run_id);
  CHECK(CellRunOptions("qwr", "quick", set, env_set, "Hopper", 7).preset == "quick");
}

TEST_CASE("A run killed with SIGKILL keeps every committed iteration and resumes bit-identically",
          "[harness][cli][resume]") {
  TempDir dir;
  const std::string ref_db = dir / "ref.sqlite", db = dir / "killed.sqlite";
  const std::string run_id = QwrRunId();
  constexpr int64_t kSteps = 4000;  // 8 iterations
  const Outcome ref = RunQwr(QwrArgs(ref_db, kSteps), dir);
  INFO(ref.err);
  REQUIRE(ref.exit_code == 0);
  const RunResults want = ReadResults(ref_db, run_id);
  REQUIRE(want.evals.size() == 8);

  const uint64_t seed = KillSeed();
  core::Rng rng(seed);
  // after 1..5 of the 8 iterations, within the next iteration: at least two are left to cut
  const int after_iterations = 1 + static_cast<int>(rng.UniformInt(5));
  const int delay_ms = DelayWithinIteration(rng, ref_db, run_id);
  std::printf("SIGKILL test: QWR_TEST_KILL_SEED=%llu -> kill %d ms into the iteration after %d\n",
              static_cast<unsigned long long>(seed), delay_ms, after_iterations);
  INFO("QWR_TEST_KILL_SEED=" << seed << ": kill " << delay_ms << " ms after iteration "
                             << after_iterations);

  const Child child = Spawn(QwrArgs(db, kSteps), dir, "killed");
  const auto frozen = FreezeAfter(child, db, run_id, after_iterations, delay_ms);
  REQUIRE(frozen);
  INFO("frozen after iteration " << frozen->iterations);
  REQUIRE(frozen->iterations < 8);
  // what the database holds at the kill (nothing moves while the child is stopped)
  db::Store store = db::Store::Open(db);
  const auto evals_before = store.Evals(run_id);
  const auto stats_before = store.IterationStats(run_id);
  const auto episodes_before = store.Episodes(run_id);
  REQUIRE(kill(child.pid, SIGKILL) == 0);
  const Outcome killed = Wait(child);
  REQUIRE(killed.signal == SIGKILL);

  // no data lost: a healthy file that still holds every row read before the kill
  CHECK(store.IntegrityCheck() == "ok");
  const auto evals_after = store.Evals(run_id);
  const auto stats_after = store.IterationStats(run_id);
  const auto episodes_after = store.Episodes(run_id);
  REQUIRE(evals_after.size() >= evals_before.size());
  REQUIRE(stats_after.size() >= stats_before.size());
  REQUIRE(episodes_after.size() >= episodes_before.size());
  for (size_t i = 0; i < evals_before.size(); ++i) {
    CHECK(evals_after[i].iteration == evals_before[i].iteration);
    CHECK(Bits(evals_after[i].mean_return) == Bits(evals_before[i].mean_return));
  }
  for (size_t i = 0; i < stats_before.size(); ++i) {
    CHECK(stats_after[i].key == stats_before[i].key);
    CHECK(Bits(stats_after[i].value) == Bits(stats_before[i].value));
  }
  for (size_t i = 0; i < episodes_before.size(); ++i) {
    CHECK(episodes_after[i].episode == episodes_before[i].episode);
    CHECK(Bits(episodes_after[i].episode_return) == Bits(episodes_before[i].episode_return));
  }
  // the killed process never reached the end
  const auto killed_run = store.GetRun(run_id);
  REQUIRE(killed_run);
  CHECK(killed_run->status == db::RunStatus::kRunning);
  CHECK(killed_run->iterations < 8);

  // the rerun takes over the dead holder's lease and finishes exactly as the straight run did
  const Outcome rerun = RunQwr(QwrArgs(db, kSteps), dir);
  INFO(rerun.err);
  REQUIRE(rerun.exit_code == 0);
  CHECK(store.GetRun(run_id)->status == db::RunStatus::kDone);
  CHECK(store.IntegrityCheck() == "ok");
  RequireSame(ReadResults(db, run_id), want);
}

TEST_CASE("SIGTERM mid-iteration exits 75 as interrupted and the rerun finishes bit-identically",
          "[harness][cli][resume]") {
  TempDir dir;
  const std::string ref_db = dir / "ref.sqlite", db = dir / "term.sqlite";
  const std::string run_id = QwrRunId();
  constexpr int64_t kSteps = 2500;  // 5 iterations
  const Outcome ref = RunQwr(QwrArgs(ref_db, kSteps), dir);
  INFO(ref.err);
  REQUIRE(ref.exit_code == 0);
  const RunResults want = ReadResults(ref_db, run_id);
  REQUIRE(want.evals.size() == 5);

  const uint64_t seed = KillSeed();
  core::Rng rng(seed);
  // after 1..3 of the 5 iterations, within the next iteration
  const int after_iterations = 1 + static_cast<int>(rng.UniformInt(3));
  const int delay_ms = DelayWithinIteration(rng, ref_db, run_id);
  std::printf("SIGTERM test: QWR_TEST_KILL_SEED=%llu -> signal %d ms into the iteration after %d\n",
              static_cast<unsigned long long>(seed), delay_ms, after_iterations);
  INFO("QWR_TEST_KILL_SEED=" << seed << ": SIGTERM " << delay_ms << " ms after iteration "
                             << after_iterations);

  const Child child = Spawn(QwrArgs(db, kSteps), dir, "term");
  const auto frozen = FreezeAfter(child, db, run_id, after_iterations, delay_ms);
  REQUIRE(frozen);
  INFO("frozen after iteration " << frozen->iterations);
  REQUIRE(frozen->iterations < 5);
  // the signal waits for the stopped child and is the first thing it gets when it runs again
  REQUIRE(kill(child.pid, SIGTERM) == 0);
  REQUIRE(kill(child.pid, SIGCONT) == 0);
  const Outcome term = Wait(child);
  INFO(term.err);
  REQUIRE(term.exit_code == kExitInterrupted);
  CHECK(term.err.find("interrupted by signal " + std::to_string(SIGTERM)) != std::string::npos);
  const auto run = ReadRun(db, run_id);
  REQUIRE(run);
  CHECK(run->status == db::RunStatus::kInterrupted);
  CHECK(run->message.find("resumable") != std::string::npos);
  CHECK(run->lease_host.empty());
  CHECK(run->iterations >= after_iterations);

  // issue 24: the dry run calls it partial, the rerun says where it resumes from
  const std::string at = std::to_string(run->iterations);
  const Outcome dry = RunQwr(With(QwrArgs(db, kSteps), {"--dry-run"}), dir);
  INFO(dry.out);
  CHECK(dry.exit_code == 0);
  CHECK(dry.out.find("status partial " + at + "/5\n") != std::string::npos);
  const Outcome rerun = RunQwr(Loud(QwrArgs(db, kSteps)), dir);
  INFO(rerun.err);
  REQUIRE(rerun.exit_code == 0);
  CHECK(rerun.err.find("resuming from iteration " + at + " of 5 (checkpoint " +
                       CheckpointOf(db, run_id) + ")") != std::string::npos);
  CHECK(rerun.err.find("extending") == std::string::npos);
  CHECK(ReadRun(db, run_id)->status == db::RunStatus::kDone);
  RequireSame(ReadResults(db, run_id), want);
}

TEST_CASE("Extending a finished QWR run to a larger budget equals a run made with that budget",
          "[harness][cli][resume]") {
  TempDir dir;
  const std::string direct_db = dir / "direct.sqlite", db = dir / "extended.sqlite";
  const std::string run_id = QwrRunId();
  const Outcome direct = RunQwr(QwrArgs(direct_db, 4000), dir);
  INFO(direct.err);
  REQUIRE(direct.exit_code == 0);
  const RunResults want = ReadResults(direct_db, run_id);
  REQUIRE(want.evals.size() == 8);

  const Outcome first = RunQwr(QwrArgs(db, 2000), dir);
  INFO(first.err);
  REQUIRE(first.exit_code == 0);
  auto run = ReadRun(db, run_id);
  REQUIRE(run);
  CHECK(run->status == db::RunStatus::kDone);
  CHECK(run->env_steps == 2000);
  CHECK(run->budget_steps == 2000);

  // the same budget again is a no-op
  const Outcome again = RunQwr(QwrArgs(db, 2000), dir);
  REQUIRE(again.exit_code == 0);
  CHECK(ReadRun(db, run_id)->iterations == 4);

  const Outcome extended = RunQwr(QwrArgs(db, 4000), dir);
  INFO(extended.err);
  REQUIRE(extended.exit_code == 0);
  run = ReadRun(db, run_id);
  REQUIRE(run);
  CHECK(run->status == db::RunStatus::kDone);
  CHECK(run->env_steps == 4000);
  CHECK(run->budget_steps == 4000);
  RequireSame(ReadResults(db, run_id), want);
}

// issue 26, items 9 and 10: a label that cannot name files or table rows is refused up front
TEST_CASE("qwr run refuses a blank or overlong label with exit 2 and stores nothing",
          "[harness][cli][issue26]") {
  TempDir dir;
  const std::string db = dir / "labels.sqlite";
  for (const std::string& label : {std::string("  "), std::string(300, 'L')}) {
    const Outcome refused = RunQwr(With(QwrArgs(db, 500), {"--label", label}), dir);
    INFO(refused.err);
    CHECK(refused.exit_code == 2);
    CHECK(refused.err.find("--label") != std::string::npos);
  }
  CHECK_FALSE(fs::exists(db));
}

// issue 24, items 1 and 2
TEST_CASE("qwr run says what it starts, resumes and extends, and --dry-run how far it is",
          "[harness][cli][start]") {
  TempDir dir;
  const std::string db = dir / "start.sqlite";
  const std::string run_id = QwrRunId();
  const std::string ckpt = CheckpointOf(db, run_id);
  auto count = [](const std::string& text, const std::string& part) {
    size_t n = 0;
    for (size_t at = text.find(part); at != std::string::npos; at = text.find(part, at + 1)) ++n;
    return n;
  };

  // a dry run reads nothing that is not there and writes nothing
  const Outcome todo = RunQwr(With(QwrArgs(db, 1000), {"--dry-run"}), dir);
  INFO(todo.err);
  REQUIRE(todo.exit_code == 0);
  CHECK(todo.out.find("run " + run_id + ": qwr preset quick on ChainGrid (toy), seed 7") !=
        std::string::npos);
  CHECK(todo.out.find("expected time") != std::string::npos);
  CHECK(todo.out.find("  status todo\n") != std::string::npos);
  CHECK_FALSE(fs::exists(db));

  // the start line: what, budget, the settings off their defaults, files, expected time
  const Outcome first = RunQwr(Loud(QwrArgs(db, 1000)), dir);
  INFO(first.err);
  REQUIRE(first.exit_code == 0);
  const std::string& e = first.err;
  CHECK(e.find("run " + run_id +
               ": qwr preset quick on ChainGrid (toy), seed 7, label qwr-quick\n") == 0);
  CHECK(e.find("  budget 1000 env steps in 2 iterations of 500\n") != std::string::npos);
  CHECK(e.find("n_critic_steps=" + std::to_string(kTrainSteps)) != std::string::npos);
  CHECK(e.find("steps_per_iteration=500") != std::string::npos);
  CHECK(e.find("  database " + db + "\n") != std::string::npos);
  CHECK(e.find("  checkpoint " + ckpt + "\n") != std::string::npos);
  CHECK(e.find("  expected time ") != std::string::npos);
  CHECK(e.find("for 2 iterations left (60.0 s per iteration, default for qwr quick)") !=
        std::string::npos);
  CHECK(e.find("  starting from iteration 0\n") != std::string::npos);
  // off a terminal: one progress line per iteration, before the first of which the start
  // line is complete
  CHECK(count(e, " | iter ") == 2);
  CHECK(e.find("starting from iteration 0") < e.find(" | iter 1/2 | 500/1000 steps | "));
  CHECK(e.find(" | iter 2/2 | 1000/1000 steps | ") != std::string::npos);
  for (const char* part :
       {" elapsed, ETA ", " | eval ", " | train return ", " | critic loss ", " steps/s\n"}) {
    CHECK(count(e, part) == 2);
  }
  // ChainGrid's episodes end within an iteration, and QWR reports its critic's loss
  CHECK(e.find("train return -") == std::string::npos);
  CHECK(e.find("critic loss -") == std::string::npos);

  const Outcome done = RunQwr(With(QwrArgs(db, 1000), {"--dry-run"}), dir);
  CHECK(done.out.find("  status done\n") != std::string::npos);
  CHECK(done.out.find("for 0 iterations left") != std::string::npos);
  const Outcome more = RunQwr(With(QwrArgs(db, 2000), {"--dry-run"}), dir);
  CHECK(more.out.find("  status partial 2/4\n") != std::string::npos);
  // the cost model has the first run's iterations now
  CHECK(more.out.find("for 2 iterations left") != std::string::npos);
  CHECK(more.out.find("measured: last 1 iterations") != std::string::npos);

  // an extension says so, and where it resumes
  const Outcome extended = RunQwr(Loud(QwrArgs(db, 2000)), dir);
  INFO(extended.err);
  REQUIRE(extended.exit_code == 0);
  CHECK(extended.err.find("  extending from 1000 to 2000 env steps\n  resuming from iteration 2 "
                          "of 4 (checkpoint " +
                          ckpt + ")\n") != std::string::npos);
  CHECK(count(extended.err, " | iter ") == 2);
  CHECK(extended.err.find(" | iter 3/4 | 1500/2000 steps") != std::string::npos);
  // --quiet says nothing at all
  const Outcome quiet = RunQwr(QwrArgs(db, 2500), dir);
  REQUIRE(quiet.exit_code == 0);
  CHECK(quiet.err.empty());
}

// issue 24, item 5
TEST_CASE("Numbers are numbers: counts as 1e5, 100k or 100_000, typed flags, one env described",
          "[harness][cli][numbers]") {
  TempDir dir;
  const std::string db = dir / "n.sqlite";
  for (const char* steps : {"1500", "1_500", "1.5e3", "1.5k", "15e2"}) {
    INFO(steps);
    const Outcome o = RunQwr({"run", "--algo", "qwr", "--env", "ChainGrid", "--preset", "quick",
                              "--db", db, "--steps", steps, "--eval-episodes", "1e1", "--dry-run"},
                             dir);
    INFO(o.err);
    CHECK(o.exit_code == 0);
    CHECK(o.out.find("  budget 1500 env steps in 3 iterations of 500\n") != std::string::npos);
  }
  // a count flag trains with the count it reads
  const Outcome trained = RunQwr(
      {"run", "--algo", "random", "--env", "ChainGrid", "--db", db, "--steps", "2k", "--quiet"},
      dir);
  INFO(trained.err);
  REQUIRE(trained.exit_code == 0);
  CHECK(db::Store::Open(db).Runs().front().env_steps == 2000);

  // --help names the type of every numeric flag, never TEXT
  const Outcome help = RunQwr({"run", "--help"}, dir);
  REQUIRE(help.exit_code == 0);
  for (const char* flag :
       {"--seed INT", "--steps INT", "--eval-episodes INT", "--stale-lease-seconds SECONDS",
        "--stop-at UNIX_SECONDS", "--threads INT", "--set KEY=VALUE"}) {
    INFO(flag);
    CHECK(help.out.find(flag) != std::string::npos);
  }
  for (const std::vector<std::string>& command : {std::vector<std::string>{"run", "--help"},
                                                  {"eval", "--help"},
                                                  {"verify", "--help"},
                                                  {"sweep", "--help"},
                                                  {"report", "--help"},
                                                  {"task", "--help"}}) {
    const Outcome o = RunQwr(command, dir);
    INFO(Joined(command) << "\n" << o.out);
    CHECK(o.exit_code == 0);
    // every TEXT left is a path or a name
    std::istringstream lines(o.out);
    for (std::string line; std::getline(lines, line);) {
      if (line.find(" TEXT") == std::string::npos) continue;
      INFO(line);
      for (const char* numeric : {"--seed", "--steps", "--episodes", "--iterations", "--jobs",
                                  "--retries", "--deadline", "--reps", "--at-steps", "--index",
                                  "--max-parallel", "--cpus-per-task", "--bootstrap-seed"}) {
        CHECK(line.find(std::string(numeric) + " ") == std::string::npos);
      }
    }
  }

  // one environment
  const Outcome hopper = RunQwr({"envs", "Hopper"}, dir);
  INFO(hopper.err);
  REQUIRE(hopper.exit_code == 0);
  CHECK(hopper.out.find("Hopper (suite mujoco)\n  observation 11\n  actions ") == 0);
  CHECK(hopper.out.find("  time limit 1000 steps\n") != std::string::npos);
}

TEST_CASE("Two qwr run processes writing one database at once both complete with all rows",
          "[harness][cli][db]") {
  TempDir dir;
  const std::string db = dir / "shared.sqlite";
  const Child a = Spawn(QwrArgs(db, 2000, /*seed=*/1), dir, "a");
  const Child b = Spawn(QwrArgs(db, 2000, /*seed=*/2), dir, "b");
  const Outcome oa = Wait(a), ob = Wait(b);
  INFO(oa.err << "\n---\n" << ob.err);
  REQUIRE(oa.exit_code == 0);
  REQUIRE(ob.exit_code == 0);
  db::Store store = db::Store::Open(db);
  CHECK(store.IntegrityCheck() == "ok");
  REQUIRE(store.Runs().size() == 2);
  for (const uint64_t seed : {1, 2}) {
    const std::string id = QwrRunId(seed);
    const auto run = store.GetRun(id);
    REQUIRE(run);
    CHECK(run->status == db::RunStatus::kDone);
    CHECK(run->iterations == 4);
    const auto evals = store.Evals(id);
    REQUIRE(evals.size() == 4);
    for (int i = 0; i < 4; ++i) {
      CHECK(evals[i].iteration == i + 1);
      CHECK(evals[i].env_steps == 500 * (i + 1));
    }
    CHECK(store.Iterations(id).size() == 4);
    // every iteration has its statistics, and every training step belongs to an episode or
    // to the episode still open at the end
    std::vector<int> stats_per_iteration(4, 0);
    for (const auto& s : store.IterationStats(id)) ++stats_per_iteration.at(s.iteration - 1);
    for (int n : stats_per_iteration) CHECK(n == stats_per_iteration[0]);
    CHECK(stats_per_iteration[0] > 3);
    int64_t steps_in_episodes = 0;
    for (const auto& e : store.Episodes(id)) steps_in_episodes += e.length;
    CHECK(steps_in_episodes <= 2000);
    CHECK(steps_in_episodes > 0);
  }
}

TEST_CASE("Bad command-line input exits 2 with a clear message and writes nothing",
          "[harness][cli][errors]") {
  TempDir dir;
  const std::string db = dir / "never.sqlite";
  struct Case {
    std::string what;
    std::vector<std::string> args;
    std::string message;  // a part of stderr
  };
  auto with = [&](std::vector<std::string> extra) {
    std::vector<std::string> args = {"run", "--db", db, "--steps", "1000", "--quiet"};
    args.insert(args.end(), extra.begin(), extra.end());
    return args;
  };
  const std::vector<Case> cases = {
      {"unknown algo", with({"--algo", "qwrr", "--env", "ChainGrid"}), "qwrr"},
      {"unknown env", with({"--algo", "qwr", "--env", "Hoper"}), "Hoper"},
      {"unknown preset", with({"--algo", "qwr", "--env", "ChainGrid", "--preset", "fast"}), "fast"},
      {"unknown key",
       with({"--algo", "qwr", "--env", "ChainGrid", "--preset", "quick", "--set", "n_critc=3"}),
       "n_critc"},
      {"malformed --set",
       with(
           {"--algo", "qwr", "--env", "ChainGrid", "--preset", "quick", "--set", "n_critic_steps"}),
       "n_critic_steps"},
      {"out-of-range value",
       with({"--algo", "qwr", "--env", "ChainGrid", "--preset", "quick", "--set", "gamma=2"}),
       "gamma"},
      {"negative --steps",
       {"run", "--db", db, "--algo", "qwr", "--env", "ChainGrid", "--preset", "quick", "--steps=-5",
        "--quiet"},
       "--steps"},
      // issue 13, item 12: no saturation, no wrap-around
      {"--steps beyond int64",
       {"run", "--db", db, "--algo", "qwr", "--env", "ChainGrid", "--preset", "quick", "--steps",
        "99999999999999999999", "--quiet"},
       "out of range"},
      {"negative --seed",
       with({"--algo", "qwr", "--env", "ChainGrid", "--preset", "quick", "--seed", "-1"}),
       "--seed"},
      {"--seed beyond 2^63 - 1",
       with({"--algo", "qwr", "--env", "ChainGrid", "--seed", "9223372036854775808"}), "--seed"},
      {"non-integer --seed", with({"--algo", "qwr", "--env", "ChainGrid", "--seed", "1e3"}),
       "--seed"},
      // issue 24: every key --set takes is among the suggestions, the loop's too
      {"unknown key near a loop key",
       with({"--algo", "qwr", "--env", "ChainGrid", "--set", "clip_actoins=true"}),
       "(did you mean 'clip_actions'?)"},
      {"the loop's keys are valid choices",
       with({"--algo", "qwr", "--env", "ChainGrid", "--set", "colect=episodes"}),
       "collect, truncation_as_terminal"},
      {"--steps that is not a count",
       {"run", "--db", db, "--algo", "qwr", "--env", "ChainGrid", "--steps", "1e-3", "--quiet"},
       "--steps expects an integer in [1, 9223372036854775807] (e.g. 100000, 100_000, 1e5, 100k), "
       "got '1e-3'"},
      {"--steps with a unit it does not know",
       {"run", "--db", db, "--algo", "qwr", "--env", "ChainGrid", "--steps", "100K", "--quiet"},
       "got '100K'"},
      {"unknown env to describe", {"envs", "Hoper"}, "(did you mean 'Hopper'?)"},
      {"empty --db",
       {"run", "--db", "", "--algo", "qwr", "--env", "ChainGrid", "--steps", "500", "--quiet"},
       "--db"},
      // issue 13, item 2: evaluations over no episode would be stored as a mean of 0.0
      {"--eval-episodes 0", with({"--algo", "qwr", "--env", "ChainGrid", "--eval-episodes", "0"}),
       "--eval-episodes"},
      {"--eval-episodes -2", with({"--algo", "qwr", "--env", "ChainGrid", "--eval-episodes=-2"}),
       "--eval-episodes"},
      {"eval --episodes 0", {"eval", "abc", "--db", db, "--episodes", "0"}, "--episodes"},
      {"eval --episodes -2", {"eval", "abc", "--db", db, "--episodes=-2"}, "--episodes"},
      {"report --at-steps -5", {"report", "--db", db, "--at-steps=-5"}, "--at-steps"},
      {"report --reps 0", {"report", "--db", db, "--reps", "0"}, "--reps"},
      {"report --db ''", {"report", "--db", ""}, "--db"},
  };
  for (const Case& c : cases) {
    INFO(c.what << ": " << Joined(c.args));
    const Outcome o = RunQwr(c.args, dir);
    INFO("stderr: " << o.err);
    CHECK(o.exit_code == 2);
    CHECK(o.err.find("error") != std::string::npos);
    CHECK(o.err.find(c.message) != std::string::npos);
    // at most one error line, never a stack trace or an abort
    CHECK(o.signal == 0);
    CHECK_FALSE(fs::exists(db));
    CHECK_FALSE(fs::exists(db + ".checkpoints"));
  }
}

TEST_CASE("An unreadable or corrupt database exits 1 naming the file and is left untouched",
          "[harness][cli][errors]") {
  TempDir dir;
  SECTION("random bytes") {
    const std::string db = dir / "corrupt.sqlite";
    std::string junk(8192, '\0');
    core::Rng rng(/*seed=*/11);
    for (char& c : junk) c = static_cast<char>(rng.UniformInt(256));
    {
      std::ofstream out(db, std::ios::binary);
      out << junk;
    }
    const Outcome o = RunQwr(QwrArgs(db, 1000), dir);
    INFO(o.err);
    CHECK(o.exit_code == 1);
    CHECK(o.signal == 0);
    CHECK(o.err.find(db) != std::string::npos);
    CHECK(Slurp(db) == junk);
    CHECK_FALSE(fs::exists(CheckpointOf(db, QwrRunId())));
  }
  SECTION("a folder in place of the file") {
    const std::string db = dir / "folder.sqlite";
    fs::create_directory(db);
    const Outcome o = RunQwr(QwrArgs(db, 1000), dir);
    INFO(o.err);
    CHECK(o.exit_code == 1);
    CHECK(o.signal == 0);
    CHECK(o.err.find(db) != std::string::npos);
    CHECK(fs::is_empty(db));
  }
}

TEST_CASE("A checkpoint of another run or a truncated checkpoint exits 1 and records nothing",
          "[harness][cli][errors]") {
  TempDir dir;
  const std::string db = dir / "ckpt.sqlite";
  const std::string id_a = QwrRunId(/*seed=*/1), id_b = QwrRunId(/*seed=*/2);
  const Outcome a = RunQwr(QwrArgs(db, 500, /*seed=*/1), dir);
  INFO(a.err);
  REQUIRE(a.exit_code == 0);
  const std::string ckpt_a = CheckpointOf(db, id_a);
  const std::string bytes_a = Slurp(ckpt_a);
  REQUIRE(!bytes_a.empty());

  SECTION("another run's checkpoint") {
    fs::copy_file(ckpt_a, CheckpointOf(db, id_b));
    const Outcome b = RunQwr(QwrArgs(db, 500, /*seed=*/2), dir);
    INFO(b.err);
    CHECK(b.exit_code == 1);
    CHECK(b.signal == 0);
    CHECK(b.err.find("checkpoint of run " + id_a) != std::string::npos);
    CHECK(b.err.find(id_b) != std::string::npos);
    db::Store store = db::Store::Open(db);
    CHECK(store.Evals(id_b).empty());
    CHECK(store.Iterations(id_b).empty());
    CHECK(Slurp(CheckpointOf(db, id_b)) == bytes_a);
    CHECK(store.Evals(id_a).size() == 1);
  }
  SECTION(
      "a checkpoint of another results version, format or GEMM backend is refused, another code "
      "version resumes") {
    // the same checkpoint with one field changed (and a valid checksum)
    const std::string payload = CheckpointPayload(bytes_a, ckpt_a);
    core::Reader in(payload, ckpt_a);
    const std::string run_id = in.Str();
    const std::string version = in.Str();
    const std::string results_versions = in.Str();  // "core:3,qwr:3,toy:3"
    const double wall = in.F64(), cpu = in.F64();
    const std::string backend = in.Str();
    const size_t rest_at = (8 + run_id.size()) + (8 + version.size()) +
                           (8 + results_versions.size()) + 16 + (8 + backend.size());
    const std::string rest = payload.substr(rest_at);
    // formats 4 and 5: without the stored rows (after the empty staged section)
    constexpr size_t kStaged = (8 + 6) + 16, kRows = (8 + 4) + 16;
    const std::string legacy_rest = rest.substr(0, kStaged) + rest.substr(kStaged + kRows);
    // kComponent: the algorithm's version differs; kLegacy*: format 4's one number, which stands
    // for every component (this binary's core version resumes, another does not)
    enum Change { kComponent, kLegacyOther, kFormat, kCodeVersion, kBackend, kLegacySame };
    for (const Change change :
         {kComponent, kLegacyOther, kFormat, kBackend, kCodeVersion, kLegacySame}) {
      INFO("change " << int(change));
      const bool legacy = change == kLegacyOther || change == kLegacySame;
      core::Writer out;
      out.Str(run_id);
      out.Str(change == kCodeVersion ? version + "-other" : version);
      if (legacy) {
        out.I64(core::kCoreResultsVersion + (change == kLegacyOther ? 1 : 0));
      } else {
        std::string v = results_versions;
        if (change == kComponent) v.replace(v.find(",qwr:"), 5, ",qwr:9");
        out.Str(v);
      }
      out.F64(wall);
      out.F64(cpu);
      out.Str(change == kBackend ? "eigen 0.0 -march=other threads=1" : backend);
      if (legacy) {
        out.Raw(legacy_rest.data(), legacy_rest.size());
      } else {
        out.Raw(rest.data(), rest.size());
      }
      const std::string file = CheckpointFile(out.bytes(), /*format=*/change == kFormat ? 7
                                                           : legacy                     ? 4
                                                                                        : 6);
      core::WriteFileAtomic(ckpt_a, file);
      const Outcome again = RunQwr(QwrArgs(db, 1000, /*seed=*/1), dir);
      INFO(again.err);
      db::Store store = db::Store::Open(db);
      CHECK(again.signal == 0);
      if (change == kCodeVersion || change == kLegacySame) {
        // the code version is informational: a binary of the same results versions resumes
        CHECK(again.exit_code == 0);
        CHECK(store.Evals(id_a).size() == 2);
        continue;
      }
      CHECK(again.exit_code == 1);
      CHECK(again.err.find(change == kFormat      ? "format"
                           : change == kBackend   ? "GEMM backend 'eigen 0.0 -march=other"
                           : change == kComponent ? "qwr 93 (this binary computes 3)"
                                                  : "results versions") != std::string::npos);
      CHECK(store.Evals(id_a).size() == 1);
      CHECK(Slurp(ckpt_a) == file);
    }
  }
  SECTION("a checkpoint of format 3 (before checksums) is still resumed") {
    const std::string payload = CheckpointPayload(bytes_a, ckpt_a);
    core::Reader in(payload, ckpt_a);
    const std::string run_id = in.Str();
    const std::string version = in.Str();
    in.Str();  // the results versions: format 3 has this binary's one number
    const int64_t results_version = core::kCoreResultsVersion;
    const double wall = in.F64(), cpu = in.F64();
    const std::string backend = in.Str();
    in.Tag("staged");
    REQUIRE(in.I64() == 0);
    REQUIRE(in.U64() == 0);
    const std::string state = CheckpointState(ckpt_a);
    // format 3: the header fields and the backend directly, no checksum, no staged section
    core::Writer out;
    out.Tag("qwr-checkpoint");
    out.U64(3);
    out.Str(run_id);
    out.Str(version);
    out.I64(results_version);
    out.F64(wall);
    out.F64(cpu);
    out.Str(backend);
    out.Raw(state.data(), state.size());
    core::WriteFileAtomic(ckpt_a, out.bytes());
    const Outcome again = RunQwr(QwrArgs(db, 1000, /*seed=*/1), dir);
    INFO(again.err);
    CHECK(again.exit_code == 0);
    CHECK(db::Store::Open(db).Evals(id_a).size() == 2);
  }
  SECTION("a truncated checkpoint") {
    const std::string cut = bytes_a.substr(0, bytes_a.size() / 2);
    core::WriteFileAtomic(ckpt_a, cut);
    // a larger budget, so that the finished run is resumed from its checkpoint
    const Outcome again = RunQwr(QwrArgs(db, 1000, /*seed=*/1), dir);
    INFO(again.err);
    CHECK(again.exit_code == 1);
    CHECK(again.signal == 0);
    CHECK(again.err.find(ckpt_a) != std::string::npos);
    db::Store store = db::Store::Open(db);
    CHECK(store.Evals(id_a).size() == 1);
    CHECK(store.Iterations(id_a).size() == 1);
    CHECK(Slurp(ckpt_a) == cut);
  }
}

TEST_CASE("A run whose checkpoint is refused is marked failed, not left running",
          "[harness][cli][errors]") {
  TempDir dir;
  const std::string db = dir / "status.sqlite";
  const std::string id_a = QwrRunId(/*seed=*/1), id_b = QwrRunId(/*seed=*/2);
  REQUIRE(RunQwr(QwrArgs(db, 500, /*seed=*/1), dir).exit_code == 0);
  fs::copy_file(CheckpointOf(db, id_a), CheckpointOf(db, id_b));
  const Outcome b = RunQwr(QwrArgs(db, 500, /*seed=*/2), dir);
  REQUIRE(b.exit_code == 1);
  const auto run = ReadRun(db, id_b);
  REQUIRE(run);
  CHECK(run->lease_host.empty());
  CHECK(run->status == db::RunStatus::kFailed);
  CHECK(run->message.find("not of run " + id_b) != std::string::npos);
}

TEST_CASE("A second trainer of a run in training refuses and names the holder's host and pid",
          "[harness][cli][lease]") {
  TempDir dir;
  const std::string db = dir / "lease.sqlite";
  const std::string run_id = QwrRunId();
  const Child first = Spawn(QwrArgs(db, 200000), dir, "first");
  REQUIRE(WaitForRun(first, db, run_id,
                     [](const db::RunRecord& r) { return r.status == db::RunStatus::kRunning; }));
  const Outcome second = RunQwr(QwrArgs(db, 200000), dir);
  INFO(second.err);
  CHECK(second.exit_code == 73);
  CHECK(second.err.find("being trained by") != std::string::npos);
  CHECK(second.err.find(core::CollectProvenance().host) != std::string::npos);
  CHECK(second.err.find("pid " + std::to_string(first.pid)) != std::string::npos);
  // the refusal changed nothing: the first trainer still holds the run and finishes cleanly
  const auto run = ReadRun(db, run_id);
  REQUIRE(run);
  CHECK(run->status == db::RunStatus::kRunning);
  CHECK(run->lease_pid == first.pid);
  REQUIRE(kill(first.pid, SIGINT) == 0);
  const Outcome o = Wait(first);
  INFO(o.err);
  CHECK(o.exit_code == kExitInterrupted);
  CHECK(ReadRun(db, run_id)->status == db::RunStatus::kInterrupted);
}

TEST_CASE("A diverging run stops as diverged naming the iteration and keeps the earlier ones",
          "[harness][cli][divergence]") {
  TempDir dir;
  const std::string db = dir / "diverge.sqlite";
  // plain SGD with momentum 0.999 and step size 0.2, no gradient clip: the losses blow up within
  // a few iterations (step size 1 already in the first); with quick's Glorot value head and bound
  // penalty 10 of before issue 22, i.e. the very run this test pinned then
  const std::vector<std::string> args = {"run",
                                         "--algo",
                                         "awr",
                                         "--env",
                                         "PointMass",
                                         "--preset",
                                         "quick",
                                         "--set",
                                         "optimizer=sgd",
                                         "--set",
                                         "actor_lr=0.2",
                                         "--set",
                                         "critic_lr=0.2",
                                         "--set",
                                         "momentum=0.999",
                                         "--set",
                                         "grad_clip=0",
                                         "--set",
                                         "critic_steps=30",
                                         "--set",
                                         "actor_steps=30",
                                         "--set",
                                         "value_head_init=0",
                                         "--set",
                                         "action_bound_penalty=10",
                                         "--seed",
                                         "1",
                                         "--steps",
                                         "10000",
                                         "--eval-episodes",
                                         "2",
                                         "--db",
                                         db,
                                         "--quiet"};
  RunOptions options;
  options.algo = "awr";
  options.env = "PointMass";
  options.preset = "quick";
  options.overrides = {
      {"optimizer", "sgd"},  {"actor_lr", "0.2"},      {"critic_lr", "0.2"},
      {"momentum", "0.999"}, {"grad_clip", "0"},       {"critic_steps", "30"},
      {"actor_steps", "30"}, {"value_head_init", "0"}, {"action_bound_penalty", "10"}};
  options.seed = 1;
  const std::string run_id = ResolveRun(options).run_id;

  const Outcome o = RunQwr(args, dir);
  INFO(o.err);
  REQUIRE(o.exit_code == 3);
  CHECK(o.signal == 0);
  const size_t at = o.err.find("diverged at iteration ");
  REQUIRE(at != std::string::npos);
  const int iteration =
      std::atoi(o.err.c_str() + at + std::string("diverged at iteration ").size());
  // the configuration was chosen so that at least one good iteration comes first
  REQUIRE(iteration >= 2);
  CHECK(iteration <= 20);  // 10000 steps of 500

  db::Store store = db::Store::Open(db);
  const auto run = store.GetRun(run_id);
  REQUIRE(run);
  CHECK(run->status == db::RunStatus::kDiverged);
  CHECK(run->message.find("diverged at iteration " + std::to_string(iteration)) !=
        std::string::npos);
  CHECK(run->lease_host.empty());
  CHECK(run->iterations == iteration - 1);
  const auto evals = store.Evals(run_id);
  REQUIRE(evals.size() == static_cast<size_t>(iteration - 1));
  for (int i = 0; i < iteration - 1; ++i) {
    CHECK(evals[i].iteration == i + 1);
    CHECK(std::isfinite(evals[i].mean_return));
  }
  for (const auto& s : store.IterationStats(run_id)) CHECK(s.iteration < iteration);
  CHECK(store.IntegrityCheck() == "ok");

  // a rerun resumes from the last good checkpoint and diverges at the same iteration again
  const Outcome again = RunQwr(args, dir);
  INFO(again.err);
  CHECK(again.exit_code == 3);
  CHECK(again.err.find("diverged at iteration " + std::to_string(iteration)) != std::string::npos);
  CHECK(store.Evals(run_id).size() == static_cast<size_t>(iteration - 1));
}

TEST_CASE("qwr eval of a finished run prints the mean return of its last evaluation",
          "[harness][cli][eval]") {
  TempDir dir;
  const std::string db = dir / "eval.sqlite";
  const std::string run_id = QwrRunId();
  const Outcome run = RunQwr(QwrArgs(db, 1000), dir);
  INFO(run.err);
  REQUIRE(run.exit_code == 0);
  const auto evals = db::Store::Open(db).Evals(run_id);
  REQUIRE(evals.size() == 2);
  // the same checkpoint on the same evaluation episodes (3 per iteration in QwrArgs)
  const Outcome eval = RunQwr({"eval", run_id, "--db", db, "--episodes", "3"}, dir);
  INFO(eval.err);
  REQUIRE(eval.exit_code == 0);
  char want[64];
  std::snprintf(want, sizeof(want), "mean return %.3f", evals.back().mean_return);
  CHECK(eval.out.find(want) != std::string::npos);
  CHECK(eval.out.find("after 1000 env steps") != std::string::npos);

  const Outcome missing = RunQwr({"eval", "nosuchrun", "--db", db}, dir);
  CHECK(missing.exit_code == 2);
  CHECK(missing.err.find("nosuchrun") != std::string::npos);

  // its checkpoint gone (harness::RestoreRun, shared with qwr video and qwr report --videos)
  const std::string checkpoint = db::Store::Open(db).GetRun(run_id)->checkpoint_path;
  REQUIRE(std::filesystem::exists(checkpoint));
  std::filesystem::rename(checkpoint, checkpoint + ".moved");
  const Outcome gone = RunQwr({"eval", run_id, "--db", db}, dir);
  CHECK(gone.exit_code == 1);
  CHECK(gone.err.find("run " + run_id + " has no checkpoint to evaluate (expected at " +
                      checkpoint + ")") != std::string::npos);
}

// ---- issue 13: nothing stored is ever lost, nothing false is ever stored ----

namespace {

// When each stored iteration was recorded: a row deleted and written again gets a new time.
std::vector<double> RecordedTimes(const std::string& db, const std::string& run_id) {
  db::StoreOptions existing;
  existing.read_only = true;
  std::vector<double> out;
  for (const auto& i : db::Store::Open(db, existing).Iterations(run_id)) out.push_back(i.recorded);
  return out;
}

// The replace_at field of a checkpoint's staged section (0: nothing staged).
int64_t StagedUntil(const std::string& path) {
  const std::string payload = CheckpointPayload(core::ReadFile(path), path);
  core::Reader in(payload, path);
  in.Str();  // run id
  in.Str();  // code version
  in.Str();  // results versions
  in.F64();
  in.F64();
  in.Str();  // GEMM backend
  in.Tag("staged");
  return in.I64();
}

// Polls until `done()` holds or the child exits; false if it exited first.
template <typename Pred>
bool WaitFor(const Child& child, Pred done) {
  const auto deadline = Clock::now() + std::chrono::duration<double>(kChildTimeoutSeconds);
  while (Clock::now() < deadline) {
    if (done()) return true;
    siginfo_t info{};
    if (waitid(P_PID, child.pid, &info, WEXITED | WNOHANG | WNOWAIT) == 0 && info.si_pid != 0) {
      return done();
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return false;
}

// SIGSTOPs `pid` at a moment it holds no write lock on `db`.
void StopOutsideWrites(pid_t pid, const std::string& db) {
  for (int attempt = 0; attempt < 100; ++attempt) {
    REQUIRE(kill(pid, SIGSTOP) == 0);
    siginfo_t info{};
    REQUIRE(waitid(P_PID, pid, &info, WSTOPPED | WNOWAIT) == 0);
    if (WriteLockFree(db)) return;
    REQUIRE(kill(pid, SIGCONT) == 0);
    std::this_thread::sleep_for(std::chrono::milliseconds(7));
  }
  FAIL("pid " << pid << " always held the write lock of " << db);
}

}  // namespace

TEST_CASE("Extending a run whose checkpoint is in another folder resumes it and deletes no row",
          "[harness][cli][resume][issue13]") {
  TempDir dir;
  const std::string direct_db = dir / "direct.sqlite", db = dir / "x.sqlite";
  const std::string run_id = QwrRunId();
  REQUIRE(RunQwr(QwrArgs(direct_db, 2000), dir).exit_code == 0);
  const RunResults want = ReadResults(direct_db, run_id);

  REQUIRE(RunQwr(QwrArgs(db, 1000), dir).exit_code == 0);
  const std::vector<double> recorded = RecordedTimes(db, run_id);
  REQUIRE(recorded.size() == 2);
  // the runs table says where the checkpoint is; --checkpoint-dir only says where to write
  const Outcome extended =
      RunQwr(With(QwrArgs(db, 2000), {"--checkpoint-dir", dir / "other"}), dir);
  INFO(extended.err);
  REQUIRE(extended.exit_code == 0);
  const std::vector<double> after = RecordedTimes(db, run_id);
  REQUIRE(after.size() == 4);
  CHECK(after[0] == recorded[0]);
  CHECK(after[1] == recorded[1]);
  CHECK(ReadRun(db, run_id)->checkpoint_path == dir / ("other/" + run_id + ".ckpt"));
  RequireSame(ReadResults(db, run_id), want);
}

// issue 26, item 2: a merge never hands the shard's checkpoint files to the target
TEST_CASE("A merged run points at no checkpoint; --checkpoint-dir naming the shard's extends it",
          "[harness][cli][resume][issue13][issue26]") {
  TempDir dir;
  const std::string shard = dir / "shard.sqlite", merged = dir / "merged.sqlite";
  const std::string task_checkpoints = dir / "task-checkpoints";
  const std::string run_id = QwrRunId();
  REQUIRE(
      RunQwr(With(QwrArgs(shard, 1000), {"--checkpoint-dir", task_checkpoints}), dir).exit_code ==
      0);
  const Outcome merge = RunQwr({"db", "merge", shard, "--into", merged}, dir);
  INFO(merge.err);
  REQUIRE(merge.exit_code == 0);
  auto run = ReadRun(merged, run_id);
  REQUIRE(run);
  CHECK(run->checkpoint_path.empty());
  CHECK_FALSE(ReadRun(shard, run_id)->checkpoint_path.empty());
  const std::vector<double> recorded = RecordedTimes(merged, run_id);
  REQUIRE(recorded.size() == 2);

  // without the shard's files: refused, naming the way on, and nothing changes
  const Outcome refused = RunQwr(QwrArgs(merged, 2000), dir);
  INFO(refused.err);
  CHECK(refused.exit_code == 2);
  CHECK(refused.err.find("--checkpoint-dir") != std::string::npos);
  CHECK(RecordedTimes(merged, run_id) == recorded);

  // naming them on purpose: the rows digest matches the merged copies, so the run extends
  const Outcome extended =
      RunQwr(With(QwrArgs(merged, 2000), {"--checkpoint-dir", task_checkpoints}), dir);
  INFO(extended.err);
  REQUIRE(extended.exit_code == 0);
  const std::vector<double> after = RecordedTimes(merged, run_id);
  REQUIRE(after.size() == 4);
  CHECK(after[0] == recorded[0]);
  CHECK(after[1] == recorded[1]);
}

TEST_CASE(
    "Stored results without their checkpoint are refused; --restart replaces them only "
    "once it has caught up",
    "[harness][cli][resume][issue13]") {
  TempDir dir;
  const std::string direct_db = dir / "direct.sqlite", db = dir / "x.sqlite";
  const std::string run_id = QwrRunId();
  REQUIRE(RunQwr(QwrArgs(direct_db, 4000), dir).exit_code == 0);
  const RunResults want = ReadResults(direct_db, run_id);

  REQUIRE(RunQwr(QwrArgs(db, 2000), dir).exit_code == 0);
  const std::vector<double> recorded = RecordedTimes(db, run_id);
  const RunResults stored = ReadResults(db, run_id);
  REQUIRE(recorded.size() == 4);
  fs::remove_all(db + ".checkpoints");

  // refused: exit 2, naming where the checkpoint was expected and how to go on; nothing changes
  const Outcome refused = RunQwr(QwrArgs(db, 4000), dir);
  INFO(refused.err);
  CHECK(refused.exit_code == 2);
  CHECK(refused.err.find(CheckpointOf(db, run_id)) != std::string::npos);
  CHECK(refused.err.find("--restart") != std::string::npos);
  CHECK(refused.err.find("--checkpoint-dir") != std::string::npos);
  CHECK(RecordedTimes(db, run_id) == recorded);
  auto run = ReadRun(db, run_id);
  REQUIRE(run);
  CHECK(run->status == db::RunStatus::kDone);
  CHECK(run->budget_steps == 2000);
  CHECK(run->lease_host.empty());

  // --restart, stopped after its first iteration: the stored rows are untouched and the run is
  // still done (what reports show)
  const Child restart = Spawn(With(QwrArgs(db, 4000), {"--restart"}), dir, "restart");
  REQUIRE(WaitFor(restart, [&] { return fs::exists(CheckpointOf(db, run_id)); }));
  REQUIRE(kill(restart.pid, SIGTERM) == 0);
  const Outcome stopped = Wait(restart);
  INFO(stopped.err);
  REQUIRE(stopped.exit_code == kExitInterrupted);
  if (StagedUntil(CheckpointOf(db, run_id)) > 0) {
    CHECK(RecordedTimes(db, run_id) == recorded);
    run = ReadRun(db, run_id);
    CHECK(run->status == db::RunStatus::kDone);
    CHECK(run->iterations == 4);
    db::StoreOptions existing;
    existing.read_only = true;
    CHECK(db::Store::Open(db, existing).Evals(run_id).size() == 4);
  } else {
    WARN("the restart had caught up before SIGTERM arrived; its staged phase went unchecked");
  }
  // the next run continues the restart (its checkpoint says so) and ends as the direct run
  const Outcome resumed = RunQwr(QwrArgs(db, 4000), dir);
  INFO(resumed.err);
  REQUIRE(resumed.exit_code == 0);
  const std::vector<double> replaced = RecordedTimes(db, run_id);
  REQUIRE(replaced.size() == 8);
  CHECK(replaced[0] != recorded[0]);
  RequireSame(ReadResults(db, run_id), want);
  CHECK(ReadRun(db, run_id)->status == db::RunStatus::kDone);
}

TEST_CASE(
    "A checkpoint with one flipped bit is refused, and the failed extension keeps the run "
    "done",
    "[harness][cli][errors][issue13]") {
  TempDir dir;
  const std::string db = dir / "flip.sqlite";
  const std::string run_id = QwrRunId();
  REQUIRE(RunQwr(QwrArgs(db, 1000), dir).exit_code == 0);
  const std::string ckpt = CheckpointOf(db, run_id);
  std::string bytes = Slurp(ckpt);
  // a bit deep inside the experiment state (the replay buffer, networks): no format check
  // could notice it
  bytes[bytes.size() * 2 / 3] ^= 0x10;
  core::WriteFileAtomic(ckpt, bytes);
  const Outcome extended = RunQwr(QwrArgs(db, 2000), dir);
  INFO(extended.err);
  CHECK(extended.exit_code == 1);
  CHECK(extended.err.find("checksum") != std::string::npos);
  CHECK(extended.err.find(ckpt) != std::string::npos);
  const auto run = ReadRun(db, run_id);
  REQUIRE(run);
  CHECK(run->status == db::RunStatus::kDone);
  CHECK(run->budget_steps == 1000);
  CHECK(run->iterations == 2);
  CHECK(Slurp(ckpt) == bytes);
  // and the report still has it
  const Outcome ls = RunQwr({"db", "ls", "--db", db}, dir);
  CHECK(ls.out.find("done") != std::string::npos);
}

TEST_CASE("An extension that fails while training leaves the run done with its good iterations",
          "[harness][cli][errors][issue13]") {
  TempDir dir;
  const std::string db = dir / "fail.sqlite";
  const std::string run_id = QwrRunId();
  REQUIRE(RunQwr(QwrArgs(db, 1000), dir).exit_code == 0);
  // the new checkpoint cannot be written: a folder holds its name
  fs::create_directories(dir / ("other/" + run_id + ".ckpt"));
  const Outcome extended =
      RunQwr(With(QwrArgs(db, 2000), {"--checkpoint-dir", dir / "other"}), dir);
  INFO(extended.err);
  CHECK(extended.exit_code == 1);
  const auto run = ReadRun(db, run_id);
  REQUIRE(run);
  CHECK(run->status == db::RunStatus::kDone);
  CHECK(run->budget_steps == 1000);
  CHECK(run->message.find("extension to 2000") != std::string::npos);
  CHECK(run->iterations >= 2);
  CHECK(run->lease_host.empty());
}

// Runs `sql` on the database (a test's own connection).
void ExecSql(const std::string& db, const std::string& sql) {
  sqlite3* raw = nullptr;
  REQUIRE(sqlite3_open(db.c_str(), &raw) == SQLITE_OK);
  char* error = nullptr;
  const int rc = sqlite3_exec(raw, sql.c_str(), nullptr, nullptr, &error);
  INFO(sql << ": " << (error ? error : ""));
  sqlite3_free(error);
  sqlite3_close(raw);
  REQUIRE(rc == SQLITE_OK);
}

// issue 26, item 7: the store fails after the training loop, at the status update to done (a
// trigger of the test's stands for a damaged page); the failure is not left as a run running
// without a lease
TEST_CASE("A failure storing a finished run's status leaves it done at its old budget, or failed",
          "[harness][cli][errors][issue26]") {
  TempDir dir;
  const std::string db = dir / "final.sqlite";
  const std::string run_id = QwrRunId(/*seed=*/1);
  REQUIRE(RunQwr(QwrArgs(db, 1000, /*seed=*/1), dir).exit_code == 0);
  // only the trainer's own update to done: the run's budget is the new one then
  auto inject = [&](const std::string& when) {
    ExecSql(db,
            "CREATE TRIGGER injected BEFORE UPDATE OF status ON runs WHEN NEW.status = 'done' "
            "AND " +
                when + " BEGIN SELECT RAISE(ABORT, 'injected failure'); END");
  };
  SECTION("an extension of a done run is done again at its old budget") {
    inject("OLD.budget_steps = 2000");
    const Outcome extended = RunQwr(QwrArgs(db, 2000, /*seed=*/1), dir);
    INFO(extended.err);
    CHECK(extended.exit_code == 1);
    CHECK(extended.err.find("injected failure") != std::string::npos);
    ExecSql(db, "DROP TRIGGER injected");
    const auto run = ReadRun(db, run_id);
    REQUIRE(run);
    CHECK(run->status == db::RunStatus::kDone);
    CHECK(run->budget_steps == 1000);
    CHECK(run->lease_host.empty());
    CHECK(run->message.find("extension to 2000 env steps failed") != std::string::npos);
    CHECK(run->message.find("--steps 2000") != std::string::npos);
    // the extension's iterations are kept: a rerun finds the run done at 2000 env steps
    CHECK(run->iterations == 4);
    CHECK(run->env_steps == 2000);
    const Outcome again = RunQwr(Loud(QwrArgs(db, 2000, /*seed=*/1)), dir);
    INFO(again.err);
    CHECK(again.exit_code == 0);
    CHECK(again.err.find("is done (2000 env steps); nothing to do") != std::string::npos);
  }
  SECTION("a new run is failed") {
    const std::string other = QwrRunId(/*seed=*/2);
    inject("OLD.run_id = '" + other + "'");
    const Outcome fresh = RunQwr(QwrArgs(db, 1000, /*seed=*/2), dir);
    INFO(fresh.err);
    CHECK(fresh.exit_code == 1);
    ExecSql(db, "DROP TRIGGER injected");
    const auto run = ReadRun(db, other);
    REQUIRE(run);
    CHECK(run->status == db::RunStatus::kFailed);
    CHECK(run->lease_host.empty());
    CHECK(run->message.find("injected failure") != std::string::npos);
  }
}

TEST_CASE("SIGHUP is an interruption: exit 75, status interrupted, lease released",
          "[harness][cli][signals][issue13]") {
  TempDir dir;
  const std::string db = dir / "hup.sqlite";
  const std::string run_id = QwrRunId();
  const Child child = Spawn(QwrArgs(db, 200000), dir, "hup");
  REQUIRE(WaitForRun(child, db, run_id, [](const db::RunRecord& r) { return r.iterations >= 1; }));
  REQUIRE(kill(child.pid, SIGHUP) == 0);
  const Outcome o = Wait(child);
  INFO(o.err);
  CHECK(o.signal == 0);
  CHECK(o.exit_code == kExitInterrupted);
  const auto run = ReadRun(db, run_id);
  REQUIRE(run);
  CHECK(run->status == db::RunStatus::kInterrupted);
  CHECK(run->lease_host.empty());
}

TEST_CASE("A stop signal that arrives before any work is an interruption, not a kill",
          "[harness][cli][signals][issue13]") {
  TempDir dir;
  const std::string db = dir / "early.sqlite";
  // started with SIGTERM blocked and pending: as if it came before the handlers were installed
  std::vector<std::string> store = {QWR_BINARY};
  for (const auto& a : QwrArgs(db, 200000)) store.push_back(a);
  std::vector<char*> argv;
  for (auto& a : store) argv.push_back(a.data());
  argv.push_back(nullptr);
  sigset_t term, old;
  sigemptyset(&term);
  sigaddset(&term, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &term, &old);
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  posix_spawnattr_setsigmask(&attr, &term);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGMASK);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  Child child{-1, dir / "early.out", dir / "early.err"};
  posix_spawn_file_actions_addopen(&actions, 1, child.out_path.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&actions, 2, child.err_path.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  const int rc = posix_spawn(&child.pid, QWR_BINARY, &actions, &attr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attr);
  pthread_sigmask(SIG_SETMASK, &old, nullptr);
  REQUIRE(rc == 0);
  REQUIRE(kill(child.pid, SIGTERM) == 0);
  const Outcome o = Wait(child);
  INFO(o.err);
  CHECK(o.signal == 0);
  CHECK(o.exit_code == kExitInterrupted);
  CHECK(o.err.find("interrupted") != std::string::npos);
}

TEST_CASE("A trainer whose lease was taken over while it was stopped exits 75 and writes nothing",
          "[harness][cli][lease][issue13]") {
  TempDir dir;
  const std::string db = dir / "takeover.sqlite";
  const std::string run_id = QwrRunId();
  const auto args = With(QwrArgs(db, 200000), {"--stale-lease-seconds", "1"});
  const Child first = Spawn(args, dir, "first");
  REQUIRE(WaitForRun(first, db, run_id, [](const db::RunRecord& r) { return r.iterations >= 1; }));
  StopOutsideWrites(first.pid, db);
  // past the stale time, a second trainer takes the run over; it is stopped too once it holds
  // the lease, so that every later change of the database could only come from the first
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  const Child second = Spawn(args, dir, "second");
  REQUIRE(WaitForRun(second, db, run_id, [&](const db::RunRecord& r) {
    return r.lease_pid == second.pid && r.status == db::RunStatus::kRunning;
  }));
  StopOutsideWrites(second.pid, db);
  const auto before = ReadRun(db, run_id);
  REQUIRE(before);
  db::StoreOptions existing;
  existing.read_only = true;
  const auto counts = db::Store::Open(db, existing).TableCounts();

  REQUIRE(kill(first.pid, SIGCONT) == 0);
  const Outcome o = Wait(first);
  INFO(o.err);
  CHECK(o.exit_code == kExitInterrupted);
  CHECK(o.err.find("took its lease over") != std::string::npos);
  const auto after = ReadRun(db, run_id);
  REQUIRE(after);
  CHECK(db::Store::Open(db, existing).TableCounts() == counts);
  CHECK(after->iterations == before->iterations);
  CHECK(after->status == db::RunStatus::kRunning);
  CHECK(after->lease_pid == second.pid);

  REQUIRE(kill(second.pid, SIGCONT) == 0);
  REQUIRE(kill(second.pid, SIGINT) == 0);
  const Outcome o2 = Wait(second);
  INFO(o2.err);
  CHECK(o2.exit_code == kExitInterrupted);
  CHECK(ReadRun(db, run_id)->status == db::RunStatus::kInterrupted);
}

TEST_CASE("Temporary checkpoint files of this host's dead writers are removed on resume",
          "[harness][cli][resume][issue13]") {
  TempDir dir;
  const std::string db = dir / "tmp.sqlite";
  const std::string run_id = QwrRunId();
  REQUIRE(RunQwr(QwrArgs(db, 500), dir).exit_code == 0);
  const std::string ckpt = CheckpointOf(db, run_id);
  // a dead pid: a child that has been reaped
  const pid_t dead = fork();
  if (dead == 0) _exit(0);
  waitpid(dead, nullptr, 0);
  const std::string host = core::HostName();
  const std::string stale = ckpt + ".tmp." + host + "." + std::to_string(dead);
  const std::string live = ckpt + ".tmp." + host + "." + std::to_string(getpid());
  const std::string other_host = ckpt + ".tmp.some-other-host." + std::to_string(dead);
  for (const std::string& f : {stale, live, other_host}) core::WriteFileAtomic(f, "partial");
  const Outcome o = RunQwr(QwrArgs(db, 1000), dir);
  INFO(o.err);
  REQUIRE(o.exit_code == 0);
  CHECK_FALSE(fs::exists(stale));
  CHECK(fs::exists(live));
  CHECK(fs::exists(other_host));
  // and what this build writes is named after host and pid
  CHECK(core::TempPathFor(ckpt) == ckpt + ".tmp." + host + "." + std::to_string(getpid()));
}

TEST_CASE("qwr db accepts --db before or after its subcommand, and read-only commands never write",
          "[harness][cli][db][issue13]") {
  TempDir dir;
  const std::string db = dir / "ro.sqlite";
  const std::string run_id = QwrRunId();
  REQUIRE(RunQwr(QwrArgs(db, 500), dir).exit_code == 0);
  const Outcome before = RunQwr({"db", "--db", db, "ls"}, dir);
  const Outcome after = RunQwr({"db", "ls", "--db", db}, dir);
  INFO(after.err);
  CHECK(before.exit_code == 0);
  CHECK(after.exit_code == 0);
  CHECK(after.out == before.out);
  CHECK(after.out.find(run_id) != std::string::npos);
  CHECK(RunQwr({"db", "show", run_id, "--db", db}, dir).exit_code == 0);

  // a foreign SQLite file: refused by every read-only command, left byte for byte as it was
  const std::string foreign = dir / "foreign.sqlite";
  {
    sqlite3* raw = nullptr;
    REQUIRE(sqlite3_open(foreign.c_str(), &raw) == SQLITE_OK);
    REQUIRE(sqlite3_exec(raw, "CREATE TABLE notes (t TEXT); INSERT INTO notes VALUES ('x');",
                         nullptr, nullptr, nullptr) == SQLITE_OK);
    sqlite3_close(raw);
  }
  const std::string bytes = Slurp(foreign);
  const std::vector<std::vector<std::string>> commands = {
      {"db", "ls", "--db", foreign},
      {"db", "show", "abc", "--db", foreign},
      {"db", "export", "--csv", dir / "csv", "--db", foreign},
      {"report", "--db", foreign, "--out", dir / "report"},
      {"eval", "abc", "--db", foreign}};
  for (const auto& c : commands) {
    INFO(Joined(c));
    const Outcome o = RunQwr(c, dir);
    INFO(o.err);
    CHECK(o.exit_code == 1);
    CHECK(o.err.find("not a qwr database") != std::string::npos);
    CHECK(Slurp(foreign) == bytes);
    CHECK_FALSE(fs::exists(foreign + "-wal"));
  }

  // a self-merge is refused before anything is opened
  const Outcome self = RunQwr({"db", "merge", db, "--into", db}, dir);
  INFO(self.err);
  CHECK(self.exit_code == 2);
  CHECK(self.err.find("into itself") != std::string::npos);
}

TEST_CASE("Read-only commands read a database in a folder they cannot write",
          "[harness][cli][db][issue13]") {
  // needs another user than root (root writes everywhere): setpriv drops to nobody
  if (geteuid() != 0 || !fs::exists("/usr/bin/setpriv")) {
    WARN("not root or no setpriv: the read-only folder case is not exercised");
    return;
  }
  TempDir dir;
  const std::string folder = dir / "ro";
  fs::create_directories(folder);
  const std::string db = folder + "/results.sqlite";
  const std::string run_id = QwrRunId();
  REQUIRE(RunQwr(QwrArgs(db, 500), dir).exit_code == 0);
  REQUIRE_FALSE(fs::exists(db + "-wal"));
  const std::string bytes = Slurp(db);
  // the test folder is private (mkdtemp); nobody may enter it but not write the database folder
  fs::permissions(fs::path(db).parent_path().parent_path(), fs::perms(0755));
  fs::permissions(folder, fs::perms(0555));
  fs::permissions(db, fs::perms(0444));
  const std::string out = dir / "nobody.out";
  const std::string command = "/usr/bin/setpriv --reuid=65534 --regid=65534 --clear-groups " +
                              std::string(QWR_BINARY) + " db ls --db " + db + " > " + out + " 2>&1";
  const int rc = std::system(command.c_str());
  INFO(Slurp(out));
  CHECK(WIFEXITED(rc));
  CHECK(WEXITSTATUS(rc) == 0);
  CHECK(Slurp(out).find(run_id) != std::string::npos);
  CHECK(Slurp(db) == bytes);
  fs::permissions(folder, fs::perms(0755));
}

TEST_CASE("Labels with control characters reach neither the terminal nor the SVG raw",
          "[harness][cli][escaping][issue13]") {
  TempDir dir;
  const std::string db = dir / "esc.sqlite";
  const std::string label = "=cmd|evil\x1b]0;pwned\x07";
  // refused as a --label (issue 26), but a database made elsewhere may hold one: store it there
  CHECK(RunQwr(With(QwrArgs(db, 500), {"--label", label}), dir).exit_code == 2);
  REQUIRE(RunQwr(With(QwrArgs(db, 500), {"--label", "plain"}), dir).exit_code == 0);
  {
    sqlite3* raw = nullptr;
    REQUIRE(sqlite3_open(db.c_str(), &raw) == SQLITE_OK);
    sqlite3_stmt* stmt = nullptr;
    REQUIRE(sqlite3_prepare_v2(raw, "UPDATE runs SET label = ?1", -1, &stmt, nullptr) == SQLITE_OK);
    sqlite3_bind_text(stmt, 1, label.c_str(), -1, SQLITE_TRANSIENT);
    CHECK(sqlite3_step(stmt) == SQLITE_DONE);
    sqlite3_finalize(stmt);
    sqlite3_close(raw);
  }
  const Outcome ls = RunQwr({"db", "ls", "--db", db}, dir);
  REQUIRE(ls.exit_code == 0);
  CHECK(ls.out.find('\x1b') == std::string::npos);
  CHECK(ls.out.find('\x07') == std::string::npos);
  CHECK(ls.out.find("=cmd|evil\\x1b]0;pwned\\x07") != std::string::npos);
  const Outcome report =
      RunQwr({"report", "--db", db, "--out", dir / "report", "--reps", "100"}, dir);
  INFO(report.err);
  REQUIRE(report.exit_code == 0);
  for (const auto& entry : fs::recursive_directory_iterator(dir / "report")) {
    const std::string text = Slurp(entry.path().string());
    INFO(entry.path());
    // CSV files hold the label as it is (data), but never as a formula
    if (entry.path().extension() != ".csv") CHECK(text.find('\x1b') == std::string::npos);
    if (entry.path().extension() == ".csv") {
      // the label is text in a spreadsheet, not a formula
      CHECK(text.find(",=") == std::string::npos);
      CHECK(text.find("\n=") == std::string::npos);
      CHECK(text.find(",\"=") == std::string::npos);
    }
  }
  const Outcome csv = RunQwr({"db", "export", "--csv", dir / "csv", "--db", db}, dir);
  REQUIRE(csv.exit_code == 0);
}

}  // namespace qwr::harness

// issue 26, items 1 and 2: a checkpoint is used only with the stored rows it was written after

namespace qwr::harness {
namespace {

// The checkpoint file a run writes into `dir`.
std::string CkptIn(const std::string& dir, const std::string& run_id) {
  return (fs::path(dir) / (run_id + ".ckpt")).string();
}

TEST_CASE("An older checkpoint is refused and deletes no stored row",
          "[harness][cli][resume][issue26]") {
  TempDir dir;
  const std::string db = dir / "x.sqlite", ckpts = dir / "ckpts", old = dir / "old";
  const std::string run_id = QwrRunId();
  REQUIRE(RunQwr(With(QwrArgs(db, 1000), {"--checkpoint-dir", ckpts}), dir).exit_code == 0);
  fs::create_directories(old);
  fs::copy_file(CkptIn(ckpts, run_id), CkptIn(old, run_id));
  REQUIRE(RunQwr(With(QwrArgs(db, 3000), {"--checkpoint-dir", ckpts}), dir).exit_code == 0);
  const std::vector<double> recorded = RecordedTimes(db, run_id);
  REQUIRE(recorded.size() == 6);
  const RunResults before = ReadResults(db, run_id);

  const Outcome refused = RunQwr(With(QwrArgs(db, 4000), {"--checkpoint-dir", old}), dir);
  INFO(refused.err);
  CHECK(refused.exit_code == 1);
  CHECK_THAT(refused.err,
             Catch::Contains("does not belong with the stored results of run " + run_id));
  CHECK_THAT(refused.err, Catch::Contains("after 2 stored iterations, the database holds 6"));
  CHECK_THAT(refused.err, Catch::Contains("--restart"));
  CHECK(RecordedTimes(db, run_id) == recorded);
  RequireSame(ReadResults(db, run_id), before);
  const std::optional<db::RunRecord> run = ReadRun(db, run_id);
  REQUIRE(run);
  CHECK(run->status == db::RunStatus::kDone);
  CHECK(run->env_steps == 3000);
  // the run's own checkpoint still extends it
  const Outcome extended = RunQwr(With(QwrArgs(db, 4000), {"--checkpoint-dir", ckpts}), dir);
  INFO(extended.err);
  REQUIRE(extended.exit_code == 0);
  const std::vector<double> after = RecordedTimes(db, run_id);
  REQUIRE(after.size() == 8);
  CHECK(std::vector<double>(after.begin(), after.begin() + 6) == recorded);
}

TEST_CASE("A checkpoint of another database with no rows is refused, and --restart trains it",
          "[harness][cli][resume][issue26]") {
  TempDir dir;
  const std::string db1 = dir / "db1.sqlite", db2 = dir / "db2.sqlite", shared = dir / "shared";
  const std::string run_id = QwrRunId();
  REQUIRE(RunQwr(With(QwrArgs(db1, 1000), {"--checkpoint-dir", shared}), dir).exit_code == 0);
  const Outcome refused = RunQwr(With(QwrArgs(db2, 2000), {"--checkpoint-dir", shared}), dir);
  INFO(refused.err);
  CHECK(refused.exit_code == 1);
  CHECK_THAT(refused.err, Catch::Contains("after 2 stored iterations, the database holds 0"));
  CHECK(RecordedTimes(db2, run_id).empty());
  REQUIRE(ReadRun(db2, run_id));
  CHECK(ReadRun(db2, run_id)->status != db::RunStatus::kDone);
  const Outcome restarted =
      RunQwr(With(QwrArgs(db2, 2000), {"--checkpoint-dir", shared, "--restart"}), dir);
  INFO(restarted.err);
  REQUIRE(restarted.exit_code == 0);
  CHECK(RecordedTimes(db2, run_id).size() == 4);
  CHECK(ReadRun(db2, run_id)->status == db::RunStatus::kDone);
}

TEST_CASE("A checkpoint ahead of a database restored from a backup is refused",
          "[harness][cli][resume][issue26]") {
  TempDir dir;
  const std::string db = dir / "x.sqlite", backup = dir / "backup.sqlite";
  const std::string run_id = QwrRunId();
  REQUIRE(RunQwr(QwrArgs(db, 1000), dir).exit_code == 0);
  REQUIRE_FALSE(fs::exists(db + "-wal"));
  fs::copy_file(db, backup);
  REQUIRE(RunQwr(QwrArgs(db, 2000), dir).exit_code == 0);
  fs::copy_file(backup, db, fs::copy_options::overwrite_existing);
  const Outcome refused = RunQwr(QwrArgs(db, 3000), dir);
  INFO(refused.err);
  CHECK(refused.exit_code == 1);
  CHECK_THAT(refused.err, Catch::Contains("after 4 stored iterations, the database holds 2"));
  CHECK(RecordedTimes(db, run_id).size() == 2);
  CHECK(ReadRun(db, run_id)->env_steps == 1000);
}

TEST_CASE("A checkpoint of as many iterations but other stored rows is refused by its digest",
          "[harness][cli][resume][issue26]") {
  TempDir dir;
  const std::string db1 = dir / "db1.sqlite", db2 = dir / "db2.sqlite", shared = dir / "shared";
  const std::string run_id = QwrRunId();
  REQUIRE(RunQwr(With(QwrArgs(db1, 1000), {"--checkpoint-dir", shared}), dir).exit_code == 0);
  REQUIRE(RunQwr(QwrArgs(db2, 1000), dir).exit_code == 0);
  const std::vector<double> recorded = RecordedTimes(db2, run_id);
  REQUIRE(recorded.size() == 2);
  const Outcome refused = RunQwr(With(QwrArgs(db2, 2000), {"--checkpoint-dir", shared}), dir);
  INFO(refused.err);
  CHECK(refused.exit_code == 1);
  CHECK_THAT(refused.err, Catch::Contains("both have 2 iterations, but the stored rows differ"));
  CHECK(RecordedTimes(db2, run_id) == recorded);
  CHECK(ReadRun(db2, run_id)->status == db::RunStatus::kDone);
  CHECK(ReadRun(db2, run_id)->env_steps == 1000);
}

// Rewrites a checkpoint of today's format as format 5 (what the checkpoints of runs in flight
// before format 6 are): the same payload without the stored rows it belongs with.
void RewriteAsFormat5(const std::string& path) {
  const std::string payload = CheckpointPayload(core::ReadFile(path), path);
  core::Reader in(payload, path);
  core::Writer out;
  for (int i = 0; i < 3; ++i) out.Str(in.Str());  // run id, code version, results versions
  out.F64(in.F64());                              // wall seconds
  out.F64(in.F64());                              // CPU seconds
  out.Str(in.Str());                              // GEMM backend
  WriteStaged(out, ReadStaged(in));
  in.Tag("rows");
  in.I64();
  in.U64();
  const std::string state = payload.substr(payload.size() - in.Remaining());
  out.Raw(state.data(), state.size());
  core::Writer file;
  file.Tag(kCheckpointMagic);
  file.U64(5);
  file.U64(core::Hash64(out.bytes()));
  file.Str(out.bytes());
  core::WriteFileAtomic(path, file.bytes());
}

TEST_CASE("A format-5 checkpoint resumes when its iteration count is the database's, else not",
          "[harness][cli][resume][issue26]") {
  TempDir dir;
  const std::string direct_db = dir / "direct.sqlite", db = dir / "x.sqlite", old = dir / "old";
  const std::string run_id = QwrRunId();
  REQUIRE(RunQwr(QwrArgs(direct_db, 2000), dir).exit_code == 0);
  REQUIRE(RunQwr(QwrArgs(db, 1000), dir).exit_code == 0);
  const std::string ckpt = ReadRun(db, run_id)->checkpoint_path;
  RewriteAsFormat5(ckpt);
  fs::create_directories(old);
  fs::copy_file(ckpt, CkptIn(old, run_id));
  const std::vector<double> recorded = RecordedTimes(db, run_id);
  const Outcome extended = RunQwr(QwrArgs(db, 2000), dir);
  INFO(extended.err);
  REQUIRE(extended.exit_code == 0);
  const std::vector<double> after = RecordedTimes(db, run_id);
  REQUIRE(after.size() == 4);
  CHECK(std::vector<double>(after.begin(), after.begin() + 2) == recorded);
  RequireSame(ReadResults(db, run_id), ReadResults(direct_db, run_id));
  // the older one (2 iterations against 4 stored) is refused
  const Outcome refused = RunQwr(With(QwrArgs(db, 3000), {"--checkpoint-dir", old}), dir);
  INFO(refused.err);
  CHECK(refused.exit_code == 1);
  CHECK_THAT(refused.err, Catch::Contains("after 2 stored iterations, the database holds 4"));
  CHECK(RecordedTimes(db, run_id) == after);
}

// issue 26, item 3
TEST_CASE(
    "An interrupted --restart keeps the old rows' provenance; the replacing one writes its own",
    "[harness][cli][resume][issue26]") {
  TempDir dir;
  const std::string db = dir / "x.sqlite";
  const std::string run_id = QwrRunId();
  REQUIRE(RunQwr(QwrArgs(db, 1000), dir).exit_code == 0);
  // the provenance the stored rows were computed under, marked so that a rewrite shows
  const std::string old_provenance = ReadRun(db, run_id)->provenance + "marker=first attempt\n";
  db::Store::Open(db).SetProvenance(run_id, old_provenance);
  const std::vector<double> recorded = RecordedTimes(db, run_id);
  // a deadline in the past: the restart starts, then stops before its first iteration
  const Outcome stopped =
      RunQwr(With(QwrArgs(db, 1000), {"--restart", "--stop-at", "1000000000"}), dir);
  INFO(stopped.err);
  REQUIRE(stopped.exit_code == kExitInterrupted);
  CHECK(ReadRun(db, run_id)->provenance == old_provenance);
  CHECK(RecordedTimes(db, run_id) == recorded);
  // continued to the end: the new rows come with the new provenance, in one transaction
  const Outcome restarted = RunQwr(With(QwrArgs(db, 1000), {"--restart"}), dir);
  INFO(restarted.err);
  REQUIRE(restarted.exit_code == 0);
  const std::vector<double> replaced = RecordedTimes(db, run_id);
  REQUIRE(replaced.size() == 2);
  CHECK(replaced[0] != recorded[0]);
  const std::string provenance = ReadRun(db, run_id)->provenance;
  CHECK(provenance.find("marker=") == std::string::npos);
  CHECK(provenance.find("results_version=") == 0);
}

}  // namespace
}  // namespace qwr::harness
