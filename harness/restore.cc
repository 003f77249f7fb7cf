// A stored run rebuilt from its record and restored from a checkpoint.
#include "harness/restore.h"

#include <filesystem>

#include "algorithms/registry.h"
#include "core/provenance.h"
#include "harness/checkpoint.h"
#include "harness/run_start.h"

namespace qwr::harness {

std::string StoredCheckpoint(const db::RunRecord& run, const std::string& dir) {
  return dir.empty() ? run.checkpoint_path : internal::CheckpointIn(dir, run.run_id);
}

std::unique_ptr<Experiment> RestoreRun(const db::RunRecord& run, const std::string& path,
                                       int eval_episodes, const std::string& use) {
  if (path.empty() || !std::filesystem::exists(path)) {
    throw NoCheckpointError(
        "run " + run.run_id + " has no checkpoint to " + use +
        (path.empty() ? std::string(" (it records none)") : " (expected at " + path + ")"));
  }
  const algorithms::AlgoConfig config{run.algo, run.preset, run.env, run.suite, run.settings, 0};
  std::unique_ptr<Experiment> experiment =
      BuildExperiment(config, run.seed, run.budget_steps, eval_episodes);
  ReadCheckpoint(path, run.run_id, core::CurrentResultsVersions(run.algo, run.suite), *experiment);
  return experiment;
}

}  // namespace qwr::harness
