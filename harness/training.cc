#include "harness/training.h"

#include <fmt/format.h>

#include <algorithm>
#include <exception>
#include <stdexcept>
#include <utility>

#include "core/clock.h"
#include "core/interrupt.h"
#include "core/strings.h"
#include "harness/cost.h"

namespace qwr::harness::internal {
namespace {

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

}  // namespace

Training::Training(db::Store& store, const RunOptions& options, const ResolvedRun& r,
                   const OpenedRun& run, const RunLease& lease, const CheckpointFiles& files,
                   StartState start)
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
      iteration_seconds_(run.stored.iterations > 0 ? run.stored.wall_seconds / run.stored.iterations
                                                   : 0) {}

int Training::Run() {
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
  try {
    if (!stop) return Finished();
    SetOutcome(*stop);
  } catch (const std::exception& e) {
    // the outcome could not be stored (a damaged database): never leave the run running; what
    // failed the training, if anything, is the error to report
    KeepStatusAfter(e.what());
    if (!failure) throw;
    std::fprintf(stderr, "run %s: cannot store its outcome: %s\n", r_.run_id.c_str(), e.what());
    std::rethrow_exception(failure);
  }
  if (failure) std::rethrow_exception(failure);
  std::fprintf(stderr, "%srun %s %s\n", stop->status == db::RunStatus::kDiverged ? "\n" : "",
               r_.run_id.c_str(), stop->message.c_str());
  return stop->exit_code;
}

std::optional<Stop> Training::Loop() {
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

void Training::RecordIteration(const IterationResult& result) {
  const double wall =
      wall_start_ +
      std::chrono::duration<double>(std::chrono::steady_clock::now() - clock_start_).count();
  const double cpu = cpu_at_start_ + core::ProcessCpuSeconds() - cpu_start_;
  db::IterationRecord rec;
  rec.iteration = result.iteration + 1;
  rec.env_steps = result.env_steps;
  rec.wall_seconds = wall;
  rec.cpu_seconds = cpu;
  rec.eval =
      db::EvalSummary{result.eval.mean_return, result.eval.std_return, result.eval.episodes, wall};
  for (const auto& [key, value] : result.stats) rec.stats.push_back({key, value});
  rec.episodes = result.episodes;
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
  WriteCheckpoint(files_.written_to, r_.run_id, start_.versions, *start_.experiment, start_.totals);
}

IterationLine Training::LineOf(const IterationResult& result) const {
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
    for (const auto& e : result.episodes) sum += e.episode_return;
    line.train_return = sum / static_cast<double>(result.episodes.size());
  }
  line.critic_loss = CriticLoss(result.stats);
  line.steps_per_second =
      elapsed > 0 ? static_cast<double>(result.env_steps - first_steps_) / elapsed : 0;
  return line;
}

void Training::SetOutcome(const Stop& stop) {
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

void Training::KeepStatusAfter(const std::string& what) {
  try {
    if (run_.was_done && start_.staging()) {
      // a restart that has not caught up: the finished run's rows are still the stored ones
      store_.SetStatus(r_.run_id, db::RunStatus::kDone,
                       std::string("restart failed: ") + what + "; the stored results are kept");
    } else if (run_.was_done && !options_.restart) {
      store_.SetBudget(r_.run_id, run_.stored.budget_steps);
      store_.SetStatus(r_.run_id, db::RunStatus::kDone,
                       fmt::format("extension to {} env steps failed after training: {}; run "
                                   "again with --steps {} to continue it",
                                   r_.budget_steps, what, r_.budget_steps));
    } else {
      store_.SetStatus(r_.run_id, db::RunStatus::kFailed,
                       std::string("failed storing the outcome: ") + what);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "run %s: cannot store its status either: %s\n", r_.run_id.c_str(),
                 e.what());
  }
}

int Training::Finished() {
  store_.SetStatus(r_.run_id, db::RunStatus::kDone);
  if (!options_.quiet) {
    std::fprintf(stderr, "run %s done: %s, %lld env steps, last eval %.2f\n", r_.run_id.c_str(),
                 name_.c_str(), static_cast<long long>(start_.experiment->env_steps()), last_eval_);
  }
  return core::kExitOk;
}

}  // namespace qwr::harness::internal
