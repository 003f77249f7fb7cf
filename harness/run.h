// One durable run: resolve settings, derive the run id, take the run's lease, train with an
// atomic checkpoint after every iteration, record everything in the database, and resume
// exactly after a crash, a kill or a signal.
#ifndef QWR_HARNESS_RUN_H_
#define QWR_HARNESS_RUN_H_

#include <cstdint>
#include <optional>
#include <string>

#include "core/params.h"

namespace qwr::harness {

struct RunOptions {
  std::string algo = "qwr";
  std::string env = "Hopper";
  std::string preset = "paper";
  core::Overrides overrides;  // --set k=v, in order
  uint64_t seed = 0;
  std::string db_path = "results.sqlite";
  std::optional<int64_t> budget_steps;  // --steps; the preset's budget if unset
  std::string checkpoint_dir;           // default: <db file>.checkpoints/ beside the database
  std::string label;                    // display label (e.g. "QWR-LSE"); default algo-preset
  std::string sweep;                    // the sweep that planned this run, if any
  int eval_episodes = 10;
  double stale_lease_seconds = 120;  // a lease whose heartbeat is older is taken over
  bool quiet = false;                // no progress output
  int threads = 1;                   // GEMM threads of this run (nn::SetGemmThreads)
};

// What a run resolves to before anything is written.
struct ResolvedRun {
  std::string run_id, algo, preset, env, suite, settings, label;
  uint64_t seed = 0;
  int64_t budget_steps = 0;
};

// UsageError for unknown names, bad --set values or a negative budget.
ResolvedRun ResolveRun(const RunOptions& options);

// Trains (or resumes, or extends) the run. Returns the exit code: 0 done, 1 runtime failure or
// divergence, 75 interrupted by SIGINT/SIGTERM/SIGUSR1 (resumable). Throws UsageError for bad
// input and core::RuntimeError for unusable databases or checkpoints.
int TrainRun(const RunOptions& options);

// Re-evaluates the latest checkpoint of a stored run; prints and returns the mean return.
double EvaluateRun(const std::string& db_path, const std::string& run_id, int episodes);

}  // namespace qwr::harness

#endif  // QWR_HARNESS_RUN_H_
