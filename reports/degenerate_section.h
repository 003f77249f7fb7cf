// The state-determines-action verdict (Theorem 1 of the QWR paper; issue 14), computed as data
// and rendered separately (builder.cc only places the rendered pieces in the page).
//
// The rule, fixed before the runs: with U the exact return of the uniform behaviour policy on a
// chain (envs/toy/chain.h, UniformReturn()), final returns at each run's budget and 95 %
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

// The exact uniform-policy return of a chain env by name (NaN if `env` is not a chain).
double ChainUniformReturn(const std::string& env);

struct DegenerateOptions {
  std::string awr_label = "AWR-memorizing";  // the memorizing AWR the rule is about
  std::string qwr_label = "QWR-LSE";
  std::string behaviour_label = "Behaviour";
  std::vector<std::string> control_envs = {"ChainGrid"};
  int reps = 2000;  // bootstrap replicates
  double confidence = 0.95;
  uint64_t bootstrap_seed = 0;
  // the report's label colours (empty: the chain's labels in order of appearance)
  LabelPalette palette;
};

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
  std::vector<std::string> theorem2_paragraphs;
  std::vector<DegenerateFigure> theorem2_figures;
  std::string theorem2_csv;  // theorem2_kl.csv
};

DegenerateRendering RenderDegenerate(const std::vector<ChainVerdict>& verdicts,
                                     const std::vector<const ReportRun*>& chain_runs,
                                     const DegenerateOptions& options);

}  // namespace qwr::reports

#endif  // QWR_REPORTS_DEGENERATE_SECTION_H_
