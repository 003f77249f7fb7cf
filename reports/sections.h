// The sections of the report and what they share while one report is written: grouping and
// scores of runs, and the ReportContext that builder.cc fills and hands to each section in the
// page's order. Internal to reports/ (builder.h is the interface).
#ifndef QWR_REPORTS_SECTIONS_H_
#define QWR_REPORTS_SECTIONS_H_

#include <algorithm>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/rng.h"
#include "reports/builder.h"
#include "reports/configuration.h"
#include "reports/degenerate_section.h"
#include "reports/document.h"
#include "reports/paper_table.h"
#include "reports/reference.h"
#include "reports/report_data.h"
#include "reports/svg.h"

namespace qwr::reports {

using Runs = std::vector<const ReportRun*>;

// first-appearance order of a key
template <typename F>
std::vector<std::string> Ordered(const Runs& runs, F key) {
  std::vector<std::string> out;
  for (const ReportRun* r : runs) {
    const std::string k = key(*r);
    if (std::find(out.begin(), out.end(), k) == out.end()) out.push_back(k);
  }
  return out;
}

template <typename F>
Runs Filter(const Runs& runs, F pred) {
  Runs out;
  for (const ReportRun* r : runs) {
    if (pred(*r)) out.push_back(r);
  }
  return out;
}

// the runs of `label` on `env`
Runs SelectRuns(const Runs& runs, const std::string& env, const std::string& label);

// mean_return of the last evaluation with env_steps <= step
std::optional<double> ScoreAt(const ReportRun& run, int64_t step);
// the scores of `runs` at `step` (each run's budget when unset)
std::vector<double> Scores(const Runs& runs, std::optional<int64_t> step);
// the training-episode scores of `runs` at `step` (each run's budget when unset), and the
// number of episodes behind them
std::pair<std::vector<double>, int64_t> TrainingScores(const Runs& runs,
                                                       std::optional<int64_t> step);
std::string ProvenanceValue(const ReportRun& run, const std::string& key);
// the distinct values of provenance item `key` over `runs`, joined ("unknown": none)
std::string Distinct(const Runs& runs, const std::string& key);
// "95 %"
std::string Ci(double confidence);

// One report being written: its input, its options, the page, and what the sections share.
struct ReportContext {
  ReportContext(const ReportData& data, const std::vector<ConfigurationSplit>& splits,
                const ReportOptions& options, Document& doc);

  core::Rng Stream(const std::string& name) const {
    return core::Rng::Derive(options.bootstrap_seed, name);
  }
  bool IsRandom(const std::string& label) const { return label == options.random_label; }
  bool IsBehaviour(const std::string& label) const { return label == options.behaviour_label; }
  // the done runs of the state-determines-action section (toy envs named
  // degenerate_env_prefix*)
  Runs ChainRuns() const;
  // the verdict's options from the report's
  DegenerateOptions DegenerateOpts() const;

  const ReportData& data;
  const std::vector<ConfigurationSplit>& splits;
  const ReportOptions& options;
  Document& doc;
  Runs all;
  Runs done;
  std::vector<ReferenceRow> reference;
  LabelPalette palette;  // every figure's colours
  PaperTable paper;
  std::string results_md;  // rows of results_table.md
  bool curves_header_written = false;
  bool profiles_header_written = false;
};

// the sections, each in its own file
void FinalScores(ReportContext& ctx);        // scores_section.cc
void Runtime(ReportContext& ctx);            // scores_section.cc
void Curves(ReportContext& ctx);             // scores_section.cc
void Aggregates(ReportContext& ctx);         // aggregates.cc
void DegenerateSection(ReportContext& ctx);  // degenerate_section.cc
void VideosSection(ReportContext& ctx);      // videos.cc: only when data.videos is set
// the state-determines-action verdict in one sentence for the summary (empty: no chain runs)
std::string DegenerateSentence(const ReportContext& ctx);  // degenerate_section.cc

}  // namespace qwr::reports

#endif  // QWR_REPORTS_SECTIONS_H_
