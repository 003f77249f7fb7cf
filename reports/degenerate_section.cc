// The state-determines-action section of the page (degenerate_section.h): Theorem 1 and the
// chains' roles, the verdict and the Theorem 2 check as rendered, one subsection per chain (its
// iterations, final returns and generated explanation) and the contrast between the chains.
#include "reports/degenerate_section.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <set>
#include <utility>

#include "core/rng.h"
#include "core/strings.h"
#include "reports/cells.h"
#include "reports/sections.h"
#include "reports/statistics.h"

namespace qwr::reports {
namespace {

// label → (iteration, mean agreement) of its last recorded agreement
using LastAgreement = std::map<std::string, std::pair<int, double>>;

// what one chain showed, for the contrast between the chains
struct ChainOutcome {
  std::string env;
  bool control = false;
  bool compared = false;    // some memorizing AWR label was compared with the behaviour
  bool awr_above = false;   // and one of them is above it
  bool awr_clones = false;  // every memorizing AWR label's agreement reached the threshold
  bool agreement = false;   // some memorizing AWR label recorded its agreement
};

// a group of runs of one label on one chain
struct ChainGroup {
  std::string label;
  std::string algo;
  std::vector<double> scores;
};

bool IsControl(const ReportContext& ctx, const std::string& env) {
  const auto& c = ctx.options.degenerate_control_envs;
  return std::find(c.begin(), c.end(), env) != c.end();
}

// the verdict and the Theorem 2 check (reports/degenerate_section.h), placed on the page
void DegenerateVerdict(ReportContext& ctx, const Runs& chain) {
  const DegenerateOptions o = ctx.DegenerateOpts();
  const DegenerateRendering r = RenderDegenerate(ComputeDegenerateVerdicts(chain, o), chain, o);
  ctx.doc.Heading(3, "Verdict", "degenerate-verdict");
  for (const std::string& p : r.paragraphs) ctx.doc.Paragraph(p);
  Table t;
  t.id = "degenerate_verdict_table";
  t.title = "State determines action: the verdict per chain (degenerate_verdict.csv)";
  t.columns = r.table_columns;
  t.rows = r.table_rows;
  t.no_csv = true;  // degenerate_verdict.csv holds it, one value per column
  ctx.doc.AddTable(t);
  ctx.doc.RawCsv("degenerate_verdict", r.verdict_csv);
  for (const auto& f : r.figures) ctx.doc.AddPlot(f.svg, f.stem, f.title);
  ctx.doc.Heading(3, "Theorem 2: the actor update reaches pi*", "theorem2");
  if (!ctx.data.theorem2) {
    ctx.doc.Paragraph(
        "Not computed: the report's data holds no Theorem 2 result (qwr report "
        "computes it).",
        "note");
    return;
  }
  const Theorem2Rendering t2 = RenderTheorem2(*ctx.data.theorem2);
  for (const std::string& p : t2.paragraphs) ctx.doc.Paragraph(p);
  for (const auto& f : t2.figures) ctx.doc.AddPlot(f.svg, f.stem, f.title);
  ctx.doc.RawCsv("theorem2_kl", t2.csv);
}

// the per-iteration means of the two statistics, per AWR label of the chain; returns each
// label's last (iteration, mean agreement)
LastAgreement IterationsTable(ReportContext& ctx, const std::string& env, const Runs& runs) {
  const Runs awr =
      Filter(runs, [](const ReportRun& r) { return core::Lowercase(r.algo) == "awr"; });
  const std::vector<std::string> awr_labels = Ordered(awr, LabelOf);
  Table it;
  it.id = "degenerate_iterations";
  it.title = env +
             ": AWR per iteration (mean over runs; long runs thinned here, every "
             "iteration in degenerate_iterations.csv)";
  it.columns = {
      "env", "label", "iteration", "runs", "buffer_action_agreement", "buffer_action_logprob"};
  it.csv_columns = it.columns;
  // (the agreement is plotted once, in the chain's figure of the verdict section)
  LastAgreement last_agreement;
  for (const std::string& label : awr_labels) {
    const Runs g = Filter(awr, [&](const ReportRun& r) { return LabelOf(r) == label; });
    std::set<int> iterations;
    for (const ReportRun* r : g) {
      for (const IterationStat& s : r->iteration_stats) {
        if (s.key == "buffer_action_agreement" || s.key == "buffer_action_logprob") {
          iterations.insert(s.iteration);
        }
      }
    }
    if (iterations.empty()) continue;
    const std::vector<int> iters(iterations.begin(), iterations.end());
    std::map<std::string, std::vector<std::vector<double>>> per_key;
    for (const std::string key : {"buffer_action_agreement", "buffer_action_logprob"}) {
      for (const ReportRun* r : g) {
        std::vector<double> v(iters.size(), kNaN);
        for (const IterationStat& s : r->iteration_stats) {
          if (s.key != key) continue;
          const auto pos =
              std::lower_bound(iters.begin(), iters.end(), s.iteration) - iters.begin();
          v[static_cast<size_t>(pos)] = s.value;
        }
        per_key[key].push_back(std::move(v));
      }
    }
    core::Rng rng = ctx.Stream("degenerate/" + env + "/" + label + "/iterations");
    const CurveBand a =
        BootstrapMeanCurve(per_key["buffer_action_agreement"], ctx.options.comparison_reps, rng,
                           ctx.options.confidence);
    const CurveBand l = BootstrapMeanCurve(
        per_key["buffer_action_logprob"], ctx.options.comparison_reps, rng, ctx.options.confidence);
    // the page shows about kPageIterations evenly spaced iterations and the last one
    constexpr size_t kPageIterations = 8;
    const size_t stride = (iters.size() + kPageIterations - 1) / kPageIterations;
    for (size_t i = 0; i < iters.size(); ++i) {
      const int n = std::max(a.n[i], l.n[i]);
      it.csv_rows.push_back({env, label, std::to_string(iters[i]), std::to_string(n),
                             CsvNumber(a.mean[i]), CsvNumber(l.mean[i])});
      if (i % stride == 0 || i + 1 == iters.size()) {
        it.rows.push_back({Txt(env), Txt(label), Int(iters[i]), Int(n), CellNumber(a.mean[i]),
                           CellNumber(l.mean[i])});
      }
      if (!std::isnan(a.mean[i])) last_agreement[label] = {iters[i], a.mean[i]};
    }
  }
  ctx.doc.AddTable(it);

  return last_agreement;
}

// the final returns of every AWR and QWR label and the behaviour policy on the chain: the
// groups other than the behaviour policy, and the behaviour policy's (if any)
std::pair<std::vector<ChainGroup>, std::optional<ChainGroup>> ReturnsTable(ReportContext& ctx,
                                                                           const std::string& env,
                                                                           const Runs& runs) {
  const DegenerateOptions o = ctx.DegenerateOpts();
  Table ret;
  ret.id = "degenerate_returns";
  ret.title = fmt::format(
      "{}: final returns ({} percentile bootstrap CI of the mean, as the verdict's rule)", env,
      Ci(ctx.options.confidence));
  ret.columns = {"env",
                 "label",
                 "algo",
                 "role",
                 "n",
                 "mean ± std",
                 "mean " + Ci(ctx.options.confidence) + " CI"};
  ret.csv_columns = {"env", "label", "algo", "role", "n", "mean", "std", "ci_lo", "ci_hi"};
  std::vector<ChainGroup> groups;
  std::optional<ChainGroup> behaviour;
  for (const std::string& label : Ordered(runs, LabelOf)) {
    const Runs g = Filter(runs, [&](const ReportRun& r) { return LabelOf(r) == label; });
    const std::string algo = core::Lowercase(g.front()->algo);
    const bool is_behaviour = ctx.IsBehaviour(label);
    if (!is_behaviour && algo != "awr" && algo != "qwr") continue;
    ChainGroup grp{label, algo, Scores(g, {})};
    if (grp.scores.empty()) continue;
    const std::string role = is_behaviour                      ? "behaviour"
                             : IsMemorizingAwr(label, algo, o) ? "memorizing AWR"
                             : algo == "awr"                   ? "smooth AWR"
                                                               : "QWR";
    core::Rng rng = ctx.Stream("degenerate/" + env + "/" + label);
    const Estimate ci = StratifiedBootstrap(
        {grp.scores}, [](const TaskScores& x) { return Mean(x[0]); }, ctx.options.comparison_reps,
        rng, ctx.options.confidence);
    ret.rows.push_back({Txt(env), Txt(label), Txt(g.front()->algo), Txt(role),
                        Int(static_cast<int64_t>(grp.scores.size())),
                        PlusMinus(Mean(grp.scores), StdDev(grp.scores)), Bracket(ci.lo, ci.hi)});
    ret.csv_rows.push_back({env, label, g.front()->algo, role, std::to_string(grp.scores.size()),
                            CsvNumber(Mean(grp.scores)), CsvNumber(StdDev(grp.scores)),
                            CsvNumber(ci.lo), CsvNumber(ci.hi)});
    if (is_behaviour) {
      behaviour = grp;
    } else {
      groups.push_back(grp);
    }
  }
  ctx.doc.AddTable(ret);
  return {groups, behaviour};
}

// the generated explanation of one chain, from the numbers; fills `outcome`
std::string Explain(const ReportContext& ctx, ChainOutcome& outcome,
                    const LastAgreement& last_agreement, const std::vector<ChainGroup>& groups,
                    const std::vector<double>* behaviour) {
  constexpr double kCloneThreshold = kCloneAgreement;  // the verdict's threshold
  const DegenerateOptions o = ctx.DegenerateOpts();
  const std::string& env = outcome.env;
  const std::string& behaviour_label = ctx.options.behaviour_label;
  std::vector<std::string> parts;
  bool consistent = true, decided = false;
  outcome.awr_clones = true;
  for (const ChainGroup& g : groups) {
    if (!IsMemorizingAwr(g.label, g.algo, o)) continue;
    const auto found = last_agreement.find(g.label);
    if (found == last_agreement.end()) {
      parts.push_back(g.label +
                      " recorded no buffer_action_agreement, so cloning cannot be checked.");
      continue;
    }
    const auto [iteration, value] = found->second;
    const bool clones = value >= kCloneThreshold;
    outcome.agreement = true;
    outcome.awr_clones = outcome.awr_clones && clones;
    std::string verdict;
    if (outcome.control) {
      verdict = clones ? "it clones the buffer even though states repeat here"
                       : "states repeat here with both actions, so cloning is not forced";
    } else {
      decided = true;
      consistent = consistent && clones;
      verdict = clones ? fmt::format("at least {}, {} clones the buffer as predicted",
                                     FormatNumber(kCloneThreshold), g.label)
                       : fmt::format("below {}, {} does not clone the buffer as predicted",
                                     FormatNumber(kCloneThreshold), g.label);
    }
    parts.push_back(
        fmt::format("At iteration {} {}'s actions agree with the buffer actions in {} of "
                    "states (mean over runs): {}.",
                    iteration, g.label, FormatNumber(value), verdict));
  }
  if (!outcome.agreement) outcome.awr_clones = false;
  if (behaviour == nullptr) {
    parts.push_back("There are no " + behaviour_label +
                    " runs, so returns cannot be compared with the behaviour policy.");
  }
  for (const ChainGroup& g : groups) {
    if (behaviour == nullptr) break;
    core::Rng rng = ctx.Stream("degenerate/" + env + "/" + g.label + "/vs-behaviour");
    const Estimate d = BootstrapMeanDifference(g.scores, *behaviour, ctx.options.comparison_reps,
                                               rng, ctx.options.confidence);
    const bool above = d.lo > 0.0, below = d.hi < 0.0;
    const bool memorizing = IsMemorizingAwr(g.label, g.algo, o);
    std::string verdict;
    if (memorizing && !outcome.control) {
      decided = true;
      consistent = consistent && !above;
      verdict = above ? g.label + " is above the behaviour policy, which contradicts the prediction"
                      : g.label + " does not exceed the behaviour policy, as predicted";
    } else {
      const std::string who =
          g.label + (memorizing ? ""
                                : (g.algo == "awr" ? " (smooth, not bound by Theorem 1)"
                                                   : " (not bound by Theorem 1)"));
      verdict = above ? who + " improves on the behaviour policy"
                      : (below ? who + " is below the behaviour policy"
                               : who + "'s improvement over the behaviour policy is not resolved");
    }
    if (memorizing) {
      outcome.compared = true;
      outcome.awr_above = outcome.awr_above || above;
    }
    parts.push_back(fmt::format("{} − {}: {} ({} CI [{}, {}]): {}.", g.label, behaviour_label,
                                FormatNumber(d.point), Ci(ctx.options.confidence),
                                FormatNumber(d.lo), FormatNumber(d.hi), verdict));
  }
  if (outcome.control) {
    parts.push_back(env +
                    " is the control: Theorem 1 makes no prediction here; see the contrast "
                    "below.");
  } else if (decided) {
    parts.push_back(consistent ? "The data is consistent with Theorem 1 on " + env + "."
                               : "The data does not show what Theorem 1 predicts on " + env + ".");
  } else {
    parts.push_back("The data is insufficient to check Theorem 1 on " + env + ".");
  }
  return core::Join(parts, " ");
}

// one chain's subsection: its iterations, its final returns and their explanation
ChainOutcome ChainEnv(ReportContext& ctx, const std::string& env, const Runs& runs) {
  ChainOutcome outcome;
  outcome.env = env;
  outcome.control = IsControl(ctx, env);
  ctx.doc.Heading(3,
                  env + (outcome.control ? " (control: states repeat)" : " (states never repeat)"));
  const LastAgreement last_agreement = IterationsTable(ctx, env, runs);
  const auto [groups, behaviour] = ReturnsTable(ctx, env, runs);
  ctx.doc.Paragraph(
      Explain(ctx, outcome, last_agreement, groups, behaviour ? &behaviour->scores : nullptr));
  return outcome;
}

// the chains side by side: the memorizing AWR should improve only where states repeat
void Contrast(ReportContext& ctx, const std::vector<ChainOutcome>& outcomes) {
  std::vector<std::string> premise_above, premise_flat, control_above, control_flat;
  for (const ChainOutcome& o : outcomes) {
    if (!o.compared) continue;
    auto& list = o.control ? (o.awr_above ? control_above : control_flat)
                           : (o.awr_above ? premise_above : premise_flat);
    list.push_back(o.env);
  }
  const bool have_premise = !premise_above.empty() || !premise_flat.empty();
  const bool have_control = !control_above.empty() || !control_flat.empty();
  std::string text;
  if (!have_premise || !have_control) {
    text =
        "Contrast: needs the memorizing AWR and the behaviour policy on both a chain where "
        "states never repeat and the control; " +
        std::string(have_premise ? "the control is missing."
                                 : "the continuous chain is "
                                   "missing.");
  } else if (!premise_above.empty()) {
    text =
        "Contrast: the memorizing AWR improves on the behaviour policy where states never "
        "repeat (" +
        core::Join(premise_above) + "), against Theorem 1.";
  } else if (!control_above.empty()) {
    text = "Contrast: the memorizing AWR improves on the behaviour policy where states repeat (" +
           core::Join(control_above) + ") but not where they never repeat (" +
           core::Join(premise_flat) + "): the contrast Theorem 1 predicts.";
  } else {
    text = "Contrast: the memorizing AWR improves on the behaviour policy on neither chain (" +
           core::Join(premise_flat) + "; control " + core::Join(control_flat) +
           "), so its flat return where states never repeat is not specific to that premise "
           "(the budget may be too short for AWR to improve at all).";
  }
  ctx.doc.Paragraph(text);
}

}  // namespace

void DegenerateSection(ReportContext& ctx) {
  const Runs chain = ctx.ChainRuns();
  if (chain.empty()) return;
  const std::vector<std::string> envs = Ordered(chain, [](const ReportRun& r) { return r.env; });
  std::vector<std::string> control_envs, premise_envs;
  for (const std::string& env : envs)
    (IsControl(ctx, env) ? control_envs : premise_envs).push_back(env);
  ctx.doc.Heading(2, "State determines action (Theorem 1)", "degenerate");
  ctx.doc.Paragraph(
      "Theorem 1 of the QWR paper: when every state in the replay buffer occurs with a single "
      "action (the state determines the action), AWR's advantage-weighted regression has the "
      "buffer action as its only target in each state, whatever the weights, so a policy that "
      "can fit each state separately (a memorizing policy, e.g. high-bandwidth Fourier "
      "features) converges to the behaviour policy: its agreement with buffer actions and the "
      "log-probability of buffer actions rise, and its return cannot exceed the behaviour "
      "policy's. A smooth policy shares its parameters across nearby states and is not bound "
      "by the theorem. QWR samples actions from the stored policy and weights them by a "
      "learned Q-function, so it is not bound to the buffer actions and can improve.");
  std::vector<std::string> setup;
  if (!premise_envs.empty()) {
    setup.push_back("On " + core::Join(premise_envs) +
                    " the start state is continuous, so states never repeat and the premise "
                    "holds: the memorizing AWR is predicted to stay at the behaviour policy.");
  }
  if (!control_envs.empty()) {
    setup.push_back("On " + core::Join(control_envs) +
                    " (the control) states repeat on a grid and are seen with both actions, "
                    "so the premise does not hold and AWR may improve.");
  }
  setup.push_back(fmt::format(
      "Roles: awr labels other than {} are taken to memorize; the behaviour policy is the label "
      "{}.",
      ctx.options.degenerate_smooth_labels.empty()
          ? std::string("(none)")
          : core::Join(ctx.options.degenerate_smooth_labels),
      ctx.options.behaviour_label));
  ctx.doc.Paragraph(core::Join(setup, " "));
  DegenerateVerdict(ctx, chain);
  std::vector<ChainOutcome> outcomes;
  for (const std::string& env : envs) {
    outcomes.push_back(
        ChainEnv(ctx, env, Filter(chain, [&](const ReportRun& r) { return r.env == env; })));
  }
  Contrast(ctx, outcomes);
}

// the state-determines-action verdict in one sentence, with distinct words for the premise
// (AWR stays at the behaviour policy) and the control (AWR improves)
std::string DegenerateSentence(const ReportContext& ctx) {
  const Runs chain = ctx.ChainRuns();
  if (chain.empty()) return "";
  const DegenerateOptions o = ctx.DegenerateOpts();
  const std::vector<ChainVerdict> verdicts = ComputeDegenerateVerdicts(chain, o);
  std::vector<std::string> parts;
  for (const ChainVerdict& v : verdicts) {
    const double flat = v.uniform_return + kFlatFraction * (1.0 - v.uniform_return);
    const double improve = v.uniform_return + kImproveFraction * (1.0 - v.uniform_return);
    if (v.awr.n == 0) {
      parts.push_back(fmt::format("{}: no {} runs", v.env,
                                  v.awr.label.empty() ? "memorizing AWR" : v.awr.label));
      continue;
    }
    const std::string what = v.control
                                 ? (v.awr.lo >= improve ? "AWR improves" : "AWR does not improve")
                                 : (v.awr.hi <= flat ? "AWR stays at the behaviour policy"
                                                     : "AWR does not stay at the behaviour policy");
    parts.push_back(fmt::format(
        "{} ({}): {} (return {} [{}, {}], behaviour policy {}, threshold {} {}; agreement {})",
        v.env, v.control ? "control" : "premise", what, FormatNumber(v.awr.mean),
        FormatNumber(v.awr.lo), FormatNumber(v.awr.hi), FormatNumber(v.uniform_return),
        v.control ? ">=" : "<=", FormatNumber(v.control ? improve : flat),
        FormatNumber(v.agreement)));
  }
  const Verdict first = verdicts.empty() ? Verdict::kInsufficient : verdicts.front().verdict;
  return fmt::format("State determines action (Theorem 1): the verdict is {}. {}.",
                     VerdictName(first), core::Join(parts, "; "));
}

}  // namespace qwr::reports
