// The schema of a qwr database, private to db/: its tables in foreign-key order with the schema
// version that added each, the columns of the per-iteration tables, and the forward
// migrations that build it.
#ifndef QWR_DB_SCHEMA_H_
#define QWR_DB_SCHEMA_H_

#include <string>
#include <vector>

namespace qwr::db {

// a table with its primary key (for ordered reads) and the schema version that added it
struct TableInfo {
  const char* name;
  const char* order_by;
  int since;
};

// every table, in foreign-key order (the order merges and exports handle them)
inline constexpr TableInfo kTables[] = {
    {"runs", "run_id", 1},
    {"iterations", "run_id, iteration", 1},
    {"evals", "run_id, env_steps", 1},
    {"iteration_stats", "run_id, iteration, key", 1},
    {"episodes", "run_id, episode", 1},
    {"sweeps", "name", 1},
    {"sweep_runs", "sweep, run_id", 2},
    {"archived_runs", "run_id, archive", 3},
    {"archived_iterations", "run_id, archive, iteration", 3},
    {"archived_evals", "run_id, archive, env_steps", 3},
    {"archived_iteration_stats", "run_id, archive, iteration, key", 3},
    {"archived_episodes", "run_id, archive, episode", 3},
};

// the number of tables of a database of schema `version`
int TablesOf(int version);

// the columns of `runs`, in schema order
inline constexpr const char* kRunColumns =
    "run_id, algo, preset, label, env, suite, seed, settings, budget_steps, status, message, "
    "env_steps, iterations, lease_host, lease_pid, lease_heartbeat, provenance, created, "
    "started, finished, wall_seconds, cpu_seconds, checkpoint_path, sweep";

// a per-iteration table of a run: its columns but run_id in schema order, its primary-key
// order within one run, and a bit mask of its REAL columns
struct RowTable {
  const char* name;
  const char* columns;
  const char* order;
  int reals;
};

inline constexpr RowTable kIterationRows = {
    "iterations", "iteration, env_steps, wall_seconds, cpu_seconds, recorded", "iteration",
    0b11100};
inline constexpr RowTable kEvalRows = {
    "evals", "iteration, env_steps, mean_return, std_return, episodes, wall_seconds", "env_steps",
    0b101100};
inline constexpr RowTable kStatRows = {"iteration_stats", "iteration, env_steps, key, value",
                                       "iteration, key", 0b1000};
inline constexpr RowTable kEpisodeRows = {
    "episodes", "iteration, episode, env_steps, return, length", "episode", 0b1000};

// the per-iteration tables, in the order of the rows digest (Store::RowsDigest)
inline constexpr const RowTable* kRowTables[] = {&kIterationRows, &kEvalRows, &kStatRows,
                                                 &kEpisodeRows};

// forward migrations: Migrations()[v] upgrades a database from user_version v to v + 1
const std::vector<std::string>& Migrations();

}  // namespace qwr::db

#endif  // QWR_DB_SCHEMA_H_
