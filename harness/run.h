// One durable run: resolve settings, derive the run id, take the run's lease, train with an
// atomic checkpoint after every iteration, record everything in the database, and resume
// exactly after a crash, a kill or a signal.
#ifndef QWR_HARNESS_RUN_H_
#define QWR_HARNESS_RUN_H_

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "core/params.h"
#include "db/store.h"
// CheckpointPayload and kLegacyGemmBackend, for the callers of this header before they moved
#include "harness/checkpoint.h"  // IWYU pragma: export

namespace qwr::harness {

struct RunOptions {
  std::string algo = "qwr";
  std::string env = "Hopper";
  std::string preset = "paper";
  core::Overrides overrides;  // --set k=v, in order
  // --env-set k=v, in order: the environment's options (envs/registry.h); those not at their
  // defaults join the settings text, and so the run id
  core::Overrides env_overrides;
  uint64_t seed = 0;
  std::string db_path = "results.sqlite";
  std::optional<int64_t> budget_steps;  // --steps; the preset's budget if unset
  std::string checkpoint_dir;           // default: <db file>.checkpoints/ beside the database
  std::string label;                    // display label (e.g. "QWR-LSE"); default algo-preset
  std::string sweep;                    // the sweep that planned this run, if any
  int eval_episodes = 10;               // must be positive
  double stale_lease_seconds = 120;     // a lease whose heartbeat is older is taken over
  bool quiet = false;                   // no progress output
  // retrain from scratch even though results are stored: the stored rows stay (and are what
  // reports show) until the new attempt reaches the stored env steps, then are replaced at once
  bool restart = false;
  // a run whose stored results are stale (other results versions of its core, algorithm or
  // suite) is trained again after its rows are moved to the archive tables; without it such a
  // run is refused (UsageError)
  bool rerun_stale = false;
  int threads = 1;  // GEMM threads of this run (nn::SetGemmThreads)
  // a deadline in unix seconds of core::WallClock: the run stops at the iteration boundary
  // before an iteration that would end after it (predicted by the last iteration's wall time,
  // or the stored mean), with its checkpoint, status interrupted and exit code 75
  std::optional<double> stop_at;
};

// What a run resolves to before anything is written.
struct ResolvedRun {
  std::string run_id, algo, preset, env, suite, settings, label;
  uint64_t seed = 0;
  int64_t budget_steps = 0;
};

// The options `qwr run` gets for one cell of a sweep (sweeps::QwrRunCommand writes the same
// flags): an empty preset is the algorithm's declared defaults, never the default preset of
// `qwr run`. The rest of the options are the defaults.
RunOptions CellRunOptions(const std::string& algo, const std::string& preset,
                          const core::Overrides& overrides, const core::Overrides& env_overrides,
                          const std::string& env, uint64_t seed);

// The one check of a run's options: UsageError naming the flag for evaluation episodes below 1,
// a stale-lease time that is not positive, an empty database path or a given budget below 1.
// ResolveRun calls it; the CLI calls it after parsing its flags.
void CheckRunOptions(const RunOptions& options);

// CheckRunOptions, then UsageError for unknown names and bad --set values.
ResolvedRun ResolveRun(const RunOptions& options);

// Opens the database a command writes (created when missing). When that fails where this user
// cannot write (a read-only database file, or a folder that cannot hold its -wal and -shm files
// or a new database), core::RuntimeError says which, instead of SQLite's error.
db::Store OpenToWrite(const std::string& path);

// Trains (or resumes, or extends) the run. Returns the exit code: 0 done, 3 diverged, 75
// interrupted by SIGINT/SIGTERM/SIGHUP/SIGUSR1 or stopped because another trainer took the lease
// over (resumable). Throws UsageError for bad input (also: stored results whose checkpoint is not
// found, without `restart`), core::BusyError when another live trainer holds the run, and
// core::RuntimeError for unusable databases or checkpoints. Stored rows are never deleted unless
// the checkpoint they are redone from was read and verified; an extension of a finished run that
// does not finish leaves it finished, at its old budget.
int TrainRun(const RunOptions& options);

// What `qwr run --dry-run` prints: the run's start line (what it is, its budget, the settings
// not at their defaults, its database and checkpoint, the expected time of what it has left)
// and its state: done, running k/N, partial k/N, stale (why) or todo (harness/status.h). The
// database is only read; a missing one holds nothing. UsageError as ResolveRun.
std::string DescribeRun(const RunOptions& options);

// A re-evaluation of a stored run's latest checkpoint.
struct Reevaluation {
  db::RunRecord run;
  int64_t env_steps = 0;  // of the checkpoint
  double mean_return = 0, std_return = 0;
  int episodes = 0;
};

// Re-evaluates the latest checkpoint of a stored run (`run_id` a whole id or a unique prefix of
// one). UsageError when `episodes` is below 1 or no run matches.
Reevaluation EvaluateRun(const std::string& db_path, const std::string& run_id, int episodes);

}  // namespace qwr::harness

#endif  // QWR_HARNESS_RUN_H_
