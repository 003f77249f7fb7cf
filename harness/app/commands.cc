#include "harness/app/commands.h"

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>

#include "algorithms/registry.h"
#include "core/error.h"
#include "core/interrupt.h"
#include "core/params.h"
#include "core/strings.h"
#include "db/store.h"
#include "envs/registry.h"
#include "harness/run.h"
#include "harness/verify.h"

namespace qwr::app {
namespace {

std::map<CLI::App*, std::function<int()>>& Handlers() {
  static std::map<CLI::App*, std::function<int()>> handlers;
  return handlers;
}

// read-only commands open the file read-only: they never create, migrate or switch a database
// to WAL, and refuse a file without the qwr schema
db::Store OpenExisting(const std::string& path) {
  db::StoreOptions options;
  options.read_only = true;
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

// the text of the numeric flags of a command that trains, checked in Finish()
struct RunFlagText {
  std::vector<std::string> sets;
  std::string seed = "0";
  std::string steps;  // empty: the preset's budget
  std::string eval_episodes = "10";
  std::string stale_lease_seconds = "120";
  std::string stop_at;  // empty: no deadline
};

// the flags every command that trains takes
void AddRunFlags(CLI::App* sub, harness::RunOptions& o, RunFlagText& t) {
  sub->add_option("--algo", o.algo, "algorithm (see `qwr algos`)")->capture_default_str();
  sub->add_option("--env", o.env, "environment (see `qwr envs`)")->capture_default_str();
  sub->add_option("--preset", o.preset, "named settings (see `qwr algos NAME`)")
      ->capture_default_str();
  sub->add_option("--set", t.sets, "override a parameter: key=value (repeatable)");
  sub->add_option("--seed", t.seed, "run seed, 0 to 2^63-1")->capture_default_str();
  sub->add_option("--db", o.db_path, "SQLite database")->capture_default_str();
  sub->add_option("--steps", t.steps, "training budget in env steps (default: the preset's)");
  sub->add_option("--checkpoint-dir", o.checkpoint_dir,
                  "checkpoint folder (default: where the run's checkpoint is, else "
                  "<db>.checkpoints)");
  sub->add_option("--label", o.label, "display label for reports (default: algo-preset)");
  sub->add_option("--sweep", o.sweep, "the sweep this run belongs to");
  sub->add_option("--eval-episodes", t.eval_episodes, "evaluation episodes per iteration (>= 1)")
      ->capture_default_str();
  sub->add_option("--stale-lease-seconds", t.stale_lease_seconds,
                  "take the run over from a trainer whose heartbeat is older than this")
      ->capture_default_str();
  sub->add_flag("--restart", o.restart,
                "train from scratch; stored results stay until the new attempt catches up, then "
                "are replaced at once");
  sub->add_flag("--rerun-stale", o.rerun_stale,
                "when the stored results are stale (other results versions of the run's core, "
                "algorithm or env suite), move them to the archive tables and train the run "
                "again (without it such a run is refused)");
  sub->add_flag("--quiet", o.quiet, "no progress output");
  sub->add_option("--stop-at", t.stop_at,
                  "deadline in unix seconds: stop at the iteration boundary before an iteration "
                  "predicted to end after it (exit 75, resumable); `qwr sweep --deadline` sets it");
  sub->add_option("--threads", o.threads,
                  "threads of the matrix products of this run (a run resumes only with its "
                  "own count; sweeps run one thread per cell)")
      ->capture_default_str()
      ->check(CLI::Range(1, 256));
}

harness::RunOptions Finish(harness::RunOptions o, const RunFlagText& t) {
  for (const std::string& s : t.sets) o.overrides.push_back(core::ParseAssignment(s));
  o.seed = ParseSeedFlag("--seed", t.seed);
  if (!t.steps.empty()) {
    o.budget_steps =
        ParseIntFlag("--steps", t.steps, /*lo=*/1, std::numeric_limits<int64_t>::max());
  }
  o.eval_episodes =
      static_cast<int>(ParseIntFlag("--eval-episodes", t.eval_episodes, /*lo=*/1, /*hi=*/1000000));
  o.stale_lease_seconds = ParseSecondsFlag("--stale-lease-seconds", t.stale_lease_seconds);
  if (!t.stop_at.empty()) o.stop_at = ParseSecondsFlag("--stop-at", t.stop_at);
  if (o.db_path.empty()) throw core::UsageError("--db must name a database file, got ''");
  return o;
}

// qwr run
void AddRun(CLI::App& app) {
  CLI::App* sub = app.add_subcommand(
      "run", "train one run (resumes it if interrupted; extends it if --steps is larger)");
  auto o = std::make_shared<harness::RunOptions>();
  auto t = std::make_shared<RunFlagText>();
  AddRunFlags(sub, *o, *t);
  auto resume = std::make_shared<bool>(false);
  sub->add_flag("--resume", *resume,
                "continue from the checkpoint (the default whenever one exists)");
  AddCommand(app, sub, [=] { return harness::TrainRun(Finish(*o, *t)); });
}

// qwr eval RUN
void AddEval(CLI::App& app) {
  CLI::App* sub = app.add_subcommand("eval", "re-evaluate a run's latest checkpoint");
  auto run = std::make_shared<std::string>();
  auto db = std::make_shared<std::string>("results.sqlite");
  auto episodes = std::make_shared<std::string>("10");
  sub->add_option("run", *run, "run id")->required();
  sub->add_option("--db", *db, "SQLite database")->capture_default_str();
  sub->add_option("--episodes", *episodes, "evaluation episodes (>= 1)")->capture_default_str();
  AddCommand(app, sub, [=] {
    harness::EvaluateRun(
        *db, *run,
        static_cast<int>(ParseIntFlag("--episodes", *episodes, /*lo=*/1, /*hi=*/1000000)));
    return 0;
  });
}

// qwr verify RUN [--iterations K | all]
void AddVerify(CLI::App& app) {
  CLI::App* sub = app.add_subcommand(
      "verify",
      "retrain a stored run's first iterations from scratch and compare them bit for bit "
      "(exit 0 equal, 1 a difference, 2 not comparable)");
  auto run = std::make_shared<std::string>();
  auto db = std::make_shared<std::string>("results.sqlite");
  auto iterations = std::make_shared<std::string>("3");
  auto quiet = std::make_shared<bool>(false);
  sub->add_option("run", *run, "run id, or a unique prefix of one")->required();
  sub->add_option("--db", *db, "SQLite database (opened read-only)")->capture_default_str();
  sub->add_option("--iterations", *iterations, "iterations to retrain: a number, or 'all'")
      ->capture_default_str();
  sub->add_flag("--quiet", *quiet, "no line per iteration");
  AddCommand(app, sub, [=] {
    harness::VerifyOptions o;
    o.db_path = *db;
    o.run = *run;
    o.quiet = *quiet;
    if (*iterations != "all") {
      o.iterations = ParseIntFlag("--iterations", *iterations, /*lo=*/1, /*hi=*/100000000);
    }
    const harness::VerifyResult r = harness::VerifyRun(o);
    std::printf("%s\n", harness::DescribeVerify(r).c_str());
    return r.ok() ? 0 : 1;
  });
}

// qwr db ls | show RUN | export --csv DIR | merge SHARD... --into DB
void AddDb(CLI::App& app) {
  CLI::App* group = app.add_subcommand("db", "inspect, export and merge databases");
  group->require_subcommand(1);
  auto db = std::make_shared<std::string>("results.sqlite");
  group->add_option("--db", *db, "SQLite database")->capture_default_str();

  // `qwr db --db X ls` and `qwr db ls --db X` both work
  auto db_flag = [db](CLI::App* sub) {
    sub->add_option("--db", *db, "SQLite database")->capture_default_str();
  };

  CLI::App* ls = group->add_subcommand("ls", "list runs");
  db_flag(ls);
  AddCommand(app, ls, [=] {
    db::Store store = OpenExisting(*db);
    fmt::print("{:<16} {:<12} {:<16} {:<6} {:<11} {:>9} {:>11}  {}\n", "run", "label", "env",
               "seed", "status", "steps", "last eval", "message");
    for (const auto& r : store.Runs()) {
      const auto evals = store.Evals(r.run_id);
      const std::string last =
          evals.empty() ? "-" : fmt::format("{:.1f}", evals.back().mean_return);
      fmt::print("{:<16} {:<12} {:<16} {:<6} {:<11} {:>9} {:>11}  {}\n", r.run_id,
                 core::TerminalSafe(r.label), core::TerminalSafe(r.env), r.seed,
                 db::StatusName(r.status), r.env_steps, last, core::TerminalSafe(r.message));
    }
    return 0;
  });

  CLI::App* show = group->add_subcommand("show", "one run: settings, provenance, evaluations");
  auto run = std::make_shared<std::string>();
  show->add_option("run", *run, "run id")->required();
  db_flag(show);
  AddCommand(app, show, [=] {
    db::Store store = OpenExisting(*db);
    const auto r = store.GetRun(*run);
    if (!r) throw core::UsageError("no run '" + *run + "' in " + *db);
    using core::TerminalSafe;
    fmt::print("run {}\n  algo {} preset {} label {} env {} ({}) seed {}\n",
               TerminalSafe(r->run_id), TerminalSafe(r->algo), TerminalSafe(r->preset),
               TerminalSafe(r->label), TerminalSafe(r->env), TerminalSafe(r->suite), r->seed);
    fmt::print("  status {} {}\n  env steps {} of {}, iterations {}\n", db::StatusName(r->status),
               TerminalSafe(r->message), r->env_steps, r->budget_steps, r->iterations);
    fmt::print("  wall {:.1f} s, cpu {:.1f} s, checkpoint {}\n", r->wall_seconds, r->cpu_seconds,
               r->checkpoint_path.empty() ? "-" : TerminalSafe(r->checkpoint_path));
    // settings and provenance are key=value lines: keep the line ends, escape the rest
    auto lines = [](const std::string& text) {
      std::string out;
      size_t at = 0;
      while (at < text.size()) {
        const size_t end = std::min(text.find('\n', at), text.size());
        out += TerminalSafe(std::string_view(text).substr(at, end - at)) + "\n";
        at = end + 1;
      }
      return out;
    };
    fmt::print(
        "settings:\n{}provenance:\n{}evaluations (env steps, mean, std, episodes, wall s):\n",
        lines(r->settings), lines(r->provenance));
    for (const auto& e : store.Evals(r->run_id)) {
      fmt::print("  {:>9} {:>10.2f} {:>9.2f} {:>4} {:>9.1f}\n", e.env_steps, e.mean_return,
                 e.std_return, e.episodes, e.wall_seconds);
    }
    return 0;
  });

  CLI::App* exp = group->add_subcommand("export", "write one CSV per table");
  auto dir = std::make_shared<std::string>();
  exp->add_option("--csv", *dir, "output folder")->required();
  db_flag(exp);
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
    if (into->empty()) throw core::UsageError("--into must name a database file, got ''");
    // a self-merge is refused before the target is opened (and locked)
    for (const std::string& shard : *shards) {
      std::error_code ec;
      if (shard == *into || std::filesystem::equivalent(shard, *into, ec)) {
        throw core::UsageError(fmt::format(
            "cannot merge {} into itself: a shard must be another database than --into", shard));
      }
    }
    db::Store::Open(*into).Merge(*shards);
    fmt::print("merged {} shard(s) into {}\n", shards->size(), *into);
    return 0;
  });
}

}  // namespace

void AddCommand(CLI::App& app, CLI::App* sub, std::function<int()> run) {
  Handlers()[sub] = std::move(run);
}

int64_t ParseIntFlag(std::string_view flag, const std::string& text, int64_t lo, int64_t hi) {
  int64_t v = 0;
  const char* begin = text.data();
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(begin, end, v);
  if (text.empty() || ec == std::errc::invalid_argument || (ec == std::errc() && ptr != end)) {
    throw core::UsageError(
        fmt::format("{} expects an integer in [{}, {}], got '{}'", flag, lo, hi, text));
  }
  if (ec == std::errc::result_out_of_range || v < lo || v > hi) {
    throw core::UsageError(fmt::format("{} {} is out of range [{}, {}]", flag, text, lo, hi));
  }
  return v;
}

uint64_t ParseSeedFlag(std::string_view flag, const std::string& text) {
  return static_cast<uint64_t>(
      ParseIntFlag(flag, text, /*lo=*/0, std::numeric_limits<int64_t>::max()));
}

double ParseSecondsFlag(std::string_view flag, const std::string& text) {
  double v = 0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || ec != std::errc() || ptr != text.data() + text.size() || !std::isfinite(v) ||
      v <= 0) {
    throw core::UsageError(
        fmt::format("{} expects a positive number of seconds, got '{}'", flag, text));
  }
  return v;
}

int RunSelected(CLI::App& app) {
  for (CLI::App* sub : app.get_subcommands()) {
    // commands that train poll for a stop (and the sweep runner takes signals itself); every
    // other command gets the default actions back, so that Ctrl-C ends it at once
    const std::string name = sub->get_name();
    if (name != "run" && name != "task" && name != "sweep") core::RestoreDefaultStopHandlers();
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
  AddVerify(app);
  AddSweepCommands(app);
  AddDb(app);
  AddReportCommands(app);
}

}  // namespace qwr::app
