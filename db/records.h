// The records of the storage layer: the rows of its tables as C++ values, and what one training
// iteration hands to Store::RecordIteration. The harness builds and reads them; db/store.h
// stores them.
#ifndef QWR_DB_RECORDS_H_
#define QWR_DB_RECORDS_H_

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace qwr::db {

// Life cycle of a run.
enum class RunStatus { kPending, kRunning, kDone, kFailed, kDiverged, kInterrupted };

// "pending", "running", "done", "failed", "diverged", "interrupted".
std::string_view StatusName(RunStatus status);

// The inverse of StatusName; throws core::RuntimeError on an unknown name.
RunStatus ParseStatus(std::string_view name);

// One row of `runs`. Times are unix seconds (0 = not set); wall and CPU seconds are totals over
// every attempt of the run.
struct RunRecord {
  std::string run_id;    // deterministic, from core::RunId (the caller computes it)
  std::string algo;      // e.g. "qwr"
  std::string preset;    // e.g. "paper"
  std::string label;     // free-form display label (may be empty)
  std::string env;       // e.g. "Hopper"
  std::string suite;     // e.g. "mujoco", "minatar", "toy"
  uint64_t seed = 0;     // stored as the INTEGER with the same 64 bits
  std::string settings;  // canonical resolved key=value text (ParamSpec::Canonical)
  int64_t budget_steps = 0;
  RunStatus status = RunStatus::kPending;
  std::string message;     // why it failed / diverged / was interrupted
  int64_t env_steps = 0;   // env steps done, as of the last recorded iteration
  int64_t iterations = 0;  // iterations done, as of the last recorded iteration
  std::string lease_host;  // empty when no process holds the run
  int64_t lease_pid = 0;
  double lease_heartbeat = 0;
  std::string provenance;  // key=value lines (core::Provenance::Items) or JSON
  double created = 0;
  double started = 0;   // first time the status became running
  double finished = 0;  // last time the status became done, failed or diverged
  double wall_seconds = 0;
  double cpu_seconds = 0;
  std::string checkpoint_path;  // the latest checkpoint file (empty if none)
  // the first sweep that planned it, if any (kept for older readers: membership of sweeps, with
  // the label the run has in each, lives in `sweep_runs`, see Store::SweepMembers)
  std::optional<std::string> sweep;
};

// One row of `sweep_runs`: a run belongs to a sweep, under the sweep's label for it. A run may
// belong to several sweeps (a hand `qwr run` adopted by a sweep, two sweeps sharing a cell).
struct SweepMember {
  std::string sweep;
  std::string run_id;
  std::string label;
};

// One row of `archived_runs`: the run as it was stored when its rows were archived.
struct ArchivedRun {
  RunRecord run;        // lease fields are empty
  std::string archive;  // names the attempt among the run's archives
  double archived = 0;  // unix seconds
};

// One evaluation's result, as handed to RecordIteration.
struct EvalSummary {
  double mean_return = 0;
  double std_return = 0;
  int64_t episodes = 0;
  double wall_seconds = 0;  // since the start of the run
};

// One row of `evals`.
struct EvalRecord {
  int64_t iteration = 0;
  int64_t env_steps = 0;
  double mean_return = 0;
  double std_return = 0;
  int64_t episodes = 0;
  double wall_seconds = 0;
};

// A named scalar of one iteration (loss, entropy, ...).
struct Stat {
  std::string key;
  double value = 0;
};

// One row of `iteration_stats`.
struct StatRecord {
  int64_t iteration = 0;
  int64_t env_steps = 0;
  std::string key;
  double value = 0;
};

// A training episode that ended: what the experiment loop reports for an iteration
// (harness::IterationResult), what RecordIteration stores, and one row of `episodes` read back.
struct EpisodeRecord {
  int64_t episode = 0;        // index within the run (0, 1, 2, ... over all iterations)
  int64_t env_steps = 0;      // the run's training env steps when the episode ended
  double episode_return = 0;  // the `return` column
  int64_t length = 0;
  // the iteration it ended in (1-based, as IterationRecord::iteration); RecordIteration stores
  // every episode of a record under the record's iteration
  int64_t iteration = 0;
  // the time limit (the env's cap) ended it; not stored (false in rows read back)
  bool truncated = false;
};

// One row of `iterations`: the run's totals when an iteration was recorded.
struct IterationRow {
  int64_t iteration = 0;
  int64_t env_steps = 0;
  double wall_seconds = 0;
  double cpu_seconds = 0;
  double recorded = 0;  // unix seconds
};

// Everything one training iteration writes; RecordIteration stores it in one transaction.
struct IterationRecord {
  int64_t iteration = 0;    // 1-based: the number of iterations done after this one
  int64_t env_steps = 0;    // the run's env steps after this iteration
  double wall_seconds = 0;  // the run's total wall seconds so far
  double cpu_seconds = 0;   // the run's total CPU seconds so far
  std::optional<EvalSummary> eval;
  std::vector<Stat> stats;
  std::vector<EpisodeRecord> episodes;
  std::string checkpoint_path;  // the checkpoint written after this iteration; empty = unchanged
  // when set, the iteration is stored only while lease_host + lease_pid hold the run's lease;
  // otherwise RecordIteration throws LeaseLost and stores nothing
  std::string lease_host;
  int64_t lease_pid = 0;
};

// One row of `sweeps`.
struct SweepRecord {
  std::string name;
  std::string file_path;
  std::string spec;  // the sweep file's text
  double created = 0;
};

}  // namespace qwr::db

#endif  // QWR_DB_RECORDS_H_
