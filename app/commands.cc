#include "app/commands.h"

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

// "11" or "4x10x10"
std::string ShapeText(const std::vector<int>& shape) {
  std::string out;
  for (size_t i = 0; i < shape.size(); ++i) out += (i ? "x" : "") + std::to_string(shape[i]);
  return out;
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
      // built, not only looked up: describing one proves its model and data files are found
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
      const envs::EnvSpec spec = envs::EnvInfo(env_name);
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

}  // namespace

db::Store OpenExisting(const std::string& path) {
  db::StoreOptions options;
  options.read_only = true;
  return db::Store::Open(path, options);
}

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
  AddDbCommands(app);
  AddReportCommands(app);
  AddVideoCommands(app);
}

}  // namespace qwr::app
