// The final-score tables (with the paper's values and results_table.md's rows), the runtime table
// and the learning curves (curves.csv and one plot per env and axis).
#include <fmt/format.h>

#include <algorithm>
#include <set>
#include <utility>

#include "core/strings.h"
#include "reports/cells.h"
#include "reports/sections.h"
#include "reports/statistics.h"

namespace qwr::reports {
namespace {

using core::CsvLine;

// the reference algorithm name of a label
std::string PaperName(const ReportContext& ctx, const std::string& label) {
  if (auto it = ctx.options.paper_algorithm.find(label); it != ctx.options.paper_algorithm.end()) {
    return it->second;
  }
  return label;
}

// the final_scores table of one suite, without rows
Table FinalScoreHead(const std::string& suite, std::optional<int64_t> step) {
  Table t;
  t.id = "final_scores";
  t.title = fmt::format("Final scores, suite {}, {}", suite,
                        step ? fmt::format("at {} env steps", *step) : "at the budget");
  t.columns = {"suite", "env",         "label",        "step",
               "n",     "mean ± std",  "median [IQR]", "mean 95 % t-interval",
               "paper", "paper steps", "ours − paper", "paper in our interval"};
  // the CSV: one value per column; the training-episode score (kTrainingScoreWindow) is the
  // mean and std over runs of each run's mean, the runs that have one, and their episodes
  t.csv_columns = {"suite",       "env",        "label",         "config",       "step",
                   "n",           "mean",       "std",           "median",       "q25",
                   "q75",         "ci_lo",      "ci_hi",         "paper_mean",   "paper_std",
                   "paper_steps", "diff",       "paper_in_ci",   "paper_source", "train_mean",
                   "train_std",   "train_runs", "train_episodes"};
  return t;
}

// one group's scores at the step of its row
struct FinalScoreStats {
  std::vector<double> s;
  int64_t at = 0;
  std::string step_text;
  double mean = 0, sd = 0, q25 = 0, q75 = 0;
  Interval ci;
};

// the paper's value beside a row: shown cells and CSV fields (empty: no reference)
struct PaperColumns {
  std::vector<std::string> cells;
  std::string mean, std, steps, diff, in_ci, source;
};

// "value ± spread" of a reference value (the value alone without a spread)
std::string ReferenceText(const ReferenceRow& ref) {
  return ref.spread ? fmt::format("{} ± {}", FormatNumber(ref.value), FormatNumber(*ref.spread))
                    : FormatNumber(ref.value);
}

PaperColumns PaperColumnsOf(const ReferenceRow* ref, const FinalScoreStats& f) {
  PaperColumns p;
  if (!ref) {
    for (int k = 0; k < 4; ++k) p.cells.push_back(Txt(k == 0 ? "—" : ""));
    return p;
  }
  p.cells.push_back(Txt(ReferenceText(*ref)));
  p.cells.push_back(Int(ref->env_steps));
  p.cells.push_back(CellNumber(f.mean - ref->value));
  if (ref->env_steps != f.at) {
    p.in_ci = "n/a (steps differ)";
  } else if (f.s.size() < 2) {
    p.in_ci = "n/a (n = 1)";
  } else {
    p.in_ci = ref->value >= f.ci.lo && ref->value <= f.ci.hi ? "yes" : "no";
  }
  p.cells.push_back(Txt(p.in_ci));
  p.mean = CsvNumber(ref->value);
  p.std = ref->spread ? CsvNumber(*ref->spread) : "";
  p.steps = std::to_string(ref->env_steps);
  p.diff = CsvNumber(f.mean - ref->value);
  p.source = ref->source;
  return p;
}

// one row of results_table.md, the short results table of the README
void ResultsMdRow(ReportContext& ctx, const std::string& suite, const std::string& env,
                  const std::string& label, const FinalScoreStats& f, const ReferenceRow* ref) {
  std::string verdict = "—";
  for (const PaperCell& c : ctx.paper.cells) {
    if (core::Lowercase(suite) == "mujoco" && c.env == env && c.label == label) {
      verdict = c.verdict_text;
    }
  }
  ctx.results_md +=
      fmt::format("| {} | {} | {} | {} ± {} | {} | {} |\n", MdEscape(env), MdEscape(label),
                  f.s.size(), FormatNumber(f.mean), f.s.size() > 1 ? FormatNumber(f.sd) : "—",
                  ref ? MdEscape(ReferenceText(*ref)) : "—", MdEscape(verdict));
}

// the row of one (suite, env, label) group of the final-score table at `step` (each run's
// budget when unset), with its CSV row and, at the budget, its row of results_table.md
void FinalScoreRow(ReportContext& ctx, Table& t, const std::string& suite, const std::string& env,
                   const std::string& label, const Runs& group, std::optional<int64_t> step) {
  FinalScoreStats f;
  f.s = Scores(group, step);
  const std::vector<double>& s = f.s;
  if (s.empty()) return;
  std::set<int64_t> budgets;
  for (const ReportRun* r : group) budgets.insert(r->budget);
  f.at = step ? *step : *budgets.rbegin();
  f.step_text = std::to_string(f.at);
  if (!step && budgets.size() > 1)
    f.step_text = "budgets " + std::to_string(*budgets.begin()) + "–" + f.step_text;
  f.mean = Mean(s);
  f.sd = StdDev(s);
  f.q25 = Quantile(s, 0.25);
  f.q75 = Quantile(s, 0.75);
  // a t-interval: honest coverage at a few seeds (a percentile bootstrap of 3 values is far too
  // narrow)
  f.ci = TInterval(MomentsOf(s), ctx.options.confidence);
  const std::string interval =
      s.size() < 2 ? "— (n = 1)"
                   : fmt::format("[{}, {}]", FormatNumber(f.ci.lo), FormatNumber(f.ci.hi));
  std::vector<std::string> row = {Txt(suite),
                                  Txt(env),
                                  Txt(label),
                                  Txt(f.step_text),
                                  Int(static_cast<int64_t>(s.size())),
                                  PlusMinus(f.mean, f.sd),
                                  Txt(fmt::format("{} [{}, {}]", FormatNumber(Median(s)),
                                                  FormatNumber(f.q25), FormatNumber(f.q75))),
                                  Txt(interval)};
  const ReferenceRow* ref = FindReference(ctx.reference, suite, env, PaperName(ctx, label), f.at);
  const PaperColumns p = PaperColumnsOf(ref, f);
  row.insert(row.end(), p.cells.begin(), p.cells.end());
  t.rows.push_back(std::move(row));
  if (!step) ResultsMdRow(ctx, suite, env, label, f, ref);
  const auto [train, train_episodes] = TrainingScores(group, step);
  t.csv_rows.push_back({suite,
                        env,
                        label,
                        group.front()->config,
                        std::to_string(f.at),
                        std::to_string(s.size()),
                        CsvNumber(f.mean),
                        CsvNumber(f.sd),
                        CsvNumber(Median(s)),
                        CsvNumber(f.q25),
                        CsvNumber(f.q75),
                        s.size() < 2 ? "" : CsvNumber(f.ci.lo),
                        s.size() < 2 ? "" : CsvNumber(f.ci.hi),
                        p.mean,
                        p.std,
                        p.steps,
                        p.diff,
                        p.in_ci,
                        p.source,
                        train.empty() ? "" : CsvNumber(Mean(train)),
                        train.size() > 1 ? CsvNumber(StdDev(train)) : "",
                        std::to_string(train.size()),
                        std::to_string(train_episodes)});
}

// one final-score table per suite at `step` (each run's budget when unset)
void FinalScoreTable(ReportContext& ctx, std::optional<int64_t> step) {
  for (const std::string& suite : Ordered(ctx.done, [](const ReportRun& r) { return r.suite; })) {
    const Runs in_suite = Filter(ctx.done, [&](const ReportRun& r) { return r.suite == suite; });
    Table t = FinalScoreHead(suite, step);
    for (const std::string& env : Ordered(in_suite, [](const ReportRun& r) { return r.env; })) {
      const Runs in_env = Filter(in_suite, [&](const ReportRun& r) { return r.env == env; });
      for (const std::string& label : Ordered(in_env, LabelOf)) {
        const Runs group = Filter(in_env, [&](const ReportRun& r) { return LabelOf(r) == label; });
        FinalScoreRow(ctx, t, suite, env, label, group, step);
      }
    }
    ctx.doc.AddTable(t);
    if (core::Lowercase(suite) == "mujoco") {
      ctx.doc.Paragraph(fmt::format(
          "Environment versions: the paper's values are Gym v2 environments on mujoco-py; ours "
          "are Gym v4 semantics on MuJoCo {} (see each env header for the differences).",
          Distinct(in_suite, "mujoco_version")));
    } else if (core::Lowercase(suite) == "minatar") {
      ctx.doc.Paragraph(
          "MinAtar games are not the Atari (ALE) games of the paper's Table 2: no paper value is "
          "set beside them.");
    }
  }
}

// one plot of every label's mean curve on env `env` against env steps or wall seconds, and
// its rows of curves.csv (the rows only when `plot` is false)
void CurvePlot(ReportContext& ctx, const std::string& env, const Runs& in_env, bool wall,
               bool plot) {
  PlotSpec spec;
  spec.title = fmt::format("{}: return vs {}", env, wall ? "wall time" : "env steps");
  spec.x_label = wall ? "wall-clock seconds" : "env steps";
  spec.y_label = "evaluation return";
  double x_max = 0.0;
  bool any = false;
  for (const ReportRun* r : in_env) {
    for (const EvalPoint& e : r->evals) {
      x_max = std::max(x_max, wall ? e.wall_seconds : static_cast<double>(e.env_steps));
      any = true;
    }
  }
  if (!any) return;
  const std::vector<double> grid = LinearGrid(0.0, x_max, ctx.options.curve_points);
  std::string csv;
  for (const std::string& label : ctx.palette.Sorted(Ordered(in_env, LabelOf))) {
    const Runs g = Filter(in_env, [&](const ReportRun& r) { return LabelOf(r) == label; });
    std::vector<std::vector<double>> curves;
    for (const ReportRun* r : g) {
      std::vector<double> x, y;
      for (const EvalPoint& e : r->evals) {
        x.push_back(wall ? e.wall_seconds : static_cast<double>(e.env_steps));
        y.push_back(e.mean_return);
      }
      curves.push_back(ResampleCurve(x, y, grid));
    }
    core::Rng rng = ctx.Stream(fmt::format("curve/{}/{}/{}", env, label, wall ? "wall" : "steps"));
    const CurveBand band =
        BootstrapMeanCurve(curves, ctx.options.comparison_reps, rng, ctx.options.confidence);
    // a cell standing still for the alive bonus says so on its curve (paper_table.h)
    int64_t budget = 0;
    for (const ReportRun* r : g) budget = std::max(budget, r->budget);
    const bool still = core::Lowercase(g.front()->suite) == "mujoco" && AliveBonusOnly(g, budget);
    spec.series.push_back(
        {fmt::format("{} (n={}){}", label, g.size(), still ? ", alive bonus only" : ""), grid,
         band.mean, band.lo, band.hi, ctx.palette.Style(label)});
    for (size_t i = 0; i < grid.size(); ++i) {
      if (band.n[i] == 0) continue;
      csv += CsvLine({g.front()->suite, env, label, wall ? "wall_seconds" : "env_steps",
                      fmt::format("{:.10g}", grid[i]), fmt::format("{:.10g}", band.mean[i]),
                      fmt::format("{:.10g}", band.lo[i]), fmt::format("{:.10g}", band.hi[i]),
                      std::to_string(band.n[i])});
    }
  }
  spec.caption = fmt::format(
      "Mean evaluation return over seeds (done runs), each run interpolated linearly onto {} "
      "grid points and never extrapolated beyond its first or last evaluation; shaded band: "
      "{} percentile bootstrap CI of the mean over runs ({} replicates, seed {}).",
      grid.size(), Ci(ctx.options.confidence), ctx.options.comparison_reps,
      ctx.options.bootstrap_seed);
  if (plot) {
    ctx.doc.AddPlot(LinePlotSvg(spec), fmt::format("curve_{}_{}", env, wall ? "wall" : "steps"),
                    spec.title);
  }
  if (!ctx.curves_header_written) {
    ctx.doc.RawCsv("curves",
                   CsvLine({"suite", "env", "label", "axis", "x", "mean", "lo", "hi", "n"}));
    ctx.curves_header_written = true;
  }
  ctx.doc.RawCsv("curves", csv);
}

}  // namespace

void FinalScores(ReportContext& ctx) {
  ctx.doc.Heading(2, "Final scores", "final-scores");
  ctx.doc.Paragraph(
      "Per environment and label (a label holding several configurations is one row per "
      "configuration): mean ± std over seeds, median [25 %, 75 % quantiles], n seeds, the 95 % "
      "t-interval of the mean over seeds; beside it the published value of the same suite and "
      "environment (reference-results.csv), the difference, and whether the published value "
      "lies in our interval (only when it was measured at the same step).");
  FinalScoreTable(ctx, std::nullopt);
  for (int64_t step : ctx.options.extra_steps) FinalScoreTable(ctx, step);
}

void Runtime(ReportContext& ctx) {
  ctx.doc.Heading(2, "Runtime", "runtime");
  Table t;
  t.id = "runtime";
  t.title = "Runtime per run (done runs)";
  t.columns = {"suite", "env", "label", "n", "wall s (mean ± std)", "CPU s (mean ± std)"};
  // seconds per run, named as in runs.csv
  t.csv_columns = {"suite",
                   "env",
                   "label",
                   "config",
                   "n",
                   "wall_seconds_mean",
                   "wall_seconds_std",
                   "cpu_seconds_mean",
                   "cpu_seconds_std"};
  for (const std::string& env : Ordered(ctx.done, [](const ReportRun& r) { return r.env; })) {
    const Runs in_env = Filter(ctx.done, [&](const ReportRun& r) { return r.env == env; });
    for (const std::string& label : Ordered(in_env, LabelOf)) {
      const Runs g = Filter(in_env, [&](const ReportRun& r) { return LabelOf(r) == label; });
      std::vector<double> wall, cpu;
      for (const ReportRun* r : g) {
        wall.push_back(r->wall_seconds);
        cpu.push_back(r->cpu_seconds);
      }
      t.rows.push_back({Txt(g.front()->suite), Txt(env), Txt(label),
                        Int(static_cast<int64_t>(g.size())), PlusMinus(Mean(wall), StdDev(wall)),
                        PlusMinus(Mean(cpu), StdDev(cpu))});
      t.csv_rows.push_back({g.front()->suite, env, label, g.front()->config,
                            std::to_string(g.size()), CsvNumber(Mean(wall)),
                            CsvNumber(StdDev(wall)), CsvNumber(Mean(cpu)), CsvNumber(StdDev(cpu))});
    }
  }
  ctx.doc.AddTable(t);
}

void Curves(ReportContext& ctx) {
  ctx.doc.Heading(2, "Learning curves", "curves");
  // a chain of the state-determines-action section has its curves in its one figure there
  const std::vector<std::string> chains =
      Ordered(ctx.ChainRuns(), [](const ReportRun& r) { return r.env; });
  for (const std::string& env : Ordered(ctx.done, [](const ReportRun& r) { return r.env; })) {
    const Runs in_env = Filter(ctx.done, [&](const ReportRun& r) { return r.env == env; });
    const bool chain = std::find(chains.begin(), chains.end(), env) != chains.end();
    if (!chain) ctx.doc.Heading(3, env);
    CurvePlot(ctx, env, in_env, /*wall=*/false, /*plot=*/!chain);
    // wall-clock plots only when some run lasted more than a minute
    double longest = 0.0;
    for (const ReportRun* r : in_env) longest = std::max(longest, r->wall_seconds);
    if (longest > 60.0) CurvePlot(ctx, env, in_env, /*wall=*/true, /*plot=*/!chain);
  }
  if (!chains.empty()) {
    ctx.doc.Paragraph(fmt::format(
        "{}: the curves of every label are in the state-determines-action section (one figure "
        "per chain); their rows are in curves.csv.",
        core::Join(chains)));
  }
}

}  // namespace qwr::reports
