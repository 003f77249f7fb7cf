// qwr sweep FILE: plan a sweep file and run its cells locally (child `qwr run` processes) or
// write a Slurm job array; qwr task: run one cell of a Slurm manifest into a shard database.
#include <fmt/format.h>

#include <ctime>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "app/commands.h"
#include "core/clock.h"
#include "core/error.h"
#include "core/provenance.h"
#include "core/serialize.h"
#include "core/strings.h"
#include "db/store.h"
#include "harness/cost.h"
#include "harness/run.h"
#include "harness/status.h"
#include "sweeps/filter.h"
#include "sweeps/plan.h"
#include "sweeps/runner.h"
#include "sweeps/slurm.h"
#include "sweeps/spec.h"

namespace qwr::app {
namespace {

namespace fs = std::filesystem;

// the sweeps resolver: the very ResolveRun of `qwr run`, so planned ids are the stored ids
sweeps::ResolvedCell ResolveCell(const std::string& algo, const std::string& preset,
                                 const core::Overrides& overrides,
                                 const core::Overrides& env_overrides, const std::string& env,
                                 uint64_t seed) {
  const harness::ResolvedRun r = harness::ResolveRun(
      harness::CellRunOptions(algo, preset, overrides, env_overrides, env, seed));
  return {r.settings, r.run_id};
}

// the absolute path of the running binary, for the children and the Slurm scripts
std::string SelfPath() {
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw core::RuntimeError("cannot find the qwr binary (/proc/self/exe): " + ec.message());
  return self.string();
}

std::string HostName() { return core::CollectProvenance().host; }

std::string Absolute(const std::string& path) { return fs::absolute(path).lexically_normal(); }

// What the databases hold of each cell of a plan: the stored run (the furthest along when several
// databases have it) and the database it is in. The databases are only read; absent ones hold
// nothing.
struct StoredCells {
  std::map<std::string, std::pair<db::RunRecord, std::string>> runs;  // run id -> (run, db)

  static StoredCells Read(const std::vector<std::string>& paths, const sweeps::Plan& plan) {
    StoredCells out;
    for (const std::string& path : paths) {
      if (!fs::exists(path)) continue;
      db::StoreOptions options;
      options.read_only = true;
      db::Store store = db::Store::Open(path, options);
      out.Add(store, plan);
    }
    return out;
  }

  // what `store` holds of the plan's cells, where it is further along than what was added before
  void Add(db::Store& store, const sweeps::Plan& plan) {
    for (const sweeps::Cell& c : plan.cells) {
      std::optional<db::RunRecord> run = store.GetRun(c.run_id);
      if (!run) continue;
      auto it = runs.find(c.run_id);
      // a current run before a stale one, a done one before one that is not, then the furthest
      const bool further =
          it == runs.end() ||
          std::make_tuple(Stale(*run).empty(), Done(*run, c), run->env_steps) >
              std::make_tuple(Stale(it->second.first).empty(), Done(it->second.first, c),
                              it->second.first.env_steps);
      if (further) runs[c.run_id] = {std::move(*run), store.path()};
    }
  }

  static std::string Stale(const db::RunRecord& run) { return harness::StaleResults(run); }

  // done at this binary's results versions: a stale run is never done
  static bool Done(const db::RunRecord& run, const sweeps::Cell& c) {
    return harness::RunDone(run, c.budget_steps);
  }

  bool IsStale(const sweeps::Cell& c) const {
    const db::RunRecord* run = Find(c);
    return run != nullptr && !Stale(*run).empty();
  }

  const db::RunRecord* Find(const sweeps::Cell& c) const {
    const auto it = runs.find(c.run_id);
    return it == runs.end() ? nullptr : &it->second.first;
  }

  bool IsDone(const sweeps::Cell& c) const {
    const db::RunRecord* run = Find(c);
    return run != nullptr && Done(*run, c);
  }
};

// "done", "running k/N", "partial k/N", "stale" or "todo", in the words of `qwr sweep --dry-run`
std::string CellState(const StoredCells& stored, const sweeps::Cell& c, double now) {
  return harness::RunState(stored.Find(c), c.settings, c.budget_steps, now);
}

// wall seconds a cell has left, by the cost model
double SecondsLeft(const harness::CostModel& cost, const StoredCells& stored,
                   const sweeps::Cell& c) {
  const db::RunRecord* run = stored.Find(c);
  const int64_t total = harness::IterationsFor(c.settings, c.budget_steps);
  const int64_t done =
      run == nullptr || !StoredCells::Stale(*run).empty() ? 0 : std::min(run->iterations, total);
  if (run != nullptr && StoredCells::Done(*run, c)) return 0;
  return static_cast<double>(total - done) *
         cost.PerIteration(c.label, c.env, c.algo, c.preset).seconds_per_iteration;
}

// the closing lines of a dry run: core-hours spent on these cells and left by the cost model,
// the cost figures used, and when the running cells are expected to finish
std::string CostSummary(const sweeps::Plan& plan, const StoredCells& stored,
                        const harness::CostModel& cost, double now) {
  double spent = 0, left = 0, running_until = 0;
  std::map<std::pair<std::string, std::string>, std::pair<const sweeps::Cell*, int>> used;
  for (const sweeps::Cell& c : plan.cells) {
    if (const db::RunRecord* run = stored.Find(c)) spent += run->cpu_seconds;
    const double seconds = SecondsLeft(cost, stored, c);
    left += seconds;
    if (seconds > 0) {
      auto& u = used[{c.label, c.env}];
      u.first = &c;
      ++u.second;
    }
    if (CellState(stored, c, now).rfind("running", 0) == 0) {
      running_until = std::max(running_until, now + seconds);
    }
  }
  std::string out = fmt::format(
      "core-hours: {:.2f} spent on these cells, about {:.2f} left (wall time of one job at this "
      "machine's recent rates)\n",
      spent / 3600, left / 3600);
  for (const auto& [key, u] : used) {
    const harness::CostEstimate e =
        cost.PerIteration(key.first, key.second, u.first->algo, u.first->preset);
    out += fmt::format("  {} on {}: {:.1f} s per iteration ({}), {} cell{} left\n",
                       core::TerminalSafe(key.first), key.second, e.seconds_per_iteration, e.source,
                       u.second, u.second == 1 ? "" : "s");
  }
  if (running_until > 0) {
    out += fmt::format(
        "the running cells are expected to finish by {} (in {:.1f} h)\n",
        core::FormatLocalTime(static_cast<std::time_t>(running_until), "%Y-%m-%d %H:%M"),
        (running_until - now) / 3600);
  }
  return out;
}

struct SweepFlags {
  std::string file;
  std::string db = "results.sqlite";
  std::string jobs = "1";
  std::string retries = "0";
  bool dry_run = false;
  std::string log_dir;
  std::string checkpoint_dir;
  std::string slurm_dir;
  sweeps::SlurmOptions slurm;
  std::vector<std::string> only;     // --only key=v1,v2 (repeatable)
  std::vector<std::string> done_in;  // --done-in DB (repeatable): cells done there are skipped
  std::string deadline;              // --deadline DURATION (wall time from now)
  bool rerun_stale = false;          // --rerun-stale: archive and retrain stale cells
};

// The sweep's text is kept with its runs, and every cell the database already holds becomes a
// member of the sweep under the cell's label, however it was started (a hand `qwr run` of the
// same settings and seed is the same run) and whether or not it is done.
void RecordMembership(const SweepFlags& f, const sweeps::Plan& plan) {
  db::Store store = harness::OpenToWrite(f.db);
  db::Transaction tx(store);
  db::SweepRecord record;
  record.name = plan.name;
  record.file_path = Absolute(f.file);
  record.spec = core::ReadFile(f.file);
  store.UpsertSweep(record);
  for (const sweeps::Cell& c : plan.cells) {
    if (store.GetRun(c.run_id)) store.AddSweepMember(c.run_id, plan.name, c.label);
  }
  tx.Commit();
}

// `qwr sweep --slurm DIR`: the job array is written, nothing is trained here
int WriteSlurmArray(const SweepFlags& f, const sweeps::Plan& plan) {
  sweeps::SlurmOptions options = f.slurm;
  options.qwr_binary = SelfPath();
  options.db = Absolute(f.db);
  const std::string dir = Absolute(f.slurm_dir);
  sweeps::WriteSlurm(plan, dir, options);
  fmt::print(
      "wrote the Slurm job array of sweep '{}' ({} cells) to {}\n"
      "submit it with:  bash {}/submit.sh\n"
      "(the merge job folds {}/shards/*.sqlite into {} once every task succeeded)\n",
      plan.name, plan.cells.size(), dir, dir, dir, options.db);
  return 0;
}

// Stale cells (their results computed under other results versions) are reported; they are
// retrained only with --rerun-stale (their rows archived first, by the trainer), otherwise
// skipped: retraining costs core-hours and is the user's decision.
void ReportStale(const StoredCells& stored, const sweeps::Plan& plan, bool rerun_stale) {
  std::vector<std::string> stale;
  for (const sweeps::Cell& c : plan.cells) {
    if (!stored.IsStale(c)) continue;
    stale.push_back(fmt::format("  {} {} seed {} (run {}): {}", core::TerminalSafe(c.label), c.env,
                                c.seed, c.run_id, StoredCells::Stale(*stored.Find(c))));
  }
  if (stale.empty()) return;
  fmt::print(stderr, "{} stale cell{} (results of other results versions){}:\n{}\n", stale.size(),
             stale.size() == 1 ? "" : "s",
             rerun_stale ? ", archived and trained again"
                         : ", skipped; pass --rerun-stale to archive and retrain them",
             fmt::join(stale, "\n"));
}

// the cells not yet done, as child `qwr run` processes, --jobs at a time
int RunLocally(const SweepFlags& f, const sweeps::Plan& plan, const StoredCells& stored, int jobs,
               int retries, std::optional<double> deadline,
               const std::function<harness::CostModel()>& cost_model) {
  sweeps::RunCommandOptions command;
  command.qwr_binary = SelfPath();
  command.db = Absolute(f.db);
  command.sweep = plan.name;
  command.rerun_stale = f.rerun_stale;
  if (!f.checkpoint_dir.empty()) command.checkpoint_dir = Absolute(f.checkpoint_dir);
  command.stop_at = deadline;

  sweeps::RunnerOptions options;
  options.jobs = jobs;
  options.retries = retries;
  options.log_dir = f.log_dir.empty() ? command.db + ".logs/" + plan.name : f.log_dir;
  options.command = [command](const sweeps::Cell& c) { return sweeps::QwrRunCommand(c, command); };
  options.is_done = [&stored, &f](const sweeps::Cell& c) {
    return stored.IsDone(c) || (!f.rerun_stale && stored.IsStale(c));
  };
  if (deadline) {
    options.deadline = deadline;
    options.predict = [&stored, cost = cost_model()](const sweeps::Cell& c) {
      return SecondsLeft(cost, stored, c);
    };
  }
  return sweeps::RunCells(plan.cells, options).ExitCode();
}

int RunSweep(const SweepFlags& f) {
  if (f.db.empty()) throw core::UsageError("--db must name a database file, got ''");
  const int jobs = static_cast<int>(ParseIntFlag("--jobs", f.jobs, /*lo=*/1, /*hi=*/1024));
  const int retries = static_cast<int>(ParseIntFlag("--retries", f.retries, /*lo=*/0, /*hi=*/100));
  const sweeps::Spec spec = sweeps::ParseSpecFile(f.file);
  std::vector<sweeps::CellFilter> filters;
  for (const std::string& text : f.only) filters.push_back(sweeps::ParseCellFilter(text));
  const sweeps::Plan plan = sweeps::FilterPlan(sweeps::MakePlan(spec, ResolveCell), filters);
  if (plan.cells.empty()) {
    throw core::UsageError(fmt::format("{}: the sweep has no cells{}", f.file,
                                       filters.empty() ? "" : " that pass every --only filter"));
  }
  std::vector<std::string> databases = {f.db};
  for (const std::string& d : f.done_in) {
    if (!fs::exists(d)) throw core::UsageError(fmt::format("--done-in {}: no such database", d));
    databases.push_back(d);
  }
  std::optional<double> deadline;
  if (!f.deadline.empty())
    deadline = core::WallClock() + core::ParseDuration("--deadline", f.deadline);
  // the cost model reads every stored iteration: only a dry run and a deadline need it
  const std::function<harness::CostModel()> cost_model = [&] {
    return harness::CostModel::FromDatabases(databases, HostName());
  };
  if (f.dry_run) {
    // nothing is written: the plan, what the databases hold of each cell, and what is left
    if (!filters.empty()) fmt::print("only: {}\n", sweeps::DescribeFilters(filters));
    const StoredCells stored = StoredCells::Read(databases, plan);
    const double now = core::WallClock();
    fmt::print("{}", sweeps::DescribePlanStates(
                         plan, [&](const sweeps::Cell& c) { return CellState(stored, c, now); }));
    fmt::print("{}", CostSummary(plan, stored, cost_model(), now));
    return 0;
  }
  RecordMembership(f, plan);
  if (!f.slurm_dir.empty()) return WriteSlurmArray(f, plan);
  const StoredCells stored = StoredCells::Read(databases, plan);
  ReportStale(stored, plan, f.rerun_stale);
  return RunLocally(f, plan, stored, jobs, retries, deadline, cost_model);
}

// qwr sweep FILE
void AddSweep(CLI::App& app) {
  CLI::App* sub = app.add_subcommand(
      "sweep", "run a sweep file's cells (skipping done ones), or write them as a Slurm array");
  auto f = std::make_shared<SweepFlags>();
  sub->add_option("file", f->file, "sweep file (TOML)")->required();
  sub->add_option("--db", f->db, "SQLite database")->capture_default_str();
  sub->add_option("--jobs,-j", f->jobs, "cells running at the same time")
      ->capture_default_str()
      ->type_name("INT");
  sub->add_option("--retries", f->retries, "extra attempts for a failed cell")
      ->capture_default_str()
      ->type_name("INT");
  sub->add_flag("--dry-run", f->dry_run, "print the cells and which are done; run nothing");
  sub->add_option("--only", f->only,
                  "keep the cells with key=value[,value...] (label, algo, preset, env, seed); "
                  "repeat for several keys, e.g. --only label=QWR-LSE,AWR-trax --only env=Hopper")
      ->type_name("KEY=V[,V...]")
      ->allow_extra_args(false);
  sub->add_option("--done-in", f->done_in,
                  "another database (read-only) whose done cells count as done here, e.g. the "
                  "committed results; repeatable");
  sub->add_option("--deadline", f->deadline,
                  "wall time from now (e.g. 45m, 2h, 1h30m): start only the cells predicted to "
                  "end by then, and stop running ones at an iteration boundary when it comes "
                  "(exit 75, resumable)")
      ->type_name("DURATION");
  sub->add_flag("--rerun-stale", f->rerun_stale,
                "train stale cells again (results of other results versions of their core, "
                "algorithm or env suite), after moving their rows to the archive tables; without "
                "it stale cells are listed and skipped");
  sub->add_option("--log-dir", f->log_dir, "per-cell logs (default: <db>.logs/<sweep>)");
  sub->add_option("--checkpoint-dir", f->checkpoint_dir,
                  "checkpoint folder of the cells (default: qwr run's)");
  CLI::Option* slurm = sub->add_option("--slurm", f->slurm_dir,
                                       "write a Slurm job array to this folder instead of running");
  sub->add_option("--max-parallel", f->slurm.max_parallel,
                  "array tasks running at once (0: no limit)")
      ->needs(slurm)
      ->capture_default_str()
      ->type_name("INT");
  sub->add_option("--time", f->slurm.time, "time limit of an array task")
      ->needs(slurm)
      ->capture_default_str();
  sub->add_option("--cpus-per-task", f->slurm.cpus_per_task, "CPUs of an array task")
      ->needs(slurm)
      ->capture_default_str()
      ->type_name("INT");
  sub->add_option("--mem", f->slurm.mem, "memory of an array task (empty: the cluster's)")
      ->needs(slurm)
      ->capture_default_str();
  sub->add_option("--partition", f->slurm.partition, "Slurm partition (default: the cluster's)")
      ->needs(slurm);
  AddCommand(app, sub, [f] { return RunSweep(*f); });
}

struct TaskFlags {
  std::string manifest;
  int index = -1;
  std::string db;
  std::string checkpoint_dir;
  bool quiet = false;
};

int RunTask(const TaskFlags& f) {
  const sweeps::Plan plan = sweeps::ReadManifest(f.manifest);
  const sweeps::Cell cell = sweeps::ReadManifestCell(f.manifest, f.index);
  harness::RunOptions o = harness::CellRunOptions(cell.algo, cell.preset, cell.overrides,
                                                  cell.env_overrides, cell.env, cell.seed);
  o.db_path = f.db;
  o.budget_steps = cell.budget_steps;
  o.label = cell.label;
  o.sweep = plan.name;
  o.quiet = f.quiet;
  // beside the manifest by default, so that a requeued task finds its checkpoint
  o.checkpoint_dir = f.checkpoint_dir.empty()
                         ? (fs::path(Absolute(f.manifest)).parent_path() / "checkpoints").string()
                         : f.checkpoint_dir;
  // a binary whose settings differ from the planning one would train another run
  const std::string run_id = harness::ResolveRun(o).run_id;
  if (run_id != cell.run_id) {
    throw core::UsageError(fmt::format(
        "manifest '{}' cell {} was planned as run {}, but this qwr resolves it to run {}; "
        "plan the sweep again with this binary",
        f.manifest, f.index, cell.run_id, run_id));
  }
  return harness::TrainRun(o);
}

// qwr task --manifest M --index I --db SHARD
void AddTask(CLI::App& app) {
  CLI::App* sub = app.add_subcommand("task", "run one cell of a sweep manifest (a Slurm task)");
  auto f = std::make_shared<TaskFlags>();
  sub->add_option("--manifest", f->manifest, "manifest written by `qwr sweep --slurm`")->required();
  sub->add_option("--index", f->index, "cell index (the array task id)")
      ->required()
      ->type_name("INT");
  sub->add_option("--db", f->db, "the task's own shard database")->required();
  sub->add_option("--checkpoint-dir", f->checkpoint_dir,
                  "checkpoint folder (default: checkpoints/ beside the manifest)");
  sub->add_flag("--quiet", f->quiet, "no progress output (as qwr run --quiet)");
  AddCommand(app, sub, [f] { return RunTask(*f); });
}

}  // namespace

std::map<std::string, std::string> StoredSweepCells(db::Store& store, const std::string& sweep) {
  std::map<std::string, std::string> out;
  const std::optional<db::SweepRecord> record = store.GetSweep(sweep);
  if (!record || record->spec.empty()) return out;
  sweeps::Plan plan;
  try {
    plan = sweeps::MakePlan(sweeps::ParseSpec(record->spec, record->file_path), ResolveCell);
  } catch (const core::UsageError& e) {
    fmt::print(stderr,
               "qwr: warning: sweep '{}': its file as {} stores it ({}) does not plan with this "
               "binary, so only the runs recorded as its members are shown: {}\n",
               core::TerminalSafe(sweep), store.path(), core::TerminalSafe(record->file_path),
               e.what());
    return out;
  }
  StoredCells stored;
  stored.Add(store, plan);
  for (const sweeps::Cell& c : plan.cells) {
    if (stored.Find(c) != nullptr) out.emplace(c.run_id, c.label);
  }
  return out;
}

void AddSweepCommands(CLI::App& app) {
  AddSweep(app);
  AddTask(app);
}

}  // namespace qwr::app
