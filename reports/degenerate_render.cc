// The state-determines-action section rendered (degenerate_section.h): the rule, one verdict line,
// table row and CSV row per chain, each chain's one figure (agreement beside returns), and the
// Theorem 2 check from the numbers the application computed.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <set>
#include <utility>

#include "core/strings.h"
#include "reports/cells.h"
#include "reports/degenerate_section.h"
#include "reports/sections.h"
#include "reports/statistics.h"
#include "reports/svg.h"

namespace qwr::reports {
namespace {

std::string Percent(double confidence) { return fmt::format("{:g} %", confidence * 100); }

// one panel's series: the mean curve of `label` on `env` over env steps, with its band
std::optional<Series> ReturnSeries(const Runs& runs, const std::string& env,
                                   const std::string& label, const std::vector<double>& grid,
                                   const DegenerateOptions& o) {
  const Runs g = SelectRuns(runs, env, label);
  if (g.empty()) return std::nullopt;
  std::vector<std::vector<double>> curves;
  for (const ReportRun* r : g) {
    std::vector<double> x, y;
    for (const EvalPoint& e : r->evals) {
      x.push_back(static_cast<double>(e.env_steps));
      y.push_back(e.mean_return);
    }
    curves.push_back(ResampleCurve(x, y, grid));
  }
  core::Rng rng = core::Rng::Derive(o.bootstrap_seed, "degenerate/figure/" + env + "/" + label);
  const CurveBand b = BootstrapMeanCurve(curves, o.reps, rng, o.confidence);
  return Series{fmt::format("{} (n={})", label, g.size()), grid, b.mean, b.lo, b.hi, {}};
}

std::optional<Series> AgreementSeries(const Runs& runs, const std::string& env,
                                      const std::string& label, const DegenerateOptions& o) {
  const Runs g = SelectRuns(runs, env, label);
  std::set<int> iterations;
  for (const ReportRun* r : g) {
    for (const IterationStat& s : r->iteration_stats) {
      if (s.key == "buffer_action_agreement") iterations.insert(s.iteration);
    }
  }
  if (iterations.empty()) return std::nullopt;
  const std::vector<int> iters(iterations.begin(), iterations.end());
  std::vector<std::vector<double>> per_run;
  for (const ReportRun* r : g) {
    std::vector<double> v(iters.size(), kNaN);
    for (const IterationStat& s : r->iteration_stats) {
      if (s.key != "buffer_action_agreement") continue;
      v[std::lower_bound(iters.begin(), iters.end(), s.iteration) - iters.begin()] = s.value;
    }
    per_run.push_back(std::move(v));
  }
  core::Rng rng =
      core::Rng::Derive(o.bootstrap_seed, "degenerate/figure/" + env + "/" + label + "/agreement");
  const CurveBand b = BootstrapMeanCurve(per_run, o.reps, rng, o.confidence);
  return Series{fmt::format("{} (n={})", label, g.size()),
                std::vector<double>(iters.begin(), iters.end()),
                b.mean,
                b.lo,
                b.hi,
                {}};
}

// the number in attribute `name`="..." of the first element of `svg` (0 if absent)
int Attribute(const std::string& svg, const std::string& name) {
  const size_t p = svg.find(" " + name + "=\"");
  return p == std::string::npos ? 0 : std::stoi(svg.substr(p + name.size() + 3));
}

// two plots side by side in one <svg>, the right one after the left one's whole width
std::string SideBySide(const std::string& left, const std::string& right) {
  auto inner = [](const std::string& svg, int x) {
    // nested <svg> elements keep their own viewport; shift the right one
    return "<svg x=\"" + std::to_string(x) + "\"" + svg.substr(std::string("<svg").size());
  };
  const int h = std::max(Attribute(left, "height"), Attribute(right, "height"));
  const int w = Attribute(left, "width") + Attribute(right, "width");
  return fmt::format(
             "<svg class=\"plot\" xmlns=\"http://www.w3.org/2000/svg\" width=\"{0}\" "
             "height=\"{1}\" viewBox=\"0 0 {0} {1}\" role=\"img\">\n",
             w, h) +
         inner(left, 0) + inner(right, Attribute(left, "width")) + "</svg>\n";
}

// the width of each panel of a chain's figure
constexpr int kPanelWidth = 560;

// the report's colours; alone, the chains' labels in order of appearance
LabelPalette PaletteOf(const Runs& runs, const DegenerateOptions& o) {
  if (!o.palette.labels().empty()) return o.palette;
  return LabelPalette(Ordered(runs, LabelOf));
}

// the memorizing AWR label the verdicts are about (a name for it when there is none)
std::string AwrName(const std::vector<ChainVerdict>& verdicts) {
  for (const ChainVerdict& v : verdicts) {
    if (!v.awr.label.empty()) return v.awr.label;
  }
  return "the memorizing AWR";
}

// the left panel of a chain's figure: every AWR label's agreement per iteration
PlotSpec AgreementPanel(const ChainVerdict& v, const Runs& runs,
                        const std::vector<std::string>& labels, const LabelPalette& palette,
                        const DegenerateOptions& o) {
  PlotSpec agreement;
  agreement.title = v.env + ": agreement with buffer actions";
  agreement.x_label = "iteration";
  agreement.y_label = "buffer_action_agreement";
  agreement.y_min = 0.0;
  agreement.y_max = 1.0;
  agreement.width = kPanelWidth;
  double last_iteration = 0;
  for (const std::string& label : labels) {
    if (auto s = AgreementSeries(runs, v.env, label, o)) {
      s->style = palette.Style(label);
      last_iteration = std::max(last_iteration, s->x.back());
      agreement.series.push_back(std::move(*s));
    }
  }
  if (!agreement.series.empty()) {
    agreement.series.push_back({fmt::format("clone line {}", FormatNumber(kCloneAgreement)),
                                {0.0, last_iteration},
                                {kCloneAgreement, kCloneAgreement},
                                {},
                                {},
                                ReferenceStyle(0)});
  }
  agreement.caption = fmt::format(
      "Buffer states where the mode is the buffer action, per label that records it; mean over "
      "runs, {} band.",
      Percent(o.confidence));
  return agreement;
}

// the right panel of a chain's figure: every label's return over env steps, with U and the
// rule's lines
PlotSpec ReturnsPanel(const ChainVerdict& v, const Runs& runs,
                      const std::vector<std::string>& labels, const LabelPalette& palette,
                      double x_max, const DegenerateOptions& o) {
  PlotSpec returns;
  returns.title = v.env + ": evaluation return";
  returns.x_label = "env steps";
  returns.y_label = "evaluation return";
  returns.y_min = 0.0;
  returns.y_max = 1.0;
  returns.width = kPanelWidth;
  const std::vector<double> grid = LinearGrid(0.0, std::max(1.0, x_max), 41);
  for (const std::string& label : labels) {
    if (auto s = ReturnSeries(runs, v.env, label, grid, o)) {
      s->style = palette.Style(label);
      returns.series.push_back(std::move(*s));
    }
  }
  const double u = v.uniform_return;
  if (!std::isnan(u)) {
    const auto line = [&](std::string name, double y, int k) {
      returns.series.push_back(
          {std::move(name), {0.0, grid.back()}, {y, y}, {}, {}, ReferenceStyle(k)});
    };
    line(fmt::format("U = {} (uniform policy)", CellNumber(u)), u, 0);
    if (!v.control) {
      line(fmt::format("U + {} (1 − U): stays at or below", FormatNumber(kFlatFraction)),
           u + kFlatFraction * (1 - u), 1);
    }
    line(fmt::format("U + {} (1 − U): improves", FormatNumber(kImproveFraction)),
         u + kImproveFraction * (1 - u), 2);
  }
  returns.caption = fmt::format("Mean over seeds, {} bands; U: uniform policy. Verdict: {}.",
                                Percent(o.confidence), VerdictName(v.verdict));
  return returns;
}

// the chain's one figure: every AWR label's agreement per iteration beside every label's return
// over env steps, each label in the report's colour
DegenerateFigure ChainFigure(const ChainVerdict& v, const Runs& runs, const LabelPalette& palette,
                             const DegenerateOptions& o) {
  double x_max = 0;
  std::vector<std::string> labels;  // of the chain, in the palette's order
  for (const ReportRun* r : runs) {
    if (r->env != v.env) continue;
    for (const EvalPoint& e : r->evals) x_max = std::max(x_max, double(e.env_steps));
    if (std::find(labels.begin(), labels.end(), LabelOf(*r)) == labels.end()) {
      labels.push_back(LabelOf(*r));
    }
  }
  labels = palette.Sorted(labels);
  const PlotSpec agreement = AgreementPanel(v, runs, labels, palette, o);
  const PlotSpec returns = ReturnsPanel(v, runs, labels, palette, x_max, o);
  return {"degenerate_verdict_" + v.env, v.env + ": agreement and returns",
          SideBySide(LinePlotSvg(agreement), LinePlotSvg(returns))};
}

}  // namespace

DegenerateRendering RenderDegenerate(const std::vector<ChainVerdict>& verdicts, const Runs& runs,
                                     const DegenerateOptions& o) {
  DegenerateRendering out;
  const LabelPalette palette = PaletteOf(runs, o);
  const std::string awr = AwrName(verdicts);
  out.paragraphs.push_back(fmt::format(
      "The verdict, by a rule fixed before the runs (reports/degenerate_section.h): with U the "
      "exact return of the uniform behaviour policy and {} percentile bootstrap CIs of the mean "
      "final return over at least {} seeds, a chain where every buffer state has one action shows "
      "the case if and only if {}'s mean final agreement with the buffer actions is at least {}, "
      "the upper CI of its return is at most U + {} (1 − U), the lower CI of {}'s return is at "
      "least U + {} (1 − U), and on the control ({}) the same {} with the same settings and budget "
      "has a lower CI of at least U + {} (1 − U).",
      Percent(o.confidence), kMinSeeds, awr, FormatNumber(kCloneAgreement),
      FormatNumber(kFlatFraction), o.qwr_label, FormatNumber(kImproveFraction),
      core::Join(o.control_envs), awr, FormatNumber(kImproveFraction)));
  out.table_columns = {"env",        "role",       "verdict",       "U",
                       "agreement",  "AWR return", "AWR CI",        "behaviour return",
                       "QWR return", "QWR CI",     "seeds (fewest)"};
  out.verdict_csv =
      "env,verdict,agreement,awr_return,behaviour_return,qwr_return,n_seeds,uniform_return,"
      "awr_ci_lo,awr_ci_hi,qwr_ci_lo,qwr_ci_hi,control\n";
  for (const ChainVerdict& v : verdicts) {
    out.paragraphs.push_back(fmt::format("{} ({}): {}. {}.", v.env,
                                         v.control ? "control" : "every state has one action",
                                         VerdictName(v.verdict), core::Join(v.reasons, "; ")));
    out.table_rows.push_back({v.env, v.control ? "control" : "premise",
                              std::string(VerdictName(v.verdict)), CellNumber(v.uniform_return),
                              CellNumber(v.agreement), CellNumber(v.awr.mean),
                              fmt::format("[{}, {}]", CellNumber(v.awr.lo), CellNumber(v.awr.hi)),
                              CellNumber(v.behaviour.mean), CellNumber(v.qwr.mean),
                              fmt::format("[{}, {}]", CellNumber(v.qwr.lo), CellNumber(v.qwr.hi)),
                              std::to_string(v.n_seeds)});
    out.verdict_csv +=
        fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{}\n", v.env, VerdictName(v.verdict),
                    CsvNumber(v.agreement), CsvNumber(v.awr.mean), CsvNumber(v.behaviour.mean),
                    CsvNumber(v.qwr.mean), v.n_seeds, CsvNumber(v.uniform_return),
                    CsvNumber(v.awr.lo), CsvNumber(v.awr.hi), CsvNumber(v.qwr.lo),
                    CsvNumber(v.qwr.hi), v.control ? "true" : "false");
    out.figures.push_back(ChainFigure(v, runs, palette, o));
  }
  return out;
}

Theorem2Rendering RenderTheorem2(const Theorem2Numbers& t2) {
  Theorem2Rendering out;
  PlotSpec kl;
  kl.title = "Theorem 2: KL(π* ‖ π) per QWR actor step (enumerated chain)";
  kl.x_label = "actor steps";
  kl.y_label = "log10 KL (nats)";
  std::vector<double> steps, log_kl;
  out.csv = "actor_step,kl\n";
  for (size_t t = 0; t < t2.kl.size(); ++t) {
    out.csv += fmt::format("{},{:.10g}\n", t, t2.kl[t]);
    steps.push_back(static_cast<double>(t));
    log_kl.push_back(std::log10(std::max(t2.kl[t], 1e-12)));
  }
  const size_t states = t2.pi_star_right.size();
  kl.series.push_back({fmt::format("mean over the {} states", states), steps, log_kl, {}, {}, {}});
  kl.series.push_back({"0.01 nats", {0.0, steps.back()}, {-2.0, -2.0}, {}, {}, ReferenceStyle(0)});
  kl.caption = fmt::format(
      "The production QWR actor update (qwr::ActorCoefficients, then Actor::Step; Adam {}, "
      "actions enumerated) on a table of logits over the chain's {} grid states, with μ(right) = "
      "{}, the exact Q_μ (γ = {}, no time limit) in place of a converged critic, β = {}, "
      "normalize_advantages = false, no weight clip. Computed when the report is built.",
      FormatNumber(t2.actor_lr), states, FormatNumber(t2.mu_right), FormatNumber(t2.gamma),
      FormatNumber(t2.beta));
  out.figures.push_back({"theorem2_kl", kl.title, LinePlotSvg(kl)});
  const auto [low, high] = std::minmax_element(t2.pi_star_right.begin(), t2.pi_star_right.end());
  out.paragraphs.push_back(fmt::format(
      "Theorem 2 (appendix A.3 of the QWR paper): with states from one behaviour policy μ and "
      "its Q_μ, QWR's actor update converges to π* = μ exp((Q_μ − V_μ) / β) / Z, whether or not "
      "states repeat. On the enumerated chain (π*(right | s) from {} far from the goal to {} "
      "beside it) the mean KL(π* ‖ π) over the states falls from {} nats before the first step to "
      "{} nats after {} actor steps ({} 0.01 nats); theorem2_kl.csv holds every step.",
      CellNumber(*low), CellNumber(std::max(0.0, *high)), CellNumber(t2.kl.front()),
      CellNumber(t2.kl.back()), t2.actor_steps, t2.kl.back() <= 0.01 ? "<=" : ">"));
  return out;
}

}  // namespace qwr::reports
