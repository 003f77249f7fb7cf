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
#include "core/process.h"
#include "core/provenance.h"
#include "core/serialize.h"
#include "core/strings.h"
#include "db/store.h"
#include "envs/registry.h"
#include "harness/cost.h"
#include "harness/experiment.h"
#include "harness/progress.h"
#include "harness/status.h"

namespace qwr::harness {
namespace {

constexpr std::string_view kCheckpointMagic = "qwr-checkpoint";
// 2: the results version follows the code version
// 3: the GEMM backend follows the run's wall and CPU seconds
// 4: the payload is length-prefixed and carries a checksum; it holds the GEMM backend and the
//    iterations a restart has trained but not yet stored (formats 2 and 3 are still read)
// 5: the run's results versions per component (core::ResultsVersions::Text) instead of the one
//    results version (format 4 is still read: its number stands for every component)
constexpr uint64_t kCheckpointFormat = 5;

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

// Iterations a restart has trained while the rows of the attempt it replaces stay stored; they
// replace those rows once the restart reaches `replace_at` env steps. Not staging: replace_at 0.
struct Staged {
  int64_t replace_at = 0;
  std::vector<db::IterationRecord> records;
};

void WriteStaged(core::Writer& out, const Staged& staged) {
  out.Tag("staged");
  out.I64(staged.replace_at);
  out.U64(staged.records.size());
  for (const db::IterationRecord& r : staged.records) {
    out.I64(r.iteration);
    out.I64(r.env_steps);
    out.F64(r.wall_seconds);
    out.F64(r.cpu_seconds);
    out.U8(r.eval.has_value());
    if (r.eval) {
      out.F64(r.eval->mean_return);
      out.F64(r.eval->std_return);
      out.I64(r.eval->episodes);
      out.F64(r.eval->wall_seconds);
    }
    out.U64(r.stats.size());
    for (const db::Stat& st : r.stats) {
      out.Str(st.key);
      out.F64(st.value);
    }
    out.U64(r.episodes.size());
    for (const db::EpisodeSummary& e : r.episodes) {
      out.I64(e.episode);
      out.I64(e.env_steps);
      out.F64(e.episode_return);
      out.I64(e.length);
    }
    out.Str(r.checkpoint_path);
  }
}

Staged ReadStaged(core::Reader& in) {
  in.Tag("staged");
  Staged staged;
  staged.replace_at = in.I64();
  const uint64_t n = in.U64();
  for (uint64_t i = 0; i < n; ++i) {
    db::IterationRecord r;
    r.iteration = in.I64();
    r.env_steps = in.I64();
    r.wall_seconds = in.F64();
    r.cpu_seconds = in.F64();
    if (in.U8() != 0) {
      db::EvalSummary e;
      e.mean_return = in.F64();
      e.std_return = in.F64();
      e.episodes = in.I64();
      e.wall_seconds = in.F64();
      r.eval = e;
    }
    const uint64_t n_stats = in.U64();
    for (uint64_t k = 0; k < n_stats; ++k) {
      db::Stat st;
      st.key = in.Str();
      st.value = in.F64();
      r.stats.push_back(std::move(st));
    }
    const uint64_t n_episodes = in.U64();
    for (uint64_t k = 0; k < n_episodes; ++k) {
      db::EpisodeSummary e;
      e.episode = in.I64();
      e.env_steps = in.I64();
      e.episode_return = in.F64();
      e.length = in.I64();
      r.episodes.push_back(e);
    }
    r.checkpoint_path = in.Str();
    staged.records.push_back(std::move(r));
  }
  return staged;
}

// The checkpoint: magic and format, a checksum of the payload, then the payload: the run it
// belongs to, the version that wrote it, the run's totals, the staged iterations of a restart
// and the whole experiment state.
void WriteCheckpoint(const std::string& path, const std::string& run_id,
                     const core::ResultsVersions& versions, const Experiment& experiment,
                     double wall, double cpu, const Staged& staged) {
  core::Writer payload;
  payload.Str(run_id);
  payload.Str(core::VersionString());
  payload.Str(versions.Text());
  payload.F64(wall);
  payload.F64(cpu);
  payload.Str(nn::GemmBackendString());
  WriteStaged(payload, staged);
  experiment.Save(payload);
  core::Writer out;
  out.Tag(kCheckpointMagic);
  out.U64(kCheckpointFormat);
  out.U64(core::Hash64(payload.bytes()));
  out.Str(payload.bytes());
  core::WriteFileAtomic(path, out.bytes());
}

// What follows the format in a checkpoint of format 4 (inside the checksummed payload), 3 or 2
// (directly, without staged iterations; 2 also without the backend), read into `experiment`.
Staged ReadBody(core::Reader& in, const std::string& run_id, uint64_t format,
                const core::ResultsVersions& current, Experiment& experiment, double& wall,
                double& cpu) {
  const std::string id = in.Str();
  if (id != run_id) in.Fail("checkpoint of run " + id + ", not of run " + run_id);
  // any binary of the same results versions (of the run's components) may resume: the code
  // version is informational
  const std::string version = in.Str();
  const core::ResultsVersions stored = core::StoredResultsVersions(
      format >= 5 ? in.Str() : std::to_string(in.I64()), current.algo, current.suite);
  if (const std::string stale = core::StaleComponents(stored, current); !stale.empty()) {
    in.Fail(
        fmt::format("checkpoint written under results versions {} (by qwr {}), this binary "
                    "computes {} for this run: {}; a run is resumed only under its own results "
                    "versions: use the binary that started it, or `qwr sweep --rerun-stale` "
                    "(which archives the stale results and trains the run again)",
                    stored.unreadable.empty() ? stored.Text() : stored.unreadable, version,
                    current.Text(), stale));
  }
  wall = in.F64();
  cpu = in.F64();
  // the same bits need the same matrix-product kernels: resume only under the backend (name,
  // version, kernel ISA, threads) that wrote the checkpoint
  const std::string backend = format == 2 ? std::string(kLegacyGemmBackend) : in.Str();
  if (backend != nn::GemmBackendString()) {
    in.Fail(
        fmt::format("checkpoint computed with GEMM backend '{}', this binary uses '{}'; a "
                    "run is resumed only under the backend that started it: use a build "
                    "with that backend (-DQWR_PORTABLE=ON is Eigen) on a CPU with the same "
                    "kernels",
                    backend, nn::GemmBackendString()));
  }
  Staged staged = format >= 4 ? ReadStaged(in) : Staged{};
  experiment.Load(in);
  if (!in.AtEnd()) in.Fail("trailing bytes after the experiment state");
  return staged;
}

// Loads a checkpoint into `experiment`; RuntimeError if it is damaged or belongs to another run,
// format or results version.
Staged ReadCheckpoint(const std::string& path, const std::string& run_id,
                      const core::ResultsVersions& current, Experiment& experiment, double& wall,
                      double& cpu) {
  const std::string bytes = core::ReadFile(path);
  {
    // formats 2 and 3 had no checksum: still read, so that runs in progress resume
    core::Reader in(bytes, "checkpoint " + path);
    bool ours = true;
    try {
      in.Tag(kCheckpointMagic);
    } catch (const core::RuntimeError&) {
      ours = false;
    }
    if (ours) {
      const uint64_t format = in.U64();
      if (format == 2 || format == 3) {
        return ReadBody(in, run_id, format, current, experiment, wall, cpu);
      }
    }
  }
  uint64_t format = 0;
  const std::string payload = CheckpointPayload(bytes, path, &format);
  core::Reader in(payload, "checkpoint " + path);
  return ReadBody(in, run_id, format, current, experiment, wall, cpu);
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

}  // namespace

std::string CheckpointPayload(std::string_view bytes, const std::string& source,
                              uint64_t* format_out) {
  core::Reader in(bytes, "checkpoint " + source);
  try {
    in.Tag(kCheckpointMagic);
  } catch (const core::RuntimeError&) {
    throw core::RuntimeError(source + " is not a qwr checkpoint");
  }
  const uint64_t format = in.U64();
  if (format != kCheckpointFormat && format != 4) {
    // format 1 predates the results version: its runs computed results version 1
    in.Fail(fmt::format("checkpoint format {} is not this build's format {} (or 4){}", format,
                        kCheckpointFormat,
                        format == 1 ? " (it was written under results version 1, which this "
                                      "binary does not compute; a run is resumed only under its "
                                      "own results versions)"
                                    : ""));
  }
  if (format_out != nullptr) *format_out = format;
  const uint64_t checksum = in.U64();
  std::string payload = in.Str();
  if (!in.AtEnd()) in.Fail("trailing bytes after the checkpoint payload");
  if (core::Hash64(payload) != checksum) {
    in.Fail(fmt::format(
        "checksum mismatch (stored {}, computed {}): the file is damaged; it is refused so that "
        "the run stays reproducible",
        core::Hex64(checksum), core::Hex64(core::Hash64(payload))));
  }
  return payload;
}

ResolvedRun ResolveRun(const RunOptions& options) {
  if (options.eval_episodes < 1) {
    throw core::UsageError(fmt::format(
        "--eval-episodes must be a positive number of episodes, got {}", options.eval_episodes));
  }
  if (!(options.stale_lease_seconds > 0)) {
    throw core::UsageError(
        fmt::format("--stale-lease-seconds must be positive, got {}", options.stale_lease_seconds));
  }
  if (options.db_path.empty()) throw core::UsageError("--db must name a database file");
  const auto env = envs::MakeEnv(options.env, options.env_overrides);
  algorithms::AlgoConfig config = algorithms::Resolve(options.algo, options.preset, options.env,
                                                      env->spec().suite, options.overrides);
  // the env options not at their defaults, after the algorithm's: none leaves the text (and the
  // run id) what it was
  config.settings += envs::EnvOptionsCanonical(options.env, options.env_overrides);
  // refused before anything is stored
  algorithms::CheckActionSpace(options.algo, options.env, env->spec().action);
  const int64_t budget = options.budget_steps.value_or(config.default_budget);
  if (budget <= 0) {
    throw core::UsageError(
        fmt::format("--steps must be a positive number of env steps, got {}", budget));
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
  db::Store store = db::Store::Open(options.db_path);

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
  db::RunRecord stored = store.UpsertRun(record);
  // results stored under other results versions of the run's components are stale: not done,
  // not resumed; --rerun-stale archives them and trains the run again
  const std::string stale = StaleResults(stored);
  if (stale.empty() && stored.status == db::RunStatus::kDone &&
      stored.env_steps >= r.budget_steps && !options.restart) {
    if (!options.quiet) {
      std::fprintf(stderr, "run %s is done (%lld env steps); nothing to do\n", r.run_id.c_str(),
                   static_cast<long long>(stored.env_steps));
    }
    return core::kExitOk;
  }
  if (!stale.empty() && !options.rerun_stale) {
    throw core::UsageError(fmt::format(
        "run {} holds results of other results versions ({}); nothing was changed. Pass "
        "--rerun-stale to move them to the archive tables (reports show them apart) and train "
        "the run again",
        r.run_id, stale));
  }
  int64_t stored_iterations = static_cast<int64_t>(store.Iterations(r.run_id).size());
  bool has_rows = stored_iterations > 0 || stored.iterations > 0;
  if (options.restart && has_rows && r.budget_steps < stored.env_steps) {
    throw core::UsageError(fmt::format(
        "--restart with --steps {} would end before the {} env steps run {} has stored, and so "
        "drop stored results; pass --steps {} or more",
        r.budget_steps, stored.env_steps, r.run_id, stored.env_steps));
  }

  // one trainer per run: refuse while another live process holds the lease
  const std::string host = Host();
  const int64_t pid = ::getpid();
  const db::LeaseResult lease =
      store.AcquireLease(r.run_id, host, pid, options.stale_lease_seconds);
  if (!lease.acquired) {
    throw core::BusyError(fmt::format(
        "run {} is being trained by {}; not starting a second trainer", r.run_id, lease.holder));
  }
  struct LeaseGuard {
    db::Store& store;
    const std::string &run_id, &host;
    int64_t pid;
    ~LeaseGuard() {
      try {
        store.ReleaseLease(run_id, host, pid);
      } catch (const std::exception& e) {
        std::fprintf(stderr, "cannot release the lease of run %s: %s\n", run_id.c_str(), e.what());
      }
    }
  } lease_guard{store, r.run_id, host, pid};
  HeartbeatThread heartbeat(options.db_path, r.run_id, host, pid,
                            /*period_seconds=*/std::max(0.5, options.stale_lease_seconds / 6));

  // where the checkpoint is: the folder given, else where the run last wrote it (the runs table
  // keeps the path: a merged database, another working directory), else the default folder
  const std::string written_to =
      options.checkpoint_dir.empty()
          ? (stored.checkpoint_path.empty() ? DefaultCheckpoint(options, r.run_id)
                                            : stored.checkpoint_path)
          : CheckpointIn(options.checkpoint_dir, r.run_id);
  std::vector<std::string> candidates = {written_to};
  for (const std::string& c : {stored.checkpoint_path, DefaultCheckpoint(options, r.run_id)}) {
    if (!c.empty() && std::find(candidates.begin(), candidates.end(), c) == candidates.end()) {
      candidates.push_back(c);
    }
  }
  std::string read_from;
  for (const std::string& c : candidates) {
    if (std::filesystem::is_regular_file(c)) {
      read_from = c;
      break;
    }
  }
  {
    std::error_code ec;
    std::filesystem::create_directories(std::filesystem::path(written_to).parent_path(), ec);
    if (ec) {
      throw core::RuntimeError(
          fmt::format("cannot create the checkpoint folder of {}: {}", written_to, ec.message()));
    }
  }
  // temporary files of this host's dead writers (a kill during a checkpoint write)
  for (const std::string& c : candidates) core::RemoveStaleTemps(c);

  // a stale run, under this trainer's lease: its checkpoints are renamed aside (they cannot be
  // resumed), then its rows are moved to the archive tables in one transaction; a crash between
  // the two leaves it stale, and the next --rerun-stale archives it then
  if (!stale.empty()) {
    const std::string archive =
        core::StoredResultsVersions(core::ProvenanceField(stored.provenance, "results_version"),
                                    stored.algo, stored.suite)
            .Text();
    for (const std::string& c : candidates) {
      if (!std::filesystem::is_regular_file(c)) continue;
      std::error_code ec;
      std::filesystem::rename(c, c + ".stale", ec);
      if (ec) {
        throw core::RuntimeError(
            fmt::format("cannot move the stale checkpoint {} aside: {}", c, ec.message()));
      }
    }
    read_from.clear();
    const std::string name = store.ArchiveRun(r.run_id, archive);
    if (!options.quiet) {
      std::fprintf(stderr, "run %s: stale results (%s) archived as '%s'; training it again\n",
                   r.run_id.c_str(), stale.c_str(), name.c_str());
    }
    stored = *store.GetRun(r.run_id);
    stored_iterations = 0;
    has_rows = false;
  }

  // without a checkpoint, only the rows of a first iteration may be redone: they are what a kill
  // between recording it and writing its checkpoint leaves, and the fresh state they are redone
  // from needs no file
  const int64_t stored_last = std::max(stored_iterations, stored.iterations);
  Staged staged;
  if (!options.restart && read_from.empty() && stored_last > 1) {
    std::string where;
    for (const std::string& c : candidates) where += (where.empty() ? "" : " nor at ") + c;
    throw core::UsageError(fmt::format(
        "run {} has {} stored iterations ({} env steps) but its checkpoint is not at {}; "
        "nothing was changed. If the checkpoint was moved, pass --checkpoint-dir with the folder "
        "that holds {}.ckpt; to train the run again from scratch pass --restart (the stored "
        "results stay, and reports show them, until the new attempt reaches {} env steps; then "
        "they are replaced in one transaction)",
        r.run_id, stored_last, stored.env_steps, where, r.run_id, stored.env_steps));
  }

  // resume state first: a refused checkpoint changes nothing stored; a run that was not done is
  // marked failed
  const bool was_done = stored.status == db::RunStatus::kDone;
  const algorithms::AlgoConfig config{r.algo, r.preset, r.env, r.suite, r.settings, 0};
  const core::ResultsVersions versions = core::CurrentResultsVersions(r.algo, r.suite);
  std::unique_ptr<Experiment> experiment;
  double wall0 = 0, cpu0 = 0;
  try {
    experiment = BuildExperiment(config, r.seed, r.budget_steps, options.eval_episodes);
    if (options.restart) {
      // a restart in progress is continued; any other checkpoint (or a damaged one) is set aside
      try {
        if (!read_from.empty())
          staged = ReadCheckpoint(read_from, r.run_id, versions, *experiment, wall0, cpu0);
      } catch (const core::RuntimeError& e) {
        std::fprintf(stderr, "--restart: not resuming from %s: %s\n", read_from.c_str(), e.what());
      }
      if (staged.replace_at == 0) {
        experiment = BuildExperiment(config, r.seed, r.budget_steps, options.eval_episodes);
        wall0 = cpu0 = 0;
        staged = Staged{};
        if (has_rows) staged.replace_at = std::max<int64_t>(stored.env_steps, 1);
      }
    } else if (!read_from.empty()) {
      staged = ReadCheckpoint(read_from, r.run_id, versions, *experiment, wall0, cpu0);
    }
  } catch (const std::exception& e) {
    if (!was_done) {
      store.SetStatus(r.run_id, db::RunStatus::kFailed, std::string("cannot resume: ") + e.what());
    }
    throw;
  }
  const bool staging = staged.replace_at > 0;
  if (r.budget_steps != stored.budget_steps) store.SetBudget(r.run_id, r.budget_steps);
  store.SetProvenance(r.run_id, ProvenanceText(versions));
  // a finished run whose restart has not caught up yet stays what reports show
  if (staging && was_done) {
    store.SetStatus(r.run_id, db::RunStatus::kDone,
                    fmt::format("restart in progress (host {} pid {}); these results stay until it "
                                "reaches {} env steps",
                                host, pid, staged.replace_at));
  } else {
    store.SetStatus(r.run_id, db::RunStatus::kRunning,
                    lease.took_over ? "took over the lease of " + lease.holder : "");
  }
  // rows recorded after the checkpoint (a kill between record and checkpoint) are redone from
  // it: it was read and verified above; a restart keeps the rows it replaces
  if (!staging) store.DeleteAfterIteration(r.run_id, experiment->iteration());
  experiment->set_budget(r.budget_steps);

  // the start line, and where the run continues from
  const int64_t iterations = IterationsFor(r.settings, r.budget_steps);
  if (!options.quiet) {
    std::string text = StartText(r, options.db_path, written_to, experiment->iteration());
    if (staging && experiment->iteration() > 0) {
      text += fmt::format(
          "  continuing the restart from iteration {} of {} (checkpoint {}); the stored results "
          "stay until it reaches {} env steps\n",
          experiment->iteration(), iterations, read_from, staged.replace_at);
    } else if (staging) {
      text += fmt::format(
          "  restarting from scratch; the stored results stay until it reaches {} env steps\n",
          staged.replace_at);
    } else if (experiment->iteration() > 0) {
      if (was_done && r.budget_steps > stored.env_steps) {
        text +=
            fmt::format("  extending from {} to {} env steps\n", stored.env_steps, r.budget_steps);
      }
      text += fmt::format("  resuming from iteration {} of {} (checkpoint {})\n",
                          experiment->iteration(), iterations, core::TerminalSafe(read_from));
    } else {
      text += "  starting from iteration 0\n";
    }
    std::fputs(text.c_str(), stderr);
    std::fflush(stderr);
  }

  // an extension of a finished run that stops short leaves it finished at its old budget
  auto keep_done = [&](const std::string& why) {
    if (!was_done || options.restart) return false;
    store.SetBudget(r.run_id, stored.budget_steps);
    store.SetStatus(r.run_id, db::RunStatus::kDone,
                    fmt::format("extension to {} env steps {}; run again with --steps {} to "
                                "continue it",
                                r.budget_steps, why, r.budget_steps));
    return true;
  };

  Progress progress(stderr);
  const int64_t first_iteration = experiment->iteration();
  const int64_t first_steps = experiment->env_steps();
  const auto start = std::chrono::steady_clock::now();
  const double cpu_start = core::ProcessCpuSeconds();
  double last_eval = NAN;
  const std::string name = core::TerminalSafe(fmt::format("{} {} seed {}", r.label, r.env, r.seed));
  // the deadline's prediction of the next iteration's wall time: the last one's, at first the
  // stored mean
  double iteration_seconds = stored.iterations > 0 ? stored.wall_seconds / stored.iterations : 0;
  try {
    while (!experiment->Done()) {
      const double iteration_start = options.stop_at ? core::WallClock() : 0;
      if (options.stop_at && iteration_start + iteration_seconds > *options.stop_at) {
        throw DeadlineReached(fmt::format(
            "stopped at the deadline after iteration {} (the next would end at {:.0f} s past it); "
            "resumable",
            experiment->iteration(), iteration_start + iteration_seconds - *options.stop_at));
      }
      const IterationResult result = experiment->RunIteration();
      if (heartbeat.lost()) throw db::LeaseLost("the lease was taken over");
      if (const std::string bad = NonFinite(result.stats, experiment->agent()); !bad.empty()) {
        const std::string message =
            fmt::format("diverged at iteration {}: {}", result.iteration + 1, bad);
        if (staging) {
          store.SetStatus(r.run_id, was_done ? db::RunStatus::kDone : db::RunStatus::kDiverged,
                          "restart " + message + "; the stored results are kept");
        } else if (!keep_done(message)) {
          store.SetStatus(r.run_id, db::RunStatus::kDiverged, message);
        }
        std::fprintf(stderr, "\nrun %s %s\n", r.run_id.c_str(), message.c_str());
        return core::kExitDiverged;
      }
      const double wall =
          wall0 + std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      const double cpu = cpu0 + core::ProcessCpuSeconds() - cpu_start;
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
      rec.checkpoint_path = written_to;
      rec.lease_host = host;
      rec.lease_pid = pid;
      // record, then checkpoint: a kill in between redoes this iteration from the previous
      // checkpoint and DeleteAfterIteration drops its rows first
      if (staged.replace_at > 0) {
        // a restart: held back (in the checkpoint) until it reaches the stored env steps, then
        // the stored rows are replaced by it in one transaction
        staged.records.push_back(std::move(rec));
        if (staged.records.back().env_steps >= staged.replace_at || experiment->Done()) {
          store.ReplaceIterations(r.run_id, staged.records);
          staged = Staged{};
          store.SetStatus(r.run_id, db::RunStatus::kRunning, "restarted");
        } else if (!store.Heartbeat(r.run_id, host, pid)) {
          throw db::LeaseLost("the lease was taken over");
        }
      } else {
        store.RecordIteration(r.run_id, rec);
      }
      WriteCheckpoint(written_to, r.run_id, versions, *experiment, wall, cpu, staged);
      last_eval = result.eval.mean_return;
      if (!options.quiet) {
        // the rates of this process's iterations
        const double elapsed =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        const int64_t trained = result.iteration + 1 - first_iteration;
        IterationLine line;
        line.name = name;
        line.iteration = result.iteration + 1;
        line.iterations = std::max(iterations, line.iteration);
        line.env_steps = result.env_steps;
        line.budget_steps = r.budget_steps;
        line.elapsed_seconds = elapsed;
        line.eta_seconds = experiment->Done() ? 0
                           : trained > 0      ? elapsed / static_cast<double>(trained) *
                                               static_cast<double>(line.iterations - line.iteration)
                                         : NAN;
        line.eval_return = last_eval;
        if (!result.episodes.empty()) {
          double sum = 0;
          for (const auto& e : result.episodes) sum += e.ret;
          line.train_return = sum / static_cast<double>(result.episodes.size());
        }
        line.critic_loss = CriticLoss(result.stats);
        line.steps_per_second =
            elapsed > 0 ? static_cast<double>(result.env_steps - first_steps) / elapsed : 0;
        progress.Line(FormatIterationLine(line));
      }
      if (options.stop_at) iteration_seconds = core::WallClock() - iteration_start;
      core::ThrowIfStopRequested();
    }
  } catch (const DeadlineReached& e) {
    progress.Finish();
    if (staging && was_done) {
      store.SetStatus(
          r.run_id, db::RunStatus::kDone,
          std::string("restart ") + e.what() + "; the stored results are kept until it catches up");
    } else if (!keep_done(e.what())) {
      store.SetStatus(r.run_id, db::RunStatus::kInterrupted, e.what());
    }
    std::fprintf(stderr, "run %s %s\n", r.run_id.c_str(), e.what());
    return core::kExitInterrupted;
  } catch (const db::LeaseLost& e) {
    // the run is another trainer's now: its status, rows and checkpoint are left to it
    progress.Finish();
    std::fprintf(stderr,
                 "run %s stopped: another trainer took its lease over (%s); nothing more "
                 "is written by this process\n",
                 r.run_id.c_str(), e.what());
    return core::kExitInterrupted;
  } catch (const core::Interrupted&) {
    progress.Finish();
    if (heartbeat.lost()) {
      std::fprintf(stderr,
                   "run %s stopped: another trainer took its lease over; nothing more "
                   "is written by this process\n",
                   r.run_id.c_str());
      return core::kExitInterrupted;
    }
    const std::string message =
        fmt::format("interrupted by signal {} after iteration {}; resumable", core::StopSignal(),
                    experiment->iteration());
    if (staging && was_done) {
      store.SetStatus(r.run_id, db::RunStatus::kDone,
                      "restart " + message +
                          "; run again to continue it; the stored results are "
                          "kept until it catches up");
    } else if (!keep_done(message)) {
      store.SetStatus(r.run_id, db::RunStatus::kInterrupted, message);
    }
    std::fprintf(stderr, "run %s %s\n", r.run_id.c_str(), message.c_str());
    return core::kExitInterrupted;
  } catch (const std::exception& e) {
    progress.Finish();
    if (staging && was_done) {
      store.SetStatus(r.run_id, db::RunStatus::kDone,
                      std::string("restart failed: ") + e.what() + "; the stored results are kept");
    } else if (!keep_done(std::string("failed: ") + e.what())) {
      store.SetStatus(r.run_id, db::RunStatus::kFailed, e.what());
    }
    throw;
  }
  progress.Finish();
  store.SetStatus(r.run_id, db::RunStatus::kDone);
  if (!options.quiet) {
    std::fprintf(stderr, "run %s done: %s, %lld env steps, last eval %.2f\n", r.run_id.c_str(),
                 name.c_str(), static_cast<long long>(experiment->env_steps()), last_eval);
  }
  return core::kExitOk;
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
  double wall = 0, cpu = 0;
  ReadCheckpoint(run->checkpoint_path, id, core::CurrentResultsVersions(run->algo, run->suite),
                 *experiment, wall, cpu);
  const EvalResult eval = experiment->Evaluate(episodes);
  return {*run, experiment->env_steps(), eval.mean_return, eval.std_return, eval.episodes};
}

}  // namespace qwr::harness
