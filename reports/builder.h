// The report builder: ReportData → index.html (self-contained: inline SVG and CSS, no scripts,
// no external assets), report.md (the same tables; plots as .svg files beside it) and one CSV per
// table plus curves.csv.
//
// Protocol (printed in the report too):
//   - Only runs with status "done" enter statistics; every other run is counted per status and
//     listed with its id and message in the provenance section, never dropped silently.
//   - A run's score at step S is the mean_return of its last evaluation with env_steps <= S;
//     "at the budget" uses each run's own budget. Its training-episode score (CleanRL's) is the
//     mean return of its training episodes that ended in (S - 10000, S], with their count:
//     final_scores.csv's train_* columns and runs.csv's train_score, train_episodes.
//   - Curves: each run's evaluations are interpolated linearly onto a common grid, never
//     extrapolated beyond its first or last evaluation; the band is a 95 % percentile bootstrap
//     over runs.
//   - Aggregates per suite: normalized scores (score - random) / (reference - random); random is
//     the mean score of the project's own runs labelled `random_label` on that env; reference is
//     the best 100K value of the paper's Table 1 for MuJoCo and the best label mean in the report
//     otherwise. Envs without a random score are left out of the aggregates, with a note. The
//     mean normalized score has a t-interval (Welch–Satterthwaite over tasks); IQM, median and
//     optimality gap, given only over two or more tasks (over one they are not three
//     statistics), have stratified percentile bootstrap intervals. Per-env differences of two
//     labels: Welch's test and its t-interval.
//   - Figures: one colour per label in every figure (label_order, svg.h's LabelPalette); a
//     chain of the state-determines-action section has one figure, so its curves are not
//     repeated among the learning curves; wall-clock curves only when some run of the env lasted
//     more than a minute; legends and captions are sized so that no text is cut.
//   - CSVs: every file has an ASCII snake_case header and one value per column (the page shows
//     "mean ± std" and "[lo, hi]"; the CSV has mean, std, ci_lo, ci_hi).
//   - State determines action (Theorem 1): toy envs named degenerate_env_prefix*; the envs in
//     degenerate_control_envs (ChainGrid: states repeat) are the control, where no verdict is
//     given; elsewhere (ChainContinuous: states never repeat) the memorizing AWR labels (awr
//     labels not in degenerate_smooth_labels) are checked for cloning (agreement >=
//     kCloneAgreement) and for not exceeding behaviour_label; a closing paragraph contrasts the two
//     kinds of chain. The verdict of reports/degenerate_section.h (degenerate_verdict.csv) and the
//     Theorem 2 check (theorem2_kl.csv) come first.
//   - Videos (only when ReportData::videos is set: `qwr report --videos`), after the curves: per
//     env, a clip of each label's median seed (reports/videos.h: by final score, ties by seed,
//     then run id; the random and behaviour labels left out) played by the application from
//     the run's checkpoint, written as videos/<env>_<label>_<run id>.webp and shown as an
//     image; the runs it could not show are listed with the reason, and videos.csv lists every
//     one. Without it the report has no such section, file or folder.
//   - Degenerate input: an empty ReportData, or one without any "done" run, still writes a
//     complete page that says so (with the run list); ReportSummary::has_results is false then,
//     so the CLI can warn. Only I/O failures throw (core::RuntimeError).
#ifndef QWR_REPORTS_BUILDER_H_
#define QWR_REPORTS_BUILDER_H_

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "reports/report_data.h"

namespace qwr::reports {

// Knobs of a report; the defaults follow rliable.
struct ReportOptions {
  std::string title = "QWR benchmark report";
  uint64_t bootstrap_seed = 0;  // every bootstrap stream is Rng::Derive(seed, statistic name)
  int aggregate_reps = 50000;   // IQM, median, mean, optimality gap
  int profile_reps = 2000;      // performance profiles and probability of improvement
  int comparison_reps = 2000;   // per-env CIs of means and of differences, curve bands
  double confidence = 0.95;
  int curve_points = 60;             // points of the common step / wall-time grid
  int profile_points = 41;           // points of the tau grid
  std::vector<int64_t> extra_steps;  // final-score tables also at these env steps
  std::string reference_path;        // empty: DefaultReferencePath()
  // label → reference algorithm name (labels without an entry are looked up as they are): the
  // paper's AWR row stands beside each of the three AWR labels of sweeps/paper-mujoco.toml
  std::map<std::string, std::string> paper_algorithm = {{"AWR-trax", "AWR"}, {"AWR-Peng", "AWR"}};
  std::string random_label = "Random";
  std::string behaviour_label = "Behaviour";
  std::string degenerate_env_prefix = "Chain";  // toy envs of the state-determines-action section
  // chain envs where states repeat: the control, where Theorem 1's premise does not hold
  std::vector<std::string> degenerate_control_envs = {"ChainGrid"};
  // awr labels with a smooth policy (not bound by Theorem 1); every other awr label is taken to
  // memorize, the policy the theorem is about
  std::vector<std::string> degenerate_smooth_labels = {"AWR-smooth"};
  // the one label → colour mapping of every figure (svg.h, LabelPalette): the report's labels
  // take the colours in this order, then those not named here in order of appearance
  std::vector<std::string> label_order = {
      "QWR-LSE", "QWR-MAX", "QWR-AVG",   "AWR-trax",       "AWR",       "AWR-Peng", "SAC",
      "PPO",     "Random",  "Behaviour", "AWR-memorizing", "AWR-smooth"};
};

// The training-episode score of `run` at `step` (see kTrainingScoreWindow); nullopt when no
// episode ended in the window. Episodes with a non-finite return are counted and make it NaN.
std::optional<TrainingScore> TrainingScoreAt(const ReportRun& run, int64_t step,
                                             int64_t window = kTrainingScoreWindow);

// What was written.
struct ReportSummary {
  std::vector<std::string> files;  // paths of every file written, index.html first
  int runs_total = 0;
  int runs_done = 0;
  bool has_results = false;  // false: the page only says why there is nothing to compare
  std::string message;       // one line for the terminal
};

// Writes the report into `out_dir` (created if missing; existing report files are replaced).
ReportSummary BuildReport(const ReportData& data, const ReportOptions& options,
                          const std::string& out_dir);

}  // namespace qwr::reports

#endif  // QWR_REPORTS_BUILDER_H_
