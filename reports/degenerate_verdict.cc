// The state-determines-action verdict as data (degenerate_section.h): each chain's groups of
// final returns, their sufficiency, and the conditions of the rule with their numbers.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <set>
#include <utility>

#include "core/rng.h"
#include "core/strings.h"
#include "reports/cells.h"
#include "reports/degenerate_section.h"
#include "reports/sections.h"
#include "reports/statistics.h"

namespace qwr::reports {
namespace {

GroupResult Group(const Runs& runs, const std::string& env, const std::string& label,
                  const DegenerateOptions& o) {
  GroupResult g;
  g.label = label;
  std::vector<double> scores;
  for (const ReportRun* r : SelectRuns(runs, env, label)) {
    if (auto s = ScoreAt(*r, r->budget)) scores.push_back(*s);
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

// the condition "lower CI of `g` >= U + kImproveFraction (1 - U)", with its sentence
bool Improves(const GroupResult& g, double u, const std::string& env, std::string& reason) {
  const double line = u + kImproveFraction * (1 - u);
  const bool ok = g.lo >= line;
  reason =
      fmt::format("{} on {}: lower CI of the final return {} {} U + {} (1 − U) = {} {}", g.label,
                  env, CellNumber(g.lo), ok ? ">=" : "<", FormatNumber(kImproveFraction),
                  CellNumber(line), ok ? "(improves)" : "(does not improve enough)");
  return ok;
}

// the chain runs and the one memorizing AWR label the rule is about (empty: none), with the
// reason when there is not exactly one
struct Setup {
  const Runs& runs;
  const DegenerateOptions& o;
  std::string awr_label;
  std::string problem;  // empty: exactly one memorizing AWR label
};

Setup MakeSetup(const Runs& runs, const DegenerateOptions& o) {
  Setup setup{runs, o, "", ""};
  const std::vector<std::string> labels = Ordered(
      Filter(runs, [&](const ReportRun& r) { return IsMemorizingAwr(LabelOf(r), r.algo, o); }),
      LabelOf);
  if (labels.size() == 1) {
    setup.awr_label = labels.front();
  } else if (labels.empty()) {
    setup.problem =
        "no memorizing AWR runs (awr labels other than " +
        (o.smooth_labels.empty() ? std::string("(none)") : core::Join(o.smooth_labels)) + ")";
  } else {
    setup.problem = "several memorizing AWR labels (" + core::Join(labels) +
                    "): the rule is "
                    "about one";
  }
  return setup;
}

// an env's groups, before any condition is checked
ChainVerdict Base(const Setup& s, const std::string& env) {
  ChainVerdict v;
  v.env = env;
  v.control = IsControl(env, s.o);
  const auto u = s.o.uniform_returns.find(env);
  v.uniform_return = u == s.o.uniform_returns.end() ? kNaN : u->second;
  v.awr = Group(s.runs, env, s.awr_label, s.o);
  v.behaviour = Group(s.runs, env, s.o.behaviour_label, s.o);
  v.qwr = Group(s.runs, env, s.o.qwr_label, s.o);
  v.agreement = FinalAgreement(SelectRuns(s.runs, env, s.awr_label));
  return v;
}

// what makes an env's data insufficient (empty: sufficient); sets v.n_seeds
std::vector<std::string> Missing(const Setup& s, ChainVerdict& v, bool need_qwr) {
  std::vector<std::string> out;
  if (std::isnan(v.uniform_return)) out.push_back(v.env + " has no exact uniform return");
  if (!s.problem.empty()) out.push_back(s.problem);
  std::vector<const GroupResult*> groups = {&v.awr, &v.behaviour};
  if (!s.problem.empty()) groups.erase(groups.begin());  // no AWR label to count
  if (need_qwr) groups.push_back(&v.qwr);
  for (const GroupResult* g : groups) {
    if (g->n < kMinSeeds) {
      out.push_back(fmt::format("{} has {} done runs labelled {} (needs {})", v.env, g->n, g->label,
                                kMinSeeds));
    }
  }
  if (!v.control && s.problem.empty() && std::isnan(v.agreement)) {
    out.push_back(v.env + ": " + s.awr_label + " recorded no buffer_action_agreement");
  }
  v.n_seeds = std::min(v.awr.n, v.behaviour.n);
  if (need_qwr) v.n_seeds = std::min(v.n_seeds, v.qwr.n);
  return out;
}

// the AWR runs' settings and budgets, to check that the control uses the same
std::set<std::pair<std::string, int64_t>> AwrSetup(const Setup& s, const std::string& env) {
  std::set<std::pair<std::string, int64_t>> out;
  for (const ReportRun* r : SelectRuns(s.runs, env, s.awr_label)) {
    out.insert({r->settings, r->budget});
  }
  return out;
}

// a control chain's row: condition 4 on it
ChainVerdict ControlVerdict(const Setup& s, const std::string& env) {
  ChainVerdict v = Base(s, env);
  v.reasons = Missing(s, v, /*need_qwr=*/false);
  if (v.reasons.empty()) {
    std::string reason;
    const bool ok = Improves(v.awr, v.uniform_return, env, reason);
    v.reasons.push_back(reason);
    v.verdict = ok ? Verdict::kShows : Verdict::kDoesNotShow;
  }
  return v;
}

// a premise chain's row: conditions 1 to 4
ChainVerdict PremiseVerdict(const Setup& s, const std::string& env,
                            const std::vector<ChainVerdict>& controls) {
  const DegenerateOptions& o = s.o;
  ChainVerdict v = Base(s, env);
  v.reasons = Missing(s, v, /*need_qwr=*/true);
  if (controls.empty())
    v.reasons.push_back("no control chain (" + core::Join(o.control_envs) + ")");
  for (const ChainVerdict& c : controls) {
    if (c.verdict == Verdict::kInsufficient) {
      v.reasons.push_back("the control " + c.env + " is insufficient");
    } else if (AwrSetup(s, c.env) != AwrSetup(s, env)) {
      v.reasons.push_back(s.awr_label + " has other settings or budgets on " + c.env + " than on " +
                          env);
    }
    v.n_seeds = std::min(v.n_seeds, c.n_seeds);
  }
  if (!v.reasons.empty()) return v;
  const double u = v.uniform_return;
  const bool clones = v.agreement >= kCloneAgreement;
  v.reasons.push_back(
      fmt::format("{} on {}: mean final agreement with the buffer actions {} {} {} {}", s.awr_label,
                  env, CellNumber(v.agreement), clones ? ">=" : "<", FormatNumber(kCloneAgreement),
                  clones ? "(clones the buffer)" : "(does not clone the buffer)"));
  const double flat_line = u + kFlatFraction * (1 - u);
  const bool flat = v.awr.hi <= flat_line;
  v.reasons.push_back(fmt::format(
      "{} on {}: upper CI of the final return {} {} U + {} (1 − U) = {} {}", s.awr_label, env,
      CellNumber(v.awr.hi), flat ? "<=" : ">", FormatNumber(kFlatFraction), CellNumber(flat_line),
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
  return v;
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

bool IsMemorizingAwr(const std::string& label, const std::string& algo,
                     const DegenerateOptions& options) {
  const auto& s = options.smooth_labels;
  return core::Lowercase(algo) == "awr" && std::find(s.begin(), s.end(), label) == s.end();
}

std::vector<ChainVerdict> ComputeDegenerateVerdicts(const std::vector<const ReportRun*>& runs,
                                                    const DegenerateOptions& o) {
  std::vector<std::string> premise, control;
  for (const ReportRun* r : runs) {
    auto& list = IsControl(r->env, o) ? control : premise;
    if (std::find(list.begin(), list.end(), r->env) == list.end()) list.push_back(r->env);
  }
  const Setup setup = MakeSetup(runs, o);
  std::vector<ChainVerdict> controls;
  for (const std::string& env : control) controls.push_back(ControlVerdict(setup, env));
  std::vector<ChainVerdict> out;
  for (const std::string& env : premise) out.push_back(PremiseVerdict(setup, env, controls));
  out.insert(out.end(), controls.begin(), controls.end());
  return out;
}

}  // namespace qwr::reports
