#include "harness/run.h"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <ctime>
#include <filesystem>
#include <mutex>
#include <thread>

#include "algorithms/nn/gemm.h"
#include "algorithms/registry.h"
#include "core/clock.h"
#include "core/error.h"
#include "core/hash.h"
#include "core/interrupt.h"
#include "core/label.h"
#include "core/process.h"
#include "core/provenance.h"
#include "core/serialize.h"
#include "core/strings.h"
#include "db/store.h"
#include "envs/registry.h"
#include "harness/checkpoint.h"
#include "harness/cost.h"
#include "harness/experiment.h"
#include "harness/progress.h"
#include "harness/status.h"

namespace qwr::harness {
namespace {

std::string Host() { return core::CollectProvenance().host; }

// the run's results versions first, then the build's provenance
std::string ProvenanceText(const core::ResultsVersions& versions) {
  std::string out = "results_version=" + versions.Text() + "\n";
  for (const auto& [k, v] : core::CollectProvenance().Items()) out += k + "=" + v + "\n";
  out += "gemm_backend=" + nn::GemmBackendString() + "\n";
  for (const char* var : {"SLURM_JOB_ID", "SLURM_ARRAY_JOB_ID", "SLURM_ARRAY_TASK_ID"}) {
    if (const char* value = std::getenv(var)) out += fmt::format("{}={}\n", var, value);
  }
  return out;
}

// <dir>/<run id>.ckpt with an absolute path (stored in the runs table, so that the run is found
// again from any working directory)
std::string CheckpointIn(const std::string& dir, const std::string& run_id) {
  return std::filesystem::absolute(std::filesystem::path(dir) / (run_id + ".ckpt"))
      .lexically_normal()
      .string();
}

std::string DefaultCheckpoint(const RunOptions& options, const std::string& run_id) {
  return CheckpointIn(options.db_path + ".checkpoints", run_id);
}

// Keeps the lease fresh from a thread of its own (with its own connection) while a long
// iteration runs. When the lease turns out to be another process's (this one was stopped or
// stalled past the stale time and a second trainer took over) it requests a stop, which the
// training loops poll: the trainer ends within one heartbeat period.
class HeartbeatThread {
 public:
  HeartbeatThread(std::string db_path, std::string run_id, std::string host, int64_t pid,
                  double period_seconds)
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
  ~HeartbeatThread() {
    {
      std::lock_guard lock(mutex_);
      stop_ = true;
    }
    cv_.notify_all();
    thread_.join();
  }
  bool lost() const { return lost_; }

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  bool stop_ = false;
  std::atomic<bool> lost_{false};
  std::thread thread_;
};

// The run reached its --stop-at deadline at an iteration boundary.
class DeadlineReached : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The first non-finite diagnostic, or "" if all are finite.
std::string NonFinite(const algorithms::IterationStats& stats, const algorithms::Agent& agent) {
  for (const auto& [key, value] : stats) {
    if (!std::isfinite(value)) return fmt::format("{} = {}", key, value);
  }
  if (!agent.ParametersFinite()) return "non-finite network parameters";
  return "";
}

// the critic's loss among an iteration's statistics (QWR and AWR: critic_loss, SAC: q_loss, PPO:
// value_loss); NaN when the agent has none
double CriticLoss(const algorithms::IterationStats& stats) {
  for (const char* key : {"critic_loss", "q_loss", "value_loss"}) {
    for (const auto& [k, v] : stats) {
      if (k == key) return v;
    }
  }
  return NAN;
}

// the resolved settings not at the algorithm's declared defaults, as "k=v k=v"
std::string NonDefaultSettings(const ResolvedRun& r) {
  const algorithms::AlgoConfig defaults = algorithms::Resolve(
      r.algo, std::string(core::kDefaultsPreset), r.env, r.suite, /*overrides=*/{});
  const core::Overrides declared = algorithms::ParseCanonical(defaults.settings);
  std::string out;
  for (const auto& kv : algorithms::ParseCanonical(r.settings)) {
    if (std::find(declared.begin(), declared.end(), kv) != declared.end()) continue;
    out += (out.empty() ? "" : " ") + kv.first + "=" + kv.second;
  }
  return out.empty() ? "none" : out;
}

// the iterations a run of these settings has for its budget, and its steps per iteration
std::string BudgetText(const ResolvedRun& r) {
  const int64_t iterations = IterationsFor(r.settings, r.budget_steps);
  return fmt::format("{} env steps in {} iteration{} of {}", r.budget_steps, iterations,
                     iterations == 1 ? "" : "s", StepsPerIteration(r.settings));
}

// What a run says before its first iteration (and `qwr run --dry-run` prints): what it is, its
// budget, the settings not at their defaults, its files, and the expected wall time of the
// iterations it has left by the cost model (harness/cost.h) of its database.
std::string StartText(const ResolvedRun& r, const std::string& db_path,
                      const std::string& checkpoint, int64_t done_iterations) {
  const int64_t iterations = IterationsFor(r.settings, r.budget_steps);
  const int64_t left = std::max<int64_t>(0, iterations - done_iterations);
  const CostEstimate cost =
      CostModel::FromDatabases({db_path}, Host()).PerIteration(r.label, r.env, r.algo, r.preset);
  using core::TerminalSafe;
  return fmt::format(
      "run {}: {} preset {} on {} ({}), seed {}, label {}\n"
      "  budget {}\n"
      "  settings not at their declared defaults: {}\n"
      "  database {}\n"
      "  checkpoint {}\n"
      "  expected time {} for {} iteration{} left ({:.1f} s per iteration, {})\n",
      r.run_id, r.algo, r.preset, r.env, r.suite, r.seed, TerminalSafe(r.label), BudgetText(r),
      TerminalSafe(NonDefaultSettings(r)),
      TerminalSafe(std::filesystem::absolute(db_path).lexically_normal().string()),
      TerminalSafe(checkpoint),
      FormatDuration(static_cast<double>(left) * cost.seconds_per_iteration), left,
      left == 1 ? "" : "s", cost.seconds_per_iteration, cost.source);
}

// The run as this trainer opens it: its stored row, and whether its results are stale.
struct OpenedRun {
  db::RunRecord stored;
  std::string stale;              // why its stored results are stale; "" when they are not
  int64_t stored_iterations = 0;  // its iteration rows
  bool has_rows = false;          // rows or a count of stored iterations
  bool was_done = false;          // finished before this trainer opened it
};

// Stores the run's row and decides, before any lease, whether there is anything to train:
// nullopt when the run is done. UsageError for stale results without --rerun-stale and for a
// restart that would end before the stored results.
std::optional<OpenedRun> OpenRun(db::Store& store, const RunOptions& options,
                                 const ResolvedRun& r) {
  db::RunRecord record;
  record.run_id = r.run_id;
  record.algo = r.algo;
  record.preset = r.preset;
  record.label = r.label;
  record.env = r.env;
  record.suite = r.suite;
  record.seed = r.seed;
  record.settings = r.settings;
  record.budget_steps = r.budget_steps;
  if (!options.sweep.empty()) record.sweep = options.sweep;
  OpenedRun run;
  run.stored = store.UpsertRun(record);
  // results stored under other results versions of the run's components are stale: not done,
  // not resumed; --rerun-stale archives them and trains the run again
  run.stale = StaleResults(run.stored);
  if (run.stale.empty() && run.stored.status == db::RunStatus::kDone &&
      run.stored.env_steps >= r.budget_steps && !options.restart) {
    if (!options.quiet) {
      std::fprintf(stderr, "run %s is done (%lld env steps); nothing to do\n", r.run_id.c_str(),
                   static_cast<long long>(run.stored.env_steps));
    }
    return std::nullopt;
  }
  if (!run.stale.empty() && !options.rerun_stale) {
    throw core::UsageError(fmt::format(
        "run {} holds results of other results versions ({}); nothing was changed. Pass "
        "--rerun-stale to move them to the archive tables (reports show them apart) and train "
        "the run again",
        r.run_id, run.stale));
  }
  run.stored_iterations = static_cast<int64_t>(store.Iterations(r.run_id).size());
  run.has_rows = run.stored_iterations > 0 || run.stored.iterations > 0;
  run.was_done = run.stored.status == db::RunStatus::kDone;
  if (options.restart && run.has_rows && r.budget_steps < run.stored.env_steps) {
    throw core::UsageError(fmt::format(
        "--restart with --steps {} would end before the {} env steps run {} has stored, and so "
        "drop stored results; pass --steps {} or more",
        r.budget_steps, run.stored.env_steps, r.run_id, run.stored.env_steps));
  }
  return run;
}

// One trainer per run: the lease is taken on construction (core::BusyError while another live
// process holds it), kept fresh by a heartbeat thread and released on destruction.
class RunLease {
 public:
  RunLease(db::Store& store, const RunOptions& options, const std::string& run_id)
      : host_(Host()),
        pid_(::getpid()),
        result_(Acquire(store, options, run_id, host_, pid_)),
        guard_{store, run_id, host_, pid_},
        heartbeat_(options.db_path, run_id, host_, pid_,
                   /*period_seconds=*/std::max(0.5, options.stale_lease_seconds / 6)) {}

  const std::string& host() const { return host_; }
  int64_t pid() const { return pid_; }
  const db::LeaseResult& result() const { return result_; }
  // another trainer took the lease over
  bool lost() const { return heartbeat_.lost(); }

 private:
  static db::LeaseResult Acquire(db::Store& store, const RunOptions& options,
                                 const std::string& run_id, const std::string& host, int64_t pid) {
    db::LeaseResult lease = store.AcquireLease(run_id, host, pid, options.stale_lease_seconds);
    if (!lease.acquired) {
      throw core::BusyError(fmt::format(
          "run {} is being trained by {}; not starting a second trainer", run_id, lease.holder));
    }
    return lease;
  }
  struct Guard {
    db::Store& store;
    std::string run_id, host;
    int64_t pid;
    ~Guard() {
      try {
        store.ReleaseLease(run_id, host, pid);
      } catch (const std::exception& e) {
        std::fprintf(stderr, "cannot release the lease of run %s: %s\n", run_id.c_str(), e.what());
      }
    }
  };

  std::string host_;
  int64_t pid_;
  db::LeaseResult result_;
  // released after the heartbeat thread has stopped (members end in reverse order)
  Guard guard_;
  HeartbeatThread heartbeat_;
};

// Where a run's checkpoint is written and where it may be read from.
struct CheckpointFiles {
  std::string written_to;               // where this trainer writes it
  std::vector<std::string> candidates;  // where it may be: written_to first
  std::string read_from;                // the first candidate that is a file; "" for none
};

// The folder given, else where the run last wrote it (the runs table keeps the path: a merged
// database, another working directory), else the default folder; the folder is created and
// this host's dead writers' temporary files (a kill during a checkpoint write) are removed.
CheckpointFiles LocateCheckpoint(const RunOptions& options, const std::string& run_id,
                                 const db::RunRecord& stored) {
  CheckpointFiles files;
  files.written_to = options.checkpoint_dir.empty()
                         ? (stored.checkpoint_path.empty() ? DefaultCheckpoint(options, run_id)
                                                           : stored.checkpoint_path)
                         : CheckpointIn(options.checkpoint_dir, run_id);
  files.candidates = {files.written_to};
  for (const std::string& c : {stored.checkpoint_path, DefaultCheckpoint(options, run_id)}) {
    if (!c.empty() &&
        std::find(files.candidates.begin(), files.candidates.end(), c) == files.candidates.end()) {
      files.candidates.push_back(c);
    }
  }
  for (const std::string& c : files.candidates) {
    if (std::filesystem::is_regular_file(c)) {
      files.read_from = c;
      break;
    }
  }
  std::error_code ec;
  std::filesystem::create_directories(std::filesystem::path(files.written_to).parent_path(), ec);
  if (ec) {
    throw core::RuntimeError(fmt::format("cannot create the checkpoint folder of {}: {}",
                                         files.written_to, ec.message()));
  }
  for (const std::string& c : files.candidates) core::RemoveStaleTemps(c);
  return files;
}

// A stale run, under this trainer's lease: its checkpoints are renamed aside (they cannot be
// resumed), then its rows are moved to the archive tables in one transaction; a crash between
// the two leaves it stale, and the next --rerun-stale archives it then.
void ArchiveStale(db::Store& store, const RunOptions& options, const std::string& run_id,
                  OpenedRun& run, CheckpointFiles& files) {
  const std::string archive =
      core::StoredResultsVersions(core::ProvenanceField(run.stored.provenance, "results_version"),
                                  run.stored.algo, run.stored.suite)
          .Text();
  for (const std::string& c : files.candidates) {
    if (!std::filesystem::is_regular_file(c)) continue;
    std::error_code ec;
    std::filesystem::rename(c, c + ".stale", ec);
    if (ec) {
      throw core::RuntimeError(
          fmt::format("cannot move the stale checkpoint {} aside: {}", c, ec.message()));
    }
  }
  files.read_from.clear();
  const std::string name = store.ArchiveRun(run_id, archive);
  if (!options.quiet) {
    std::fprintf(stderr, "run %s: stale results (%s) archived as '%s'; training it again\n",
                 run_id.c_str(), run.stale.c_str(), name.c_str());
  }
  run.stored = *store.GetRun(run_id);
  run.stored_iterations = 0;
  run.has_rows = false;
  run.was_done = run.stored.status == db::RunStatus::kDone;
}

// Without a checkpoint, only the rows of a first iteration may be redone: they are what a kill
// between recording it and writing its checkpoint leaves, and the fresh state they are redone
// from needs no file. UsageError otherwise (without --restart).
void RequireCheckpoint(const RunOptions& options, const std::string& run_id, const OpenedRun& run,
                       const CheckpointFiles& files) {
  const int64_t stored_last = std::max(run.stored_iterations, run.stored.iterations);
  if (options.restart || !files.read_from.empty() || stored_last <= 1) return;
  std::string where;
  for (const std::string& c : files.candidates) where += (where.empty() ? "" : " nor at ") + c;
  throw core::UsageError(fmt::format(
      "run {} has {} stored iterations ({} env steps) but its checkpoint is not at {}; "
      "nothing was changed. If the checkpoint was moved, pass --checkpoint-dir with the folder "
      "that holds {}.ckpt; to train the run again from scratch pass --restart (the stored "
      "results stay, and reports show them, until the new attempt reaches {} env steps; then "
      "they are replaced in one transaction)",
      run_id, stored_last, run.stored.env_steps, where, run_id, run.stored.env_steps));
}

// What training starts from: the experiment (restored or fresh) and the checkpoint's totals.
struct StartState {
  std::unique_ptr<Experiment> experiment;
  CheckpointTotals totals;
  core::ResultsVersions versions;  // this binary's, of the run's components
  bool staging() const { return totals.staged.replace_at > 0; }
};

// The stored rows of the run, as a checkpoint is matched against them.
struct StoredRows {
  int64_t iterations = 0;  // the last stored iteration (0: none)
  uint64_t digest = db::kEmptyRowsDigest;
};

StoredRows ReadStoredRows(db::Store& store, const std::string& run_id) {
  const std::vector<db::IterationRow> rows = store.Iterations(run_id);
  StoredRows out;
  out.iterations = rows.empty() ? 0 : rows.back().iteration;
  out.digest = store.RowsDigest(run_id, out.iterations);
  return out;
}

// A checkpoint is used only with the database rows it was written after: the iterations it has
// trained (a restart that has not caught up: the iterations of the attempt it replaces) are the
// ones stored, and (format 6) their digest is the one it records. The one exception is the
// iteration a kill between recording it and writing its checkpoint leaves stored: one iteration
// past the checkpoint, whose rows are then redone from it. Anything else (an older checkpoint, one
// of another database, a database restored from a backup) is refused with core::RuntimeError
// naming both sides; nothing stored is changed by it. Sets `totals` to the stored rows it matched.
void MatchCheckpoint(db::Store& store, const RunOptions& options, const ResolvedRun& r,
                     const std::string& path, const Experiment& experiment,
                     CheckpointTotals& totals) {
  const StoredRows stored = ReadStoredRows(store, r.run_id);
  const bool staging = totals.staged.replace_at > 0;
  const int64_t at = experiment.iteration();
  // the iterations the checkpoint says the database holds
  const int64_t expected = staging ? totals.stored_iterations.value_or(stored.iterations) : at;
  std::string why;
  if (stored.iterations != expected && (staging || stored.iterations != at + 1)) {
    why = fmt::format("the checkpoint {} after {} stored iteration{}, the database holds {}",
                      staging ? "was written by a restart" : "was written", expected,
                      expected == 1 ? "" : "s", stored.iterations);
  } else if (totals.stored_iterations) {
    const uint64_t digest =
        stored.iterations == expected ? stored.digest : store.RowsDigest(r.run_id, expected);
    if (*totals.stored_iterations != expected) {
      why = fmt::format("the checkpoint is at iteration {} but records {} stored iterations", at,
                        *totals.stored_iterations);
    } else if (digest != totals.rows_digest) {
      why = fmt::format(
          "both have {} iteration{}, but the stored rows differ from those the checkpoint was "
          "written after (rows digest {} in the database, {} in the checkpoint): the checkpoint "
          "belongs to another database or another attempt of the run",
          expected, expected == 1 ? "" : "s", core::Hex64(digest), core::Hex64(totals.rows_digest));
    }
  }
  if (!why.empty()) {
    throw core::RuntimeError(fmt::format(
        "checkpoint {} does not belong with the stored results of run {} in {}: {}; nothing "
        "stored was changed. Pass --checkpoint-dir with the folder of this database's own "
        "checkpoint, or --restart to train the run again from scratch (the stored results stay "
        "until the new attempt reaches their env steps; then they are replaced in one "
        "transaction)",
        path, r.run_id, options.db_path, why));
  }
  if (!staging) {
    totals.stored_iterations = at;
    totals.rows_digest = stored.iterations == at ? stored.digest : store.RowsDigest(r.run_id, at);
  } else {
    totals.stored_iterations = stored.iterations;
    totals.rows_digest = stored.digest;
  }
}

// Restores the run from its checkpoint, or (--restart) starts it from scratch unless a restart
// in progress is continued. A refused checkpoint changes nothing stored but the status of a run
// that was not done, which is marked failed.
StartState RestoreOrRestart(db::Store& store, const RunOptions& options, const ResolvedRun& r,
                            const OpenedRun& run, const std::string& read_from) {
  const algorithms::AlgoConfig config{r.algo, r.preset, r.env, r.suite, r.settings, 0};
  StartState start;
  start.versions = core::CurrentResultsVersions(r.algo, r.suite);
  try {
    start.experiment = BuildExperiment(config, r.seed, r.budget_steps, options.eval_episodes);
    if (options.restart) {
      // a restart in progress is continued; any other checkpoint (or a damaged one) is set aside
      try {
        if (!read_from.empty()) {
          start.totals = ReadCheckpoint(read_from, r.run_id, start.versions, *start.experiment);
          if (start.staging()) {
            MatchCheckpoint(store, options, r, read_from, *start.experiment, start.totals);
          }
        }
      } catch (const core::RuntimeError& e) {
        start.totals = CheckpointTotals{};
        std::fprintf(stderr, "--restart: not resuming from %s: %s\n", read_from.c_str(), e.what());
      }
      if (!start.staging()) {
        start.experiment = BuildExperiment(config, r.seed, r.budget_steps, options.eval_episodes);
        start.totals = CheckpointTotals{};
        if (run.has_rows)
          start.totals.staged.replace_at = std::max<int64_t>(run.stored.env_steps, 1);
        MatchCheckpoint(store, options, r, "(none: restarting)", *start.experiment, start.totals);
      }
    } else if (!read_from.empty()) {
      start.totals = ReadCheckpoint(read_from, r.run_id, start.versions, *start.experiment);
      MatchCheckpoint(store, options, r, read_from, *start.experiment, start.totals);
    } else {
      MatchCheckpoint(store, options, r, "(none)", *start.experiment, start.totals);
    }
  } catch (const std::exception& e) {
    if (!run.was_done) {
      store.SetStatus(r.run_id, db::RunStatus::kFailed, std::string("cannot resume: ") + e.what());
    }
    throw;
  }
  return start;
}

// The run's row as training starts: its budget (set here once), provenance and status; rows
// recorded after the checkpoint (a kill between record and checkpoint) are redone from it (it
// was read and verified), while a restart keeps the rows it replaces, and their provenance:
// the restart's is written in the transaction that replaces them (Training::RecordIteration).
void MarkStarted(db::Store& store, const ResolvedRun& r, const OpenedRun& run,
                 const RunLease& lease, const StartState& start) {
  if (r.budget_steps != run.stored.budget_steps) store.SetBudget(r.run_id, r.budget_steps);
  if (!start.staging()) store.SetProvenance(r.run_id, ProvenanceText(start.versions));
  // a finished run whose restart has not caught up yet stays what reports show
  if (start.staging() && run.was_done) {
    store.SetStatus(r.run_id, db::RunStatus::kDone,
                    fmt::format("restart in progress (host {} pid {}); these results stay until it "
                                "reaches {} env steps",
                                lease.host(), lease.pid(), start.totals.staged.replace_at));
  } else {
    store.SetStatus(
        r.run_id, db::RunStatus::kRunning,
        lease.result().took_over ? "took over the lease of " + lease.result().holder : "");
  }
  if (!start.staging()) store.DeleteAfterIteration(r.run_id, start.experiment->iteration());
}

// The start line, and where the run continues from.
std::string ContinueText(const RunOptions& options, const ResolvedRun& r, const OpenedRun& run,
                         const CheckpointFiles& files, const StartState& start) {
  const int64_t iterations = IterationsFor(r.settings, r.budget_steps);
  const int64_t at = start.experiment->iteration();
  const int64_t replace_at = start.totals.staged.replace_at;
  std::string text = StartText(r, options.db_path, files.written_to, at);
  if (start.staging() && at > 0) {
    text += fmt::format(
        "  continuing the restart from iteration {} of {} (checkpoint {}); the stored results "
        "stay until it reaches {} env steps\n",
        at, iterations, files.read_from, replace_at);
  } else if (start.staging()) {
    text += fmt::format(
        "  restarting from scratch; the stored results stay until it reaches {} env steps\n",
        replace_at);
  } else if (at > 0) {
    if (run.was_done && r.budget_steps > run.stored.env_steps) {
      text += fmt::format("  extending from {} to {} env steps\n", run.stored.env_steps,
                          r.budget_steps);
    }
    text += fmt::format("  resuming from iteration {} of {} (checkpoint {})\n", at, iterations,
                        core::TerminalSafe(files.read_from));
  } else {
    text += "  starting from iteration 0\n";
  }
  return text;
}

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
           const RunLease& lease, const CheckpointFiles& files, StartState start)
      : store_(store),
        options_(options),
        r_(r),
        run_(run),
        lease_(lease),
        files_(files),
        start_(std::move(start)),
        iterations_(IterationsFor(r.settings, r.budget_steps)),
        first_iteration_(start_.experiment->iteration()),
        first_steps_(start_.experiment->env_steps()),
        name_(core::TerminalSafe(fmt::format("{} {} seed {}", r.label, r.env, r.seed))),
        // the deadline's prediction of the next iteration's wall time: the last one's, at first
        // the stored mean
        iteration_seconds_(
            run.stored.iterations > 0 ? run.stored.wall_seconds / run.stored.iterations : 0) {}

  // Trains to the budget or to a stop, sets the outcome once and returns the exit code;
  // rethrows what failed the run after its status is stored.
  int Run() {
    std::optional<Stop> stop;
    std::exception_ptr failure;
    bool lease_lost = false;
    std::string lost_why;
    try {
      stop = Loop();
    } catch (const DeadlineReached& e) {
      stop = Stop{
          db::RunStatus::kInterrupted,
          e.what(),
          std::string("restart ") + e.what() + "; the stored results are kept until it catches up",
          false,
          e.what(),
          core::kExitInterrupted};
    } catch (const db::LeaseLost& e) {
      lease_lost = true;
      lost_why = fmt::format(" ({})", e.what());
    } catch (const core::Interrupted&) {
      lease_lost = lease_.lost();
      const std::string message =
          fmt::format("interrupted by signal {} after iteration {}; resumable", core::StopSignal(),
                      start_.experiment->iteration());
      stop = Stop{db::RunStatus::kInterrupted,
                  message,
                  "restart " + message +
                      "; run again to continue it; the stored results are kept until it "
                      "catches up",
                  false,
                  message,
                  core::kExitInterrupted};
    } catch (const std::exception& e) {
      failure = std::current_exception();
      stop = Stop{db::RunStatus::kFailed,
                  e.what(),
                  std::string("restart failed: ") + e.what() + "; the stored results are kept",
                  false,
                  std::string("failed: ") + e.what(),
                  core::kExitRuntime};
    }
    // a divergence ends the progress line with its own line break
    if (!stop || stop->status != db::RunStatus::kDiverged) progress_.Finish();
    if (lease_lost) {
      // the run is another trainer's now: its status, rows and checkpoint are left to it
      std::fprintf(stderr,
                   "run %s stopped: another trainer took its lease over%s; nothing more is written "
                   "by this process\n",
                   r_.run_id.c_str(), lost_why.c_str());
      return core::kExitInterrupted;
    }
    if (!stop) return Finished();
    SetOutcome(*stop);
    if (failure) std::rethrow_exception(failure);
    std::fprintf(stderr, "%srun %s %s\n", stop->status == db::RunStatus::kDiverged ? "\n" : "",
                 r_.run_id.c_str(), stop->message.c_str());
    return stop->exit_code;
  }

 private:
  // the iterations until the budget (nullopt) or a divergence; the other stops are thrown
  std::optional<Stop> Loop() {
    Experiment& experiment = *start_.experiment;
    while (!experiment.Done()) {
      const double iteration_start = options_.stop_at ? core::WallClock() : 0;
      if (options_.stop_at && iteration_start + iteration_seconds_ > *options_.stop_at) {
        throw DeadlineReached(fmt::format(
            "stopped at the deadline after iteration {} (the next would end at {:.0f} s past it); "
            "resumable",
            experiment.iteration(), iteration_start + iteration_seconds_ - *options_.stop_at));
      }
      const IterationResult result = experiment.RunIteration();
      if (lease_.lost()) throw db::LeaseLost("the lease was taken over");
      if (const std::string bad = NonFinite(result.stats, experiment.agent()); !bad.empty()) {
        const std::string message =
            fmt::format("diverged at iteration {}: {}", result.iteration + 1, bad);
        return Stop{db::RunStatus::kDiverged,
                    message,
                    "restart " + message + "; the stored results are kept",
                    /*restart_text_always=*/true,
                    message,
                    core::kExitDiverged};
      }
      RecordIteration(result);
      last_eval_ = result.eval.mean_return;
      if (!options_.quiet) progress_.Line(FormatIterationLine(LineOf(result)));
      if (options_.stop_at) iteration_seconds_ = core::WallClock() - iteration_start;
      core::ThrowIfStopRequested();
    }
    return std::nullopt;
  }

  // Records the iteration, then checkpoints it: a kill in between redoes this iteration from
  // the previous checkpoint and DeleteAfterIteration drops its rows first.
  void RecordIteration(const IterationResult& result) {
    const double wall =
        wall_start_ +
        std::chrono::duration<double>(std::chrono::steady_clock::now() - clock_start_).count();
    const double cpu = cpu_at_start_ + core::ProcessCpuSeconds() - cpu_start_;
    db::IterationRecord rec;
    rec.iteration = result.iteration + 1;
    rec.env_steps = result.env_steps;
    rec.wall_seconds = wall;
    rec.cpu_seconds = cpu;
    rec.eval = db::EvalSummary{result.eval.mean_return, result.eval.std_return,
                               result.eval.episodes, wall};
    for (const auto& [key, value] : result.stats) rec.stats.push_back({key, value});
    for (const auto& e : result.episodes) {
      rec.episodes.push_back({e.index, e.end_env_steps, e.ret, e.length});
    }
    rec.checkpoint_path = files_.written_to;
    rec.lease_host = lease_.host();
    rec.lease_pid = lease_.pid();
    Staged& staged = start_.totals.staged;
    if (staged.replace_at > 0) {
      // a restart: held back (in the checkpoint) until it reaches the stored env steps, then
      // the stored rows are replaced by it in one transaction
      staged.records.push_back(std::move(rec));
      if (staged.records.back().env_steps >= staged.replace_at || start_.experiment->Done()) {
        store_.ReplaceIterations(r_.run_id, staged.records, ProvenanceText(start_.versions));
        const int64_t last = staged.records.back().iteration;
        staged = Staged{};
        start_.totals.stored_iterations = last;
        start_.totals.rows_digest = store_.RowsDigest(r_.run_id, last);
        store_.SetStatus(r_.run_id, db::RunStatus::kRunning, "restarted");
      } else if (!store_.Heartbeat(r_.run_id, lease_.host(), lease_.pid())) {
        throw db::LeaseLost("the lease was taken over");
      }
    } else {
      store_.RecordIteration(r_.run_id, rec);
      start_.totals.rows_digest =
          store_.ExtendRowsDigest(start_.totals.rows_digest, r_.run_id, rec.iteration);
      start_.totals.stored_iterations = rec.iteration;
    }
    start_.totals.wall_seconds = wall;
    start_.totals.cpu_seconds = cpu;
    WriteCheckpoint(files_.written_to, r_.run_id, start_.versions, *start_.experiment,
                    start_.totals);
  }

  // the progress line of an iteration, with the rates of this process's iterations
  IterationLine LineOf(const IterationResult& result) const {
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - clock_start_).count();
    const int64_t trained = result.iteration + 1 - first_iteration_;
    IterationLine line;
    line.name = name_;
    line.iteration = result.iteration + 1;
    line.iterations = std::max(iterations_, line.iteration);
    line.env_steps = result.env_steps;
    line.budget_steps = r_.budget_steps;
    line.elapsed_seconds = elapsed;
    line.eta_seconds = start_.experiment->Done() ? 0
                       : trained > 0             ? elapsed / static_cast<double>(trained) *
                                           static_cast<double>(line.iterations - line.iteration)
                                     : NAN;
    line.eval_return = last_eval_;
    if (!result.episodes.empty()) {
      double sum = 0;
      for (const auto& e : result.episodes) sum += e.ret;
      line.train_return = sum / static_cast<double>(result.episodes.size());
    }
    line.critic_loss = CriticLoss(result.stats);
    line.steps_per_second =
        elapsed > 0 ? static_cast<double>(result.env_steps - first_steps_) / elapsed : 0;
    return line;
  }

  // The one place a stopped training stores its status: a restart of a finished run leaves it
  // done until the restart catches up, and an extension of a finished run that stops short
  // leaves it finished at its old budget.
  void SetOutcome(const Stop& stop) {
    const bool staging = start_.staging();
    if (staging && (run_.was_done || stop.restart_text_always)) {
      store_.SetStatus(r_.run_id, run_.was_done ? db::RunStatus::kDone : stop.status,
                       stop.restart_text);
    } else if (run_.was_done && !options_.restart) {
      store_.SetBudget(r_.run_id, run_.stored.budget_steps);
      store_.SetStatus(r_.run_id, db::RunStatus::kDone,
                       fmt::format("extension to {} env steps {}; run again with --steps {} to "
                                   "continue it",
                                   r_.budget_steps, stop.extension_why, r_.budget_steps));
    } else {
      store_.SetStatus(r_.run_id, stop.status, stop.message);
    }
  }

  // the budget is reached
  int Finished() {
    store_.SetStatus(r_.run_id, db::RunStatus::kDone);
    if (!options_.quiet) {
      std::fprintf(stderr, "run %s done: %s, %lld env steps, last eval %.2f\n", r_.run_id.c_str(),
                   name_.c_str(), static_cast<long long>(start_.experiment->env_steps()),
                   last_eval_);
    }
    return core::kExitOk;
  }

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

}  // namespace

// The one check of a run's options (the CLI's flags and the library's callers alike).
void CheckRunOptions(const RunOptions& options) {
  if (options.eval_episodes < 1) {
    throw core::UsageError(fmt::format(
        "--eval-episodes must be a positive number of episodes, got {}", options.eval_episodes));
  }
  if (!(options.stale_lease_seconds > 0)) {
    throw core::UsageError(
        fmt::format("--stale-lease-seconds must be positive, got {}", options.stale_lease_seconds));
  }
  if (options.db_path.empty()) throw core::UsageError("--db must name a database file, got ''");
  if (const std::string problem = core::LabelProblem(options.label); !problem.empty()) {
    throw core::UsageError(
        fmt::format("--label '{}' {}", core::TerminalSafe(options.label), problem));
  }
  if (options.budget_steps && *options.budget_steps <= 0) {
    throw core::UsageError(fmt::format("--steps must be a positive number of env steps, got {}",
                                       *options.budget_steps));
  }
}

ResolvedRun ResolveRun(const RunOptions& options) {
  CheckRunOptions(options);
  const auto env = envs::MakeEnv(options.env, options.env_overrides);
  algorithms::AlgoConfig config = algorithms::Resolve(options.algo, options.preset, options.env,
                                                      env->spec().suite, options.overrides);
  // the env options not at their defaults, after the algorithm's: none leaves the text (and the
  // run id) what it was
  config.settings += envs::EnvOptionsCanonical(options.env, options.env_overrides);
  // refused before anything is stored
  algorithms::CheckActionSpace(options.algo, options.env, env->spec().action);
  // a given budget is checked above; a preset's here
  const int64_t budget = options.budget_steps.value_or(config.default_budget);
  if (budget <= 0) {
    throw core::UsageError(
        fmt::format("preset {} of {} has no positive budget (got {}); pass --steps", options.preset,
                    options.algo, budget));
  }
  ResolvedRun r;
  r.run_id = core::RunId(options.algo, config.settings, options.env, options.seed);
  r.algo = options.algo;
  r.preset = options.preset;
  r.env = options.env;
  r.suite = env->spec().suite;
  r.settings = config.settings;
  r.label = options.label.empty() ? options.algo + "-" + options.preset : options.label;
  r.seed = options.seed;
  r.budget_steps = budget;
  return r;
}

int TrainRun(const RunOptions& options) {
  // main() installs them first thing; again here for callers that are not the qwr binary
  core::InstallStopHandlers();
  const ResolvedRun r = ResolveRun(options);
  // before anything is stored: the thread count is part of the recorded GEMM backend
  nn::SetGemmThreads(options.threads);
  if (core::StopRequested()) {
    std::fprintf(stderr, "run %s interrupted by signal %d before it started; resumable\n",
                 r.run_id.c_str(), core::StopSignal());
    return core::kExitInterrupted;
  }
  // open the run and its lease
  db::Store store = db::Store::Open(options.db_path);
  std::optional<OpenedRun> run = OpenRun(store, options, r);
  if (!run) return core::kExitOk;
  const RunLease lease(store, options, r.run_id);
  // locate the checkpoint (a stale run's set aside with its rows)
  CheckpointFiles files = LocateCheckpoint(options, r.run_id, run->stored);
  if (!run->stale.empty()) ArchiveStale(store, options, r.run_id, *run, files);
  RequireCheckpoint(options, r.run_id, *run, files);
  // restore or restart, then mark the run started
  StartState start = RestoreOrRestart(store, options, r, *run, files.read_from);
  MarkStarted(store, r, *run, lease, start);
  if (!options.quiet) {
    std::fputs(ContinueText(options, r, *run, files, start).c_str(), stderr);
    std::fflush(stderr);
  }
  // record iterations until the budget or a stop, and set the outcome once
  Training training(store, options, r, *run, lease, files, std::move(start));
  return training.Run();
}
std::string DescribeRun(const RunOptions& options) {
  const ResolvedRun r = ResolveRun(options);
  std::optional<db::RunRecord> stored;
  if (std::filesystem::exists(options.db_path)) {
    db::StoreOptions existing;
    existing.read_only = true;
    stored = db::Store::Open(options.db_path, existing).GetRun(r.run_id);
  }
  // where TrainRun would write the checkpoint
  const std::string checkpoint =
      !options.checkpoint_dir.empty()              ? CheckpointIn(options.checkpoint_dir, r.run_id)
      : stored && !stored->checkpoint_path.empty() ? stored->checkpoint_path
                                                   : DefaultCheckpoint(options, r.run_id);
  const db::RunRecord* run = stored ? &*stored : nullptr;
  const std::string stale = run != nullptr ? StaleResults(*run) : "";
  int64_t done = run != nullptr && stale.empty() ? run->iterations : 0;
  if (run != nullptr && RunDone(*run, r.budget_steps)) {
    done = IterationsFor(r.settings, r.budget_steps);
  }
  std::string state = RunState(run, r.settings, r.budget_steps, core::WallClock());
  if (state == "stale") state += " (" + stale + ")";
  return StartText(r, options.db_path, checkpoint, done) + "  status " + state +
         "\n(dry run: nothing was trained or written)\n";
}

Reevaluation EvaluateRun(const std::string& db_path, const std::string& run_id, int episodes) {
  if (episodes < 1) {
    throw core::UsageError(
        fmt::format("--episodes must be a positive number of episodes, got {}", episodes));
  }
  db::StoreOptions existing;
  existing.read_only = true;
  db::Store store = db::Store::Open(db_path, existing);
  const std::optional<db::RunRecord> run = store.GetRun(store.FindRunId(run_id));
  const std::string& id = run->run_id;
  if (run->checkpoint_path.empty() || !std::filesystem::exists(run->checkpoint_path)) {
    throw core::RuntimeError("run " + id + " has no checkpoint to evaluate" +
                             (run->checkpoint_path.empty()
                                  ? std::string()
                                  : " (expected at " + run->checkpoint_path + ")"));
  }
  const algorithms::AlgoConfig config{run->algo,  run->preset,   run->env,
                                      run->suite, run->settings, 0};
  auto experiment = BuildExperiment(config, run->seed, run->budget_steps, episodes);
  ReadCheckpoint(run->checkpoint_path, id, core::CurrentResultsVersions(run->algo, run->suite),
                 *experiment);
  const EvalResult eval = experiment->Evaluate(episodes);
  return {*run, experiment->env_steps(), eval.mean_return, eval.std_return, eval.episodes};
}

}  // namespace qwr::harness
