#include "harness/run_lease.h"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>

#include "core/error.h"
#include "core/interrupt.h"
#include "core/provenance.h"

namespace qwr::harness::internal {

std::string Host() { return core::CollectProvenance().host; }

HeartbeatThread::HeartbeatThread(std::string db_path, std::string run_id, std::string host,
                                 int64_t pid, double period_seconds)
    : thread_([=, this] {
        try {
          db::Store store = db::Store::Open(db_path);
          std::unique_lock lock(mutex_);
          while (!stop_) {
            cv_.wait_for(lock, std::chrono::duration<double>(period_seconds));
            if (stop_) break;
            if (!store.Heartbeat(run_id, host, pid)) {
              lost_ = true;
              core::RequestStop(0);
              break;
            }
          }
        } catch (const std::exception& e) {
          // the per-iteration record refreshes the heartbeat too; a busy database is survivable
          std::fprintf(stderr, "heartbeat of run %s stopped: %s\n", run_id.c_str(), e.what());
        }
      }) {}

HeartbeatThread::~HeartbeatThread() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  cv_.notify_all();
  thread_.join();
}

RunLease::RunLease(db::Store& store, const RunOptions& options, const std::string& run_id)
    : host_(Host()),
      pid_(::getpid()),
      result_(Acquire(store, options, run_id, host_, pid_)),
      guard_{store, run_id, host_, pid_},
      heartbeat_(options.db_path, run_id, host_, pid_,
                 /*period_seconds=*/std::max(0.5, options.stale_lease_seconds / 6)) {}

db::LeaseResult RunLease::Acquire(db::Store& store, const RunOptions& options,
                                  const std::string& run_id, const std::string& host, int64_t pid) {
  db::LeaseResult lease = store.AcquireLease(run_id, host, pid, options.stale_lease_seconds);
  if (!lease.acquired) {
    throw core::BusyError(fmt::format(
        "run {} is being trained by {}; not starting a second trainer", run_id, lease.holder));
  }
  return lease;
}

RunLease::Guard::~Guard() {
  try {
    store.ReleaseLease(run_id, host, pid);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cannot release the lease of run %s: %s\n", run_id.c_str(), e.what());
  }
}

}  // namespace qwr::harness::internal
