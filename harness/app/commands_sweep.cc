// qwr sweep, qwr task: filled in by the sweeps work.
#include "harness/app/commands.h"

namespace qwr::app {

void AddSweepCommands(CLI::App& app) { (void)app; }

}  // namespace qwr::app
