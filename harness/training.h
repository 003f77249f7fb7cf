// The iterations of one run's training, from its start state to its outcome (private to
// harness/run.cc): each iteration recorded in the database and then checkpointed, a stop (a
// signal, the --stop-at deadline, a divergence, a failure, a lost lease) turned into the run's
// status once.
#ifndef QWR_HARNESS_TRAINING_H_
#define QWR_HARNESS_TRAINING_H_

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <optional>
#include <string>

#include "core/clock.h"
#include "core/error.h"
#include "db/store.h"
#include "harness/experiment.h"
#include "harness/progress.h"
#include "harness/run.h"
#include "harness/run_lease.h"
#include "harness/run_start.h"

namespace qwr::harness::internal {

// How a training that did not reach its budget ends.
struct Stop {
  db::RunStatus status = db::RunStatus::kInterrupted;  // kDiverged, kInterrupted or kFailed
  std::string message;  // its status text, and what the line on stderr says
  // the status text of a restart while it has not caught up: a finished run stays done
  std::string restart_text;
  // a divergence: a restart stores restart_text even when the run was not done
  bool restart_text_always = false;
  // why an extension of a finished run stopped short (it stays finished, at its old budget)
  std::string extension_why;
  int exit_code = core::kExitInterrupted;
};

// The iterations of one training, from the first after its start state to its outcome.
class Training {
 public:
  Training(db::Store& store, const RunOptions& options, const ResolvedRun& r, const OpenedRun& run,
           const RunLease& lease, const CheckpointFiles& files, StartState start);

  // Trains to the budget or to a stop, sets the outcome once and returns the exit code;
  // rethrows what failed the run after its status is stored.
  int Run();

 private:
  // the iterations until the budget (nullopt) or a divergence; the other stops are thrown
  std::optional<Stop> Loop();

  // Records the iteration, then checkpoints it: a kill in between redoes this iteration from
  // the previous checkpoint and DeleteAfterIteration drops its rows first.
  void RecordIteration(const IterationResult& result);

  // the progress line of an iteration, with the rates of this process's iterations
  IterationLine LineOf(const IterationResult& result) const;

  // The one place a stopped training stores its status: a restart of a finished run leaves it
  // done until the restart catches up, and an extension of a finished run that stops short
  // leaves it finished at its old budget.
  void SetOutcome(const Stop& stop);

  // the budget is reached
  int Finished();

  // Best effort after storing the outcome failed (`what`): a finished run whose restart has not
  // caught up stays done, an extension of a finished run is done again at its old budget, any
  // other run is failed; none is left running without a lease.
  void KeepStatusAfter(const std::string& what);

  db::Store& store_;
  const RunOptions& options_;
  const ResolvedRun& r_;
  const OpenedRun& run_;
  const RunLease& lease_;
  const CheckpointFiles& files_;
  StartState start_;
  // the run's wall and CPU seconds at its checkpoint
  const double wall_start_ = start_.totals.wall_seconds;
  const double cpu_at_start_ = start_.totals.cpu_seconds;
  const int64_t iterations_;
  const int64_t first_iteration_;
  const int64_t first_steps_;
  const std::string name_;
  double iteration_seconds_;
  double last_eval_ = NAN;
  Progress progress_{stderr};
  const std::chrono::steady_clock::time_point clock_start_ = std::chrono::steady_clock::now();
  const double cpu_start_ = core::ProcessCpuSeconds();
};

}  // namespace qwr::harness::internal

#endif  // QWR_HARNESS_TRAINING_H_
