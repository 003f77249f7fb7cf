// Store, the merge: folding per-task shard databases into this one in one transaction, a run's
// results whole from the database that is furthest along.
#include <fmt/format.h>
#include <sqlite3.h>

#include <filesystem>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "core/error.h"
#include "db/schema.h"
#include "db/store.h"

namespace qwr::db {

void Store::Merge(const std::vector<std::string>& shard_paths) {
  // every shard is checked and copied into temporary tables first (ATTACH cannot run inside a
  // transaction), then all of them are folded in with one write transaction
  std::vector<std::string> aliases;
  struct DropTemps {
    Store* store;
    std::vector<std::string>* aliases;
    ~DropTemps() {
      for (const std::string& a : *aliases) {
        for (const TableInfo& t : kTables) {
          const std::string sql = fmt::format("DROP TABLE IF EXISTS temp.{}_{}", a, t.name);
          sqlite3_exec(store->db_, sql.c_str(), nullptr, nullptr, nullptr);
        }
      }
    }
  } drop{this, &aliases};
  for (size_t i = 0; i < shard_paths.size(); ++i) {
    aliases.push_back(fmt::format("merge{}", i));
    MergeOne(shard_paths[i], aliases.back());
  }
  Transaction tx(*this);
  for (const std::string& a : aliases) {
    // the runs this shard has further along than we do (or we lack): every row of theirs
    // comes from this shard and none from elsewhere, so two attempts at a run never mix
    Exec(fmt::format(
        "CREATE TEMP TABLE {0}_ahead AS SELECT s.run_id FROM temp.{0}_runs s "
        "LEFT JOIN main.runs m ON m.run_id = s.run_id WHERE m.run_id IS NULL OR "
        "s.env_steps > m.env_steps OR (s.env_steps = m.env_steps AND s.status = 'done' AND "
        "m.status <> 'done')",
        a));
    // runs: copy new ones; replace ours only by a row that is further along
    Exec(fmt::format(
        "INSERT INTO main.runs ({0}) SELECT {0} FROM temp.{1}_runs WHERE true "
        "ON CONFLICT (run_id) DO UPDATE SET "
        "algo = excluded.algo, preset = excluded.preset, label = excluded.label, "
        "env = excluded.env, suite = excluded.suite, seed = excluded.seed, "
        "settings = excluded.settings, budget_steps = excluded.budget_steps, "
        "status = excluded.status, message = excluded.message, env_steps = excluded.env_steps, "
        "iterations = excluded.iterations, lease_host = excluded.lease_host, "
        "lease_pid = excluded.lease_pid, lease_heartbeat = excluded.lease_heartbeat, "
        "provenance = excluded.provenance, created = excluded.created, "
        "started = excluded.started, finished = excluded.finished, "
        "wall_seconds = excluded.wall_seconds, cpu_seconds = excluded.cpu_seconds, "
        "checkpoint_path = excluded.checkpoint_path, sweep = excluded.sweep "
        "WHERE excluded.env_steps > runs.env_steps OR (excluded.env_steps = runs.env_steps AND "
        "excluded.status = 'done' AND runs.status <> 'done')",
        kRunColumns, a));
    for (const TableInfo& t : kTables) {
      const std::string_view name = t.name;
      if (name == "runs") continue;
      if (name == "iterations" || name == "evals" || name == "iteration_stats" ||
          name == "episodes") {
        // a run's results: all of them from the shard that is ahead, else ours stay as they are
        Exec(fmt::format("DELETE FROM main.{0} WHERE run_id IN (SELECT run_id FROM temp.{1}_ahead)",
                         t.name, a));
        Exec(
            fmt::format("INSERT INTO main.{0} SELECT * FROM temp.{1}_{0} "
                        "WHERE run_id IN (SELECT run_id FROM temp.{1}_ahead)",
                        t.name, a));
      } else {
        // sweeps, memberships and archives: the union
        Exec(fmt::format("INSERT OR IGNORE INTO main.{0} SELECT * FROM temp.{1}_{0}", t.name, a));
      }
    }
    Exec(fmt::format("DROP TABLE temp.{}_ahead", a));
  }
  tx.Commit();
}

void Store::MergeOne(const std::string& shard, const std::string& alias) {
  if (!std::filesystem::is_regular_file(shard)) {
    Fail(fmt::format("shard {} does not exist or is not a file", shard));
  }
  std::error_code ec;
  if (std::filesystem::equivalent(shard, path_, ec)) {
    throw core::UsageError(fmt::format(
        "cannot merge {} into itself: a shard must be another database than --into", shard));
  }
  // ATTACH cannot run inside a transaction; DETACH on every way out
  {
    sqlite3_stmt* raw = nullptr;
    int rc = sqlite3_prepare_v2(db_, "ATTACH DATABASE ?1 AS shard", -1, &raw, nullptr);
    if (rc == SQLITE_OK) rc = sqlite3_bind_text(raw, 1, shard.c_str(), -1, SQLITE_TRANSIENT);
    if (rc == SQLITE_OK) rc = sqlite3_step(raw);
    const std::string err = sqlite3_errmsg(db_);
    sqlite3_finalize(raw);
    if (rc != SQLITE_DONE) Fail(fmt::format("cannot attach shard {}: {}", shard, err));
  }
  struct Detach {
    Store* store;
    ~Detach() { sqlite3_exec(store->db_, "DETACH DATABASE shard", nullptr, nullptr, nullptr); }
  } detach{this};
  int version = 0;
  {
    sqlite3_stmt* raw = nullptr;
    const int rc = sqlite3_prepare_v2(db_, "PRAGMA shard.user_version", -1, &raw, nullptr);
    const int step = rc == SQLITE_OK ? sqlite3_step(raw) : rc;
    if (step == SQLITE_ROW) version = sqlite3_column_int(raw, 0);
    const std::string err = sqlite3_errmsg(db_);
    sqlite3_finalize(raw);
    if (step != SQLITE_ROW) Fail(fmt::format("shard {} is not a qwr database ({})", shard, err));
  }
  if (version < 1 || version > kSchemaVersion) {
    Fail(fmt::format("shard {} has schema version {}, this qwr reads schemas 1 to {}; {}", shard,
                     version, kSchemaVersion,
                     version > kSchemaVersion ? "merge it with a newer qwr binary"
                                              : "it is not a qwr database"));
  }
  for (const TableInfo& t : kTables) {
    char* err = nullptr;
    // a table the shard's older schema lacks holds what the migration would put there
    std::string source = fmt::format("SELECT * FROM shard.{}", t.name);
    if (t.since > version) {
      source = std::string_view(t.name) == "sweep_runs"
                   ? "SELECT sweep, run_id, label FROM shard.runs WHERE sweep IS NOT NULL"
                   : fmt::format("SELECT * FROM main.{} WHERE false", t.name);
    }
    const std::string sql = fmt::format("CREATE TEMP TABLE {}_{} AS {}", alias, t.name, source);
    if (sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
      const std::string msg = err ? err : sqlite3_errmsg(db_);
      sqlite3_free(err);
      Fail(fmt::format("cannot read table {} of shard {}: {}", t.name, shard, msg));
    }
  }
  // a shard's checkpoint files stay the shard's: the merged runs point at none
  Exec(fmt::format("UPDATE temp.{}_runs SET checkpoint_path = ''", alias));
}

}  // namespace qwr::db
