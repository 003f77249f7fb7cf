// A report row is a configuration, not a label (issue 23): runs pool as seeds only when their
// run ids differ by the seed alone. The one function that keys a run's configuration is
// ConfigurationKey; sweep membership (today runs.label / runs.sweep) is read only here.
#ifndef QWR_REPORTS_CONFIGURATION_H_
#define QWR_REPORTS_CONFIGURATION_H_

#include <string>
#include <vector>

#include "reports/report_data.h"

namespace qwr::reports {

// The run id without the seed: algo, the resolved settings text and env (core::RunId's inputs
// but the seed).
std::string ConfigurationKey(const ReportRun& run);

// 8 hex digits of ConfigurationKey's hash.
std::string ConfigurationId(const ReportRun& run);

// One label that held several configurations on one env.
struct ConfigurationSplit {
  std::string suite;
  std::string env;
  std::string label;                // the label as stored
  std::vector<std::string> labels;  // the labels given to its configurations, in key order
  std::vector<int> runs;            // runs per configuration
  // the configuration the paper table uses: the one with the most runs created by a sweep,
  // then the most runs, then the first to appear in the data
  std::string preferred;
  std::string warning;  // one sentence for the report
};

// Within each (suite, env, label) with more than one configuration, every run's label gets a
// suffix naming the settings lines that tell its configuration apart from the preferred one,
// e.g. "qwr {hidden=32}" (the preferred one names its own values of those settings; "{config
// 1a2b3c4d}" when the lines are too long); base_label keeps the stored label;
// every run's `config` is set to ConfigurationId. Returns one entry per split label.
std::vector<ConfigurationSplit> SplitConfigurations(std::vector<ReportRun>& runs);

}  // namespace qwr::reports

#endif  // QWR_REPORTS_CONFIGURATION_H_
