#include "harness/app/commands.h"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>

#include "algorithms/registry.h"
#include "core/count.h"
#include "core/error.h"
#include "core/interrupt.h"
#include "core/json.h"
#include "core/params.h"
#include "core/serialize.h"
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

// "11" or "4x10x10"
std::string ShapeText(const std::vector<int>& shape) {
  std::string out;
  for (size_t i = 0; i < shape.size(); ++i) out += (i ? "x" : "") + std::to_string(shape[i]);
  return out;
}

// a run as a JSON object: what it is, where it stands, its last evaluation
core::JsonObject RunJson(const db::RunRecord& r, const std::vector<db::EvalRecord>& evals) {
  core::JsonObject o;
  o.Str("run_id", r.run_id)
      .Str("algo", r.algo)
      .Str("preset", r.preset)
      .Str("label", r.label)
      .Str("env", r.env)
      .Str("suite", r.suite)
      .UInt("seed", r.seed)
      .Str("status", db::StatusName(r.status))
      .Str("message", r.message)
      .Int("env_steps", r.env_steps)
      .Int("budget_steps", r.budget_steps)
      .Int("iterations", r.iterations);
  if (evals.empty()) {
    o.Null("last_eval").Null("last_eval_env_steps");
  } else {
    o.Num("last_eval", evals.back().mean_return).Int("last_eval_env_steps", evals.back().env_steps);
  }
  o.Num("wall_seconds", r.wall_seconds).Num("cpu_seconds", r.cpu_seconds);
  if (r.checkpoint_path.empty()) {
    o.Null("checkpoint");
  } else {
    o.Str("checkpoint", r.checkpoint_path);
  }
  return o;
}

// key=value lines as a JSON object of strings (a line without '=' is kept whole, as its key)
std::string LinesJson(const std::string& text) {
  core::JsonObject o;
  size_t at = 0;
  while (at < text.size()) {
    const size_t end = std::min(text.find('\n', at), text.size());
    const std::string_view line = std::string_view(text).substr(at, end - at);
    const size_t eq = line.find('=');
    if (!line.empty()) {
      o.Str(line.substr(0, eq), eq == std::string_view::npos ? "" : line.substr(eq + 1));
    }
    at = end + 1;
  }
  return o.Text();
}

// qwr envs [NAME]
void AddEnvs(CLI::App& app) {
  CLI::App* sub = app.add_subcommand(
      "envs", "list environments (observation, actions, time limit), or describe one");
  auto name = std::make_shared<std::string>();
  sub->add_option("name", *name, "an environment to describe");
  AddCommand(app, sub, [name] {
    if (!name->empty()) {
      // unknown names are refused with the nearest valid one
      const auto env = envs::MakeEnv(*name);
      const envs::EnvSpec& spec = env->spec();
      fmt::print("{} (suite {})\n  observation {}\n  actions {}\n  time limit {} steps\n",
                 spec.name, spec.suite, ShapeText(spec.obs_shape), spec.action.ToString(),
                 spec.time_limit);
      const std::vector<core::ParamInfo> options = envs::DescribeEnvOptions(*name);
      if (options.empty()) {
        fmt::print("\noptions: none\n");
        return 0;
      }
      // the options `--env-set` and a sweep entry's env_overrides take
      fmt::print("\noptions (--env-set key=value; name, type, default, range: doc):\n");
      for (const auto& p : options) {
        fmt::print("  {:<18} {:<7} {:<8} {}: {}\n", p.name, p.type, p.default_value, p.range,
                   p.doc);
      }
      return 0;
    }
    fmt::print("{:<16} {:<8} {:<14} {:<22} {}\n", "name", "suite", "observation", "actions",
               "time limit");
    for (const std::string& env_name : envs::EnvNames()) {
      const auto env = envs::MakeEnv(env_name);
      const envs::EnvSpec& spec = env->spec();
      fmt::print("{:<16} {:<8} {:<14} {:<22} {}\n", env_name, spec.suite, ShapeText(spec.obs_shape),
                 spec.action.ToString(), spec.time_limit);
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
  std::vector<std::string> env_sets;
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
  sub->add_option("--set", t.sets, "override a parameter: key=value (repeatable)")
      ->type_name("KEY=VALUE");
  sub->add_option("--env-set", t.env_sets,
                  "set an environment option: key=value (repeatable; see `qwr envs NAME`); one "
                  "at its default leaves the run id unchanged")
      ->type_name("KEY=VALUE");
  sub->add_option("--seed", t.seed, "run seed, 0 to 2^63-1")
      ->capture_default_str()
      ->type_name("INT");
  sub->add_option("--db", o.db_path, "SQLite database")->capture_default_str();
  sub->add_option("--steps", t.steps,
                  "training budget in env steps, e.g. 100000, 100_000, 1e5 or 100k (default: the "
                  "preset's)")
      ->type_name("INT");
  sub->add_option("--checkpoint-dir", o.checkpoint_dir,
                  "checkpoint folder (default: where the run's checkpoint is, else "
                  "<db>.checkpoints)");
  sub->add_option("--label", o.label, "display label for reports (default: algo-preset)");
  sub->add_option("--sweep", o.sweep, "the sweep this run belongs to");
  sub->add_option("--eval-episodes", t.eval_episodes, "evaluation episodes per iteration (>= 1)")
      ->capture_default_str()
      ->type_name("INT");
  sub->add_option("--stale-lease-seconds", t.stale_lease_seconds,
                  "take the run over from a trainer whose heartbeat is older than this")
      ->capture_default_str()
      ->type_name("SECONDS");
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
                  "predicted to end after it (exit 75, resumable); `qwr sweep --deadline` sets it")
      ->type_name("UNIX_SECONDS");
  sub->add_option("--threads", o.threads,
                  "threads of the matrix products of this run (a run resumes only with its "
                  "own count; sweeps run one thread per cell)")
      ->capture_default_str()
      ->type_name("INT")
      ->check(CLI::Range(1, 256));
}

harness::RunOptions Finish(harness::RunOptions o, const RunFlagText& t) {
  for (const std::string& s : t.sets) o.overrides.push_back(core::ParseAssignment(s));
  for (const std::string& s : t.env_sets) o.env_overrides.push_back(core::ParseAssignment(s));
  o.seed = ParseSeedFlag("--seed", t.seed);
  if (!t.steps.empty()) {
    o.budget_steps =
        ParseIntFlag("--steps", t.steps, /*lo=*/1, std::numeric_limits<int64_t>::max());
  }
  o.eval_episodes =
      static_cast<int>(ParseIntFlag("--eval-episodes", t.eval_episodes, /*lo=*/1, /*hi=*/1000000));
  o.stale_lease_seconds = ParseSecondsFlag("--stale-lease-seconds", t.stale_lease_seconds);
  if (!t.stop_at.empty()) o.stop_at = ParseSecondsFlag("--stop-at", t.stop_at);
  // the rules of a run's options are harness::CheckRunOptions's, checked here before --json
  // or --dry-run use the database path
  harness::CheckRunOptions(o);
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
  auto dry_run = std::make_shared<bool>(false);
  sub->add_flag("--dry-run", *dry_run,
                "print the start line and the run's state (done, running k/N, partial k/N, "
                "stale, todo); train nothing, write nothing");
  auto json = std::make_shared<bool>(false);
  sub->add_flag("--json", *json,
                "when the run ends, print its final record as one JSON object on stdout (run id, "
                "status, env steps, last evaluation, exit code, ...; the human lines stay on "
                "stderr)");
  AddCommand(app, sub, [=] {
    const harness::RunOptions options = Finish(*o, *t);
    if (*dry_run) {
      std::fputs(harness::DescribeRun(options).c_str(), stdout);
      return 0;
    }
    if (!*json) return harness::TrainRun(options);
    // the record is printed however the run ends; an error still reaches stderr and the exit
    // code through main
    auto record = [&](int code, const std::string& error) {
      core::JsonObject out;
      std::optional<db::RunRecord> run;
      std::vector<db::EvalRecord> evals;
      try {
        const std::string id = harness::ResolveRun(options).run_id;
        if (std::filesystem::exists(options.db_path)) {
          db::Store store = OpenExisting(options.db_path);
          run = store.GetRun(id);
          if (run) evals = store.Evals(id);
        }
        if (!run) out.Str("run_id", id);
      } catch (const std::exception&) {
        // nothing resolvable or stored: the record has the error alone
      }
      if (run) out = RunJson(*run, evals);
      out.Str("database", std::filesystem::absolute(options.db_path).lexically_normal().string())
          .Int("exit_code", code);
      if (!error.empty()) out.Str("error", error);
      std::printf("%s\n", out.Text().c_str());
      std::fflush(stdout);
    };
    int code = 0;
    try {
      code = harness::TrainRun(options);
    } catch (const std::exception& e) {
      record(ExitCodeOf(e), e.what());
      throw;
    }
    record(code, "");
    return code;
  });
}

// qwr eval RUN
void AddEval(CLI::App& app) {
  CLI::App* sub = app.add_subcommand("eval", "re-evaluate a run's latest checkpoint");
  auto run = std::make_shared<std::string>();
  auto db = std::make_shared<std::string>("results.sqlite");
  auto episodes = std::make_shared<std::string>("10");
  auto json = std::make_shared<bool>(false);
  sub->add_option("run", *run, "run id, or a unique prefix of one")->required();
  sub->add_option("--db", *db, "SQLite database")->capture_default_str();
  sub->add_option("--episodes", *episodes, "evaluation episodes (>= 1)")
      ->capture_default_str()
      ->type_name("INT");
  sub->add_flag("--json", *json, "print the evaluation as one JSON object");
  AddCommand(app, sub, [=] {
    const harness::Reevaluation e = harness::EvaluateRun(
        *db, *run,
        static_cast<int>(ParseIntFlag("--episodes", *episodes, /*lo=*/1, /*hi=*/1000000)));
    if (*json) {
      fmt::print("{}\n", core::JsonObject()
                             .Str("run_id", e.run.run_id)
                             .Str("label", e.run.label)
                             .Str("env", e.run.env)
                             .UInt("seed", e.run.seed)
                             .Int("env_steps", e.env_steps)
                             .Num("mean_return", e.mean_return)
                             .Num("std_return", e.std_return)
                             .Int("episodes", e.episodes)
                             .Text());
      return 0;
    }
    fmt::print("{} {} seed {} after {} env steps: mean return {:.3f} ± {:.3f} over {} episodes\n",
               core::TerminalSafe(e.run.label), core::TerminalSafe(e.run.env), e.run.seed,
               e.env_steps, e.mean_return, e.std_return, e.episodes);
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
      ->capture_default_str()
      ->type_name("INT|all");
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

  CLI::App* ls = group->add_subcommand(
      "ls", "list runs, sorted by label, env and seed (the label a sweep gives them with --sweep)");
  db_flag(ls);
  auto ls_env = std::make_shared<std::string>();
  auto ls_label = std::make_shared<std::string>();
  auto ls_status = std::make_shared<std::string>();
  auto ls_sweep = std::make_shared<std::string>();
  auto ls_json = std::make_shared<bool>(false);
  ls->add_option("--env", *ls_env, "only the runs on this environment");
  ls->add_option("--label", *ls_label, "only the runs with this label");
  ls->add_option("--status", *ls_status,
                 "only the runs in this status: pending, running, done, failed, diverged, "
                 "interrupted");
  ls->add_option("--sweep", *ls_sweep, "only the members of this sweep, under its labels");
  ls->add_flag("--json", *ls_json, "print the runs as one JSON array");
  AddCommand(app, ls, [=] {
    db::Store store = OpenExisting(*db);
    db::RunFilter filter;
    if (!ls_status->empty()) {
      std::vector<std::string> names;
      for (const db::RunStatus st :
           {db::RunStatus::kPending, db::RunStatus::kRunning, db::RunStatus::kDone,
            db::RunStatus::kFailed, db::RunStatus::kDiverged, db::RunStatus::kInterrupted}) {
        names.emplace_back(db::StatusName(st));
        if (names.back() == *ls_status) filter.status = st;
      }
      if (!filter.status) core::ThrowUnknown("status", *ls_status, names);
    }
    if (!ls_env->empty() && !std::ranges::count(envs::EnvNames(), *ls_env)) {
      core::ThrowUnknown("environment", *ls_env, envs::EnvNames());
    }
    // a sweep's members carry the sweep's labels
    std::map<std::string, std::string> sweep_labels;
    if (!ls_sweep->empty()) {
      std::vector<std::string> sweeps;
      for (const db::SweepRecord& sw : store.Sweeps()) sweeps.push_back(sw.name);
      for (const db::SweepMember& m : store.SweepMembers()) {
        if (!std::ranges::count(sweeps, m.sweep)) sweeps.push_back(m.sweep);
      }
      if (sweeps.empty()) {
        throw core::UsageError(
            fmt::format("unknown sweep '{}': {} holds no sweep", *ls_sweep, *db));
      }
      if (!std::ranges::count(sweeps, *ls_sweep)) core::ThrowUnknown("sweep", *ls_sweep, sweeps);
      filter.sweep = *ls_sweep;
      for (const db::SweepMember& m : store.SweepMembers(*ls_sweep)) {
        sweep_labels[m.run_id] = m.label;
      }
    }
    std::vector<db::RunRecord> runs = store.ListRuns(filter);
    for (db::RunRecord& r : runs) {
      if (auto it = sweep_labels.find(r.run_id); it != sweep_labels.end()) r.label = it->second;
    }
    if (!ls_label->empty()) {
      std::vector<std::string> labels;
      for (const db::RunRecord& r : runs) {
        if (!std::ranges::count(labels, r.label)) labels.push_back(r.label);
      }
      if (!std::ranges::count(labels, *ls_label)) {
        core::ThrowUnknown("label", *ls_label, labels);
      }
      std::erase_if(runs, [&](const db::RunRecord& r) { return r.label != *ls_label; });
    }
    if (!ls_env->empty()) {
      std::erase_if(runs, [&](const db::RunRecord& r) { return r.env != *ls_env; });
    }
    std::ranges::sort(runs, [](const db::RunRecord& a, const db::RunRecord& b) {
      return std::tie(a.label, a.env, a.seed, a.run_id) <
             std::tie(b.label, b.env, b.seed, b.run_id);
    });
    if (*ls_json) {
      std::vector<std::string> items;
      for (const db::RunRecord& r : runs) items.push_back(RunJson(r, store.Evals(r.run_id)).Text());
      fmt::print("{}\n", core::JsonArray(items));
      return 0;
    }
    // columns as wide as their widest cell
    size_t label_w = 5, env_w = 3;
    for (const db::RunRecord& r : runs) {
      label_w = std::max(label_w, core::TerminalSafe(r.label).size());
      env_w = std::max(env_w, core::TerminalSafe(r.env).size());
    }
    fmt::print("{:<16} {:<{}} {:<{}} {:<6} {:<11} {:>9} {:>11}  {}\n", "run", "label", label_w,
               "env", env_w, "seed", "status", "steps", "last eval", "message");
    for (const db::RunRecord& r : runs) {
      const auto evals = store.Evals(r.run_id);
      const std::string last =
          evals.empty() ? "-" : fmt::format("{:.1f}", evals.back().mean_return);
      fmt::print("{:<16} {:<{}} {:<{}} {:<6} {:<11} {:>9} {:>11}  {}\n", r.run_id,
                 core::TerminalSafe(r.label), label_w, core::TerminalSafe(r.env), env_w, r.seed,
                 db::StatusName(r.status), r.env_steps, last, core::TerminalSafe(r.message));
    }
    return 0;
  });

  CLI::App* show = group->add_subcommand("show", "one run: settings, provenance, evaluations");
  auto run = std::make_shared<std::string>();
  auto show_json = std::make_shared<bool>(false);
  show->add_option("run", *run, "run id, or a unique prefix of one")->required();
  show->add_flag("--json", *show_json,
                 "print the run as one JSON object (settings and provenance as objects, the "
                 "evaluations as an array)");
  db_flag(show);
  AddCommand(app, show, [=] {
    db::Store store = OpenExisting(*db);
    const auto r = store.GetRun(store.FindRunId(*run));
    const std::vector<db::EvalRecord> evals = store.Evals(r->run_id);
    if (*show_json) {
      std::vector<std::string> items;
      for (const auto& e : evals) {
        items.push_back(core::JsonObject()
                            .Int("iteration", e.iteration)
                            .Int("env_steps", e.env_steps)
                            .Num("mean_return", e.mean_return)
                            .Num("std_return", e.std_return)
                            .Int("episodes", e.episodes)
                            .Num("wall_seconds", e.wall_seconds)
                            .Text());
      }
      fmt::print("{}\n", RunJson(*r, evals)
                             .Raw("settings", LinesJson(r->settings))
                             .Raw("provenance", LinesJson(r->provenance))
                             .Raw("evals", core::JsonArray(items))
                             .Text());
      return 0;
    }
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
    for (const auto& e : evals) {
      fmt::print("  {:>9} {:>10.2f} {:>9.2f} {:>4} {:>9.1f}\n", e.env_steps, e.mean_return,
                 e.std_return, e.episodes, e.wall_seconds);
    }
    return 0;
  });

  CLI::App* exp = group->add_subcommand(
      "export", "write one CSV per table (--csv DIR), or every number as one tidy CSV (--long)");
  auto dir = std::make_shared<std::string>();
  auto long_file = std::make_shared<std::string>();
  CLI::Option* csv = exp->add_option("--csv", *dir, "output folder: one CSV file per table");
  exp->add_option("--long", *long_file,
                  "one tidy CSV file (- for stdout): run_id, label, env, seed, env_steps, "
                  "metric, value; the metrics eval_return, eval_return_std, every iteration "
                  "statistic, episode_return and episode_length")
      ->excludes(csv)
      ->type_name("FILE");
  db_flag(exp);
  AddCommand(app, exp, [=] {
    if (dir->empty() && long_file->empty()) {
      throw core::UsageError("db export needs --csv DIR (one file per table) or --long FILE");
    }
    db::Store store = OpenExisting(*db);
    if (!long_file->empty()) {
      const std::string text = store.LongCsv();
      if (*long_file == "-") {
        std::fwrite(text.data(), 1, text.size(), stdout);
        return 0;
      }
      core::WriteFileAtomic(*long_file, text);
      fmt::print("wrote every number of {} as one long CSV to {}\n", *db, *long_file);
      return 0;
    }
    store.ExportCsv(*dir);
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

int ExitCodeOf(const std::exception& e) {
  if (dynamic_cast<const core::BusyError*>(&e) != nullptr) return core::kExitBusy;
  if (dynamic_cast<const core::UsageError*>(&e) != nullptr) return core::kExitUsage;
  return core::kExitRuntime;
}

int64_t ParseIntFlag(std::string_view flag, const std::string& text, int64_t lo, int64_t hi) {
  return core::ParseCount(flag, text, lo, hi);
}

uint64_t ParseSeedFlag(std::string_view flag, const std::string& text) {
  // a seed is a name, not a quantity: digits only
  constexpr int64_t kMax = std::numeric_limits<int64_t>::max();
  int64_t v = 0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || ec == std::errc::invalid_argument ||
      (ec == std::errc() && ptr != text.data() + text.size())) {
    throw core::UsageError(
        fmt::format("{} expects an integer in [0, {}] (digits only), got '{}'", flag, kMax, text));
  }
  if (ec == std::errc::result_out_of_range || v < 0) {
    throw core::UsageError(fmt::format("{} {} is out of range [0, {}]", flag, text, kMax));
  }
  return static_cast<uint64_t>(v);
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
