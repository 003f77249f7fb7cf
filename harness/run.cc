#include "harness/run.h"

#include <fmt/format.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <ctime>
#include <filesystem>
#include <mutex>
#include <thread>

#include "algorithms/nn/gemm.h"
#include "algorithms/registry.h"
#include "core/error.h"
#include "core/hash.h"
#include "core/interrupt.h"
#include "core/provenance.h"
#include "core/serialize.h"
#include "db/store.h"
#include "envs/registry.h"
#include "harness/experiment.h"
#include "harness/progress.h"

namespace qwr::harness {
namespace {

constexpr std::string_view kCheckpointMagic = "qwr-checkpoint";
// 2: the results version follows the code version
// 3 adds the GEMM backend after the run's wall and CPU seconds
constexpr uint64_t kCheckpointFormat = 3;
// what format-2 checkpoints were computed with: every build before the backend existed
constexpr std::string_view kLegacyGemmBackend = "eigen 3.4.0 -march=x86-64-v3 threads=1";

double CpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec + ts.tv_nsec * 1e-9;
}

std::string Host() { return core::CollectProvenance().host; }

std::string ProvenanceText() {
  std::string out;
  for (const auto& [k, v] : core::CollectProvenance().Items()) out += k + "=" + v + "\n";
  out += "gemm_backend=" + nn::GemmBackendString() + "\n";
  for (const char* var : {"SLURM_JOB_ID", "SLURM_ARRAY_JOB_ID", "SLURM_ARRAY_TASK_ID"}) {
    if (const char* value = std::getenv(var)) out += fmt::format("{}={}\n", var, value);
  }
  return out;
}

std::string CheckpointPath(const RunOptions& options, const std::string& run_id) {
  std::string dir = options.checkpoint_dir;
  if (dir.empty()) dir = options.db_path + ".checkpoints";
  std::filesystem::create_directories(dir);
  return (std::filesystem::path(dir) / (run_id + ".ckpt")).string();
}

// The checkpoint: a header that ties it to one run and one format, the run's totals, then the
// whole experiment state.
void WriteCheckpoint(const std::string& path, const std::string& run_id,
                     const Experiment& experiment, double wall, double cpu) {
  core::Writer out;
  out.Tag(kCheckpointMagic);
  out.U64(kCheckpointFormat);
  out.Str(run_id);
  out.Str(core::VersionString());
  out.I64(core::kResultsVersion);
  out.F64(wall);
  out.F64(cpu);
  out.Str(nn::GemmBackendString());
  experiment.Save(out);
  core::WriteFileAtomic(path, out.bytes());
}

// Loads a checkpoint into `experiment`; RuntimeError if it belongs to another run or format.
void ReadCheckpoint(const std::string& path, const std::string& run_id, Experiment& experiment,
                    double& wall, double& cpu) {
  const std::string bytes = core::ReadFile(path);
  core::Reader in(bytes, "checkpoint " + path);
  try {
    in.Tag(kCheckpointMagic);
  } catch (const core::RuntimeError&) {
    throw core::RuntimeError(path + " is not a qwr checkpoint");
  }
  const uint64_t format = in.U64();
  if (format != kCheckpointFormat && format != 2) {
    // format 1 predates the results version: its runs computed results version 1
    in.Fail(fmt::format("checkpoint format {} is not this build's format {}{}", format,
                        kCheckpointFormat,
                        format == 1 ? fmt::format(" (it was written under results version 1, this "
                                                  "binary computes results version {}; a run is "
                                                  "resumed only under its own results version)",
                                                  core::kResultsVersion)
                                    : ""));
  }
  const std::string id = in.Str();
  if (id != run_id) in.Fail("checkpoint of run " + id + ", not of run " + run_id);
  // any binary of the same results version may resume: the code version is informational
  const std::string version = in.Str();
  const int64_t results_version = in.I64();
  if (results_version != core::kResultsVersion) {
    in.Fail(
        fmt::format("checkpoint written under results version {} (by qwr {}), this binary "
                    "computes results version {}; a run is resumed only under its own "
                    "results version: use the binary that started it, or train the new "
                    "version into another database",
                    results_version, version, core::kResultsVersion));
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
  experiment.Load(in);
  if (!in.AtEnd()) in.Fail("trailing bytes after the experiment state");
}

// Keeps the lease fresh from a thread of its own (with its own connection) while a long
// iteration runs.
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
              if (!stop_) store.Heartbeat(run_id, host, pid);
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

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  bool stop_ = false;
  std::thread thread_;
};

// The first non-finite diagnostic, or "" if all are finite.
std::string NonFinite(const algorithms::IterationStats& stats, const algorithms::Agent& agent) {
  for (const auto& [key, value] : stats) {
    if (!std::isfinite(value)) return fmt::format("{} = {}", key, value);
  }
  if (!agent.ParametersFinite()) return "non-finite network parameters";
  return "";
}

}  // namespace

ResolvedRun ResolveRun(const RunOptions& options) {
  const auto env = envs::MakeEnv(options.env);
  const algorithms::AlgoConfig config = algorithms::Resolve(
      options.algo, options.preset, options.env, env->spec().suite, options.overrides);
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
  const ResolvedRun r = ResolveRun(options);
  // before anything is stored: the thread count is part of the recorded GEMM backend
  nn::SetGemmThreads(options.threads);
  core::InstallStopHandlers();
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
  const db::RunRecord stored = store.UpsertRun(record);
  if (stored.status == db::RunStatus::kDone && stored.env_steps >= r.budget_steps) {
    if (!options.quiet) {
      std::fprintf(stderr, "run %s is done (%lld env steps); nothing to do\n", r.run_id.c_str(),
                   static_cast<long long>(stored.env_steps));
    }
    return core::kExitOk;
  }

  // one trainer per run: refuse while another live process holds the lease
  const std::string host = Host();
  const int64_t pid = ::getpid();
  const db::LeaseResult lease =
      store.AcquireLease(r.run_id, host, pid, options.stale_lease_seconds);
  if (!lease.acquired) {
    throw core::RuntimeError(
        fmt::format("run {} is being trained by {}; not starting a second "
                    "trainer",
                    r.run_id, lease.holder));
  }
  struct LeaseGuard {
    db::Store& store;
    const std::string &run_id, &host;
    int64_t pid;
    ~LeaseGuard() { store.ReleaseLease(run_id, host, pid); }
  } lease_guard{store, r.run_id, host, pid};
  HeartbeatThread heartbeat(options.db_path, r.run_id, host, pid,
                            /*period_seconds=*/std::max(1.0, options.stale_lease_seconds / 6));

  // resume state first: a refused checkpoint marks the run failed and changes nothing else
  const algorithms::AlgoConfig config{r.algo, r.preset, r.env, r.suite, r.settings, 0};
  std::unique_ptr<Experiment> experiment;
  const std::string checkpoint = CheckpointPath(options, r.run_id);
  double wall0 = 0, cpu0 = 0;
  try {
    experiment = BuildExperiment(config, r.seed, r.budget_steps, options.eval_episodes);
    if (std::filesystem::exists(checkpoint)) {
      ReadCheckpoint(checkpoint, r.run_id, *experiment, wall0, cpu0);
    }
  } catch (const std::exception& e) {
    store.SetStatus(r.run_id, db::RunStatus::kFailed, std::string("cannot resume: ") + e.what());
    throw;
  }
  if (r.budget_steps != stored.budget_steps) store.SetBudget(r.run_id, r.budget_steps);
  store.SetProvenance(r.run_id, ProvenanceText());
  store.SetStatus(r.run_id, db::RunStatus::kRunning,
                  lease.took_over ? "took over the lease of " + lease.holder : "");
  // rows recorded after the checkpoint (a kill between record and checkpoint) are redone
  store.DeleteAfterIteration(r.run_id, experiment->iteration());
  experiment->set_budget(r.budget_steps);

  Progress progress(stderr);
  // the first line then shows the first iteration's own rate
  progress.Start(static_cast<double>(experiment->env_steps()));
  const auto start = std::chrono::steady_clock::now();
  const double cpu_start = CpuSeconds();
  double last_eval = NAN;
  const std::string name = fmt::format("{} {} seed {}", r.label, r.env, r.seed);
  try {
    while (!experiment->Done()) {
      const IterationResult result = experiment->RunIteration();
      if (const std::string bad = NonFinite(result.stats, experiment->agent()); !bad.empty()) {
        const std::string message =
            fmt::format("diverged at iteration {}: {}", result.iteration + 1, bad);
        store.SetStatus(r.run_id, db::RunStatus::kDiverged, message);
        std::fprintf(stderr, "\nrun %s %s\n", r.run_id.c_str(), message.c_str());
        return core::kExitRuntime;
      }
      const double wall =
          wall0 + std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      const double cpu = cpu0 + CpuSeconds() - cpu_start;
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
      rec.checkpoint_path = checkpoint;
      // record, then checkpoint: a kill in between redoes this iteration from the previous
      // checkpoint and DeleteAfterIteration drops its rows first
      store.RecordIteration(r.run_id, rec);
      WriteCheckpoint(checkpoint, r.run_id, *experiment, wall, cpu);
      last_eval = result.eval.mean_return;
      if (!options.quiet) {
        progress.Update(
            static_cast<double>(result.env_steps), static_cast<double>(r.budget_steps), "steps",
            fmt::format("{} | iter {} | eval {:.1f}", name, result.iteration + 1, last_eval));
      }
      core::ThrowIfStopRequested();
    }
  } catch (const core::Interrupted&) {
    progress.Finish();
    const std::string message =
        fmt::format("interrupted by signal {} after iteration {}; resumable", core::StopSignal(),
                    experiment->iteration());
    store.SetStatus(r.run_id, db::RunStatus::kInterrupted, message);
    std::fprintf(stderr, "run %s %s\n", r.run_id.c_str(), message.c_str());
    return core::kExitInterrupted;
  } catch (const std::exception& e) {
    progress.Finish();
    store.SetStatus(r.run_id, db::RunStatus::kFailed, e.what());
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

double EvaluateRun(const std::string& db_path, const std::string& run_id, int episodes) {
  db::StoreOptions existing;
  existing.create_if_missing = false;
  db::Store store = db::Store::Open(db_path, existing);
  const std::optional<db::RunRecord> run = store.GetRun(run_id);
  if (!run) throw core::UsageError("no run '" + run_id + "' in " + db_path);
  if (run->checkpoint_path.empty() || !std::filesystem::exists(run->checkpoint_path)) {
    throw core::RuntimeError("run " + run_id + " has no checkpoint to evaluate");
  }
  const algorithms::AlgoConfig config{run->algo,  run->preset,   run->env,
                                      run->suite, run->settings, 0};
  auto experiment = BuildExperiment(config, run->seed, run->budget_steps, episodes);
  double wall = 0, cpu = 0;
  ReadCheckpoint(run->checkpoint_path, run_id, *experiment, wall, cpu);
  const EvalResult eval = experiment->Evaluate(episodes);
  std::printf("%s %s seed %llu after %lld env steps: mean return %.3f ± %.3f over %d episodes\n",
              run->label.c_str(), run->env.c_str(), static_cast<unsigned long long>(run->seed),
              static_cast<long long>(experiment->env_steps()), eval.mean_return, eval.std_return,
              eval.episodes);
  return eval.mean_return;
}

}  // namespace qwr::harness
