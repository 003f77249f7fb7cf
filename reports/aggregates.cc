// The aggregates across environments of each suite: normalization, the rliable aggregates
// (with a t-interval for the mean), probability of improvement, performance profiles and the
// per-env Welch comparisons.
#include <fmt/format.h>

#include <algorithm>
#include <map>
#include <set>
#include <string_view>
#include <utility>

#include "core/strings.h"
#include "reports/cells.h"
#include "reports/sections.h"
#include "reports/statistics.h"
#include "reports/verdict.h"

namespace qwr::reports {
namespace {

using core::CsvLine;
// env → (random, reference)
using Bounds = std::map<std::string, std::pair<double, double>>;
// normalized[label][task][run], tasks = normalizable envs where the label has scores
using Normalized = std::map<std::string, std::map<std::string, std::vector<double>>>;

// the scores of `label` on the tasks `on`
TaskScores TaskScoresOf(Normalized& normalized, const std::string& label,
                        const std::vector<std::string>& on) {
  TaskScores ts;
  for (const std::string& env : on) ts.push_back(normalized[label][env]);
  return ts;
}

// the normalization table of a suite and its notes; returns the envs that can be normalized
Bounds Normalization(ReportContext& ctx, const std::string& suite, const Runs& in_suite,
                     const std::vector<std::string>& envs, const std::vector<std::string>& labels) {
  const bool mujoco = core::Lowercase(suite) == "mujoco";
  Table norm;
  norm.id = "normalization";
  norm.title = "Normalization, suite " + suite;
  norm.columns = {"suite", "env", "random", "random n", "reference", "reference source"};
  norm.csv_columns = {"suite", "env", "random", "random_n", "reference", "reference_source"};
  std::map<std::string, std::pair<double, double>> bounds;  // env → (random, reference)
  std::vector<std::string> notes;
  for (const std::string& env : envs) {
    const Runs in_env = Filter(in_suite, [&](const ReportRun& r) { return r.env == env; });
    const std::vector<double> random =
        Scores(Filter(in_env, [&](const ReportRun& r) { return ctx.IsRandom(LabelOf(r)); }), {});
    std::optional<double> reference;
    std::string source;
    if (mujoco) {
      reference = BestReference(ctx.reference, "qwr_paper_table1", suite, env, 100000);
      source = "best 100K value of the paper's Table 1";
    } else {
      for (const std::string& l : labels) {
        const std::vector<double> s =
            Scores(Filter(in_env, [&](const ReportRun& r) { return LabelOf(r) == l; }), {});
        if (s.empty()) continue;
        if (!reference || Mean(s) > *reference) {
          reference = Mean(s);
          source = "best mean in this report (" + l + ")";
        }
      }
    }
    if (random.empty()) {
      notes.push_back(env + ": no " + ctx.options.random_label + " runs");
    } else if (!reference) {
      notes.push_back(env + ": no reference value");
    } else if (*reference == Mean(random)) {
      notes.push_back(env + ": reference equals the random score");
    } else {
      bounds[env] = {Mean(random), *reference};
    }
    norm.rows.push_back({Txt(suite), Txt(env), random.empty() ? Txt("—") : CellNumber(Mean(random)),
                         Int(static_cast<int64_t>(random.size())),
                         reference ? CellNumber(*reference) : Txt("—"), Txt(source)});
    norm.csv_rows.push_back({suite, env, random.empty() ? "" : CsvNumber(Mean(random)),
                             std::to_string(random.size()), reference ? CsvNumber(*reference) : "",
                             source});
  }
  ctx.doc.Paragraph(fmt::format(
      "Normalized score = (score − random) / (reference − random); random = the mean score of "
      "this project's {} runs on the env; reference = {}.",
      ctx.options.random_label,
      mujoco ? "the best 100K value of the paper's Table 1 for that env"
             : "the best label mean on that env in this report"));
  ctx.doc.AddTable(norm);
  if (!notes.empty()) {
    ctx.doc.Paragraph("Left out of the aggregates: " + core::Join(notes, "; ") + ".", "note");
  }
  return bounds;
}

Normalized NormalizedScores(const Runs& in_suite, const std::vector<std::string>& labels,
                            const Bounds& bounds) {
  std::map<std::string, std::map<std::string, std::vector<double>>> normalized;
  for (const std::string& l : labels) {
    for (const auto& [env, b] : bounds) {
      const std::vector<double> s = Scores(
          // (a structured binding is captured through a reference: clang 14 cannot capture it)
          Filter(in_suite,
                 [&, &e = env](const ReportRun& r) { return r.env == e && LabelOf(r) == l; }),
          {});
      if (s.empty()) continue;
      for (double v : s) normalized[l][env].push_back(NormalizeScore(v, b.first, b.second));
    }
  }
  return normalized;
}

// per label: the rliable aggregates over two or more tasks; over one task only the mean (its
// median and mean over tasks are the task's mean, its IQM a trimmed mean of its runs)
void AggregatesTable(ReportContext& ctx, const std::string& suite, Normalized& normalized,
                     const std::vector<std::string>& labels) {
  Table agg;
  agg.id = "aggregates";
  agg.title = fmt::format(
      "Aggregates of normalized scores, suite {} (mean: {} t-interval; IQM, median and "
      "optimality gap: {} stratified percentile bootstrap, {} replicates, seed {})",
      suite, Ci(ctx.options.confidence), Ci(ctx.options.confidence), ctx.options.aggregate_reps,
      ctx.options.bootstrap_seed);
  agg.columns = {"suite", "label", "tasks", "runs", "mean", "IQM", "median", "optimality gap"};
  // long form: one statistic per row, with the method of its interval
  agg.csv_columns = {"suite", "label", "tasks", "envs",  "runs",    "statistic",
                     "value", "ci_lo", "ci_hi", "ci_df", "interval"};
  std::set<std::string> single;  // the envs of the labels with one task
  for (const std::string& l : ctx.palette.Sorted(labels)) {
    std::vector<std::string> on;
    for (const auto& [env, v] : normalized[l]) on.push_back(env);
    if (on.empty()) continue;
    const TaskScores ts = TaskScoresOf(normalized, l, on);
    size_t runs = 0;
    for (const auto& v : ts) runs += v.size();
    const std::vector<std::string> lead = {suite, l, std::to_string(on.size()), core::Join(on, ";"),
                                           std::to_string(runs)};
    const auto csv_row = [&](std::string_view statistic, double value, double lo, double hi,
                             double df, std::string_view interval) {
      std::vector<std::string> row = lead;
      row.insert(row.end(), {std::string(statistic), CsvNumber(value), CsvNumber(lo), CsvNumber(hi),
                             CsvNumber(df), std::string(interval)});
      agg.csv_rows.push_back(std::move(row));
    };
    const TaskMean m = TaskMeanInterval(ts, ctx.options.confidence);
    std::vector<std::string> row = {Txt(suite), Txt(l), Int(static_cast<int64_t>(on.size())),
                                    Int(static_cast<int64_t>(runs)),
                                    CellNumber(m.mean) + " " + Bracket(m.ci.lo, m.ci.hi)};
    csv_row("mean", m.mean, m.ci.lo, m.ci.hi, m.df, "t");
    if (on.size() == 1) {
      single.insert(on.front());
      for (int k = 0; k < 3; ++k) row.push_back("— (one task)");
    } else {
      for (Aggregate a : {Aggregate::kIqm, Aggregate::kMedian, Aggregate::kOptimalityGap}) {
        core::Rng rng = ctx.Stream(fmt::format("aggregate/{}/{}/{}", suite, l, AggregateName(a)));
        const Estimate e =
            BootstrapAggregate(ts, a, ctx.options.aggregate_reps, rng, ctx.options.confidence);
        row.push_back(WithCi(e));
        std::string name = core::Lowercase(std::string(AggregateName(a)));
        std::replace(name.begin(), name.end(), ' ', '_');
        csv_row(name, e.point, e.lo, e.hi, kNaN, "stratified_percentile_bootstrap");
      }
    }
    agg.rows.push_back(std::move(row));
  }
  ctx.doc.AddTable(agg);
  std::vector<std::string> agg_notes = {fmt::format(
      "Mean: over tasks of the per-task mean, with a {} t-interval (standard error "
      "sqrt(Σ s²/n) / tasks, Welch–Satterthwaite df; honest at a few runs). IQM: 25 % trimmed "
      "mean of all runs × tasks pooled; median: over tasks of the per-task mean; optimality "
      "gap: 1 − mean(min(score, 1)); their intervals are stratified percentile bootstrap "
      "intervals (runs resampled within each task), which are too narrow at a few runs per "
      "task.",
      Ci(ctx.options.confidence))};
  if (!single.empty()) {
    agg_notes.push_back(fmt::format(
        "One task ({}): the median and mean over one task are that task's mean and its IQM is "
        "a trimmed mean of its runs, not three statistics, so a label with one task shows the "
        "mean with its t-interval only.",
        core::Join(std::vector<std::string>(single.begin(), single.end()))));
  }
  ctx.doc.Paragraph(core::Join(agg_notes, " "), "note");
}

// probability of improvement per label pair on their common tasks
void ProbabilityOfImprovement(ReportContext& ctx, const std::string& suite, Normalized& normalized,
                              const std::vector<std::string>& labels) {
  Table poi;
  poi.id = "probability_of_improvement";
  poi.title = fmt::format(
      "Probability of improvement P(X > Y), suite {} ({} stratified percentile bootstrap CI, {} "
      "replicates)",
      suite, Ci(ctx.options.confidence), ctx.options.profile_reps);
  poi.columns = {"suite", "X", "Y", "common tasks", "P(X > Y)", "exact p (one task)"};
  poi.csv_columns = {"suite",     "x",     "y",     "common_tasks",
                     "p_improve", "ci_lo", "ci_hi", "mann_whitney_p"};
  for (size_t i = 0; i < labels.size(); ++i) {
    for (size_t j = i + 1; j < labels.size(); ++j) {
      std::vector<std::string> common;
      for (const auto& [env, v] : normalized[labels[i]]) {
        if (normalized[labels[j]].count(env)) common.push_back(env);
      }
      if (common.empty()) continue;
      core::Rng rng = ctx.Stream(fmt::format("poi/{}/{}/{}", suite, labels[i], labels[j]));
      const Estimate e = BootstrapProbabilityOfImprovement(
          TaskScoresOf(normalized, labels[i], common), TaskScoresOf(normalized, labels[j], common),
          ctx.options.profile_reps, rng, ctx.options.confidence);
      // over one task, the exact two-sided Mann–Whitney p of P(X > Y) = 0.5 (honest at any n)
      double exact = kNaN;
      if (common.size() == 1) {
        const std::vector<double>& x = normalized[labels[i]][common.front()];
        const std::vector<double>& y = normalized[labels[j]][common.front()];
        exact = std::min(1.0, 2.0 * std::min(ExactMannWhitneyP(x, y), ExactMannWhitneyP(y, x)));
      }
      poi.rows.push_back({Txt(suite), Txt(labels[i]), Txt(labels[j]),
                          Int(static_cast<int64_t>(common.size())), WithCi(e), CellNumber(exact)});
      poi.csv_rows.push_back({suite, labels[i], labels[j], std::to_string(common.size()),
                              CsvNumber(e.point), CsvNumber(e.lo), CsvNumber(e.hi),
                              CsvNumber(exact)});
    }
  }
  ctx.doc.AddTable(poi);
  ctx.doc.Paragraph(
      "At a few runs the percentile bootstrap of P(X > Y) is too narrow: [0, 0] or [1, 1] only "
      "says that every resample ordered the runs the same way. Over one common task the exact "
      "two-sided Mann–Whitney p of P(X > Y) = 0.5 (its permutation distribution, mid-ranks for "
      "ties) stands beside it; the paper's claim per env is judged by the exact test too (the "
      "paper table section).",
      "note");
}

// the performance profiles of a suite: one plot and its rows of profiles.csv
void Profiles(ReportContext& ctx, const std::string& suite, Normalized& normalized,
              const std::vector<std::string>& labels) {
  PlotSpec profile;
  profile.title = "Performance profiles, suite " + suite;
  double tau_max = 1.0;
  for (const auto& [l, per_env] : normalized) {
    for (const auto& [env, v] : per_env) {
      for (double x : v) tau_max = std::max(tau_max, x);
    }
  }
  const std::vector<double> taus = LinearGrid(0.0, tau_max, ctx.options.profile_points);
  std::string profile_csv;
  for (const std::string& l : ctx.palette.Sorted(labels)) {
    std::vector<std::string> on;
    for (const auto& [env, v] : normalized[l]) on.push_back(env);
    if (on.empty()) continue;
    const TaskScores ts = TaskScoresOf(normalized, l, on);
    core::Rng rng = ctx.Stream(fmt::format("profile/{}/{}", suite, l));
    const Profile p =
        PerformanceProfile(ts, taus, ctx.options.profile_reps, rng, ctx.options.confidence);
    profile.series.push_back({l, p.tau, p.fraction, p.lo, p.hi, ctx.palette.Style(l)});
    for (size_t i = 0; i < p.tau.size(); ++i) {
      profile_csv += CsvLine({suite, l, fmt::format("{:.10g}", p.tau[i]),
                              fmt::format("{:.10g}", p.fraction[i]),
                              fmt::format("{:.10g}", p.lo[i]), fmt::format("{:.10g}", p.hi[i])});
    }
  }
  profile.caption = fmt::format(
      "Fraction of runs with normalized score > τ, averaged over tasks; {} τ values from 0 to "
      "{}; band: {} stratified-bootstrap CI ({} replicates, seed {}).",
      taus.size(), FormatNumber(tau_max), Ci(ctx.options.confidence), ctx.options.profile_reps,
      ctx.options.bootstrap_seed);
  ctx.doc.AddPlot(PerformanceProfileSvg(profile), "profile_" + suite, profile.title);
  if (!ctx.profiles_header_written) {
    ctx.doc.RawCsv("profiles", CsvLine({"suite", "label", "tau", "fraction", "lo", "hi"}));
    ctx.profiles_header_written = true;
  }
  ctx.doc.RawCsv("profiles", profile_csv);
}

void PerEnvComparisons(ReportContext& ctx, const Runs& in_suite,
                       const std::vector<std::string>& envs,
                       const std::vector<std::string>& labels) {
  Table t;
  t.id = "welch";
  t.title = fmt::format(
      "Per-environment comparisons (Welch's t-test and its {} t-interval of the difference of "
      "means)",
      Ci(ctx.options.confidence));
  t.columns = {"suite", "env", "X", "Y", "n X", "n Y", "mean X − mean Y", "CI", "t", "df", "p"};
  t.csv_columns = {"suite", "env",   "x",     "y", "n_x", "n_y",
                   "diff",  "ci_lo", "ci_hi", "t", "df",  "p"};
  for (const std::string& env : envs) {
    for (size_t i = 0; i < labels.size(); ++i) {
      for (size_t j = i + 1; j < labels.size(); ++j) {
        auto scores = [&](const std::string& l) {
          return Scores(
              Filter(in_suite, [&](const ReportRun& r) { return r.env == env && LabelOf(r) == l; }),
              {});
        };
        const std::vector<double> x = scores(labels[i]), y = scores(labels[j]);
        if (x.size() < 2 || y.size() < 2) continue;
        const WelchResult w = WelchTTest(x, y);
        // the interval of the same test: diff ± t_df se (reports/verdict.h)
        const PaperComparison c = CompareWithPaper(MomentsOf(x), MomentsOf(y));
        const Interval d = DifferenceInterval(c, ctx.options.confidence);
        t.rows.push_back({Txt(in_suite.front()->suite), Txt(env), Txt(labels[i]), Txt(labels[j]),
                          Int(static_cast<int64_t>(x.size())), Int(static_cast<int64_t>(y.size())),
                          CellNumber(c.diff), Bracket(d.lo, d.hi), CellNumber(w.t),
                          CellNumber(w.df), CellNumber(w.p)});
        t.csv_rows.push_back({in_suite.front()->suite, env, labels[i], labels[j],
                              std::to_string(x.size()), std::to_string(y.size()), CsvNumber(c.diff),
                              CsvNumber(d.lo), CsvNumber(d.hi), CsvNumber(w.t), CsvNumber(w.df),
                              CsvNumber(w.p)});
      }
    }
  }
  ctx.doc.AddTable(t);
}

void SuiteAggregates(ReportContext& ctx, const std::string& suite) {
  const Runs in_suite = Filter(ctx.done, [&](const ReportRun& r) { return r.suite == suite; });
  ctx.doc.Heading(3, "Suite " + suite);
  const std::vector<std::string> envs = Ordered(in_suite, [](const ReportRun& r) { return r.env; });
  std::vector<std::string> labels;
  for (const std::string& l : Ordered(in_suite, LabelOf)) {
    if (!ctx.IsRandom(l) && !ctx.IsBehaviour(l)) labels.push_back(l);
  }
  const Bounds bounds = Normalization(ctx, suite, in_suite, envs, labels);
  if (bounds.empty() || labels.empty()) {
    ctx.doc.Paragraph("No environment of this suite can be normalized: no aggregates.", "note");
    PerEnvComparisons(ctx, in_suite, envs, labels);
    return;
  }
  Normalized normalized = NormalizedScores(in_suite, labels, bounds);
  AggregatesTable(ctx, suite, normalized, labels);
  ProbabilityOfImprovement(ctx, suite, normalized, labels);
  Profiles(ctx, suite, normalized, labels);
  PerEnvComparisons(ctx, in_suite, envs, labels);
}

}  // namespace

void Aggregates(ReportContext& ctx) {
  ctx.doc.Heading(2, "Aggregates across environments", "aggregates");
  for (const std::string& suite : Ordered(ctx.done, [](const ReportRun& r) { return r.suite; })) {
    SuiteAggregates(ctx, suite);
  }
}

}  // namespace qwr::reports
