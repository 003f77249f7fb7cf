// qwr sweep FILE: plan a sweep file and run its cells locally (child `qwr run` processes) or
// write a Slurm job array; qwr task: run one cell of a Slurm manifest into a shard database.
#include <fmt/format.h>

#include <filesystem>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/serialize.h"
#include "db/store.h"
#include "harness/app/commands.h"
#include "harness/run.h"
#include "sweeps/filter.h"
#include "sweeps/plan.h"
#include "sweeps/runner.h"
#include "sweeps/slurm.h"
#include "sweeps/spec.h"

namespace qwr::app {
namespace {

namespace fs = std::filesystem;

// the options `qwr run` would get for a cell (sweeps::QwrRunCommand): an empty preset is the
// declared defaults
harness::RunOptions CellRunOptions(const std::string& algo, const std::string& preset,
                                   const core::Overrides& overrides, const std::string& env,
                                   uint64_t seed) {
  harness::RunOptions o;
  o.algo = algo;
  o.preset = preset.empty() ? std::string(core::kDefaultsPreset) : preset;
  o.overrides = overrides;
  o.env = env;
  o.seed = seed;
  return o;
}

// the sweeps resolver: the very ResolveRun of `qwr run`, so planned ids are the stored ids
sweeps::ResolvedCell ResolveCell(const std::string& algo, const std::string& preset,
                                 const core::Overrides& overrides, const std::string& env,
                                 uint64_t seed) {
  const harness::ResolvedRun r =
      harness::ResolveRun(CellRunOptions(algo, preset, overrides, env, seed));
  return {r.settings, r.run_id};
}

// the absolute path of the running binary, for the children and the Slurm scripts
std::string SelfPath() {
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw core::RuntimeError("cannot find the qwr binary (/proc/self/exe): " + ec.message());
  return self.string();
}

std::string Absolute(const std::string& path) { return fs::absolute(path).lexically_normal(); }

// run ids of the cells that are done in the database (status done, budget reached); the database
// is only read, and an absent one has nothing done
std::set<std::string> DoneRunIds(const std::string& db_path, const sweeps::Plan& plan) {
  std::set<std::string> done;
  if (!fs::exists(db_path)) return done;
  db::StoreOptions options;
  options.read_only = true;
  db::Store store = db::Store::Open(db_path, options);
  for (const sweeps::Cell& c : plan.cells) {
    const auto run = store.GetRun(c.run_id);
    if (run && run->status == db::RunStatus::kDone && run->env_steps >= c.budget_steps) {
      done.insert(c.run_id);
    }
  }
  return done;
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
  std::vector<std::string> only;  // --only key=v1,v2 (repeatable)
};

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

  if (f.dry_run) {
    // nothing is written: the plan, and which cells the database already holds as done
    if (!filters.empty()) fmt::print("only: {}\n", sweeps::DescribeFilters(filters));
    const std::set<std::string> done = DoneRunIds(f.db, plan);
    fmt::print("{}", sweeps::DescribePlan(
                         plan, [&](const sweeps::Cell& c) { return done.count(c.run_id) > 0; }));
    return 0;
  }

  // the sweep's text is kept with its runs
  {
    db::Store store = db::Store::Open(f.db);
    db::SweepRecord record;
    record.name = plan.name;
    record.file_path = Absolute(f.file);
    record.spec = core::ReadFile(f.file);
    store.UpsertSweep(record);
  }

  if (!f.slurm_dir.empty()) {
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

  const std::set<std::string> done = DoneRunIds(f.db, plan);
  sweeps::RunCommandOptions command;
  command.qwr_binary = SelfPath();
  command.db = Absolute(f.db);
  command.sweep = plan.name;
  if (!f.checkpoint_dir.empty()) command.checkpoint_dir = Absolute(f.checkpoint_dir);

  sweeps::RunnerOptions options;
  options.jobs = jobs;
  options.retries = retries;
  options.log_dir = f.log_dir.empty() ? command.db + ".logs/" + plan.name : f.log_dir;
  options.command = [command](const sweeps::Cell& c) { return sweeps::QwrRunCommand(c, command); };
  options.is_done = [&done](const sweeps::Cell& c) { return done.count(c.run_id) > 0; };
  return sweeps::RunCells(plan.cells, options).ExitCode();
}

// qwr sweep FILE
void AddSweep(CLI::App& app) {
  CLI::App* sub = app.add_subcommand(
      "sweep", "run a sweep file's cells (skipping done ones), or write them as a Slurm array");
  auto f = std::make_shared<SweepFlags>();
  sub->add_option("file", f->file, "sweep file (TOML)")->required();
  sub->add_option("--db", f->db, "SQLite database")->capture_default_str();
  sub->add_option("--jobs,-j", f->jobs, "cells running at the same time")->capture_default_str();
  sub->add_option("--retries", f->retries, "extra attempts for a failed cell")
      ->capture_default_str();
  sub->add_flag("--dry-run", f->dry_run, "print the cells and which are done; run nothing");
  sub->add_option("--only", f->only,
                  "keep the cells with key=value[,value...] (label, algo, preset, env, seed); "
                  "repeat for several keys, e.g. --only label=QWR-LSE,AWR-trax --only env=Hopper")
      ->allow_extra_args(false);
  sub->add_option("--log-dir", f->log_dir, "per-cell logs (default: <db>.logs/<sweep>)");
  sub->add_option("--checkpoint-dir", f->checkpoint_dir,
                  "checkpoint folder of the cells (default: qwr run's)");
  CLI::Option* slurm = sub->add_option("--slurm", f->slurm_dir,
                                       "write a Slurm job array to this folder instead of running");
  sub->add_option("--max-parallel", f->slurm.max_parallel,
                  "array tasks running at once (0: no limit)")
      ->needs(slurm)
      ->capture_default_str();
  sub->add_option("--time", f->slurm.time, "time limit of an array task")
      ->needs(slurm)
      ->capture_default_str();
  sub->add_option("--cpus-per-task", f->slurm.cpus_per_task, "CPUs of an array task")
      ->needs(slurm)
      ->capture_default_str();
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
};

int RunTask(const TaskFlags& f) {
  const sweeps::Plan plan = sweeps::ReadManifest(f.manifest);
  const sweeps::Cell cell = sweeps::ReadManifestCell(f.manifest, f.index);
  harness::RunOptions o =
      CellRunOptions(cell.algo, cell.preset, cell.overrides, cell.env, cell.seed);
  o.db_path = f.db;
  o.budget_steps = cell.budget_steps;
  o.label = cell.label;
  o.sweep = plan.name;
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
  sub->add_option("--index", f->index, "cell index (the array task id)")->required();
  sub->add_option("--db", f->db, "the task's own shard database")->required();
  sub->add_option("--checkpoint-dir", f->checkpoint_dir,
                  "checkpoint folder (default: checkpoints/ beside the manifest)");
  AddCommand(app, sub, [f] { return RunTask(*f); });
}

}  // namespace

void AddSweepCommands(CLI::App& app) {
  AddSweep(app);
  AddTask(app);
}

}  // namespace qwr::app
