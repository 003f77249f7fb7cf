// The paper's Table 1, whole, beside ours (issue 23): per MuJoCo env and each of our labels of
// the paper's columns (QWR-LSE, QWR-MAX, QWR-AVG, AWR three ways, SAC, PPO) the paper's value,
// ours (n, mean ± std, median, 95 % t-interval, the training-episode score, the evaluation
// episode length), ours − paper with its 95 % t-interval, Welch's p, Holm's p and the verdict of
// reports/verdict.h; a cell without enough runs is `pending (k of 5 seeds)`. Then the claim
// "QWR-LSE beats AWR" per env from our runs only, and the MinAtar games beside the paper's Atari
// values without verdicts. Computed as data and rendered here; builder.cc places the pieces.
#ifndef QWR_REPORTS_PAPER_TABLE_H_
#define QWR_REPORTS_PAPER_TABLE_H_

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "reports/configuration.h"
#include "reports/reference.h"
#include "reports/report_data.h"
#include "reports/verdict.h"

namespace qwr::reports {

// the alive bonus per step of a MuJoCo env (Gym v4; 0 when it has none) and its time limit
double AliveBonus(const std::string& env);
inline constexpr int64_t kMujocoTimeLimit = 1000;
// a cell is "alive bonus only" when every run's evaluation episodes reach the time limit and
// mean return - bonus × length < kStandStillFraction × mean return
inline constexpr double kStandStillFraction = 0.1;

// the mean evaluation episode length of a run at `step` (the statistic eval/mean_length of its
// last iteration at or before step); NaN when the run does not store it
double EvalLengthAt(const ReportRun& run, int64_t step);

// whether the runs' final evaluations look like standing still for the alive bonus (see above);
// false when a length is not stored or the env pays no alive bonus
bool AliveBonusOnly(const std::vector<const ReportRun*>& runs, int64_t step);

struct PaperTableOptions {
  // our labels of the table, in the paper's column order, each with the paper's column
  std::vector<std::pair<std::string, std::string>> columns = {
      {"QWR-LSE", "QWR-LSE"}, {"QWR-MAX", "QWR-MAX"}, {"QWR-AVG", "QWR-AVG"}, {"AWR-trax", "AWR"},
      {"AWR", "AWR"},         {"AWR-Peng", "AWR"},    {"SAC", "SAC"},         {"PPO", "PPO"}};
  std::string qwr_label = "QWR-LSE";  // the claim: this label beats each AWR label
  int seeds = 5;                      // seeds per cell of the sweep
  std::string source = "qwr_paper_table1";
  std::string atari_source = "qwr_paper_table2";
};

struct PaperCell {
  std::string env;
  std::string label;   // our label (the configuration's when the label was split)
  std::string config;  // ConfigurationId of its runs ("" when none)
  std::string paper_algorithm;
  const ReferenceRow* paper = nullptr;
  int runs_total = 0;  // runs of the cell in the data, any status
  Moments ours;        // of the done runs' evaluation scores at the paper's steps
  double median = 0.0;
  Interval ci;              // 95 % t-interval of our mean
  double train_mean = 0.0;  // mean over runs of the training-episode score (NaN: none)
  int train_runs = 0;
  double ep_len = 0.0;  // mean over runs of eval/mean_length (NaN: not stored)
  bool alive_bonus_only = false;
  bool judged = false;  // n >= kMinJudgedRuns and a paper value
  PaperComparison cmp;
  double holm_p = 0.0;
  PaperVerdict verdict = PaperVerdict::kInconclusive;
  std::string verdict_text;   // also "pending (k of 5 seeds)"
  std::string verdict_if_se;  // the verdict with the paper's ± read as a standard error
};

struct PaperClaim {
  std::string env;
  std::string awr_label;
  int n_qwr = 0, n_awr = 0;
  ClaimResult result;
  std::string text;  // "holds", "does not hold", "pending (...)"
};

struct PaperTable {
  std::vector<std::string> envs;  // the paper's, in its order
  std::vector<PaperCell> cells;   // env-major, columns in options order
  std::vector<PaperClaim> claims;
  int judged = 0;
  int changed_if_se = 0;  // verdicts that differ with the ± read as a standard error
};

// `runs`: every run (any status) of the report; `splits`: SplitConfigurations' result
PaperTable ComputePaperTable(const std::vector<const ReportRun*>& runs,
                             const std::vector<ReferenceRow>& reference,
                             const std::vector<ConfigurationSplit>& splits,
                             const PaperTableOptions& options);

// The pieces the report places.
struct PaperTableRendering {
  std::vector<std::string> intro;  // the rule and the reading of the paper's ±
  std::vector<std::string> grid_columns;
  std::vector<std::vector<std::string>> grid_rows;  // envs × labels, shaped like Table 1
  std::vector<std::string> detail_columns;
  std::vector<std::vector<std::string>> detail_rows;
  std::string csv;      // paper_table.csv (ASCII snake_case header, one value per column)
  std::string grid_md;  // the grid alone as a Markdown table (paper_table.md, README)
  std::vector<std::string> claim_columns;
  std::vector<std::vector<std::string>> claim_rows;
  std::string claims_csv;  // paper_claims.csv
  std::vector<std::string> notes;
};
PaperTableRendering RenderPaperTable(const PaperTable& table, const PaperTableOptions& options);

// The MinAtar games beside the paper's Atari values (no verdicts): rows and CSV.
struct MinatarRendering {
  std::vector<std::string> columns;
  std::vector<std::vector<std::string>> rows;
  std::string csv;  // minatar_vs_atari.csv
};
MinatarRendering RenderMinatar(const std::vector<const ReportRun*>& runs,
                               const std::vector<ReferenceRow>& reference,
                               const PaperTableOptions& options);

}  // namespace qwr::reports

#endif  // QWR_REPORTS_PAPER_TABLE_H_
