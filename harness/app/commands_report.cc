// qwr report: filled in by the reports work.
#include "harness/app/commands.h"

namespace qwr::app {

void AddReportCommands(CLI::App& app) { (void)app; }

}  // namespace qwr::app
