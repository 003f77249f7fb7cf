// The SQLite storage layer: runs, evaluations, iteration statistics, training episodes and
// sweeps in one database file, plus the merge of per-task shard databases and CSV export.
//
// Facts the design follows (sqlite.org/wal.html, the SQLite FAQ):
//   - WAL journal mode, busy_timeout on every connection, foreign keys on;
//   - writers use short BEGIN IMMEDIATE transactions;
//   - WAL does not work over a network file system: on a cluster every array task writes its own
//     shard database, and Merge() folds the shards into the main database afterwards;
//   - every primary key is deterministic (run id from core::RunId, iteration numbers, env steps,
//     episode indices, statistic names), so INSERT OR IGNORE makes re-inserts idempotent
//     (merges are, by their own rule: Merge()).
// Schema versions live in PRAGMA user_version and are upgraded by forward migrations; a database
// written by a newer schema is refused.
//
// A Store is one connection: not thread-safe, and not to be shared across fork(); every process
// or thread opens its own Store on the same file.
//
// One class, implemented by job: store.cc (connection, open, schema checks, migrations,
// transactions), store_runs.cc (runs, sweeps, leases, status, archives), store_rows.cc
// (iterations, evaluations, statistics, episodes, the rows digest), store_merge.cc (shard merge),
// store_csv.cc (CSV export); schema.h holds the tables and migrations, statement.h the prepared
// statement every file queries through.
#ifndef QWR_DB_STORE_H_
#define QWR_DB_STORE_H_

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "db/records.h"

struct sqlite3;
struct sqlite3_stmt;

namespace qwr::db {

// The schema version this build writes (PRAGMA user_version).
// History: 1 the initial schema; 2 sweep membership (sweep_runs); 3 archive tables (archived_*).
inline constexpr int kSchemaVersion = 3;

// The RowsDigest of a run with no stored rows.
inline constexpr uint64_t kEmptyRowsDigest = 0x717772726f777331;  // "qwrrows1"

// RecordIteration found the run's lease held by another process: nothing was stored.
class LeaseLost : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Which runs ListRuns returns; unset fields match everything. `sweep` matches the members of
// the sweep (sweep_runs).
struct RunFilter {
  std::optional<std::string> sweep = std::nullopt;
  std::optional<RunStatus> status = std::nullopt;
};

// The outcome of AcquireLease.
struct LeaseResult {
  bool acquired = false;
  bool took_over = false;  // acquired from a stale or dead holder
  // the refusing or replaced holder, e.g. "host a pid 12 (heartbeat 3.0 s ago)"
  std::string holder;
};

// Options of Store::Open.
struct StoreOptions {
  double busy_timeout_seconds = 30;
  // unix seconds; defaults to the real-time clock (tests inject a fake one)
  std::function<double()> clock = nullptr;
  // false: a missing file is a RuntimeError instead of a new database (for read-only commands)
  bool create_if_missing = true;
  // true: open read-only (implies !create_if_missing); nothing in the file or its folder is
  // changed, and a file without the qwr schema is refused instead of given one. In a folder this
  // user cannot write, a database whose -shm file is missing is read as immutable when it has no
  // -wal file (or an empty one), and refused when its -wal file holds data: SQLite cannot read
  // the log there, and the file alone may be behind it
  bool read_only = false;
};

struct RowTable;
class Statement;
class Transaction;

// One connection to a qwr database.
class Store {
 public:
  // Opens or creates the database at `path`, migrating its schema forward. Throws
  // core::RuntimeError naming the file if it is not a database, cannot be opened, or was written
  // by a newer schema; read-only, also if it is not a qwr database or of an older schema.
  static Store Open(const std::string& path, StoreOptions options = {});

  Store(Store&& other) noexcept;
  Store& operator=(Store&& other) noexcept;
  Store(const Store&) = delete;
  Store& operator=(const Store&) = delete;
  ~Store();

  // The file this store was opened on.
  const std::string& path() const { return path_; }

  // The schema version stored in the file (PRAGMA user_version).
  int UserVersion();

  // The schema this connection reads: kSchemaVersion, or an older one opened read-only.
  int schema() const { return schema_; }

  // Current time of the store's clock (unix seconds).
  double Now() const;

  // Inserts the run if its id is new (created = now if unset) and returns the stored row; an
  // existing row is returned unchanged. With `sweep` set, the run also becomes a member of that
  // sweep under `label` (AddSweepMember), new row or not.
  RunRecord UpsertRun(const RunRecord& run);

  // Makes the run a member of the sweep under `label`, or sets its label there. Throws if the
  // run does not exist.
  void AddSweepMember(const std::string& run_id, const std::string& sweep,
                      const std::string& label);

  // The memberships of one sweep (all sweeps when unset), ordered by sweep and run id. A database
  // of schema 1 opened read-only derives them from the runs' sweep and label columns, as the
  // migration to schema 2 does.
  std::vector<SweepMember> SweepMembers(const std::optional<std::string>& sweep = std::nullopt);

  // Moves everything stored of the run — a copy of its row, its iterations, evaluations,
  // statistics and episodes — into the archive tables under an archive name made from `name`
  // (`name`, else `name#2`, `name#3`, ...: never one the run already has), and resets the run to
  // pending with no iterations, totals, provenance or checkpoint path, all in one transaction.
  // Returns the archive name. Throws if the run does not exist.
  std::string ArchiveRun(const std::string& run_id, const std::string& name);

  // The archived attempts of every run, ordered by run id and archive (empty for a database of
  // a schema before 3 opened read-only).
  std::vector<ArchivedRun> ArchivedRuns();

  // The archived rows of one attempt, ordered as Evals, IterationStats and Episodes.
  std::vector<EvalRecord> ArchivedEvals(const std::string& run_id, const std::string& archive);
  std::vector<StatRecord> ArchivedIterationStats(const std::string& run_id,
                                                 const std::string& archive);
  std::vector<EpisodeRecord> ArchivedEpisodes(const std::string& run_id,
                                              const std::string& archive);

  // The run with this id, if any.
  std::optional<RunRecord> GetRun(const std::string& run_id);

  // The id of the run `text` names: a whole run id, or a prefix of exactly one. UsageError naming
  // the database when no run matches, or the matching runs when several do.
  std::string FindRunId(const std::string& text);

  // Runs matching the filter, ordered by run id.
  std::vector<RunRecord> ListRuns(const RunFilter& filter = {});

  // All runs, ordered by run id.
  std::vector<RunRecord> Runs() { return ListRuns(); }

  // Atomically takes the run's lease if it is free, already held by host+pid, its heartbeat is
  // older than `stale_after_seconds`, or it is held on this same host by a pid that no longer
  // exists; otherwise refuses and names the holder. Throws if the run does not exist.
  LeaseResult AcquireLease(const std::string& run_id, const std::string& host, int64_t pid,
                           double stale_after_seconds);

  // Refreshes the heartbeat of a lease held by host+pid; false if the lease is not (or no
  // longer) theirs.
  bool Heartbeat(const std::string& run_id, const std::string& host, int64_t pid);

  // Frees a lease held by host+pid; false if it was not theirs.
  bool ReleaseLease(const std::string& run_id, const std::string& host, int64_t pid);

  // Sets status and message; `started` is set the first time the status becomes running and
  // `finished` whenever it becomes done, failed or diverged.
  void SetStatus(const std::string& run_id, RunStatus status, const std::string& message = "");

  // Sets the run's budget (a finished run is extended by raising its budget and resuming it).
  void SetBudget(const std::string& run_id, int64_t budget_steps);

  // Sets the run's provenance text.
  void SetProvenance(const std::string& run_id, const std::string& provenance);

  // Stores one iteration — its `iterations` row, eval row, stats, episodes — and updates the
  // run's env_steps, iterations, wall and CPU seconds, heartbeat and checkpoint path, all in one
  // transaction. Re-recording an iteration already stored leaves its rows unchanged.
  void RecordIteration(const std::string& run_id, const IterationRecord& record);

  // Replaces every stored iteration of the run by `records` (a restarted run that has caught up
  // with the attempt it replaces), in one transaction: readers see the old rows or the new ones.
  // With a lease in the records, throws LeaseLost and changes nothing if it is not held. With
  // `provenance`, the run's provenance becomes it in the same transaction (the old rows keep
  // the provenance they were computed under until they are replaced).
  void ReplaceIterations(const std::string& run_id, const std::vector<IterationRecord>& records,
                         const std::optional<std::string>& provenance = std::nullopt);

  // Removes every row of iterations after `iteration` (for a resume from an older checkpoint)
  // and rolls the run's env_steps, iterations, wall and CPU seconds back to that iteration's.
  void DeleteAfterIteration(const std::string& run_id, int64_t iteration);

  // The digest of a run's stored rows through iteration `through` (every row of `iterations`,
  // `evals`, `iteration_stats` and `episodes` with iteration <= through): a running hash, so
  // that a checkpoint can name exactly the rows it was written after.
  //   D_0 = kEmptyRowsDigest; D_i = core::Hash64(D_{i-1} as 8 little-endian bytes, then the
  //   rows of iteration i in core::Writer encoding: per table in the order iterations, evals,
  //   iteration_stats, episodes, each row in primary-key order as a table tag byte (1 to 4)
  //   followed by its columns but run_id in schema order, integers as I64, text as Str, a
  //   REAL as U8(1) + F64 bits or U8(0) for NULL (NaN)).
  // An iteration with no rows at all leaves the digest unchanged. Deterministic: it depends
  // only on the stored values, not on the connection, the platform's SQLite or the time.
  uint64_t RowsDigest(const std::string& run_id, int64_t through);

  // `digest` (the RowsDigest through iteration - 1) extended by the rows of `iteration`: what
  // a trainer keeps after each recorded iteration without hashing the run's rows again.
  uint64_t ExtendRowsDigest(uint64_t digest, const std::string& run_id, int64_t iteration);

  // Reads for reports, ordered by their primary keys.
  std::vector<EvalRecord> Evals(const std::string& run_id);
  std::vector<StatRecord> IterationStats(const std::string& run_id);
  std::vector<EpisodeRecord> Episodes(const std::string& run_id);
  std::vector<IterationRow> Iterations(const std::string& run_id);

  // Inserts a sweep (created = now if unset) or updates its file path and spec.
  void UpsertSweep(const SweepRecord& sweep);

  // The sweep with this name, if any.
  std::optional<SweepRecord> GetSweep(const std::string& name);

  // All sweeps, ordered by name.
  std::vector<SweepRecord> Sweeps();

  // Folds the shard databases into this one in a single transaction: either every shard is
  // merged or, on any error, nothing is. Every shard is checked before the first row is copied;
  // a shard that is this database itself is refused (core::UsageError). A shard's run replaces
  // this database's only if it is further along: more env_steps, or as many env_steps and done
  // where this one is not; a run missing here is copied. A run's results (iterations,
  // evaluations, statistics, episodes) always come whole from one database: the shard's when
  // its run replaces ours, else ours untouched, so two attempts at one run never mix. Sweeps,
  // sweep memberships and archives are the union. Repeating a merge changes nothing. Throws
  // core::RuntimeError naming the shard if it is missing, not a database, or of a newer schema
  // version; a shard of an older schema is read as the migration would have made it (sweep
  // membership from its runs' sweep and label columns, no archives). A merged run row points at no
  // checkpoint: the shard's checkpoint files stay the shard's, so extending the run here needs
  // --checkpoint-dir naming them (their rows digest must match) or --restart.
  void Merge(const std::vector<std::string>& shard_paths);

  // Writes <dir>/<table>.csv for every table: a header row, then the rows in primary-key order,
  // RFC 4180 quoting, CRLF line ends; NULL is an empty field; a text field that a spreadsheet
  // would run as a formula (it starts with = + - @, tab or CR and is not a number) is written
  // with a leading apostrophe. Creates `dir` if needed.
  void ExportCsv(const std::string& dir);

  // Every stored number of every run as one tidy CSV (the long format pandas and
  // openrlbenchmark-style tools read): a header, then one row per run, env steps and metric,
  // ordered by label, env, seed, run id, env steps and metric. The columns: run_id, label, env,
  // seed, env_steps, metric, value. The metrics: eval_return and eval_return_std (the
  // evaluation after an iteration), every iteration statistic under its key, and
  // episode_return and episode_length of each training episode at the env steps it ended. A
  // NaN value is an empty field.
  std::string LongCsv();

  // The text of PRAGMA integrity_check ("ok" for a healthy file).
  std::string IntegrityCheck();

  // Row count of every table (of the schema this connection reads), by table name.
  std::map<std::string, int64_t> TableCounts();

  // The tables of the schema, in the order merges and exports handle them.
  static const std::vector<std::string>& TableNames();

 private:
  friend class Statement;
  friend class Transaction;

  Store(std::string path, StoreOptions options);
  void Exec(const std::string& sql);
  // the cached prepared statement of `sql`, prepared on first use (db/statement.h)
  Statement Prepare(const std::string& sql);
  // Prepare, then `args` bound to ?1, ?2, ... in order (db/statement.h)
  template <class... Args>
  Statement Query(const std::string& sql, const Args&... args);
  [[noreturn]] void Fail(const std::string& what) const;
  void Migrate();
  void CheckReadable();
  // refuses (names the files and the fix) a database with a non-empty -wal file that cannot be
  // read in `folder`, which this user cannot write: called before falling back to immutable
  void RefuseUnreadableWal(const std::string& folder) const;
  void MergeOne(const std::string& shard, const std::string& alias);
  // folds the rows of iterations first..last into `digest` (RowsDigest)
  uint64_t FoldRows(uint64_t digest, const std::string& run_id, int64_t first, int64_t last);
  // a run's rows of one per-iteration table (iterations, evals, iteration_stats, episodes) in
  // primary-key order; with an archive, of its archived_ twin
  Statement RowsOf(const RowTable& table, const std::string& run_id, const std::string* archive);

  std::string path_;
  StoreOptions options_;
  int schema_ = 0;
  sqlite3* db_ = nullptr;
  std::map<std::string, sqlite3_stmt*> cache_;  // prepared statements by SQL text
};

// A scoped write transaction (BEGIN IMMEDIATE); rolled back unless Commit() was called. Inside
// an open transaction a nested Transaction joins it, and only the outermost one commits.
class Transaction {
 public:
  explicit Transaction(Store& store);
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  ~Transaction();

  // Commits (a no-op for a nested transaction).
  void Commit();

 private:
  Store& store_;
  bool outermost_ = false;
  bool done_ = false;
};

}  // namespace qwr::db

#endif  // QWR_DB_STORE_H_
