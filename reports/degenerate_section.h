// The state-determines-action section (Theorem 1 of the QWR paper; issue 14): the verdict,
// computed as data (degenerate_verdict.cc) and rendered separately (degenerate_render.cc, with the
// Theorem 2 check), and the section of the page that places them beside the per-chain prose
// (degenerate_section.cc).
//
// The memorizing AWR, the one label the rule and the prose are about: the label of the awr runs
// on the chains that is not among `smooth_labels` (IsMemorizingAwr); a chain set with none, or
// with several, makes every row `insufficient`.
//
// The rule, fixed before the runs: with U the exact return of the uniform behaviour policy on a
// chain (envs/toy/chain.h, UniformReturn(); the application passes it in
// ReportData::uniform_returns), final returns at each run's budget and 95 %
// percentile bootstrap CIs of the mean over seeds, the premise chain (ChainContinuous: every
// buffer state has one action) `shows` the case if and only if
//   1. the memorizing AWR's mean final agreement with the buffer actions >= kCloneAgreement;
//   2. the upper CI of its final return <= U + kFlatFraction (1 − U) (it does not improve);
//   3. the lower CI of QWR's final return >= U + kImproveFraction (1 − U) (QWR improves);
//   4. on every control chain (ChainGrid: states repeat) the same AWR label, whose settings and
//      budget must equal the premise chain's, has a lower CI >= U_control +
//      kImproveFraction (1 − U_control) (the same AWR improves where the premise fails).
// A control chain's own row `shows` iff condition 4 holds for it. A row is `insufficient` when a
// label is missing, has fewer than kMinSeeds done runs, records no agreement, or the AWR settings
// or budgets differ between the chains; otherwise `does_not_show`.
#ifndef QWR_REPORTS_DEGENERATE_SECTION_H_
#define QWR_REPORTS_DEGENERATE_SECTION_H_

#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "reports/report_data.h"
#include "reports/svg.h"

namespace qwr::reports {

// the thresholds of the rule (the tests use these constants too)
inline constexpr double kCloneAgreement = 0.95;
inline constexpr double kFlatFraction = 0.1;
inline constexpr double kImproveFraction = 0.5;
inline constexpr int kMinSeeds = 3;

enum class Verdict { kShows, kDoesNotShow, kInsufficient };
// "shows", "does_not_show", "insufficient"
std::string_view VerdictName(Verdict verdict);

struct DegenerateOptions {
  // awr labels with a smooth policy (not bound by Theorem 1); the other awr label memorizes
  std::vector<std::string> smooth_labels = {"AWR-smooth"};
  std::string qwr_label = "QWR-LSE";
  std::string behaviour_label = "Behaviour";
  std::vector<std::string> control_envs = {"ChainGrid"};
  int reps = 2000;  // bootstrap replicates
  double confidence = 0.95;
  uint64_t bootstrap_seed = 0;
  // the report's label colours (empty: the chain's labels in order of appearance)
  LabelPalette palette;
  // env → the exact return of the uniform policy (ReportData::uniform_returns; an env without
  // one is insufficient)
  std::map<std::string, double> uniform_returns;
};

// Whether runs of `label` with registry algorithm `algo` are a memorizing AWR: an awr label not
// among options.smooth_labels. The one definition of the verdict and of the section's prose.
bool IsMemorizingAwr(const std::string& label, const std::string& algo,
                     const DegenerateOptions& options);

// the final returns of one label on one env
struct GroupResult {
  std::string label;
  int n = 0;                        // done runs with a score
  double mean = 0, lo = 0, hi = 0;  // NaN when n = 0
};

struct ChainVerdict {
  std::string env;
  bool control = false;
  double uniform_return = 0;  // U
  double agreement = 0;       // mean over AWR runs of the last recorded agreement (NaN: none)
  GroupResult awr, behaviour, qwr;
  int n_seeds = 0;  // the fewest runs of the groups the verdict needs
  Verdict verdict = Verdict::kInsufficient;
  std::vector<std::string> reasons;  // every condition checked, with its numbers
};

// The verdict per chain env (premise envs first, in order of appearance, then the controls).
// `chain_runs` are the done runs of the chain envs.
std::vector<ChainVerdict> ComputeDegenerateVerdicts(const std::vector<const ReportRun*>& chain_runs,
                                                    const DegenerateOptions& options);

// The pieces the report places: text, a table, CSVs and figures.
struct DegenerateFigure {
  std::string stem;  // file stem of the .svg beside report.md
  std::string title;
  std::string svg;
};
struct DegenerateRendering {
  std::vector<std::string> paragraphs;     // the rule, then one verdict line per chain
  std::vector<std::string> table_columns;  // the verdict table shown on the page
  std::vector<std::vector<std::string>> table_rows;
  std::string verdict_csv;  // degenerate_verdict.csv
  // per chain, its one figure: every AWR label's agreement beside every label's return curve
  std::vector<DegenerateFigure> figures;
};

DegenerateRendering RenderDegenerate(const std::vector<ChainVerdict>& verdicts,
                                     const std::vector<const ReportRun*>& chain_runs,
                                     const DegenerateOptions& options);

// The Theorem 2 check as the report shows it: its paragraph, the KL figure and theorem2_kl.csv.
struct Theorem2Rendering {
  std::vector<std::string> paragraphs;
  std::vector<DegenerateFigure> figures;
  std::string csv;  // theorem2_kl.csv
};

Theorem2Rendering RenderTheorem2(const Theorem2Numbers& numbers);

}  // namespace qwr::reports

#endif  // QWR_REPORTS_DEGENERATE_SECTION_H_
