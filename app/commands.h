// Subcommand registration for the `qwr` binary.
#ifndef QWR_APP_COMMANDS_H_
#define QWR_APP_COMMANDS_H_

#include <CLI/CLI.hpp>
#include <cstdint>
#include <exception>
#include <functional>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "core/json.h"
#include "db/store.h"

namespace qwr::app {

// Adds every subcommand to `app`.
void RegisterCommands(CLI::App& app);

// Runs the subcommand that was parsed; returns the exit code.
int RunSelected(CLI::App& app);

// The exit code of a command that ended with `e`: 73 busy, 2 usage, 1 anything else.
int ExitCodeOf(const std::exception& e);

// Each commands_*.cc adds its subcommands through this: `run` is called when it was selected.
void AddCommand(CLI::App& app, CLI::App* sub, std::function<int()> run);

// The text of an integer flag as a number in [lo, hi], written as digits, 100_000, 1e5 or 100k
// (core::ParseCount): UsageError naming the flag otherwise (never wrapped or saturated: 10^20 is
// not a budget).
int64_t ParseIntFlag(std::string_view flag, const std::string& text, int64_t lo, int64_t hi);

// A seed: digits only, an integer in [0, 2^63 - 1] (what a database and a manifest hold; "-1"
// and "1e3" are not seeds).
uint64_t ParseSeedFlag(std::string_view flag, const std::string& text);

// A positive finite number of seconds.
double ParseSecondsFlag(std::string_view flag, const std::string& text);

// Read-only commands open the file read-only: they never create, migrate or switch a database
// to WAL, and refuse a file without the qwr schema.
db::Store OpenExisting(const std::string& path);

// A run as a JSON object: what it is, where it stands, its last evaluation.
core::JsonObject RunJson(const db::RunRecord& r, const std::vector<db::EvalRecord>& evals);

// qwr db ls, show, export, merge (commands_db.cc)
void AddDbCommands(CLI::App& app);
// qwr sweep, qwr task (commands_sweep.cc)
void AddSweepCommands(CLI::App& app);
// The cells of sweep `sweep` that `store` holds, run id -> the cell's label: the plan of the
// sweep file the database keeps (planned by this binary, as `qwr sweep` plans it), each cell
// looked up as the sweep's done-check looks it up, so a run the sweep counts as done is among
// them however it was made (a hand `qwr run` of the same settings, another sweep, a merged
// shard). Empty when the database keeps no file for the sweep; a file this binary cannot plan
// any more (an algorithm or preset gone) gives a warning on stderr and an empty map.
std::map<std::string, std::string> StoredSweepCells(db::Store& store, const std::string& sweep);
// qwr report (commands_report.cc)
void AddReportCommands(CLI::App& app);
// qwr video (commands_video.cc)
void AddVideoCommands(CLI::App& app);

}  // namespace qwr::app

#endif  // QWR_APP_COMMANDS_H_
