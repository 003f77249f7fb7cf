// Subcommand registration for the `qwr` binary.
#ifndef QWR_HARNESS_APP_COMMANDS_H_
#define QWR_HARNESS_APP_COMMANDS_H_

#include <CLI/CLI.hpp>
#include <functional>

namespace qwr::app {

// Adds every subcommand to `app`.
void RegisterCommands(CLI::App& app);

// Runs the subcommand that was parsed; returns the exit code.
int RunSelected(CLI::App& app);

// Each commands_*.cc adds its subcommands through this: `run` is called when it was selected.
void AddCommand(CLI::App& app, CLI::App* sub, std::function<int()> run);

// qwr sweep, qwr task (commands_sweep.cc)
void AddSweepCommands(CLI::App& app);
// qwr report (commands_report.cc)
void AddReportCommands(CLI::App& app);

}  // namespace qwr::app

#endif  // QWR_HARNESS_APP_COMMANDS_H_
