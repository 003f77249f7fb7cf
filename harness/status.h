// The words a stored run's state is told in, by `qwr run --dry-run`, `qwr sweep --dry-run` and
// the start line of `qwr run`: done, running k/N, partial k/N, stale, todo.
#ifndef QWR_HARNESS_STATUS_H_
#define QWR_HARNESS_STATUS_H_

#include <cstdint>
#include <string>

#include "db/store.h"

namespace qwr::harness {

// A lease whose heartbeat is this recent belongs to a live trainer (qwr run's default
// --stale-lease-seconds).
inline constexpr double kLiveLeaseSeconds = 120;

// Why the run's results are stale (their results versions differ from this binary's for the
// run's core, algorithm or suite); empty when they are current or nothing was computed yet.
std::string StaleResults(const db::RunRecord& run);

// Done for `budget` env steps at this binary's results versions: a stale run is never done.
bool RunDone(const db::RunRecord& run, int64_t budget);

// "done", "running k/N" (a live lease), "partial k/N", "stale" or "todo" (also for `run` null:
// not stored), N the iterations of `budget` under `settings`, `now` in unix seconds.
std::string RunState(const db::RunRecord* run, const std::string& settings, int64_t budget,
                     double now);

}  // namespace qwr::harness

#endif  // QWR_HARNESS_STATUS_H_
