// A stored run's experiment restored from a checkpoint: what `qwr eval`, `qwr video` and
// `qwr report --videos` play. One function builds and restores it for all of them.
#ifndef QWR_HARNESS_RESTORE_H_
#define QWR_HARNESS_RESTORE_H_

#include <memory>
#include <string>

#include "core/error.h"
#include "db/records.h"
#include "harness/experiment.h"

namespace qwr::harness {

// Where a stored run's checkpoint is read from: DIR/RUN_ID.ckpt when `dir` is given (the file
// name every run writes, as `qwr run --checkpoint-dir DIR` places it), else the path the run
// records (empty when it records none, as in a merged database).
std::string StoredCheckpoint(const db::RunRecord& run, const std::string& dir = "");

// No checkpoint file where one was looked for: the run records none, or the file is gone.
class NoCheckpointError : public core::RuntimeError {
 public:
  using core::RuntimeError::RuntimeError;
};

// The run's experiment (its algorithm, settings, env options, seed and budget, with
// `eval_episodes` evaluation episodes) restored from the checkpoint at `path`.
// NoCheckpointError "run ID has no checkpoint to USE (it records none | expected at PATH)"
// when `path` is empty or names no file; core::RuntimeError naming the file when it is damaged
// or belongs to another run or results version.
std::unique_ptr<Experiment> RestoreRun(const db::RunRecord& run, const std::string& path,
                                       int eval_episodes, const std::string& use);

}  // namespace qwr::harness

#endif  // QWR_HARNESS_RESTORE_H_
