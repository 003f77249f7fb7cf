// The `qwr` command line: parses flags and wires the libraries together. Each subcommand
// lives in its own file (commands_*.cc) and is registered in RegisterCommands().
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>

#include "app/commands.h"
#include "core/error.h"
#include "core/interrupt.h"
#include "core/provenance.h"

int main(int argc, char** argv) {
  // before any work: a SIGINT/SIGTERM/SIGHUP from now on is an interruption (exit 75)
  qwr::core::InstallStopHandlers();
  CLI::App app{"qwr: a reproducibility benchmark harness for Q-Value Weighted Regression"};
  app.set_version_flag("--version", qwr::core::VersionString());
  app.require_subcommand(1);
  qwr::app::RegisterCommands(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    // CLI11 returns 0 for --help/--version; every other parse failure is a usage error
    return code == 0 ? 0 : qwr::core::kExitUsage;
  }
  try {
    return qwr::app::RunSelected(app);
  } catch (const std::exception& e) {
    const int code = qwr::app::ExitCodeOf(e);
    std::fprintf(stderr, "qwr: %s%s\n", code == qwr::core::kExitBusy ? "" : "error: ", e.what());
    return code;
  }
}
