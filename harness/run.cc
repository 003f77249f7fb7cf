#include "harness/run.h"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <optional>
#include <utility>

#include "algorithms/nn/gemm.h"
#include "algorithms/registry.h"
#include "core/clock.h"
#include "core/error.h"
#include "core/hash.h"
#include "core/interrupt.h"
#include "core/label.h"
#include "core/strings.h"
#include "db/store.h"
#include "envs/registry.h"
#include "harness/checkpoint.h"
#include "harness/cost.h"
#include "harness/experiment.h"
#include "harness/restore.h"
#include "harness/run_lease.h"
#include "harness/run_start.h"
#include "harness/status.h"
#include "harness/training.h"

namespace qwr::harness {
namespace {

using internal::CheckpointFiles;
using internal::OpenedRun;
using internal::StartState;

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
  const CostEstimate cost = CostModel::FromDatabases({db_path}, internal::Host())
                                .PerIteration(r.label, r.env, r.algo, r.preset);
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
      core::FormatDuration(static_cast<double>(left) * cost.seconds_per_iteration), left,
      left == 1 ? "" : "s", cost.seconds_per_iteration, TerminalSafe(cost.source));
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
        at, iterations, core::TerminalSafe(files.read_from), replace_at);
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

// Why `path` cannot be written by this user, or "" when nothing says so.
std::string ReadOnlyPlace(const std::string& path) {
  const std::filesystem::path file = std::filesystem::absolute(path).lexically_normal();
  const std::filesystem::path folder = file.parent_path();
  std::string why, what;
  if (std::filesystem::exists(file) && ::access(file.c_str(), W_OK) != 0) {
    why = fmt::format("the file is read-only for this user ({})", std::strerror(errno));
    what = "it";
  }
  if (::access(folder.c_str(), W_OK) != 0 && (errno == EACCES || errno == EROFS)) {
    why += fmt::format(
        "{}its folder {} is read-only for this user ({}), and SQLite writes a database's -wal and "
        "-shm files beside it",
        why.empty() ? "" : "; ", core::TerminalSafe(folder.string()), std::strerror(errno));
    what += what.empty() ? "the folder" : " and its folder";
  }
  if (why.empty()) return "";
  return fmt::format(
      "{}: make {} writable, or use a database in a writable folder (the read-only commands qwr "
      "db ls, qwr db show and qwr report read it where it is)",
      why, what);
}

}  // namespace

RunOptions CellRunOptions(const std::string& algo, const std::string& preset,
                          const core::Overrides& overrides, const core::Overrides& env_overrides,
                          const std::string& env, uint64_t seed) {
  RunOptions o;
  o.algo = algo;
  o.preset = preset.empty() ? std::string(core::kDefaultsPreset) : preset;
  o.overrides = overrides;
  o.env_overrides = env_overrides;
  o.env = env;
  o.seed = seed;
  return o;
}

db::Store OpenToWrite(const std::string& path) {
  try {
    return db::Store::Open(path);
  } catch (const std::exception&) {
    const std::string why = ReadOnlyPlace(path);
    if (why.empty()) throw;
    throw core::RuntimeError(
        fmt::format("database {}: {}; nothing was written", core::TerminalSafe(path), why));
  }
}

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
  const envs::EnvSpec env = envs::EnvInfo(options.env, options.env_overrides);
  algorithms::AlgoConfig config =
      algorithms::Resolve(options.algo, options.preset, options.env, env.suite, options.overrides);
  // the env options not at their defaults, after the algorithm's: none leaves the text (and the
  // run id) what it was
  config.settings += envs::EnvOptionsCanonical(options.env, options.env_overrides);
  // refused before anything is stored
  algorithms::CheckActionSpace(options.algo, options.env, env.action);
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
  r.suite = env.suite;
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
  db::Store store = OpenToWrite(options.db_path);
  std::optional<OpenedRun> run = internal::OpenRun(store, options, r);
  if (!run) return core::kExitOk;
  const internal::RunLease lease(store, options, r.run_id);
  // locate the checkpoint (a stale run's set aside with its rows)
  CheckpointFiles files = internal::LocateCheckpoint(options, r.run_id, run->stored);
  if (!run->stale.empty()) internal::ArchiveStale(store, options, r.run_id, *run, files);
  internal::RequireCheckpoint(options, r.run_id, *run, files);
  // restore or restart, then mark the run started
  StartState start = internal::RestoreOrRestart(store, options, r, *run, files.read_from);
  internal::MarkStarted(store, r, *run, lease, start);
  if (!options.quiet) {
    std::fputs(ContinueText(options, r, *run, files, start).c_str(), stderr);
    std::fflush(stderr);
  }
  // record iterations until the budget or a stop, and set the outcome once
  internal::Training training(store, options, r, *run, lease, files, std::move(start));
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
      !options.checkpoint_dir.empty() ? internal::CheckpointIn(options.checkpoint_dir, r.run_id)
      : stored && !stored->checkpoint_path.empty() ? stored->checkpoint_path
                                                   : internal::DefaultCheckpoint(options, r.run_id);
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
  const std::unique_ptr<Experiment> experiment =
      RestoreRun(*run, StoredCheckpoint(*run), episodes, /*use=*/"evaluate");
  const EvalResult eval = experiment->Evaluate(episodes);
  return {*run, experiment->env_steps(), eval.mean_return, eval.std_return, eval.episodes};
}

}  // namespace qwr::harness
