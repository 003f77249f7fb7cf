// The plain data a report is built from: runs with their evaluations and iteration statistics.
// Independent of the database; db → ReportData is the loader's job (see builder.h for the use).
#ifndef QWR_REPORTS_REPORT_DATA_H_
#define QWR_REPORTS_REPORT_DATA_H_

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace qwr::reports {

// One evaluation of a run's policy.
struct EvalPoint {
  int64_t env_steps = 0;      // training env steps when the evaluation ran
  double mean_return = 0.0;   // mean return over the evaluation episodes
  double std_return = 0.0;    // std of the return over the evaluation episodes
  double wall_seconds = 0.0;  // wall-clock seconds since the run started
};

// One finished training episode (the exploring policy's, as the `episodes` table stores it).
struct TrainingEpisode {
  int64_t env_steps = 0;  // the run's env steps when the episode ended
  double ret = 0.0;       // its undiscounted return
};

// One named scalar of one training iteration (e.g. "buffer_action_agreement").
struct IterationStat {
  int iteration = 0;
  int64_t env_steps = 0;
  std::string key;
  double value = 0.0;
};

// One run: a (label, env, seed) cell with its outcome.
struct ReportRun {
  std::string run_id;
  std::string algo;    // registry name, e.g. "qwr", "awr", "random"
  std::string label;   // the name shown in the report, e.g. "QWR-LSE" (empty: algo is used)
  std::string sweep;   // the sweep that created the run (empty: none, e.g. `qwr train --db`)
  std::string preset;  // e.g. "paper"
  std::string env;     // e.g. "Hopper"
  std::string suite;   // "mujoco", "minatar", "toy", ...
  uint64_t seed = 0;
  std::string status;    // pending/running/done/failed/diverged/interrupted
  std::string message;   // the failure or divergence message, if any
  std::string settings;  // the fully resolved settings as text
  // provenance as name → value, e.g. core::Provenance::Items() ("code_version", "mujoco_version")
  std::vector<std::pair<std::string, std::string>> provenance;
  std::string results_version;  // core::kResultsVersion of the code that computed the run
  double wall_seconds = 0.0;
  double cpu_seconds = 0.0;
  int64_t budget = 0;                          // env-step budget of the run
  std::vector<EvalPoint> evals;                // in increasing env_steps
  std::vector<IterationStat> iteration_stats;  // in increasing iteration
  std::vector<TrainingEpisode> episodes;       // in the order they ended
  // set by SplitConfigurations (reports/configuration.h): the label before a configuration
  // suffix was added (empty: the label has one configuration) and the configuration's short id
  std::string base_label;
  std::string config;
};

// The window of the training-episode score: CleanRL reports no evaluation, only the returns
// of its training episodes (`charts/episodic_return`, sac_continuous_action.py and
// ppo_continuous_action.py), so a run is also scored by the episodes of its last 10,000 steps.
inline constexpr int64_t kTrainingScoreWindow = 10000;

// The mean return of the training episodes whose last step lies in (step - window, step], and
// how many there were.
struct TrainingScore {
  double mean = 0.0;
  int64_t episodes = 0;
};

// Theorem 2 of the QWR paper on the enumerated chain, computed by the application
// (algorithms/qwr/theorem2.h) for the state-determines-action section: the settings it ran with
// and its numbers.
struct Theorem2Numbers {
  double gamma = 0.0;     // discount of Q_μ
  double beta = 0.0;      // temperature of π*
  double mu_right = 0.0;  // μ(right | s) in every state
  double actor_lr = 0.0;  // Adam step size
  int actor_steps = 0;
  std::vector<double> kl;  // kl[t]: mean over states of KL(π* ‖ π) after t actor steps
  std::vector<double> pi_star_right;  // π*(right | k), one per chain state
};

// One clip of the report's Videos section (`qwr report --videos`): the final policy of the
// median seed of one label on one env. reports/videos.h picks the run; the application plays
// its checkpoint and fills `webp`, or `reason` when it cannot.
struct VideoClip {
  std::string env;
  std::string label;  // as the report shows it (a label's configurations are split)
  std::string run_id;
  uint64_t seed = 0;
  double score = 0.0;   // the run's final score (its evaluation at its budget)
  int runs = 0;         // the runs it is the median of
  std::string webp;     // the animated WebP file's bytes (empty: not shown)
  std::string reason;   // why it is not shown, e.g. "no checkpoint at PATH" (empty: shown)
  std::string caption;  // what the clip shows, e.g. "return 812.3 in the first 300 steps"
};

// The Videos section: the clips and how many env steps each shows at most.
struct VideoSection {
  int64_t max_steps = 0;
  std::vector<VideoClip> clips;
};

// Everything a report needs. Besides the runs (the loader's, from the database), the numbers
// the report shows but does not compute: the application fills them (app/
// commands_report.cc), so that reports/ needs no algorithm and no environment.
struct ReportData {
  std::string sweep;  // sweep name (empty: all runs of the database)
  std::vector<ReportRun> runs;
  // env → the exact return of the uniform policy on it (the chains' behaviour policy,
  // envs/toy/chain.h); the state-determines-action verdict needs it for every chain
  std::map<std::string, double> uniform_returns;
  // the Theorem 2 check (empty: the section says it was not computed)
  std::optional<Theorem2Numbers> theorem2;
  // the Videos section (nullopt: the report has none, as without `qwr report --videos`)
  std::optional<VideoSection> videos;
};

// The label of a run: `label`, or `algo` when the label is empty.
inline const std::string& LabelOf(const ReportRun& run) {
  return run.label.empty() ? run.algo : run.label;
}

}  // namespace qwr::reports

#endif  // QWR_REPORTS_REPORT_DATA_H_
