#include "harness/app/commands.h"

#include <fmt/format.h>

#include <limits>
#include <map>
#include <memory>

#include "algorithms/registry.h"
#include "core/params.h"
#include "db/store.h"
#include "envs/registry.h"
#include "harness/run.h"

namespace qwr::app {
namespace {

std::map<CLI::App*, std::function<int()>>& Handlers() {
  static std::map<CLI::App*, std::function<int()>> handlers;
  return handlers;
}

// read-only commands never create an empty database by accident
db::Store OpenExisting(const std::string& path) {
  db::StoreOptions options;
  options.create_if_missing = false;
  return db::Store::Open(path, options);
}

// qwr envs
void AddEnvs(CLI::App& app) {
  CLI::App* sub = app.add_subcommand("envs", "list environments: observation, actions, limit");
  AddCommand(app, sub, [] {
    fmt::print("{:<16} {:<8} {:<14} {:<22} {}\n", "name", "suite", "observation", "actions",
               "time limit");
    for (const std::string& name : envs::EnvNames()) {
      const auto env = envs::MakeEnv(name);
      const envs::EnvSpec& spec = env->spec();
      std::string shape;
      for (size_t i = 0; i < spec.obs_shape.size(); ++i) {
        shape += (i ? "x" : "") + std::to_string(spec.obs_shape[i]);
      }
      fmt::print("{:<16} {:<8} {:<14} {:<22} {}\n", name, spec.suite, shape, spec.action.ToString(),
                 spec.time_limit);
    }
    return 0;
  });
}

// qwr algos [NAME]
void AddAlgos(CLI::App& app) {
  CLI::App* sub = app.add_subcommand("algos", "list algorithms, or one's presets and parameters");
  auto name = std::make_shared<std::string>();
  sub->add_option("name", *name, "an algorithm to describe");
  AddCommand(app, sub, [name] {
    if (name->empty()) {
      for (const std::string& algo : algorithms::AlgoNames()) {
        const auto d = algorithms::DescribeAlgo(algo);
        std::string presets;
        for (const auto& p : d.presets) presets += (presets.empty() ? "" : ", ") + p.name;
        fmt::print("{:<8} {} (presets: {})\n", algo, d.doc, presets);
      }
      return 0;
    }
    const auto d = algorithms::DescribeAlgo(*name);
    fmt::print("{}: {}\n\npresets:\n", d.name, d.doc);
    for (const auto& p : d.presets) {
      fmt::print("  {} (budget {} steps): {}\n", p.name, p.budget_steps, p.doc);
      for (const auto& [k, v] : p.values) fmt::print("      {}={}\n", k, v);
      for (const auto& [env, values] : p.per_env) {
        for (const auto& [k, v] : values) fmt::print("      [{}] {}={}\n", env, k, v);
      }
    }
    fmt::print("\nparameters (name, type, default, range: doc):\n");
    for (const auto& p : d.params) {
      fmt::print("  {:<22} {:<8} {:<12} {}: {}\n", p.name, p.type, p.default_value, p.range, p.doc);
    }
    return 0;
  });
}

// the flags every command that trains takes
void AddRunFlags(CLI::App* sub, harness::RunOptions& o, std::vector<std::string>& sets,
                 int64_t& steps) {
  sub->add_option("--algo", o.algo, "algorithm (see `qwr algos`)")->capture_default_str();
  sub->add_option("--env", o.env, "environment (see `qwr envs`)")->capture_default_str();
  sub->add_option("--preset", o.preset, "named settings (see `qwr algos NAME`)")
      ->capture_default_str();
  sub->add_option("--set", sets, "override a parameter: key=value (repeatable)");
  sub->add_option("--seed", o.seed, "run seed")->capture_default_str();
  sub->add_option("--db", o.db_path, "SQLite database")->capture_default_str();
  sub->add_option("--steps", steps, "training budget in env steps (default: the preset's)");
  sub->add_option("--checkpoint-dir", o.checkpoint_dir,
                  "checkpoint folder (default: <db>.checkpoints)");
  sub->add_option("--label", o.label, "display label for reports (default: algo-preset)");
  sub->add_option("--sweep", o.sweep, "the sweep this run belongs to");
  sub->add_option("--eval-episodes", o.eval_episodes, "evaluation episodes per iteration")
      ->capture_default_str();
  sub->add_flag("--quiet", o.quiet, "no progress output");
  sub->add_option("--threads", o.threads,
                  "threads of the matrix products of this run (a run resumes only with its "
                  "own count; sweeps run one thread per cell)")
      ->capture_default_str()
      ->check(CLI::Range(1, 256));
}

harness::RunOptions Finish(harness::RunOptions o, const std::vector<std::string>& sets,
                           int64_t steps) {
  for (const std::string& s : sets) o.overrides.push_back(core::ParseAssignment(s));
  if (steps != std::numeric_limits<int64_t>::min()) o.budget_steps = steps;
  return o;
}

// qwr run
void AddRun(CLI::App& app) {
  CLI::App* sub = app.add_subcommand(
      "run", "train one run (resumes it if interrupted; extends it if --steps is larger)");
  auto o = std::make_shared<harness::RunOptions>();
  auto sets = std::make_shared<std::vector<std::string>>();
  auto steps = std::make_shared<int64_t>(std::numeric_limits<int64_t>::min());
  AddRunFlags(sub, *o, *sets, *steps);
  auto resume = std::make_shared<bool>(false);
  sub->add_flag("--resume", *resume,
                "continue from the checkpoint (the default whenever one exists)");
  AddCommand(app, sub, [=] { return harness::TrainRun(Finish(*o, *sets, *steps)); });
}

// qwr eval RUN
void AddEval(CLI::App& app) {
  CLI::App* sub = app.add_subcommand("eval", "re-evaluate a run's latest checkpoint");
  auto run = std::make_shared<std::string>();
  auto db = std::make_shared<std::string>("results.sqlite");
  auto episodes = std::make_shared<int>(10);
  sub->add_option("run", *run, "run id")->required();
  sub->add_option("--db", *db, "SQLite database")->capture_default_str();
  sub->add_option("--episodes", *episodes, "evaluation episodes")->capture_default_str();
  AddCommand(app, sub, [=] {
    harness::EvaluateRun(*db, *run, *episodes);
    return 0;
  });
}

// qwr db ls | show RUN | export --csv DIR | merge SHARD... --into DB
void AddDb(CLI::App& app) {
  CLI::App* group = app.add_subcommand("db", "inspect, export and merge databases");
  group->require_subcommand(1);
  auto db = std::make_shared<std::string>("results.sqlite");
  group->add_option("--db", *db, "SQLite database")->capture_default_str();

  CLI::App* ls = group->add_subcommand("ls", "list runs");
  AddCommand(app, ls, [=] {
    db::Store store = OpenExisting(*db);
    fmt::print("{:<16} {:<12} {:<16} {:<6} {:<11} {:>9} {:>11}  {}\n", "run", "label", "env",
               "seed", "status", "steps", "last eval", "message");
    for (const auto& r : store.Runs()) {
      const auto evals = store.Evals(r.run_id);
      const std::string last =
          evals.empty() ? "-" : fmt::format("{:.1f}", evals.back().mean_return);
      fmt::print("{:<16} {:<12} {:<16} {:<6} {:<11} {:>9} {:>11}  {}\n", r.run_id, r.label, r.env,
                 r.seed, db::StatusName(r.status), r.env_steps, last, r.message);
    }
    return 0;
  });

  CLI::App* show = group->add_subcommand("show", "one run: settings, provenance, evaluations");
  auto run = std::make_shared<std::string>();
  show->add_option("run", *run, "run id")->required();
  AddCommand(app, show, [=] {
    db::Store store = OpenExisting(*db);
    const auto r = store.GetRun(*run);
    if (!r) throw core::UsageError("no run '" + *run + "' in " + *db);
    fmt::print("run {}\n  algo {} preset {} label {} env {} ({}) seed {}\n", r->run_id, r->algo,
               r->preset, r->label, r->env, r->suite, r->seed);
    fmt::print("  status {} {}\n  env steps {} of {}, iterations {}\n", db::StatusName(r->status),
               r->message, r->env_steps, r->budget_steps, r->iterations);
    fmt::print("  wall {:.1f} s, cpu {:.1f} s, checkpoint {}\n", r->wall_seconds, r->cpu_seconds,
               r->checkpoint_path.empty() ? "-" : r->checkpoint_path);
    fmt::print(
        "settings:\n{}provenance:\n{}evaluations (env steps, mean, std, episodes, wall s):\n",
        r->settings, r->provenance);
    for (const auto& e : store.Evals(r->run_id)) {
      fmt::print("  {:>9} {:>10.2f} {:>9.2f} {:>4} {:>9.1f}\n", e.env_steps, e.mean_return,
                 e.std_return, e.episodes, e.wall_seconds);
    }
    return 0;
  });

  CLI::App* exp = group->add_subcommand("export", "write one CSV per table");
  auto dir = std::make_shared<std::string>();
  exp->add_option("--csv", *dir, "output folder")->required();
  AddCommand(app, exp, [=] {
    OpenExisting(*db).ExportCsv(*dir);
    fmt::print("wrote the tables of {} as CSV files to {}\n", *db, *dir);
    return 0;
  });

  CLI::App* merge = group->add_subcommand("merge", "fold shard databases into one (idempotent)");
  auto shards = std::make_shared<std::vector<std::string>>();
  auto into = std::make_shared<std::string>();
  merge->add_option("shards", *shards, "shard databases")->required();
  merge->add_option("--into", *into, "target database")->required();
  AddCommand(app, merge, [=] {
    db::Store::Open(*into).Merge(*shards);
    fmt::print("merged {} shard(s) into {}\n", shards->size(), *into);
    return 0;
  });
}

}  // namespace

void AddCommand(CLI::App& app, CLI::App* sub, std::function<int()> run) {
  Handlers()[sub] = std::move(run);
}

int RunSelected(CLI::App& app) {
  for (CLI::App* sub : app.get_subcommands()) {
    // nested groups (`qwr db ls`) select their own leaf
    for (CLI::App* leaf : sub->get_subcommands()) {
      if (auto it = Handlers().find(leaf); it != Handlers().end()) return it->second();
    }
    if (auto it = Handlers().find(sub); it != Handlers().end()) return it->second();
  }
  return 0;
}

void RegisterCommands(CLI::App& app) {
  // one line per command family; the order is the order `qwr --help` prints
  AddEnvs(app);
  AddAlgos(app);
  AddRun(app);
  AddEval(app);
  AddSweepCommands(app);
  AddDb(app);
  AddReportCommands(app);
}

}  // namespace qwr::app
