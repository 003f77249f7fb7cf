// qwr db ls | show RUN | export --csv DIR | --long FILE | merge SHARD... --into DB: the commands
// that inspect, export and merge databases.
#include <fmt/format.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>
#include <tuple>
#include <vector>

#include "app/commands.h"
#include "core/error.h"
#include "core/json.h"
#include "core/serialize.h"
#include "core/strings.h"
#include "db/store.h"
#include "envs/registry.h"
#include "harness/run.h"

namespace qwr::app {
namespace {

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

// the flags of `qwr db ls`
struct ListFlags {
  std::string env, label, status, sweep;
  bool json = false;
};

// --status as a status; UsageError naming the valid ones
db::RunStatus StatusNamed(const std::string& name) {
  std::vector<std::string> names;
  for (const db::RunStatus st :
       {db::RunStatus::kPending, db::RunStatus::kRunning, db::RunStatus::kDone,
        db::RunStatus::kFailed, db::RunStatus::kDiverged, db::RunStatus::kInterrupted}) {
    names.emplace_back(db::StatusName(st));
    if (names.back() == name) return st;
  }
  core::ThrowUnknown("status", name, names);
}

// the labels the sweep gives its members, by run id; UsageError for a sweep the database does
// not hold
std::map<std::string, std::string> SweepLabels(db::Store& store, const std::string& db,
                                               const std::string& sweep) {
  std::vector<std::string> sweeps;
  for (const db::SweepRecord& sw : store.Sweeps()) sweeps.push_back(sw.name);
  for (const db::SweepMember& m : store.SweepMembers()) {
    if (!std::ranges::count(sweeps, m.sweep)) sweeps.push_back(m.sweep);
  }
  if (sweeps.empty()) {
    throw core::UsageError(fmt::format("unknown sweep '{}': {} holds no sweep", sweep, db));
  }
  if (!std::ranges::count(sweeps, sweep)) core::ThrowUnknown("sweep", sweep, sweeps);
  std::map<std::string, std::string> labels;
  for (const db::SweepMember& m : store.SweepMembers(sweep)) labels[m.run_id] = m.label;
  return labels;
}

// the runs `qwr db ls` lists (a sweep's members under its labels), sorted by label, env, seed
std::vector<db::RunRecord> SelectRuns(db::Store& store, const std::string& db, const ListFlags& f) {
  db::RunFilter filter;
  if (!f.status.empty()) filter.status = StatusNamed(f.status);
  if (!f.env.empty() && !std::ranges::count(envs::EnvNames(), f.env)) {
    core::ThrowUnknown("environment", f.env, envs::EnvNames());
  }
  std::map<std::string, std::string> sweep_labels;
  if (!f.sweep.empty()) {
    sweep_labels = SweepLabels(store, db, f.sweep);
    filter.sweep = f.sweep;
  }
  std::vector<db::RunRecord> runs = store.ListRuns(filter);
  for (db::RunRecord& r : runs) {
    if (auto it = sweep_labels.find(r.run_id); it != sweep_labels.end()) r.label = it->second;
  }
  if (!f.label.empty()) {
    std::vector<std::string> labels;
    for (const db::RunRecord& r : runs) {
      if (!std::ranges::count(labels, r.label)) labels.push_back(r.label);
    }
    if (!std::ranges::count(labels, f.label)) core::ThrowUnknown("label", f.label, labels);
    std::erase_if(runs, [&](const db::RunRecord& r) { return r.label != f.label; });
  }
  if (!f.env.empty()) {
    std::erase_if(runs, [&](const db::RunRecord& r) { return r.env != f.env; });
  }
  std::ranges::sort(runs, [](const db::RunRecord& a, const db::RunRecord& b) {
    return std::tie(a.label, a.env, a.seed, a.run_id) < std::tie(b.label, b.env, b.seed, b.run_id);
  });
  return runs;
}

int ListRuns(const std::string& db, const ListFlags& f) {
  db::Store store = OpenExisting(db);
  const std::vector<db::RunRecord> runs = SelectRuns(store, db, f);
  if (f.json) {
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
  fmt::print("{:<16} {:<{}} {:<{}} {:<6} {:<11} {:>9} {:>11}  {}\n", "run", "label", label_w, "env",
             env_w, "seed", "status", "steps", "last eval", "message");
  for (const db::RunRecord& r : runs) {
    const auto evals = store.Evals(r.run_id);
    const std::string last = evals.empty() ? "-" : fmt::format("{:.1f}", evals.back().mean_return);
    fmt::print("{:<16} {:<{}} {:<{}} {:<6} {:<11} {:>9} {:>11}  {}\n", r.run_id,
               core::TerminalSafe(r.label), label_w, core::TerminalSafe(r.env), env_w, r.seed,
               db::StatusName(r.status), r.env_steps, last, core::TerminalSafe(r.message));
  }
  return 0;
}

// `qwr db show RUN --json`: settings and provenance as objects, the evaluations as an array
void PrintRunJson(const db::RunRecord& r, const std::vector<db::EvalRecord>& evals) {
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
  fmt::print("{}\n", RunJson(r, evals)
                         .Raw("settings", LinesJson(r.settings))
                         .Raw("provenance", LinesJson(r.provenance))
                         .Raw("evals", core::JsonArray(items))
                         .Text());
}

// settings and provenance are key=value lines: keep the line ends, escape the rest
std::string SafeLines(const std::string& text) {
  std::string out;
  size_t at = 0;
  while (at < text.size()) {
    const size_t end = std::min(text.find('\n', at), text.size());
    out += core::TerminalSafe(std::string_view(text).substr(at, end - at)) + "\n";
    at = end + 1;
  }
  return out;
}

// `qwr db show RUN`
void PrintRunText(const db::RunRecord& r, const std::vector<db::EvalRecord>& evals) {
  using core::TerminalSafe;
  fmt::print("run {}\n  algo {} preset {} label {} env {} ({}) seed {}\n", TerminalSafe(r.run_id),
             TerminalSafe(r.algo), TerminalSafe(r.preset), TerminalSafe(r.label),
             TerminalSafe(r.env), TerminalSafe(r.suite), r.seed);
  fmt::print("  status {} {}\n  env steps {} of {}, iterations {}\n", db::StatusName(r.status),
             TerminalSafe(r.message), r.env_steps, r.budget_steps, r.iterations);
  fmt::print("  wall {:.1f} s, cpu {:.1f} s, checkpoint {}\n", r.wall_seconds, r.cpu_seconds,
             r.checkpoint_path.empty() ? "-" : TerminalSafe(r.checkpoint_path));
  fmt::print("settings:\n{}provenance:\n{}evaluations (env steps, mean, std, episodes, wall s):\n",
             SafeLines(r.settings), SafeLines(r.provenance));
  for (const auto& e : evals) {
    fmt::print("  {:>9} {:>10.2f} {:>9.2f} {:>4} {:>9.1f}\n", e.env_steps, e.mean_return,
               e.std_return, e.episodes, e.wall_seconds);
  }
}

int ShowRun(const std::string& db, const std::string& run, bool json) {
  db::Store store = OpenExisting(db);
  const auto r = store.GetRun(store.FindRunId(run));
  const std::vector<db::EvalRecord> evals = store.Evals(r->run_id);
  if (json) {
    PrintRunJson(*r, evals);
  } else {
    PrintRunText(*r, evals);
  }
  return 0;
}

int Export(const std::string& db, const std::string& dir, const std::string& long_file) {
  if (dir.empty() && long_file.empty()) {
    throw core::UsageError("db export needs --csv DIR (one file per table) or --long FILE");
  }
  db::Store store = OpenExisting(db);
  if (!long_file.empty()) {
    const std::string text = store.LongCsv();
    if (long_file == "-") {
      std::fwrite(text.data(), 1, text.size(), stdout);
      return 0;
    }
    core::WriteFileAtomic(long_file, text);
    fmt::print("wrote every number of {} as one long CSV to {}\n", db, long_file);
    return 0;
  }
  store.ExportCsv(dir);
  fmt::print("wrote the tables of {} as CSV files to {}\n", db, dir);
  return 0;
}

int Merge(const std::vector<std::string>& shards, const std::string& into) {
  if (into.empty()) throw core::UsageError("--into must name a database file, got ''");
  // a self-merge is refused before the target is opened (and locked)
  for (const std::string& shard : shards) {
    std::error_code ec;
    if (shard == into || std::filesystem::equivalent(shard, into, ec)) {
      throw core::UsageError(fmt::format(
          "cannot merge {} into itself: a shard must be another database than --into", shard));
    }
  }
  harness::OpenToWrite(into).Merge(shards);
  fmt::print("merged {} shard(s) into {}\n", shards.size(), into);
  return 0;
}

}  // namespace

void AddDbCommands(CLI::App& app) {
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
  auto list = std::make_shared<ListFlags>();
  ls->add_option("--env", list->env, "only the runs on this environment");
  ls->add_option("--label", list->label, "only the runs with this label");
  ls->add_option("--status", list->status,
                 "only the runs in this status: pending, running, done, failed, diverged, "
                 "interrupted");
  ls->add_option("--sweep", list->sweep, "only the members of this sweep, under its labels");
  ls->add_flag("--json", list->json, "print the runs as one JSON array");
  AddCommand(app, ls, [=] { return ListRuns(*db, *list); });

  CLI::App* show = group->add_subcommand("show", "one run: settings, provenance, evaluations");
  auto run = std::make_shared<std::string>();
  auto show_json = std::make_shared<bool>(false);
  show->add_option("run", *run, "run id, or a unique prefix of one")->required();
  show->add_flag("--json", *show_json,
                 "print the run as one JSON object (settings and provenance as objects, the "
                 "evaluations as an array)");
  db_flag(show);
  AddCommand(app, show, [=] { return ShowRun(*db, *run, *show_json); });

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
  AddCommand(app, exp, [=] { return Export(*db, *dir, *long_file); });

  CLI::App* merge = group->add_subcommand("merge", "fold shard databases into one (idempotent)");
  auto shards = std::make_shared<std::vector<std::string>>();
  auto into = std::make_shared<std::string>();
  merge->add_option("shards", *shards, "shard databases")->required();
  merge->add_option("--into", *into, "target database")->required();
  AddCommand(app, merge, [=] { return Merge(*shards, *into); });
}

}  // namespace qwr::app
