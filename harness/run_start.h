// How a run starts (the steps of harness::TrainRun before its first iteration, private to
// harness/run.cc and harness/training.cc): the run opened in the database, its checkpoint
// located, the experiment restored from it or restarted, and the run marked started.
#ifndef QWR_HARNESS_RUN_START_H_
#define QWR_HARNESS_RUN_START_H_

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/provenance.h"
#include "db/store.h"
#include "harness/checkpoint.h"
#include "harness/experiment.h"
#include "harness/run.h"
#include "harness/run_lease.h"

namespace qwr::harness::internal {

// The run as this trainer opens it: its stored row, and whether its results are stale.
struct OpenedRun {
  db::RunRecord stored;
  std::string stale;              // why its stored results are stale; "" when they are not
  int64_t stored_iterations = 0;  // its iteration rows
  bool has_rows = false;          // rows or a count of stored iterations
  bool was_done = false;          // finished before this trainer opened it
};

// Where a run's checkpoint is written and where it may be read from.
struct CheckpointFiles {
  std::string written_to;               // where this trainer writes it
  std::vector<std::string> candidates;  // where it may be: written_to first
  std::string read_from;                // the first candidate that is a file; "" for none
};

// What training starts from: the experiment (restored or fresh) and the checkpoint's totals.
struct StartState {
  std::unique_ptr<Experiment> experiment;
  CheckpointTotals totals;
  core::ResultsVersions versions;  // this binary's, of the run's components
  bool staging() const { return totals.staged.replace_at > 0; }
};

// the run's results versions first, then the build's provenance
std::string ProvenanceText(const core::ResultsVersions& versions);

// <dir>/<run id>.ckpt with an absolute path (stored in the runs table, so that the run is found
// again from any working directory)
std::string CheckpointIn(const std::string& dir, const std::string& run_id);

std::string DefaultCheckpoint(const RunOptions& options, const std::string& run_id);

// Stores the run's row and decides, before any lease, whether there is anything to train:
// nullopt when the run is done. UsageError for stale results without --rerun-stale and for a
// restart that would end before the stored results.
std::optional<OpenedRun> OpenRun(db::Store& store, const RunOptions& options, const ResolvedRun& r);

// The folder given, else where the run last wrote it (the runs table keeps the path: a merged
// database, another working directory), else the default folder; the folder is created and
// this host's dead writers' temporary files (a kill during a checkpoint write) are removed.
CheckpointFiles LocateCheckpoint(const RunOptions& options, const std::string& run_id,
                                 const db::RunRecord& stored);

// A stale run, under this trainer's lease: its checkpoints are renamed aside (they cannot be
// resumed), then its rows are moved to the archive tables in one transaction; a crash between
// the two leaves it stale, and the next --rerun-stale archives it then.
void ArchiveStale(db::Store& store, const RunOptions& options, const std::string& run_id,
                  OpenedRun& run, CheckpointFiles& files);

// Without a checkpoint, only the rows of a first iteration may be redone: they are what a kill
// between recording it and writing its checkpoint leaves, and the fresh state they are redone
// from needs no file. UsageError otherwise (without --restart).
void RequireCheckpoint(const RunOptions& options, const std::string& run_id, const OpenedRun& run,
                       const CheckpointFiles& files);

// Restores the run from its checkpoint, or (--restart) starts it from scratch unless a restart
// in progress is continued. A refused checkpoint changes nothing stored but the status of a run
// that was not done, which is marked failed.
StartState RestoreOrRestart(db::Store& store, const RunOptions& options, const ResolvedRun& r,
                            const OpenedRun& run, const std::string& read_from);

// The run's row as training starts: its budget (set here once), provenance and status; rows
// recorded after the checkpoint (a kill between record and checkpoint) are redone from it (it
// was read and verified), while a restart keeps the rows it replaces, and their provenance:
// the restart's is written in the transaction that replaces them (Training::RecordIteration).
void MarkStarted(db::Store& store, const ResolvedRun& r, const OpenedRun& run,
                 const RunLease& lease, const StartState& start);

}  // namespace qwr::harness::internal

#endif  // QWR_HARNESS_RUN_START_H_
