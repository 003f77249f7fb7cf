// The database → ReportData loader: reads the runs of one sweep (or all runs) with their
// evaluations and iteration statistics from a db::Store. It only reads.
#ifndef QWR_REPORTS_LOAD_H_
#define QWR_REPORTS_LOAD_H_

#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "db/store.h"
#include "reports/report_data.h"

namespace qwr::reports {

// Splits provenance text into (name, value) pairs: one `name=value` per line (the value may
// contain '='); blank lines are skipped, a line without '=' becomes (line, ""). Text starting
// with '{' (a JSON provenance) is kept whole as ("provenance", text).
std::vector<std::pair<std::string, std::string>> SplitProvenance(std::string_view text);

// The runs of `sweep` — its members in sweep_runs, each under the label it has in the sweep, and
// the runs of `planned` (run id -> label: the cells of the sweep's plan the database holds, which
// the application computes, as only it can plan a sweep) that sweep_runs does not list —
// (every run of the database, under its own label, when unset), ordered by suite, env, label,
// seed and run id (the report lists envs and labels in this order), each with its evaluations
// (by env steps) and iteration statistics (by iteration). Throws
// core::UsageError naming the valid sweep names if `sweep` is not a sweep of the database.
ReportData LoadReportData(db::Store& store, const std::optional<std::string>& sweep,
                          const std::map<std::string, std::string>& planned = {});

}  // namespace qwr::reports

#endif  // QWR_REPORTS_LOAD_H_
