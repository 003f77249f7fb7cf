// The schema of a qwr database: the SQL of each forward migration, one function per schema
// version, and the table count of a schema version.
#include "db/schema.h"

namespace qwr::db {
namespace {

// version 1: the initial schema
const char* InitialSchema() {
  return R"sql(
CREATE TABLE runs (
  run_id TEXT PRIMARY KEY NOT NULL,
  algo TEXT NOT NULL,
  preset TEXT NOT NULL,
  label TEXT NOT NULL,
  env TEXT NOT NULL,
  suite TEXT NOT NULL,
  seed INTEGER NOT NULL,
  settings TEXT NOT NULL,
  budget_steps INTEGER NOT NULL,
  status TEXT NOT NULL CHECK (status IN
    ('pending', 'running', 'done', 'failed', 'diverged', 'interrupted')),
  message TEXT NOT NULL,
  env_steps INTEGER NOT NULL,
  iterations INTEGER NOT NULL,
  lease_host TEXT NOT NULL,
  lease_pid INTEGER NOT NULL,
  lease_heartbeat REAL NOT NULL,
  provenance TEXT NOT NULL,
  created REAL NOT NULL,
  started REAL NOT NULL,
  finished REAL NOT NULL,
  wall_seconds REAL NOT NULL,
  cpu_seconds REAL NOT NULL,
  checkpoint_path TEXT NOT NULL,
  sweep TEXT
);
CREATE INDEX runs_by_sweep ON runs (sweep, status);
CREATE TABLE iterations (
  run_id TEXT NOT NULL REFERENCES runs (run_id) ON DELETE CASCADE,
  iteration INTEGER NOT NULL,
  env_steps INTEGER NOT NULL,
  wall_seconds REAL NOT NULL,
  cpu_seconds REAL NOT NULL,
  recorded REAL NOT NULL,
  PRIMARY KEY (run_id, iteration)
);
CREATE TABLE evals (
  run_id TEXT NOT NULL REFERENCES runs (run_id) ON DELETE CASCADE,
  iteration INTEGER NOT NULL,
  env_steps INTEGER NOT NULL,
  mean_return REAL,
  std_return REAL,
  episodes INTEGER NOT NULL,
  wall_seconds REAL NOT NULL,
  PRIMARY KEY (run_id, env_steps)
);
CREATE TABLE iteration_stats (
  run_id TEXT NOT NULL REFERENCES runs (run_id) ON DELETE CASCADE,
  iteration INTEGER NOT NULL,
  env_steps INTEGER NOT NULL,
  key TEXT NOT NULL,
  value REAL,
  PRIMARY KEY (run_id, iteration, key)
);
CREATE TABLE episodes (
  run_id TEXT NOT NULL REFERENCES runs (run_id) ON DELETE CASCADE,
  iteration INTEGER NOT NULL,
  episode INTEGER NOT NULL,
  env_steps INTEGER NOT NULL,
  return REAL,
  length INTEGER NOT NULL,
  PRIMARY KEY (run_id, episode)
);
CREATE TABLE sweeps (
  name TEXT PRIMARY KEY NOT NULL,
  file_path TEXT NOT NULL,
  spec TEXT NOT NULL,
  created REAL NOT NULL
);
)sql";
}

// version 2: sweep membership in a table of its own (a run may belong to several sweeps, each
// with its label), backfilled from the runs' sweep and label columns
const char* SweepMembership() {
  return R"sql(
CREATE TABLE sweep_runs (
  sweep TEXT NOT NULL,
  run_id TEXT NOT NULL REFERENCES runs (run_id) ON DELETE CASCADE,
  label TEXT NOT NULL,
  PRIMARY KEY (sweep, run_id)
);
CREATE INDEX sweep_runs_by_run ON sweep_runs (run_id);
INSERT OR IGNORE INTO sweep_runs (sweep, run_id, label)
  SELECT sweep, run_id, label FROM runs WHERE sweep IS NOT NULL;
)sql";
}

// version 3: archive tables, where the rows of a run computed by other results versions go
// before it is trained again (Store::ArchiveRun); `archive` names the attempt
const char* ArchiveTables() {
  return R"sql(
CREATE TABLE archived_runs (
  run_id TEXT NOT NULL,
  archive TEXT NOT NULL,
  archived REAL NOT NULL,
  algo TEXT NOT NULL,
  preset TEXT NOT NULL,
  label TEXT NOT NULL,
  env TEXT NOT NULL,
  suite TEXT NOT NULL,
  seed INTEGER NOT NULL,
  settings TEXT NOT NULL,
  budget_steps INTEGER NOT NULL,
  status TEXT NOT NULL,
  message TEXT NOT NULL,
  env_steps INTEGER NOT NULL,
  iterations INTEGER NOT NULL,
  provenance TEXT NOT NULL,
  created REAL NOT NULL,
  started REAL NOT NULL,
  finished REAL NOT NULL,
  wall_seconds REAL NOT NULL,
  cpu_seconds REAL NOT NULL,
  checkpoint_path TEXT NOT NULL,
  sweep TEXT,
  PRIMARY KEY (run_id, archive)
);
CREATE TABLE archived_iterations (
  run_id TEXT NOT NULL,
  archive TEXT NOT NULL,
  iteration INTEGER NOT NULL,
  env_steps INTEGER NOT NULL,
  wall_seconds REAL NOT NULL,
  cpu_seconds REAL NOT NULL,
  recorded REAL NOT NULL,
  PRIMARY KEY (run_id, archive, iteration),
  FOREIGN KEY (run_id, archive) REFERENCES archived_runs (run_id, archive) ON DELETE CASCADE
);
CREATE TABLE archived_evals (
  run_id TEXT NOT NULL,
  archive TEXT NOT NULL,
  iteration INTEGER NOT NULL,
  env_steps INTEGER NOT NULL,
  mean_return REAL,
  std_return REAL,
  episodes INTEGER NOT NULL,
  wall_seconds REAL NOT NULL,
  PRIMARY KEY (run_id, archive, env_steps),
  FOREIGN KEY (run_id, archive) REFERENCES archived_runs (run_id, archive) ON DELETE CASCADE
);
CREATE TABLE archived_iteration_stats (
  run_id TEXT NOT NULL,
  archive TEXT NOT NULL,
  iteration INTEGER NOT NULL,
  env_steps INTEGER NOT NULL,
  key TEXT NOT NULL,
  value REAL,
  PRIMARY KEY (run_id, archive, iteration, key),
  FOREIGN KEY (run_id, archive) REFERENCES archived_runs (run_id, archive) ON DELETE CASCADE
);
CREATE TABLE archived_episodes (
  run_id TEXT NOT NULL,
  archive TEXT NOT NULL,
  iteration INTEGER NOT NULL,
  episode INTEGER NOT NULL,
  env_steps INTEGER NOT NULL,
  return REAL,
  length INTEGER NOT NULL,
  PRIMARY KEY (run_id, archive, episode),
  FOREIGN KEY (run_id, archive) REFERENCES archived_runs (run_id, archive) ON DELETE CASCADE
);
)sql";
}

}  // namespace

int TablesOf(int version) {
  int n = 0;
  for (const TableInfo& t : kTables) n += t.since <= version ? 1 : 0;
  return n;
}

const std::vector<std::string>& Migrations() {
  static const std::vector<std::string> kMigrations = {InitialSchema(), SweepMembership(),
                                                       ArchiveTables()};
  return kMigrations;
}

}  // namespace qwr::db
