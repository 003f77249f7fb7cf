#include "harness/run_start.h"

#include <fmt/format.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <system_error>

#include "algorithms/nn/gemm.h"
#include "algorithms/registry.h"
#include "core/error.h"
#include "core/hash.h"
#include "core/process.h"
#include "harness/status.h"

namespace qwr::harness::internal {
namespace {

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

}  // namespace

std::string ProvenanceText(const core::ResultsVersions& versions) {
  std::string out = "results_version=" + versions.Text() + "\n";
  for (const auto& [k, v] : core::CollectProvenance().Items()) out += k + "=" + v + "\n";
  out += "gemm_backend=" + nn::GemmBackendString() + "\n";
  for (const char* var : {"SLURM_JOB_ID", "SLURM_ARRAY_JOB_ID", "SLURM_ARRAY_TASK_ID"}) {
    if (const char* value = std::getenv(var)) out += fmt::format("{}={}\n", var, value);
  }
  return out;
}

std::string CheckpointIn(const std::string& dir, const std::string& run_id) {
  return std::filesystem::absolute(std::filesystem::path(dir) / (run_id + ".ckpt"))
      .lexically_normal()
      .string();
}

std::string DefaultCheckpoint(const RunOptions& options, const std::string& run_id) {
  return CheckpointIn(options.db_path + ".checkpoints", run_id);
}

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

}  // namespace qwr::harness::internal
