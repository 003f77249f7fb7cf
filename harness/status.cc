#include "harness/status.h"

#include <fmt/format.h>

#include "core/provenance.h"
#include "harness/cost.h"

namespace qwr::harness {

std::string StaleResults(const db::RunRecord& run) {
  if (run.iterations == 0 && run.env_steps == 0) return "";
  return core::StaleComponents(
      core::StoredResultsVersions(core::ProvenanceField(run.provenance, "results_version"),
                                  run.algo, run.suite),
      core::CurrentResultsVersions(run.algo, run.suite));
}

bool RunDone(const db::RunRecord& run, int64_t budget) {
  return run.status == db::RunStatus::kDone && run.env_steps >= budget && StaleResults(run).empty();
}

std::string RunState(const db::RunRecord* run, const std::string& settings, int64_t budget,
                     double now) {
  if (run == nullptr) return "todo";
  if (RunDone(*run, budget)) return "done";
  const int64_t total = IterationsFor(settings, budget);
  const bool live = !run->lease_host.empty() && now - run->lease_heartbeat < kLiveLeaseSeconds;
  if (live) return fmt::format("running {}/{}", run->iterations, total);
  if (!StaleResults(*run).empty()) return "stale";
  if (run->iterations > 0) return fmt::format("partial {}/{}", run->iterations, total);
  return "todo";
}

}  // namespace qwr::harness
