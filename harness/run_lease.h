// The lease of one trainer on one run (private to harness/run.cc and its parts): taken when a
// trainer opens the run, kept fresh by a heartbeat thread, released when training ends.
#ifndef QWR_HARNESS_RUN_LEASE_H_
#define QWR_HARNESS_RUN_LEASE_H_

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <string>
#include <thread>

#include "db/store.h"
#include "harness/run.h"

namespace qwr::harness::internal {

// this machine's name, as leases and the cost model record it
std::string Host();

// Keeps the lease fresh from a thread of its own (with its own connection) while a long
// iteration runs. When the lease turns out to be another process's (this one was stopped or
// stalled past the stale time and a second trainer took over) it requests a stop, which the
// training loops poll: the trainer ends within one heartbeat period.
class HeartbeatThread {
 public:
  HeartbeatThread(std::string db_path, std::string run_id, std::string host, int64_t pid,
                  double period_seconds);
  ~HeartbeatThread();
  bool lost() const { return lost_; }

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  bool stop_ = false;
  std::atomic<bool> lost_{false};
  std::thread thread_;
};

// One trainer per run: the lease is taken on construction (core::BusyError while another live
// process holds it), kept fresh by a heartbeat thread and released on destruction.
class RunLease {
 public:
  RunLease(db::Store& store, const RunOptions& options, const std::string& run_id);

  const std::string& host() const { return host_; }
  int64_t pid() const { return pid_; }
  const db::LeaseResult& result() const { return result_; }
  // another trainer took the lease over
  bool lost() const { return heartbeat_.lost(); }

 private:
  static db::LeaseResult Acquire(db::Store& store, const RunOptions& options,
                                 const std::string& run_id, const std::string& host, int64_t pid);
  struct Guard {
    db::Store& store;
    std::string run_id, host;
    int64_t pid;
    ~Guard();
  };

  std::string host_;
  int64_t pid_;
  db::LeaseResult result_;
  // released after the heartbeat thread has stopped (members end in reverse order)
  Guard guard_;
  HeartbeatThread heartbeat_;
};

}  // namespace qwr::harness::internal

#endif  // QWR_HARNESS_RUN_LEASE_H_
