// The grouping and scores the report's sections share, and the ReportContext of one report.
#include "reports/sections.h"

#include <fmt/format.h>

#include <set>

#include "core/strings.h"

namespace qwr::reports {

Runs SelectRuns(const Runs& runs, const std::string& env, const std::string& label) {
  return Filter(runs, [&](const ReportRun& r) { return r.env == env && LabelOf(r) == label; });
}

// mean_return of the last evaluation with env_steps <= step
std::optional<double> ScoreAt(const ReportRun& run, int64_t step) {
  std::optional<double> score;
  for (const EvalPoint& e : run.evals) {
    if (e.env_steps <= step) score = e.mean_return;
  }
  return score;
}

std::vector<double> Scores(const Runs& runs, std::optional<int64_t> step) {
  std::vector<double> out;
  for (const ReportRun* r : runs) {
    if (auto s = ScoreAt(*r, step ? *step : r->budget)) out.push_back(*s);
  }
  return out;
}

// the training-episode scores of `runs` at `step` (each run's budget when unset), and the
// number of episodes behind them
std::pair<std::vector<double>, int64_t> TrainingScores(const Runs& runs,
                                                       std::optional<int64_t> step) {
  std::vector<double> scores;
  int64_t episodes = 0;
  for (const ReportRun* r : runs) {
    if (auto s = TrainingScoreAt(*r, step ? *step : r->budget)) {
      scores.push_back(s->mean);
      episodes += s->episodes;
    }
  }
  return {scores, episodes};
}

std::string ProvenanceValue(const ReportRun& run, const std::string& key) {
  for (const auto& [k, v] : run.provenance) {
    if (k == key) return v;
  }
  return "";
}

std::string Distinct(const Runs& runs, const std::string& key) {
  std::set<std::string> values;
  for (const ReportRun* r : runs) {
    const std::string v = ProvenanceValue(*r, key);
    if (!v.empty()) values.insert(v);
  }
  if (values.empty()) return "unknown";
  return core::Join(std::vector<std::string>(values.begin(), values.end()));
}

std::string Ci(double confidence) { return fmt::format("{:g} %", confidence * 100.0); }

ReportContext::ReportContext(const ReportData& data, const std::vector<ConfigurationSplit>& splits,
                             const ReportOptions& options, Document& doc)
    : data(data), splits(splits), options(options), doc(doc) {
  for (const ReportRun& r : data.runs) {
    all.push_back(&r);
    if (r.status == "done") done.push_back(&r);
  }
  reference = LoadReference(options.reference_path.empty() ? DefaultReferencePath()
                                                           : options.reference_path);
  palette = LabelPalette::InOrder(Ordered(all, LabelOf), options.label_order);
}

Runs ReportContext::ChainRuns() const {
  return Filter(done, [&](const ReportRun& r) {
    return core::Lowercase(r.suite) == "toy" && r.env.rfind(options.degenerate_env_prefix, 0) == 0;
  });
}

DegenerateOptions ReportContext::DegenerateOpts() const {
  DegenerateOptions o;
  o.smooth_labels = options.degenerate_smooth_labels;
  o.behaviour_label = options.behaviour_label;
  o.control_envs = options.degenerate_control_envs;
  o.reps = options.comparison_reps;
  o.confidence = options.confidence;
  o.bootstrap_seed = options.bootstrap_seed;
  o.palette = palette;
  o.uniform_returns = data.uniform_returns;
  return o;
}

}  // namespace qwr::reports
