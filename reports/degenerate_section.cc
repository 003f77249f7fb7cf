#include "reports/degenerate_section.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <set>

#include "core/rng.h"
#include "core/strings.h"
#include "envs/toy/chain.h"
#include "reports/cells.h"
#include "reports/statistics.h"
#include "reports/svg.h"
#include "reports/theorem2.h"

namespace qwr::reports {
namespace {

using Runs = std::vector<const ReportRun*>;

// mean_return of the last evaluation at or before the run's budget
std::optional<double> FinalScore(const ReportRun& run) {
  std::optional<double> score;
  for (const EvalPoint& e : run.evals) {
    if (e.env_steps <= run.budget) score = e.mean_return;
  }
  return score;
}

Runs Select(const Runs& runs, const std::string& env, const std::string& label) {
  Runs out;
  for (const ReportRun* r : runs) {
    if (r->env == env && LabelOf(*r) == label) out.push_back(r);
  }
  return out;
}

GroupResult Group(const Runs& runs, const std::string& env, const std::string& label,
                  const DegenerateOptions& o) {
  GroupResult g;
  g.label = label;
  std::vector<double> scores;
  for (const ReportRun* r : Select(runs, env, label)) {
    if (auto s = FinalScore(*r)) scores.push_back(*s);
  }
  g.n = static_cast<int>(scores.size());
  if (scores.empty()) {
    g.mean = g.lo = g.hi = kNaN;
    return g;
  }
  core::Rng rng = core::Rng::Derive(o.bootstrap_seed, "degenerate/verdict/" + env + "/" + label);
  const Estimate e = StratifiedBootstrap(
      {scores}, [](const TaskScores& x) { return Mean(x[0]); }, o.reps, rng, o.confidence);
  g.mean = Mean(scores);
  g.lo = e.lo;
  g.hi = e.hi;
  return g;
}

// the last recorded buffer_action_agreement of each run, averaged (NaN: none recorded)
double FinalAgreement(const Runs& runs) {
  std::vector<double> last;
  for (const ReportRun* r : runs) {
    std::optional<std::pair<int, double>> latest;
    for (const IterationStat& s : r->iteration_stats) {
      if (s.key == "buffer_action_agreement" && (!latest || s.iteration >= latest->first)) {
        latest = {s.iteration, s.value};
      }
    }
    if (latest) last.push_back(latest->second);
  }
  return last.empty() ? kNaN : Mean(last);
}

bool IsControl(const std::string& env, const DegenerateOptions& o) {
  return std::find(o.control_envs.begin(), o.control_envs.end(), env) != o.control_envs.end();
}

std::string F(double v) { return std::isnan(v) ? std::string("—") : FormatNumber(v); }

// the condition "lower CI of `g` >= U + kImproveFraction (1 - U)", with its sentence
bool Improves(const GroupResult& g, double u, const std::string& env, std::string& reason) {
  const double line = u + kImproveFraction * (1 - u);
  const bool ok = g.lo >= line;
  reason = fmt::format("{} on {}: lower CI of the final return {} {} U + {} (1 − U) = {} {}",
                       g.label, env, F(g.lo), ok ? ">=" : "<", FormatNumber(kImproveFraction),
                       F(line), ok ? "(improves)" : "(does not improve enough)");
  return ok;
}

}  // namespace

std::string_view VerdictName(Verdict verdict) {
  switch (verdict) {
    case Verdict::kShows:
      return "shows";
    case Verdict::kDoesNotShow:
      return "does_not_show";
    case Verdict::kInsufficient:
      return "insufficient";
  }
  return "insufficient";
}

double ChainUniformReturn(const std::string& env) {
  if (env == "ChainContinuous") return envs::ChainContinuous::UniformReturn();
  if (env == "ChainGrid") return envs::ChainGrid::UniformReturn();
  return kNaN;
}

std::vector<ChainVerdict> ComputeDegenerateVerdicts(const std::vector<const ReportRun*>& runs,
                                                    const DegenerateOptions& o) {
  std::vector<std::string> premise, control;
  for (const ReportRun* r : runs) {
    auto& list = IsControl(r->env, o) ? control : premise;
    if (std::find(list.begin(), list.end(), r->env) == list.end()) list.push_back(r->env);
  }
  // the groups and their sufficiency, per env
  auto base = [&](const std::string& env) {
    ChainVerdict v;
    v.env = env;
    v.control = IsControl(env, o);
    v.uniform_return = ChainUniformReturn(env);
    v.awr = Group(runs, env, o.awr_label, o);
    v.behaviour = Group(runs, env, o.behaviour_label, o);
    v.qwr = Group(runs, env, o.qwr_label, o);
    v.agreement = FinalAgreement(Select(runs, env, o.awr_label));
    return v;
  };
  // what makes an env's data insufficient (empty: sufficient)
  auto missing = [&](const ChainVerdict& v, bool need_qwr) {
    std::vector<std::string> out;
    if (std::isnan(v.uniform_return)) out.push_back(v.env + " has no exact uniform return");
    std::vector<const GroupResult*> groups = {&v.awr, &v.behaviour};
    if (need_qwr) groups.push_back(&v.qwr);
    for (const GroupResult* g : groups) {
      if (g->n < kMinSeeds) {
        out.push_back(fmt::format("{} has {} done runs labelled {} (needs {})", v.env, g->n,
                                  g->label, kMinSeeds));
      }
    }
    if (!v.control && std::isnan(v.agreement)) {
      out.push_back(v.env + ": " + o.awr_label + " recorded no buffer_action_agreement");
    }
    return out;
  };
  auto seeds = [](const ChainVerdict& v, bool need_qwr) {
    int n = std::min(v.awr.n, v.behaviour.n);
    return need_qwr ? std::min(n, v.qwr.n) : n;
  };
  // the AWR runs' settings and budgets, to check that the control uses the same
  auto awr_setup = [&](const std::string& env) {
    std::set<std::pair<std::string, int64_t>> s;
    for (const ReportRun* r : Select(runs, env, o.awr_label)) s.insert({r->settings, r->budget});
    return s;
  };

  std::vector<ChainVerdict> controls;
  for (const std::string& env : control) {
    ChainVerdict v = base(env);
    v.n_seeds = seeds(v, /*need_qwr=*/false);
    v.reasons = missing(v, /*need_qwr=*/false);
    if (v.reasons.empty()) {
      std::string reason;
      const bool ok = Improves(v.awr, v.uniform_return, env, reason);
      v.reasons.push_back(reason);
      v.verdict = ok ? Verdict::kShows : Verdict::kDoesNotShow;
    }
    controls.push_back(v);
  }
  std::vector<ChainVerdict> out;
  for (const std::string& env : premise) {
    ChainVerdict v = base(env);
    v.n_seeds = seeds(v, /*need_qwr=*/true);
    v.reasons = missing(v, /*need_qwr=*/true);
    if (controls.empty())
      v.reasons.push_back("no control chain (" + core::Join(o.control_envs) + ")");
    for (const ChainVerdict& c : controls) {
      if (c.verdict == Verdict::kInsufficient) {
        v.reasons.push_back("the control " + c.env + " is insufficient");
      } else if (awr_setup(c.env) != awr_setup(env)) {
        v.reasons.push_back(o.awr_label + " has other settings or budgets on " + c.env +
                            " than on " + env);
      }
      v.n_seeds = std::min(v.n_seeds, c.n_seeds);
    }
    if (!v.reasons.empty()) {
      out.push_back(v);
      continue;
    }
    const double u = v.uniform_return;
    const bool clones = v.agreement >= kCloneAgreement;
    v.reasons.push_back(fmt::format(
        "{} on {}: mean final agreement with the buffer actions {} {} {} {}", o.awr_label, env,
        F(v.agreement), clones ? ">=" : "<", FormatNumber(kCloneAgreement),
        clones ? "(clones the buffer)" : "(does not clone the buffer)"));
    const double flat_line = u + kFlatFraction * (1 - u);
    const bool flat = v.awr.hi <= flat_line;
    v.reasons.push_back(fmt::format(
        "{} on {}: upper CI of the final return {} {} U + {} (1 − U) = {} {}", o.awr_label, env,
        F(v.awr.hi), flat ? "<=" : ">", FormatNumber(kFlatFraction), F(flat_line),
        flat ? "(does not improve on the behaviour policy)" : "(improves)"));
    std::string reason;
    const bool qwr = Improves(v.qwr, u, env, reason);
    v.reasons.push_back(reason);
    bool control_ok = true;
    for (const ChainVerdict& c : controls) {
      control_ok = control_ok && c.verdict == Verdict::kShows;
      v.reasons.push_back("control: " + c.reasons.back());
    }
    v.verdict = clones && flat && qwr && control_ok ? Verdict::kShows : Verdict::kDoesNotShow;
    out.push_back(v);
  }
  out.insert(out.end(), controls.begin(), controls.end());
  return out;
}

namespace {

// one panel's series: the mean curve of `label` on `env` over env steps, with its band
std::optional<Series> ReturnSeries(const Runs& runs, const std::string& env,
                                   const std::string& label, const std::vector<double>& grid,
                                   const DegenerateOptions& o) {
  const Runs g = Select(runs, env, label);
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
  const Runs g = Select(runs, env, label);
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

}  // namespace

DegenerateRendering RenderDegenerate(const std::vector<ChainVerdict>& verdicts,
                                     const std::vector<const ReportRun*>& runs,
                                     const DegenerateOptions& o) {
  DegenerateRendering out;
  // the report's colours; alone, the chains' labels in order of appearance
  LabelPalette palette = o.palette;
  if (palette.labels().empty()) {
    std::vector<std::string> labels;
    for (const ReportRun* r : runs) {
      if (std::find(labels.begin(), labels.end(), LabelOf(*r)) == labels.end()) {
        labels.push_back(LabelOf(*r));
      }
    }
    palette = LabelPalette(std::move(labels));
  }
  out.paragraphs.push_back(fmt::format(
      "The verdict, by a rule fixed before the runs (reports/degenerate_section.h): with U the "
      "exact return of the uniform behaviour policy and {} percentile bootstrap CIs of the mean "
      "final return over at least {} seeds, a chain where every buffer state has one action shows "
      "the case if and only if {}'s mean final agreement with the buffer actions is at least {}, "
      "the upper CI of its return is at most U + {} (1 − U), the lower CI of {}'s return is at "
      "least U + {} (1 − U), and on the control ({}) the same {} with the same settings and budget "
      "has a lower CI of at least U + {} (1 − U).",
      fmt::format("{:g} %", o.confidence * 100), kMinSeeds, o.awr_label,
      FormatNumber(kCloneAgreement), FormatNumber(kFlatFraction), o.qwr_label,
      FormatNumber(kImproveFraction), core::Join(o.control_envs), o.awr_label,
      FormatNumber(kImproveFraction)));
  out.table_columns = {"env",        "role",       "verdict",       "U",
                       "agreement",  "AWR return", "AWR CI",        "behaviour return",
                       "QWR return", "QWR CI",     "seeds (fewest)"};
  out.verdict_csv =
      "env,verdict,agreement,awr_return,behaviour_return,qwr_return,n_seeds,uniform_return,"
      "awr_ci_lo,awr_ci_hi,qwr_ci_lo,qwr_ci_hi,control\n";
  auto num = [](double v) { return std::isnan(v) ? std::string() : fmt::format("{:.10g}", v); };
  for (const ChainVerdict& v : verdicts) {
    out.paragraphs.push_back(fmt::format("{} ({}): {}. {}.", v.env,
                                         v.control ? "control" : "every state has one action",
                                         VerdictName(v.verdict), core::Join(v.reasons, "; ")));
    out.table_rows.push_back(
        {v.env, v.control ? "control" : "premise", std::string(VerdictName(v.verdict)),
         F(v.uniform_return), F(v.agreement), F(v.awr.mean),
         fmt::format("[{}, {}]", F(v.awr.lo), F(v.awr.hi)), F(v.behaviour.mean), F(v.qwr.mean),
         fmt::format("[{}, {}]", F(v.qwr.lo), F(v.qwr.hi)), std::to_string(v.n_seeds)});
    out.verdict_csv += fmt::format(
        "{},{},{},{},{},{},{},{},{},{},{},{},{}\n", v.env, VerdictName(v.verdict), num(v.agreement),
        num(v.awr.mean), num(v.behaviour.mean), num(v.qwr.mean), v.n_seeds, num(v.uniform_return),
        num(v.awr.lo), num(v.awr.hi), num(v.qwr.lo), num(v.qwr.hi), v.control ? "true" : "false");

    // the chain's one figure: every AWR label's agreement per iteration beside every label's
    // return over env steps, each label in the report's colour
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
    constexpr int kPanelWidth = 560;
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
        fmt::format("{:g} %", o.confidence * 100));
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
      line(fmt::format("U = {} (uniform policy)", F(u)), u, 0);
      if (!v.control) {
        line(fmt::format("U + {} (1 − U): stays at or below", FormatNumber(kFlatFraction)),
             u + kFlatFraction * (1 - u), 1);
      }
      line(fmt::format("U + {} (1 − U): improves", FormatNumber(kImproveFraction)),
           u + kImproveFraction * (1 - u), 2);
    }
    returns.caption =
        fmt::format("Mean over seeds, {} bands; U: uniform policy. Verdict: {}.",
                    fmt::format("{:g} %", o.confidence * 100), VerdictName(v.verdict));
    out.figures.push_back({"degenerate_verdict_" + v.env, v.env + ": agreement and returns",
                           SideBySide(LinePlotSvg(agreement), LinePlotSvg(returns))});
  }

  // Theorem 2: the actor update reaches π* on the enumerated chain
  const Theorem2Options t2;
  const Theorem2Result r = RunTheorem2(t2);
  PlotSpec kl;
  kl.title = "Theorem 2: KL(π* ‖ π) per QWR actor step (enumerated chain)";
  kl.x_label = "actor steps";
  kl.y_label = "log10 KL (nats)";
  std::vector<double> steps, log_kl;
  out.theorem2_csv = "actor_step,kl\n";
  for (size_t t = 0; t < r.kl.size(); ++t) {
    out.theorem2_csv += fmt::format("{},{:.10g}\n", t, r.kl[t]);
    steps.push_back(static_cast<double>(t));
    log_kl.push_back(std::log10(std::max(r.kl[t], 1e-12)));
  }
  kl.series.push_back({"mean over the 20 states", steps, log_kl, {}, {}, {}});
  kl.series.push_back({"0.01 nats", {0.0, steps.back()}, {-2.0, -2.0}, {}, {}, ReferenceStyle(0)});
  kl.caption = fmt::format(
      "The production QWR actor update (qwr::ActorCoefficients, then Actor::Step; Adam {}, "
      "actions enumerated) on a table of logits over the chain's 20 grid states, with μ(right) = "
      "{}, the exact Q_μ (γ = {}, no time limit) in place of a converged critic, β = {}, "
      "normalize_advantages = false, no weight clip. Computed when the report is built.",
      FormatNumber(t2.actor_lr), FormatNumber(t2.mu_right), FormatNumber(t2.gamma),
      FormatNumber(t2.beta));
  out.theorem2_figures.push_back({"theorem2_kl", kl.title, LinePlotSvg(kl)});
  double top = 0;
  for (double p : r.pi_star_right) top = std::max(top, p);
  out.theorem2_paragraphs.push_back(fmt::format(
      "Theorem 2 (appendix A.3 of the QWR paper): with states from one behaviour policy μ and "
      "its Q_μ, QWR's actor update converges to π* = μ exp((Q_μ − V_μ) / β) / Z, whether or not "
      "states repeat. On the enumerated chain (π*(right | s) from {} far from the goal to {} "
      "beside it) the mean KL(π* ‖ π) over the states falls from {} nats before the first step to "
      "{} nats after {} actor steps ({} 0.01 nats); theorem2_kl.csv holds every step.",
      F(*std::min_element(r.pi_star_right.begin(), r.pi_star_right.end())), F(top), F(r.kl.front()),
      F(r.kl.back()), t2.actor_steps, r.kl.back() <= 0.01 ? "<=" : ">"));
  return out;
}

}  // namespace qwr::reports
