// Tests of db::Store: schema and migrations, leases, iteration records, concurrency, merge, CSV.
#include "db/store.h"

#include <sqlite3.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/hash.h"
#include "core/serialize.h"

namespace qwr::db {
namespace {

namespace fs = std::filesystem;

// a fresh, empty folder for one test case
std::string TempDir(const std::string& name) {
  const fs::path dir = fs::path(QWR_BINARY_DIR) / "db_test_tmp" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir.string();
}

// runs one statement on a raw connection (independent of Store)
void RawExec(const std::string& path, const std::string& sql) {
  sqlite3* db = nullptr;
  REQUIRE(sqlite3_open(path.c_str(), &db) == SQLITE_OK);
  char* err = nullptr;
  const int rc = sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &err);
  INFO((err ? err : ""));
  sqlite3_free(err);
  sqlite3_close(db);
  REQUIRE(rc == SQLITE_OK);
}

// the first column of the first row of a query, as text, on a raw connection
std::string RawQuery(const std::string& path, const std::string& sql) {
  sqlite3* db = nullptr;
  REQUIRE(sqlite3_open(path.c_str(), &db) == SQLITE_OK);
  sqlite3_stmt* stmt = nullptr;
  REQUIRE(sqlite3_prepare_v2(db, sql.c_str(), -1, &stmt, nullptr) == SQLITE_OK);
  std::string out;
  if (sqlite3_step(stmt) == SQLITE_ROW) {
    const auto* p = reinterpret_cast<const char*>(sqlite3_column_text(stmt, 0));
    out = p ? p : "";
  }
  sqlite3_finalize(stmt);
  sqlite3_close(db);
  return out;
}

// a hash of every table's content in primary-key order, computed on a raw connection
uint64_t ContentHash(const std::string& path) {
  sqlite3* db = nullptr;
  REQUIRE(sqlite3_open(path.c_str(), &db) == SQLITE_OK);
  core::Hasher h;
  const std::vector<std::pair<std::string, std::string>> tables = {
      {"runs", "run_id"},
      {"iterations", "run_id, iteration"},
      {"evals", "run_id, env_steps"},
      {"iteration_stats", "run_id, iteration, key"},
      {"episodes", "run_id, episode"},
      {"sweeps", "name"},
      {"sweep_runs", "sweep, run_id"},
      {"archived_runs", "run_id, archive"},
      {"archived_evals", "run_id, archive, env_steps"}};
  for (const auto& [table, key] : tables) {
    h.Add(table);
    sqlite3_stmt* stmt = nullptr;
    const std::string sql = "SELECT * FROM " + table + " ORDER BY " + key;
    REQUIRE(sqlite3_prepare_v2(db, sql.c_str(), -1, &stmt, nullptr) == SQLITE_OK);
    while (sqlite3_step(stmt) == SQLITE_ROW) {
      for (int c = 0; c < sqlite3_column_count(stmt); ++c) {
        const auto* p = reinterpret_cast<const char*>(sqlite3_column_text(stmt, c));
        h.Add(p ? std::string_view(p) : std::string_view("<null>")).Add(uint64_t{0x1f});
      }
    }
    sqlite3_finalize(stmt);
  }
  sqlite3_close(db);
  return h.Digest();
}

RunRecord MakeRun(const std::string& env, uint64_t seed) {
  RunRecord r;
  r.algo = "qwr";
  r.preset = "paper";
  r.env = env;
  r.suite = "toy";
  r.seed = seed;
  r.settings = "n_iterations=3\nn_samples=8";
  r.run_id = core::RunId(r.algo, r.settings, r.env, r.seed);
  r.budget_steps = 3000;
  return r;
}

// iteration k of a run with 1000 env steps per iteration, one eval, two stats, one episode
IterationRecord MakeIteration(int64_t k) {
  IterationRecord it;
  it.iteration = k;
  it.env_steps = 1000 * k;
  it.wall_seconds = 2.0 * static_cast<double>(k);
  it.cpu_seconds = 1.5 * static_cast<double>(k);
  it.eval = EvalSummary{/*mean_return=*/10.0 * static_cast<double>(k), /*std_return=*/1.0,
                        /*episodes=*/5, /*wall_seconds=*/2.0 * static_cast<double>(k)};
  it.stats = {{"critic_loss", 0.5 / static_cast<double>(k)}, {"actor_loss", -0.25}};
  it.episodes = {{/*episode=*/k - 1, /*env_steps=*/1000 * k, /*episode_return=*/3.0 * k,
                  /*length=*/1000}};
  it.checkpoint_path = "ckpt/" + std::to_string(k) + ".bin";
  return it;
}

// a clock the test moves by hand
struct FakeClock {
  double now = 1'700'000'000.0;
};

TEST_CASE("A new database gets the current schema in user_version and WAL journal mode") {
  const std::string path = TempDir("schema") + "/qwr.db";
  {
    Store store = Store::Open(path);
    CHECK(store.UserVersion() == kSchemaVersion);
    CHECK(store.IntegrityCheck() == "ok");
    const auto counts = store.TableCounts();
    for (const char* table : {"runs", "evals", "iteration_stats", "episodes", "sweeps"}) {
      REQUIRE(counts.count(table) == 1);
      CHECK(counts.at(table) == 0);
    }
  }
  CHECK(RawQuery(path, "PRAGMA user_version") == std::to_string(kSchemaVersion));
  CHECK(RawQuery(path, "PRAGMA journal_mode") == "wal");
  // reopening an up-to-date database changes nothing
  Store again = Store::Open(path);
  CHECK(again.UserVersion() == kSchemaVersion);
}

TEST_CASE("A database written by a newer schema is refused with a clear message") {
  const std::string path = TempDir("newer") + "/qwr.db";
  { Store::Open(path); }
  RawExec(path, "PRAGMA user_version = " + std::to_string(kSchemaVersion + 5));
  try {
    Store::Open(path);
    FAIL("a newer schema was accepted");
  } catch (const core::RuntimeError& e) {
    const std::string msg = e.what();
    CHECK_THAT(msg, Catch::Contains("newer qwr"));
    CHECK_THAT(msg, Catch::Contains("schema " + std::to_string(kSchemaVersion + 5) + " > " +
                                    std::to_string(kSchemaVersion)));
    CHECK_THAT(msg, Catch::Contains(path));
  }
}

TEST_CASE("A file that is not a database gives a RuntimeError naming the file") {
  const std::string dir = TempDir("notadb");
  const std::string random_path = dir + "/random.db";
  const std::string text_path = dir + "/text.db";
  {
    std::string bytes;
    uint64_t x = 12345;
    for (int i = 0; i < 8192; ++i) {
      x = core::Mix64(x);
      bytes += static_cast<char>(x & 0xff);
    }
    std::ofstream(random_path, std::ios::binary) << bytes;
    std::ofstream(text_path) << "run_id,algo\nabc,qwr\nthis is a CSV file, not a database\n";
  }
  for (const std::string& path : {random_path, text_path}) {
    INFO(path);
    try {
      Store::Open(path);
      FAIL("a non-database file was opened");
    } catch (const core::RuntimeError& e) {
      CHECK_THAT(std::string(e.what()), Catch::Contains(path));
      CHECK_THAT(std::string(e.what()), Catch::Contains("not"));
    }
  }
}

TEST_CASE("UpsertRun inserts a new run once and returns the stored row afterwards") {
  const std::string path = TempDir("upsert") + "/qwr.db";
  FakeClock clock;
  Store store = Store::Open(path, {.clock = [&] { return clock.now; }});
  RunRecord run = MakeRun("Toy", /*seed=*/0xfedcba9876543210ULL);
  run.sweep = "smoke";
  const RunRecord stored = store.UpsertRun(run);
  CHECK(stored.run_id == run.run_id);
  CHECK(stored.seed == 0xfedcba9876543210ULL);
  CHECK(stored.status == RunStatus::kPending);
  CHECK(stored.created == clock.now);
  REQUIRE(stored.sweep.has_value());
  CHECK(*stored.sweep == "smoke");
  // a second upsert with other fields returns the row already stored
  RunRecord changed = run;
  changed.label = "other";
  changed.budget_steps = 99;
  const RunRecord again = store.UpsertRun(changed);
  CHECK(again.label.empty());
  CHECK(again.budget_steps == 3000);
  CHECK(store.Runs().size() == 1);
  CHECK_FALSE(store.GetRun("missing").has_value());
}

TEST_CASE("SetStatus stamps started and finished and ListRuns filters by sweep and status") {
  const std::string path = TempDir("status") + "/qwr.db";
  FakeClock clock;
  Store store = Store::Open(path, {.clock = [&] { return clock.now; }});
  RunRecord a = MakeRun("A", 1);
  a.sweep = "s1";
  RunRecord b = MakeRun("B", 1);
  b.sweep = "s2";
  RunRecord c = MakeRun("C", 1);
  store.UpsertRun(a);
  store.UpsertRun(b);
  store.UpsertRun(c);
  const double t0 = clock.now;
  store.SetStatus(a.run_id, RunStatus::kRunning);
  clock.now += 10;
  store.SetStatus(a.run_id, RunStatus::kRunning);  // a second start keeps the first time
  clock.now += 5;
  store.SetStatus(a.run_id, RunStatus::kDone, "budget reached");
  const RunRecord got = *store.GetRun(a.run_id);
  CHECK(got.started == t0);
  CHECK(got.finished == t0 + 15);
  CHECK(got.message == "budget reached");
  CHECK(store.ListRuns({.sweep = "s1"}).size() == 1);
  CHECK(store.ListRuns({.status = RunStatus::kDone}).size() == 1);
  CHECK(store.ListRuns({.status = RunStatus::kPending}).size() == 2);
  CHECK(store.ListRuns({.sweep = "s2", .status = RunStatus::kDone}).empty());
  CHECK(store.ListRuns().size() == 3);
  CHECK_THROWS_AS(store.SetStatus("missing", RunStatus::kDone), core::RuntimeError);
}

TEST_CASE("A second holder is refused a lease, and the refusal names the holder") {
  const std::string path = TempDir("lease") + "/qwr.db";
  FakeClock clock;
  Store store = Store::Open(path, {.clock = [&] { return clock.now; }});
  const RunRecord run = store.UpsertRun(MakeRun("Toy", 1));
  const LeaseResult first = store.AcquireLease(run.run_id, "hostA", 111, /*stale_after=*/60);
  CHECK(first.acquired);
  CHECK_FALSE(first.took_over);
  // the holder itself may re-acquire
  CHECK(store.AcquireLease(run.run_id, "hostA", 111, /*stale_after=*/60).acquired);
  clock.now += 12;
  const LeaseResult second = store.AcquireLease(run.run_id, "hostB", 222, /*stale_after=*/60);
  CHECK_FALSE(second.acquired);
  CHECK_THAT(second.holder, Catch::Contains("hostA"));
  CHECK_THAT(second.holder, Catch::Contains("111"));
  CHECK_THAT(second.holder, Catch::Contains("12.0 s"));
  const RunRecord stored = *store.GetRun(run.run_id);
  CHECK(stored.lease_host == "hostA");
  CHECK(stored.lease_pid == 111);
  // heartbeats and releases only work for the holder
  CHECK_FALSE(store.Heartbeat(run.run_id, "hostB", 222));
  CHECK(store.Heartbeat(run.run_id, "hostA", 111));
  CHECK(store.GetRun(run.run_id)->lease_heartbeat == clock.now);
  CHECK_FALSE(store.ReleaseLease(run.run_id, "hostB", 222));
  CHECK(store.ReleaseLease(run.run_id, "hostA", 111));
  CHECK(store.AcquireLease(run.run_id, "hostB", 222, /*stale_after=*/60).acquired);
}

TEST_CASE("A lease whose heartbeat is older than the staleness limit is taken over") {
  const std::string path = TempDir("stale") + "/qwr.db";
  FakeClock clock;
  Store store = Store::Open(path, {.clock = [&] { return clock.now; }});
  const RunRecord run = store.UpsertRun(MakeRun("Toy", 1));
  REQUIRE(store.AcquireLease(run.run_id, "hostA", 111, /*stale_after=*/60).acquired);
  clock.now += 59;
  CHECK_FALSE(store.AcquireLease(run.run_id, "hostB", 222, /*stale_after=*/60).acquired);
  clock.now += 2;  // 61 s since the last heartbeat
  const LeaseResult taken = store.AcquireLease(run.run_id, "hostB", 222, /*stale_after=*/60);
  CHECK(taken.acquired);
  CHECK(taken.took_over);
  CHECK_THAT(taken.holder, Catch::Contains("hostA"));
  CHECK(store.GetRun(run.run_id)->lease_host == "hostB");
  // the old holder has lost it
  CHECK_FALSE(store.Heartbeat(run.run_id, "hostA", 111));
}

TEST_CASE("A lease held on the same host by a process that no longer exists is taken over") {
  const std::string path = TempDir("deadpid") + "/qwr.db";
  Store store = Store::Open(path);
  const RunRecord run = store.UpsertRun(MakeRun("Toy", 1));
  // a child that exits at once: after waitpid its pid names no process
  const pid_t child = fork();
  REQUIRE(child >= 0);
  if (child == 0) _exit(0);
  int status = 0;
  REQUIRE(waitpid(child, &status, 0) == child);
  REQUIRE(store.AcquireLease(run.run_id, "thishost", child, /*stale_after=*/3600).acquired);
  // another host cannot judge the pid, so it is refused
  CHECK_FALSE(store.AcquireLease(run.run_id, "otherhost", getpid(), /*stale_after=*/3600).acquired);
  const LeaseResult taken = store.AcquireLease(run.run_id, "thishost", getpid(), 3600);
  CHECK(taken.acquired);
  CHECK(taken.took_over);
  // a live holder on the same host (this process) is not taken over
  const LeaseResult refused =
      store.AcquireLease(run.run_id, "thishost", getppid(), /*stale_after=*/3600);
  CHECK_FALSE(refused.acquired);
  CHECK_THAT(refused.holder, Catch::Contains(std::to_string(getpid())));
}

TEST_CASE("RecordIteration stores every row of an iteration together and updates the run") {
  const std::string path = TempDir("record") + "/qwr.db";
  FakeClock clock;
  Store store = Store::Open(path, {.clock = [&] { return clock.now; }});
  const RunRecord run = store.UpsertRun(MakeRun("Toy", 1));
  REQUIRE(store.AcquireLease(run.run_id, "h", 1, 60).acquired);
  clock.now += 7;
  store.RecordIteration(run.run_id, MakeIteration(1));
  const RunRecord got = *store.GetRun(run.run_id);
  CHECK(got.iterations == 1);
  CHECK(got.env_steps == 1000);
  CHECK(got.wall_seconds == 2.0);
  CHECK(got.cpu_seconds == 1.5);
  CHECK(got.lease_heartbeat == clock.now);
  CHECK(got.checkpoint_path == "ckpt/1.bin");
  const auto evals = store.Evals(run.run_id);
  REQUIRE(evals.size() == 1);
  CHECK(evals[0].iteration == 1);
  CHECK(evals[0].env_steps == 1000);
  CHECK(evals[0].mean_return == 10.0);
  CHECK(evals[0].episodes == 5);
  const auto stats = store.IterationStats(run.run_id);
  REQUIRE(stats.size() == 2);
  CHECK(stats[0].key == "actor_loss");  // ordered by key within an iteration
  CHECK(stats[1].key == "critic_loss");
  CHECK(stats[1].value == 0.5);
  const auto episodes = store.Episodes(run.run_id);
  REQUIRE(episodes.size() == 1);
  CHECK(episodes[0].iteration == 1);
  CHECK(episodes[0].episode_return == 3.0);
  REQUIRE(store.Iterations(run.run_id).size() == 1);

  // an iteration that fails midway (an unknown run) leaves no rows at all
  CHECK_THROWS_AS(store.RecordIteration("missing", MakeIteration(1)), core::RuntimeError);
  // an iteration inside a transaction that is rolled back leaves none of its rows
  {
    Transaction tx(store);
    store.RecordIteration(run.run_id, MakeIteration(2));
    // no Commit: the whole iteration must vanish
  }
  CHECK(store.GetRun(run.run_id)->iterations == 1);
  CHECK(store.Evals(run.run_id).size() == 1);
  CHECK(store.IterationStats(run.run_id).size() == 2);
  CHECK(store.Episodes(run.run_id).size() == 1);
  CHECK(store.Iterations(run.run_id).size() == 1);
}

TEST_CASE("Recording the same iteration twice leaves one copy of each row") {
  const std::string path = TempDir("idempotent") + "/qwr.db";
  Store store = Store::Open(path);
  const RunRecord run = store.UpsertRun(MakeRun("Toy", 1));
  store.RecordIteration(run.run_id, MakeIteration(1));
  store.RecordIteration(run.run_id, MakeIteration(2));
  const auto before = store.TableCounts();
  store.RecordIteration(run.run_id, MakeIteration(2));
  CHECK(store.TableCounts() == before);
  CHECK(before.at("evals") == 2);
  CHECK(before.at("iteration_stats") == 4);
  CHECK(before.at("episodes") == 2);
  CHECK(store.GetRun(run.run_id)->iterations == 2);
}

TEST_CASE("DeleteAfterIteration removes later rows and rolls the run back for a resume") {
  const std::string path = TempDir("delete_after") + "/qwr.db";
  Store store = Store::Open(path);
  const RunRecord run = store.UpsertRun(MakeRun("Toy", 1));
  const RunRecord other = store.UpsertRun(MakeRun("Toy", 2));
  for (int k = 1; k <= 5; ++k) {
    store.RecordIteration(run.run_id, MakeIteration(k));
    store.RecordIteration(other.run_id, MakeIteration(k));
  }
  store.DeleteAfterIteration(run.run_id, /*iteration=*/3);
  const RunRecord got = *store.GetRun(run.run_id);
  CHECK(got.iterations == 3);
  CHECK(got.env_steps == 3000);
  CHECK(got.wall_seconds == 6.0);
  CHECK(got.cpu_seconds == 4.5);
  CHECK(store.Evals(run.run_id).size() == 3);
  CHECK(store.IterationStats(run.run_id).size() == 6);
  CHECK(store.Episodes(run.run_id).size() == 3);
  CHECK(store.Iterations(run.run_id).size() == 3);
  for (const auto& e : store.Evals(run.run_id)) CHECK(e.iteration <= 3);
  // the other run is untouched
  CHECK(store.Evals(other.run_id).size() == 5);
  // the resumed run records iterations 4 and 5 again without duplicates
  store.RecordIteration(run.run_id, MakeIteration(4));
  store.RecordIteration(run.run_id, MakeIteration(5));
  CHECK(store.Evals(run.run_id).size() == 5);
  CHECK(store.Episodes(run.run_id).size() == 5);
  // back to before the first iteration
  store.DeleteAfterIteration(run.run_id, /*iteration=*/0);
  CHECK(store.GetRun(run.run_id)->env_steps == 0);
  CHECK(store.Episodes(run.run_id).empty());
}

TEST_CASE("Two processes writing different runs to one database at once both complete") {
  const std::string path = TempDir("fork") + "/qwr.db";
  constexpr int kIterations = 40;
  // both children create the schema and write concurrently
  std::vector<pid_t> children;
  for (uint64_t seed : {1, 2}) {
    const pid_t pid = fork();
    REQUIRE(pid >= 0);
    if (pid == 0) {
      int code = 0;
      try {
        Store store = Store::Open(path);
        const RunRecord run = store.UpsertRun(MakeRun("Toy", seed));
        if (!store.AcquireLease(run.run_id, "h", getpid(), 60).acquired) code = 3;
        for (int k = 1; k <= kIterations && code == 0; ++k) {
          store.RecordIteration(run.run_id, MakeIteration(k));
          store.Heartbeat(run.run_id, "h", getpid());
        }
        store.SetStatus(run.run_id, RunStatus::kDone);
      } catch (...) {
        code = 1;
      }
      _exit(code);
    }
    children.push_back(pid);
  }
  for (pid_t pid : children) {
    int status = 0;
    REQUIRE(waitpid(pid, &status, 0) == pid);
    CHECK(WIFEXITED(status));
    CHECK(WEXITSTATUS(status) == 0);
  }
  Store store = Store::Open(path);
  CHECK(store.IntegrityCheck() == "ok");
  const auto runs = store.Runs();
  REQUIRE(runs.size() == 2);
  for (const RunRecord& run : runs) {
    CHECK(run.status == RunStatus::kDone);
    CHECK(run.iterations == kIterations);
    CHECK(store.Evals(run.run_id).size() == kIterations);
    CHECK(store.IterationStats(run.run_id).size() == 2 * kIterations);
    CHECK(store.Episodes(run.run_id).size() == kIterations);
  }
}

TEST_CASE("Merging shards twice gives the same rows as merging them once") {
  const std::string dir = TempDir("merge");
  const std::string main_path = dir + "/main.db";
  const std::string shard1 = dir + "/shard1.db";
  const std::string shard2 = dir + "/shard2.db";
  const RunRecord a = MakeRun("A", 1);
  const RunRecord b = MakeRun("B", 1);
  {
    Store s1 = Store::Open(shard1);
    s1.UpsertSweep({"grid", "sweeps/grid.toml", "seeds = [1]", 0});
    s1.UpsertRun(a);
    for (int k = 1; k <= 3; ++k) s1.RecordIteration(a.run_id, MakeIteration(k));
    s1.SetStatus(a.run_id, RunStatus::kDone);
    Store s2 = Store::Open(shard2);
    s2.UpsertRun(b);
    for (int k = 1; k <= 2; ++k) s2.RecordIteration(b.run_id, MakeIteration(k));
    // the same run a, but less far along, in the second shard
    s2.UpsertRun(a);
    s2.RecordIteration(a.run_id, MakeIteration(1));
  }
  Store main = Store::Open(main_path);
  // main already knows run b at iteration 1
  main.UpsertRun(b);
  main.RecordIteration(b.run_id, MakeIteration(1));
  main.Merge({shard1, shard2});
  const auto counts = main.TableCounts();
  CHECK(counts.at("runs") == 2);
  CHECK(counts.at("evals") == 5);
  CHECK(counts.at("iteration_stats") == 10);
  CHECK(counts.at("episodes") == 5);
  CHECK(counts.at("sweeps") == 1);
  // run a comes from shard 1 (done, 3000 steps), not from the less advanced shard 2
  const RunRecord got_a = *main.GetRun(a.run_id);
  CHECK(got_a.status == RunStatus::kDone);
  CHECK(got_a.env_steps == 3000);
  // run b was replaced by shard 2's row, which is further along
  CHECK(main.GetRun(b.run_id)->env_steps == 2000);
  // the shards' checkpoint files stay theirs (issue 26, item 2)
  REQUIRE_FALSE(Store::Open(shard1).GetRun(a.run_id)->checkpoint_path.empty());
  CHECK(got_a.checkpoint_path.empty());
  CHECK(main.GetRun(b.run_id)->checkpoint_path.empty());
  CHECK(main.IntegrityCheck() == "ok");
  const uint64_t hash = ContentHash(main_path);
  main.Merge({shard1, shard2});
  main.Merge({shard2, shard1});
  CHECK(main.TableCounts() == counts);
  CHECK(ContentHash(main_path) == hash);
}

// issue 26, item 4: two attempts at one run in two shards (1 evaluation episode to 2000 steps,
// 50 to 3000 steps) merge, in either order, into the further one's rows only
TEST_CASE("A merge takes all of a run's rows from the shard that is furthest along") {
  const std::string dir = TempDir("merge_attempts");
  const std::string short_path = dir + "/short.db", long_path = dir + "/long.db";
  const RunRecord run = MakeRun("A", 1);
  {
    Store s = Store::Open(short_path);
    s.UpsertRun(run);
    for (int k = 1; k <= 2; ++k) {
      IterationRecord it = MakeIteration(k);
      it.eval->episodes = 1;
      it.eval->mean_return += 1000.0;
      it.stats[0].value += 1.0;
      it.episodes[0].episode_return += 7.0;
      s.RecordIteration(run.run_id, it);
    }
    Store l = Store::Open(long_path);
    l.UpsertRun(run);
    for (int k = 1; k <= 3; ++k) {
      IterationRecord it = MakeIteration(k);
      it.eval->episodes = 50;
      l.RecordIteration(run.run_id, it);
    }
  }
  Store want = Store::Open(long_path);
  for (const std::vector<std::string>& order :
       {std::vector<std::string>{short_path, long_path}, {long_path, short_path}}) {
    const std::string path = dir + "/merged" + std::to_string(order[0] == long_path) + ".db";
    Store main = Store::Open(path);
    main.Merge(order);
    if (order[0] == short_path) main.Merge({short_path});  // a later, shorter shard changes nothing
    CHECK(main.GetRun(run.run_id)->env_steps == 3000);
    const auto evals = main.Evals(run.run_id);
    REQUIRE(evals.size() == 3);
    for (const auto& e : evals) CHECK(e.episodes == 50);
    CHECK(main.IterationStats(run.run_id).size() == want.IterationStats(run.run_id).size());
    CHECK(main.Episodes(run.run_id).size() == 3);
    // every row (values, wall and recorded times) is the long shard's
    CHECK(main.RowsDigest(run.run_id, 3) == want.RowsDigest(run.run_id, 3));
  }
}

// issue 26, item 9: a FIFO given as the database used to hang in SQLite
TEST_CASE("A FIFO or a folder given as the database is refused by name, read-only or not") {
  const std::string dir = TempDir("fifo");
  const std::string fifo = dir + "/results.sqlite";
  REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
  for (const bool read_only : {false, true}) {
    StoreOptions options;
    options.read_only = read_only;
    try {
      Store::Open(fifo, options);
      FAIL("a FIFO opened as a database");
    } catch (const core::RuntimeError& e) {
      CHECK(std::string(e.what()).find(fifo) != std::string::npos);
      CHECK(std::string(e.what()).find("not a regular file") != std::string::npos);
    }
    CHECK_THROWS_WITH(Store::Open(dir, options), Catch::Contains("is a folder"));
  }
}

TEST_CASE("A shard of another schema version or a non-database shard is refused by name") {
  const std::string dir = TempDir("merge_refuse");
  const std::string main_path = dir + "/main.db";
  const std::string old_shard = dir + "/old.db";
  const std::string junk_shard = dir + "/junk.db";
  { Store::Open(old_shard).UpsertRun(MakeRun("A", 1)); }
  RawExec(old_shard, "PRAGMA user_version = " + std::to_string(kSchemaVersion + 1));
  std::ofstream(junk_shard) << "not a database at all, just some text that is long enough\n";
  Store main = Store::Open(main_path);
  for (const std::string& shard : {old_shard, junk_shard, dir + "/missing.db"}) {
    INFO(shard);
    try {
      main.Merge({shard});
      FAIL("the shard was merged");
    } catch (const core::RuntimeError& e) {
      CHECK_THAT(std::string(e.what()), Catch::Contains(shard));
    }
  }
  CHECK(main.TableCounts().at("runs") == 0);
  // the connection is still usable: the shard was detached
  const std::string good = dir + "/good.db";
  { Store::Open(good).UpsertRun(MakeRun("B", 1)); }
  main.Merge({good});
  CHECK(main.TableCounts().at("runs") == 1);
}

TEST_CASE("ExportCsv writes one CSV per table with a header row and RFC 4180 quoting") {
  const std::string dir = TempDir("csv");
  Store store = Store::Open(dir + "/qwr.db");
  RunRecord run = MakeRun("Toy", 7);
  run.label = "a,b \"quoted\"\nsecond line";
  store.UpsertRun(run);
  IterationRecord it = MakeIteration(1);
  it.stats = {{"loss", 0.1}};
  store.RecordIteration(run.run_id, it);
  store.ExportCsv(dir + "/csv");
  for (const std::string& table : Store::TableNames()) {
    CHECK(fs::exists(dir + "/csv/" + table + ".csv"));
  }
  const std::string runs_csv = core::ReadFile(dir + "/csv/runs.csv");
  CHECK(runs_csv.rfind("run_id,algo,preset,label,env,suite,seed,settings,", 0) == 0);
  CHECK_THAT(runs_csv, Catch::Contains(",\"a,b \"\"quoted\"\"\nsecond line\","));
  // settings hold a newline, so they are quoted too
  CHECK_THAT(runs_csv, Catch::Contains("\"n_iterations=3\nn_samples=8\""));
  const std::string stats_csv = core::ReadFile(dir + "/csv/iteration_stats.csv");
  // 0.1 is written in the shortest form that reads back to the same double
  CHECK(stats_csv ==
        "run_id,iteration,env_steps,key,value\r\n" + run.run_id + ",1,1000,loss,0.1\r\n");
  const std::string sweeps_csv = core::ReadFile(dir + "/csv/sweeps.csv");
  CHECK(sweeps_csv == "name,file_path,spec,created\r\n");
}

TEST_CASE("A scoped transaction commits only when asked and rolls back otherwise") {
  const std::string path = TempDir("tx") + "/qwr.db";
  Store store = Store::Open(path);
  {
    Transaction tx(store);
    store.UpsertRun(MakeRun("A", 1));
  }
  CHECK(store.Runs().empty());
  {
    Transaction tx(store);
    store.UpsertRun(MakeRun("A", 1));
    store.UpsertRun(MakeRun("B", 1));
    tx.Commit();
  }
  CHECK(store.Runs().size() == 2);
}

TEST_CASE("NaN returns and statistics are stored and read back as NaN") {
  const std::string path = TempDir("nan") + "/qwr.db";
  Store store = Store::Open(path);
  const RunRecord run = store.UpsertRun(MakeRun("Toy", 1));
  IterationRecord it = MakeIteration(1);
  it.eval->mean_return = std::nan("");
  it.stats = {{"loss", std::nan("")}};
  store.RecordIteration(run.run_id, it);
  CHECK(std::isnan(store.Evals(run.run_id).at(0).mean_return));
  CHECK(std::isnan(store.IterationStats(run.run_id).at(0).value));
}

TEST_CASE("SetBudget and SetProvenance change an existing run and refuse a missing one") {
  const std::string path = TempDir("budget") + "/qwr.db";
  Store store = Store::Open(path);
  const RunRecord run = store.UpsertRun(MakeRun("Toy", 1));
  store.SetBudget(run.run_id, /*budget_steps=*/6000);
  store.SetProvenance(run.run_id, "host=a\ncompiler=GCC 12.2.0");
  const RunRecord got = *store.GetRun(run.run_id);
  CHECK(got.budget_steps == 6000);
  CHECK(got.provenance == "host=a\ncompiler=GCC 12.2.0");
  CHECK_THROWS_AS(store.SetBudget("missing", 1), core::RuntimeError);
  CHECK_THROWS_AS(store.SetProvenance("missing", ""), core::RuntimeError);
  CHECK_THROWS_AS(store.AcquireLease("missing", "h", 1, 60), core::RuntimeError);
}

TEST_CASE("UpsertSweep inserts a sweep and later updates its path and spec but not its time") {
  const std::string path = TempDir("sweep") + "/qwr.db";
  Store store = Store::Open(path);
  store.UpsertSweep({"grid", "a.toml", "seeds = [1]", /*created=*/100.0});
  store.UpsertSweep({"grid", "b.toml", "seeds = [1, 2]", /*created=*/200.0});
  const auto sweep = store.GetSweep("grid");
  REQUIRE(sweep.has_value());
  CHECK(sweep->file_path == "b.toml");
  CHECK(sweep->spec == "seeds = [1, 2]");
  CHECK(sweep->created == 100.0);
  CHECK(store.Sweeps().size() == 1);
  CHECK_FALSE(store.GetSweep("other").has_value());
}

TEST_CASE("A missing file is refused by name when creation is turned off") {
  const std::string path = TempDir("missing") + "/absent.db";
  try {
    Store::Open(path, {.create_if_missing = false});
    FAIL("a missing database was opened");
  } catch (const core::RuntimeError& e) {
    CHECK_THAT(std::string(e.what()), Catch::Contains(path));
  }
  CHECK_FALSE(fs::exists(path));
  { Store::Open(path); }
  CHECK(Store::Open(path, {.create_if_missing = false}).UserVersion() == kSchemaVersion);
}

}  // namespace
// ---- issue 13 ----

TEST_CASE("A lease held by a zombie (killed, not yet reaped) is taken over") {
  const std::string path = TempDir("zombie") + "/qwr.db";
  Store store = Store::Open(path);
  const RunRecord run = store.UpsertRun(MakeRun("Toy", 1));
  const pid_t child = fork();
  REQUIRE(child >= 0);
  if (child == 0) _exit(0);
  // wait until it has exited, without reaping it: kill(pid, 0) still succeeds on it
  siginfo_t info{};
  REQUIRE(waitid(P_PID, child, &info, WEXITED | WNOWAIT) == 0);
  REQUIRE(kill(child, 0) == 0);
  REQUIRE(store.AcquireLease(run.run_id, "thishost", child, /*stale_after=*/3600).acquired);
  const LeaseResult taken = store.AcquireLease(run.run_id, "thishost", getpid(), 3600);
  CHECK(taken.acquired);
  CHECK(taken.took_over);
  waitpid(child, nullptr, 0);
}

TEST_CASE("A trainer that lost its lease records nothing") {
  const std::string path = TempDir("leaselost") + "/qwr.db";
  Store store = Store::Open(path);
  const RunRecord run = store.UpsertRun(MakeRun("Toy", 1));
  REQUIRE(store.AcquireLease(run.run_id, "h", 1, 60).acquired);
  IterationRecord it = MakeIteration(1);
  it.lease_host = "h";
  it.lease_pid = 1;
  store.RecordIteration(run.run_id, it);
  // pid 2 takes the run over (as after a stale heartbeat)
  REQUIRE(store.AcquireLease(run.run_id, "h", 2, /*stale_after=*/-1).acquired);
  const auto counts = store.TableCounts();
  IterationRecord late = MakeIteration(2);
  late.lease_host = "h";
  late.lease_pid = 1;
  CHECK_THROWS_AS(store.RecordIteration(run.run_id, late), LeaseLost);
  CHECK_THROWS_AS(store.ReplaceIterations(run.run_id, {late}), LeaseLost);
  CHECK(store.TableCounts() == counts);
  CHECK(store.GetRun(run.run_id)->iterations == 1);
}

TEST_CASE("ReplaceIterations swaps a run's rows for new ones in one transaction") {
  const std::string path = TempDir("replace") + "/qwr.db";
  Store store = Store::Open(path);
  const RunRecord run = store.UpsertRun(MakeRun("Toy", 1));
  for (int k = 1; k <= 3; ++k) store.RecordIteration(run.run_id, MakeIteration(k));
  std::vector<IterationRecord> fresh;
  for (int k = 1; k <= 4; ++k) {
    IterationRecord it = MakeIteration(k);
    it.eval->mean_return = -1.0 * k;
    fresh.push_back(it);
  }
  store.ReplaceIterations(run.run_id, fresh);
  const auto evals = store.Evals(run.run_id);
  REQUIRE(evals.size() == 4);
  for (int k = 0; k < 4; ++k) CHECK(evals[k].mean_return == -1.0 * (k + 1));
  CHECK(store.GetRun(run.run_id)->iterations == 4);
  CHECK_THROWS_AS(store.ReplaceIterations(run.run_id, {}), core::RuntimeError);
  CHECK(store.Evals(run.run_id).size() == 4);
  // issue 26, item 3: the provenance of the new rows only with them, in the same transaction
  store.SetProvenance(run.run_id, "results_version=old\n");
  IterationRecord late = MakeIteration(1);
  late.lease_host = "elsewhere";
  late.lease_pid = 1;
  CHECK_THROWS_AS(store.ReplaceIterations(run.run_id, {late}, "results_version=new\n"), LeaseLost);
  CHECK(store.GetRun(run.run_id)->provenance == "results_version=old\n");
  store.ReplaceIterations(run.run_id, fresh, "results_version=new\n");
  CHECK(store.GetRun(run.run_id)->provenance == "results_version=new\n");
  store.ReplaceIterations(run.run_id, fresh);
  CHECK(store.GetRun(run.run_id)->provenance == "results_version=new\n");
}

TEST_CASE("A merge with a bad shard among good ones changes nothing; a self-merge is refused") {
  const std::string dir = TempDir("merge_atomic");
  const std::string main_path = dir + "/main.db";
  const std::string good = dir + "/good.db", junk = dir + "/junk.db";
  { Store::Open(good).UpsertRun(MakeRun("A", 1)); }
  std::ofstream(junk) << "not a database at all, just some text that is long enough\n";
  Store main = Store::Open(main_path);
  main.UpsertRun(MakeRun("B", 1));
  const uint64_t before = ContentHash(main_path);
  CHECK_THROWS_AS(main.Merge({good, junk}), core::RuntimeError);
  CHECK(ContentHash(main_path) == before);
  CHECK(main.TableCounts().at("runs") == 1);
  CHECK_THROWS_AS(main.Merge({good, main_path}), core::UsageError);
  CHECK(ContentHash(main_path) == before);
  // and the good shard alone still merges
  main.Merge({good});
  CHECK(main.TableCounts().at("runs") == 2);
}

TEST_CASE("A read-only store changes nothing and refuses a database without the qwr schema") {
  const std::string dir = TempDir("readonly");
  const std::string foreign = dir + "/foreign.db";
  RawExec(foreign, "CREATE TABLE t (x INTEGER); INSERT INTO t VALUES (1);");
  const std::string bytes = core::ReadFile(foreign);
  StoreOptions ro;
  ro.read_only = true;
  try {
    Store::Open(foreign, ro);
    FAIL("a foreign database was opened");
  } catch (const core::RuntimeError& e) {
    CHECK_THAT(std::string(e.what()), Catch::Contains("not a qwr database"));
    CHECK_THAT(std::string(e.what()), Catch::Contains(foreign));
  }
  CHECK(core::ReadFile(foreign) == bytes);
  CHECK(RawQuery(foreign, "PRAGMA journal_mode") == "delete");
  CHECK(RawQuery(foreign, "SELECT count(*) FROM sqlite_schema") == "1");
  CHECK_THROWS_AS(Store::Open(dir + "/missing.db", ro), core::RuntimeError);
  CHECK_FALSE(fs::exists(dir + "/missing.db"));
  // a qwr database reads fine, and a write through a read-only store fails
  const std::string path = dir + "/qwr.db";
  { Store::Open(path).UpsertRun(MakeRun("A", 1)); }
  Store store = Store::Open(path, ro);
  CHECK(store.Runs().size() == 1);
  CHECK_THROWS_AS(store.UpsertRun(MakeRun("B", 1)), core::RuntimeError);
  CHECK_THROWS_AS(Store::Open(""), core::UsageError);
}

TEST_CASE("ExportCsv writes text that looks like a formula with a leading apostrophe") {
  const std::string dir = TempDir("csv_formula");
  Store store = Store::Open(dir + "/qwr.db");
  RunRecord run = MakeRun("Toy", 7);
  run.label = "=HYPERLINK(\"http://x\")";
  store.UpsertRun(run);
  RunRecord other = MakeRun("Toy", 8);
  other.label = "@SUM(1)";
  store.UpsertRun(other);
  IterationRecord it = MakeIteration(1);
  it.stats = {{"+cmd", -0.5}, {"-2", 1.0}};
  store.RecordIteration(run.run_id, it);
  store.ExportCsv(dir + "/csv");
  const std::string runs_csv = core::ReadFile(dir + "/csv/runs.csv");
  CHECK_THAT(runs_csv, Catch::Contains(",\"'=HYPERLINK(\"\"http://x\"\")\","));
  CHECK_THAT(runs_csv, Catch::Contains(",'@SUM(1),"));
  const std::string stats_csv = core::ReadFile(dir + "/csv/iteration_stats.csv");
  // a negative number stays a number; a key that is text becomes text
  CHECK_THAT(stats_csv, Catch::Contains(",'+cmd,-0.5\r\n"));
  CHECK_THAT(stats_csv, Catch::Contains(",-2,1\r\n"));
}

// ---- issue 21: sweep membership and archives ----

namespace {

// turns a new database into one of schema 1, as qwr wrote it before schema 2: the tables of
// schema 1 are untouched by later migrations, so dropping the later ones is that database
void MakeSchema1(const std::string& path) {
  RawExec(path,
          "DROP TABLE archived_episodes; DROP TABLE archived_iteration_stats; "
          "DROP TABLE archived_evals; DROP TABLE archived_iterations; DROP TABLE archived_runs; "
          "DROP TABLE sweep_runs; PRAGMA user_version = 1;");
}

}  // namespace

TEST_CASE("A schema-1 database migrates forward: membership from runs.sweep and label, archives") {
  const std::string path = TempDir("migrate1") + "/qwr.db";
  RunRecord a = MakeRun("A", 1);
  a.sweep = "grid";
  a.label = "QWR-LSE";
  const RunRecord b = MakeRun("B", 1);  // in no sweep
  {
    Store store = Store::Open(path);
    store.UpsertRun(a);
    store.UpsertRun(b);
  }
  MakeSchema1(path);
  // read-only: the old schema is read as it is, membership derived, no archives, nothing changed
  {
    Store ro = Store::Open(path, {.read_only = true});
    CHECK(ro.schema() == 1);
    const std::vector<SweepMember> members = ro.SweepMembers();
    REQUIRE(members.size() == 1);
    CHECK(members[0].run_id == a.run_id);
    CHECK(members[0].label == "QWR-LSE");
    CHECK(ro.ListRuns({.sweep = "grid"}).size() == 1);
    CHECK(ro.ArchivedRuns().empty());
    CHECK(ro.TableCounts().count("sweep_runs") == 0);
  }
  CHECK(RawQuery(path, "PRAGMA user_version") == "1");
  // a writing open migrates it
  Store store = Store::Open(path);
  CHECK(store.UserVersion() == kSchemaVersion);
  CHECK(store.schema() == kSchemaVersion);
  const std::vector<SweepMember> members = store.SweepMembers("grid");
  REQUIRE(members.size() == 1);
  CHECK(members[0].run_id == a.run_id);
  CHECK(members[0].label == "QWR-LSE");
  CHECK(store.TableCounts().at("archived_runs") == 0);
  CHECK(store.IntegrityCheck() == "ok");
}

TEST_CASE("A run belongs to several sweeps, each with its own label") {
  const std::string path = TempDir("members") + "/qwr.db";
  Store store = Store::Open(path);
  RunRecord hand = MakeRun("Hopper", 0);
  hand.label = "qwr-quick";  // a hand `qwr run`: no sweep
  store.UpsertRun(hand);
  CHECK(store.SweepMembers().empty());
  CHECK(store.ListRuns({.sweep = "quick"}).empty());
  store.AddSweepMember(hand.run_id, "quick", "QWR-LSE");
  // a sweep child's upsert of the same run adds its own sweep, the row stays as it was
  RunRecord child = hand;
  child.label = "QWR paper";
  child.sweep = "paper";
  CHECK(store.UpsertRun(child).label == "qwr-quick");
  const std::vector<SweepMember> members = store.SweepMembers();
  REQUIRE(members.size() == 2);
  CHECK(members[0].sweep == "paper");
  CHECK(members[0].label == "QWR paper");
  CHECK(members[1].sweep == "quick");
  CHECK(members[1].label == "QWR-LSE");
  CHECK(store.ListRuns({.sweep = "quick"}).size() == 1);
  CHECK(store.ListRuns({.sweep = "paper"}).size() == 1);
  // a relabelled cell: the membership follows the sweep's label
  store.AddSweepMember(hand.run_id, "quick", "QWR-LSE v2");
  CHECK(store.SweepMembers("quick").at(0).label == "QWR-LSE v2");
  CHECK_THROWS_AS(store.AddSweepMember("missing", "quick", "x"), core::RuntimeError);
}

TEST_CASE("ArchiveRun moves every stored row to the archive tables and resets the run") {
  const std::string path = TempDir("archive") + "/qwr.db";
  Store store = Store::Open(path);
  RunRecord run = MakeRun("Toy", 1);
  run.sweep = "grid";
  store.UpsertRun(run);
  store.SetProvenance(run.run_id, "results_version=2\n");
  store.RecordIteration(run.run_id, MakeIteration(1));
  store.RecordIteration(run.run_id, MakeIteration(2));
  store.SetStatus(run.run_id, RunStatus::kDone);
  const auto before = store.TableCounts();
  const std::vector<EvalRecord> evals = store.Evals(run.run_id);
  CHECK(store.ArchiveRun(run.run_id, "core:2,qwr:2,toy:2") == "core:2,qwr:2,toy:2");
  const auto after = store.TableCounts();
  // moved, not deleted
  for (const char* table : {"iterations", "evals", "iteration_stats", "episodes"}) {
    INFO(table);
    CHECK(after.at(table) == 0);
    CHECK(after.at(std::string("archived_") + table) == before.at(table));
  }
  CHECK(after.at("runs") == 1);
  CHECK(after.at("sweep_runs") == 1);  // membership is the run's, not the attempt's
  const RunRecord reset = *store.GetRun(run.run_id);
  CHECK(reset.status == RunStatus::kPending);
  CHECK(reset.env_steps == 0);
  CHECK(reset.iterations == 0);
  CHECK(reset.provenance.empty());
  CHECK(reset.checkpoint_path.empty());
  const std::vector<ArchivedRun> archived = store.ArchivedRuns();
  REQUIRE(archived.size() == 1);
  CHECK(archived[0].run.status == RunStatus::kDone);
  CHECK(archived[0].run.env_steps == 2000);
  CHECK(archived[0].run.provenance == "results_version=2\n");
  const std::vector<EvalRecord> kept = store.ArchivedEvals(run.run_id, archived[0].archive);
  REQUIRE(kept.size() == evals.size());
  CHECK(kept[1].mean_return == evals[1].mean_return);
  CHECK(store.ArchivedIterationStats(run.run_id, archived[0].archive).size() == 4);
  CHECK(store.ArchivedEpisodes(run.run_id, archived[0].archive).size() == 2);
  // a second archive under the same name gets a name of its own
  store.RecordIteration(run.run_id, MakeIteration(1));
  CHECK(store.ArchiveRun(run.run_id, "core:2,qwr:2,toy:2") == "core:2,qwr:2,toy:2#2");
  CHECK(store.ArchivedRuns().size() == 2);
  CHECK_THROWS_AS(store.ArchiveRun("missing", "x"), core::RuntimeError);
  CHECK(store.IntegrityCheck() == "ok");
}

TEST_CASE("Merge copies membership and archives, and reads a schema-1 shard as migrated") {
  const std::string dir = TempDir("merge_members");
  const std::string old_shard = dir + "/old.db";
  const std::string new_shard = dir + "/new.db";
  RunRecord a = MakeRun("A", 1);
  a.sweep = "grid";
  a.label = "QWR-LSE";
  {
    Store shard = Store::Open(old_shard);
    shard.UpsertRun(a);
    shard.RecordIteration(a.run_id, MakeIteration(1));
  }
  MakeSchema1(old_shard);
  const RunRecord b = MakeRun("B", 1);
  {
    Store shard = Store::Open(new_shard);
    shard.UpsertRun(b);
    shard.AddSweepMember(b.run_id, "grid", "AWR");
    shard.AddSweepMember(b.run_id, "other", "AWR other");
    shard.RecordIteration(b.run_id, MakeIteration(1));
    shard.ArchiveRun(b.run_id, "old");
    shard.RecordIteration(b.run_id, MakeIteration(1));
  }
  const std::string main_path = dir + "/main.db";
  Store main = Store::Open(main_path);
  main.Merge({old_shard, new_shard});
  CHECK(RawQuery(old_shard, "PRAGMA user_version") == "1");  // a shard is only read
  const std::vector<SweepMember> grid = main.SweepMembers("grid");
  REQUIRE(grid.size() == 2);
  CHECK(main.SweepMembers("other").size() == 1);
  const auto counts = main.TableCounts();
  CHECK(counts.at("archived_runs") == 1);
  CHECK(counts.at("archived_evals") == 1);
  CHECK(counts.at("evals") == 2);
  const uint64_t hash = ContentHash(main_path);
  main.Merge({new_shard, old_shard});
  CHECK(ContentHash(main_path) == hash);
}

}  // namespace qwr::db

namespace qwr::db {
namespace {

// issue 24, item 4
TEST_CASE("FindRunId takes a whole id or a unique prefix and names the matches otherwise") {
  const std::string path = TempDir("prefix") + "/qwr.db";
  Store store = Store::Open(path);
  for (const char* id : {"abc123", "abc456", "abd000"}) {
    RunRecord r = MakeRun("Toy", 1);
    r.run_id = id;
    store.UpsertRun(r);
  }
  CHECK(store.FindRunId("abc123") == "abc123");
  CHECK(store.FindRunId("abc4") == "abc456");
  CHECK(store.FindRunId("abd") == "abd000");
  CHECK_THROWS_WITH(store.FindRunId("abc"),
                    Catch::Contains("'abc' is the prefix of 2 runs in " + path) &&
                        Catch::Contains("abc123, abc456"));
  CHECK_THROWS_WITH(store.FindRunId("ff"), Catch::Contains("no run 'ff' in " + path));
  CHECK_THROWS_AS(store.FindRunId(""), core::UsageError);
  // a prefix is text, never a LIKE pattern
  CHECK_THROWS_AS(store.FindRunId("ab%"), core::UsageError);
  CHECK_THROWS_AS(store.FindRunId("a_c"), core::UsageError);
}

TEST_CASE("LongCsv writes every number as one tidy row, sorted by label, env and seed") {
  const std::string path = TempDir("long") + "/qwr.db";
  Store store = Store::Open(path);
  RunRecord b = MakeRun("Toy", 2);
  b.label = "B";
  RunRecord a2 = MakeRun("Toy", 2);
  a2.settings += "\nx=1";
  a2.run_id = core::RunId(a2.algo, a2.settings, a2.env, a2.seed);
  a2.label = "A,quoted";
  RunRecord a1 = a2;
  a1.seed = 1;
  a1.run_id = core::RunId(a1.algo, a1.settings, a1.env, a1.seed);
  for (const RunRecord& r : {b, a2, a1}) {
    store.UpsertRun(r);
    store.RecordIteration(r.run_id, MakeIteration(1));
  }
  IterationRecord nan = MakeIteration(2);
  nan.stats = {{"critic_loss", std::nan("")}};
  nan.episodes.clear();
  store.RecordIteration(b.run_id, nan);
  const std::string header = "run_id,label,env,seed,env_steps,metric,value\n";
  // one iteration: the evaluation, its statistics by key, the episode
  auto rows = [](const RunRecord& r, const std::string& label) {
    const std::string head = r.run_id + "," + label + ",Toy," + std::to_string(r.seed) + ",1000,";
    return head + "eval_return,10\n" + head + "eval_return_std,1\n" + head + "actor_loss,-0.25\n" +
           head + "critic_loss,0.5\n" + head + "episode_return,3\n" + head +
           "episode_length,1000\n";
  };
  const std::string b2 = b.run_id + ",B,Toy,2,2000,";
  CHECK(store.LongCsv() == header + rows(a1, "\"A,quoted\"") + rows(a2, "\"A,quoted\"") +
                               rows(b, "B") + b2 + "eval_return,20\n" + b2 + "eval_return_std,1\n" +
                               b2 + "critic_loss,\n");
  CHECK(Store::Open(TempDir("long-empty") + "/qwr.db").LongCsv() == header);
}

// issue 26: the digest a checkpoint records of the rows it was written after
TEST_CASE("RowsDigest is a running hash of a run's stored rows, pinned, and sees any changed value",
          "[db][issue26]") {
  const std::string dir = TempDir("rows-digest");
  FakeClock clock;
  StoreOptions options;
  options.clock = [&clock] { return clock.now; };
  Store store = Store::Open(dir + "/qwr.db", options);
  const RunRecord run = MakeRun("ChainGrid", 1);
  store.UpsertRun(run);
  CHECK(store.RowsDigest(run.run_id, 0) == kEmptyRowsDigest);
  CHECK(store.RowsDigest(run.run_id, 5) == kEmptyRowsDigest);
  uint64_t running = kEmptyRowsDigest;
  std::vector<uint64_t> through;
  for (int64_t k = 1; k <= 3; ++k) {
    IterationRecord it = MakeIteration(k);
    if (k == 2) it.eval->mean_return = NAN;  // stored as NULL
    store.RecordIteration(run.run_id, it);
    running = store.ExtendRowsDigest(running, run.run_id, k);
    through.push_back(running);
    CHECK(store.RowsDigest(run.run_id, k) == running);
    clock.now += 1;
  }
  // a prefix's digest ignores later iterations, and every prefix differs
  CHECK(store.RowsDigest(run.run_id, 1) == through[0]);
  CHECK(store.RowsDigest(run.run_id, 2) == through[1]);
  CHECK(through[0] != kEmptyRowsDigest);
  CHECK(through[0] != through[1]);
  CHECK(through[1] != through[2]);
  // pinned: the encoding documented in store.h must not change under a stored checkpoint
  CHECK(core::Hex64(through[2]) == "0f65cba34078141b");
  // the same rows in another database (a merge copies them) give the same digest
  const std::string merged = dir + "/merged.db";
  Store target = Store::Open(merged);
  target.Merge({dir + "/qwr.db"});
  CHECK(target.RowsDigest(run.run_id, 3) == through[2]);
  // a value changed in any table changes the digest from that iteration on
  for (const char* sql :
       {"UPDATE iterations SET cpu_seconds = 7 WHERE iteration = 2",
        "UPDATE evals SET std_return = 2 WHERE iteration = 2",
        "UPDATE iteration_stats SET value = 1e-300 WHERE iteration = 2 AND key = 'actor_loss'",
        "UPDATE episodes SET length = 999 WHERE iteration = 2",
        "DELETE FROM episodes WHERE iteration = 2"}) {
    INFO(sql);
    const std::string copy = dir + "/copy.db";
    fs::remove(copy);
    Store::Open(copy).Merge({dir + "/qwr.db"});
    RawExec(copy, sql);
    Store changed = Store::Open(copy);
    CHECK(changed.RowsDigest(run.run_id, 1) == through[0]);
    CHECK(changed.RowsDigest(run.run_id, 2) != through[1]);
    CHECK(changed.RowsDigest(run.run_id, 3) != through[2]);
  }
  // another run's rows are not part of it
  RunRecord other = MakeRun("ChainGrid", 2);
  store.UpsertRun(other);
  store.RecordIteration(other.run_id, MakeIteration(1));
  CHECK(store.RowsDigest(run.run_id, 3) == through[2]);
  CHECK(store.RowsDigest(other.run_id, 1) != through[0]);
}

}  // namespace
}  // namespace qwr::db
