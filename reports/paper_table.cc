// The paper's Table 1 beside ours as data (paper_table.h): the cells, their verdicts (Holm over
// the judged cells) and the claim per env; MinAtar beside the paper's Atari values.
#include "reports/paper_table.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <optional>
#include <set>

#include "core/strings.h"
#include "reports/cells.h"
#include "reports/statistics.h"
#include "reports/svg.h"

namespace qwr::reports {
namespace {

using Runs = std::vector<const ReportRun*>;

// the evaluation score at `step`: the last evaluation at or before it, for runs that trained
// at least that long
std::optional<double> EvalScoreAt(const ReportRun& run, int64_t step) {
  if (run.budget < step) return std::nullopt;
  std::optional<double> score;
  for (const EvalPoint& e : run.evals) {
    if (e.env_steps <= step) score = e.mean_return;
  }
  return score;
}

std::optional<double> TrainScoreAt(const ReportRun& run, int64_t step) {
  double sum = 0.0;
  int64_t n = 0;
  for (const TrainingEpisode& e : run.episodes) {
    if (e.env_steps <= step - kTrainingScoreWindow || e.env_steps > step) continue;
    sum += e.ret;
    ++n;
  }
  if (n == 0) return std::nullopt;
  return sum / static_cast<double>(n);
}

using core::CsvLine;

}  // namespace

double AliveBonus(const std::string& env) {
  const std::string e = core::Lowercase(env);
  if (e == "hopper" || e == "walker2d") return 1.0;
  if (e == "humanoid") return 5.0;
  return 0.0;  // HalfCheetah pays none
}

double EvalLengthAt(const ReportRun& run, int64_t step) {
  double len = kNaN;
  for (const IterationStat& s : run.iteration_stats) {
    if (s.key == "eval/mean_length" && s.env_steps <= step) len = s.value;
  }
  return len;
}

bool AliveBonusOnly(const Runs& runs, int64_t step) {
  if (runs.empty()) return false;
  std::vector<double> returns;
  for (const ReportRun* r : runs) {
    const double bonus = AliveBonus(r->env);
    const double len = EvalLengthAt(*r, step);
    const auto score = EvalScoreAt(*r, step);
    if (bonus == 0.0 || std::isnan(len) || !score) return false;
    if (len < static_cast<double>(kMujocoTimeLimit)) return false;
    returns.push_back(*score);
  }
  const double mean = Mean(returns);
  const double bonus_part = AliveBonus(runs.front()->env) * static_cast<double>(kMujocoTimeLimit);
  return mean - bonus_part < kStandStillFraction * mean;
}

namespace {

// the envs of the paper's table, in the reference's order
std::vector<std::string> PaperEnvs(const std::vector<ReferenceRow>& reference,
                                   const PaperTableOptions& options) {
  std::vector<std::string> envs;
  for (const ReferenceRow& row : reference) {
    if (row.source == options.source &&
        std::find(envs.begin(), envs.end(), row.env) == envs.end()) {
      envs.push_back(row.env);
    }
  }
  return envs;
}

// the label of a paper column on `env`: the preferred configuration of a split label
std::string Resolve(const std::vector<ConfigurationSplit>& splits, const std::string& env,
                    const std::string& label) {
  for (const ConfigurationSplit& s : splits) {
    if (core::Lowercase(s.suite) == "mujoco" && s.env == env && s.label == label)
      return s.preferred;
  }
  return label;
}

// one cell: our runs of `label` on `env` beside the paper's value of `algorithm`, not judged yet
PaperCell ComputeCell(const Runs& runs, const std::vector<ReferenceRow>& reference,
                      const std::string& env, const std::string& label,
                      const std::string& algorithm, const PaperTableOptions& options) {
  PaperCell c;
  c.env = env;
  c.label = label;
  c.paper_algorithm = algorithm;
  for (const ReferenceRow& row : reference) {
    if (row.source == options.source && row.env == env && row.algorithm == algorithm) {
      c.paper = &row;
    }
  }
  const int64_t step = c.paper ? c.paper->env_steps : 100000;
  Runs done;
  std::vector<double> scores, train, lens;
  for (const ReportRun* r : runs) {
    if (core::Lowercase(r->suite) != "mujoco" || r->env != env || LabelOf(*r) != c.label) continue;
    ++c.runs_total;
    c.config = r->config;
    if (r->status != "done") continue;
    const auto s = EvalScoreAt(*r, step);
    if (!s) continue;
    done.push_back(r);
    scores.push_back(*s);
    if (auto t = TrainScoreAt(*r, step)) train.push_back(*t);
    lens.push_back(EvalLengthAt(*r, step));
  }
  c.ours = MomentsOf(scores);
  c.median = Median(scores);
  c.ci = TInterval(c.ours, 0.95);
  c.train_runs = static_cast<int>(train.size());
  c.train_mean = Mean(train);
  c.ep_len =
      lens.empty() || std::any_of(lens.begin(), lens.end(), [](double v) { return std::isnan(v); })
          ? kNaN
          : Mean(lens);
  c.alive_bonus_only = AliveBonusOnly(done, step);
  c.judged = c.paper != nullptr && c.paper->spread && c.paper->runs && c.ours.n >= kMinJudgedRuns;
  if (c.judged) {
    const Moments paper{c.paper->value, *c.paper->spread, *c.paper->runs};
    c.cmp = CompareWithPaper(c.ours, paper);
  }
  return c;
}

// the verdicts: Holm over every judged cell, for each reading of the paper's ±; the other cells
// pending
void JudgeCells(PaperTable& table, const PaperTableOptions& options) {
  std::vector<size_t> judged;
  std::vector<double> p, p_se;
  std::vector<PaperComparison> se_cmp;
  for (size_t i = 0; i < table.cells.size(); ++i) {
    const PaperCell& c = table.cells[i];
    if (!c.judged) continue;
    judged.push_back(i);
    p.push_back(c.cmp.p);
    se_cmp.push_back(CompareWithPaper(c.ours, {c.paper->value, *c.paper->spread, *c.paper->runs},
                                      /*paper_spread_is_se=*/true));
    p_se.push_back(se_cmp.back().p);
  }
  const std::vector<double> holm = HolmAdjust(p), holm_se = HolmAdjust(p_se);
  table.judged = static_cast<int>(judged.size());
  for (size_t k = 0; k < judged.size(); ++k) {
    PaperCell& c = table.cells[judged[k]];
    c.holm_p = holm[k];
    c.verdict = DecidePaperVerdict(c.cmp, c.holm_p);
    c.verdict_text = PaperVerdictText(c.verdict, c.ours.n);
    const PaperVerdict v_se = DecidePaperVerdict(se_cmp[k], holm_se[k]);
    c.verdict_if_se = PaperVerdictText(v_se, c.ours.n);
    if (v_se != c.verdict) ++table.changed_if_se;
    if (c.ours.n < options.seeds && c.verdict != PaperVerdict::kInconclusive) {
      c.verdict_text += fmt::format(" ({} of {} seeds)", c.ours.n, options.seeds);
    }
  }
  for (PaperCell& c : table.cells) {
    if (c.judged) continue;
    c.holm_p = kNaN;
    c.verdict_text = c.paper == nullptr
                         ? "no paper value"
                         : fmt::format("pending ({} of {} seeds)", c.ours.n, options.seeds);
  }
}

// the claim per env and AWR label, from our runs only
std::vector<PaperClaim> Claims(const PaperTable& table, const Runs& runs,
                               const std::vector<ConfigurationSplit>& splits,
                               const PaperTableOptions& options) {
  std::vector<PaperClaim> out;
  for (const std::string& env : table.envs) {
    auto scores_of = [&](const std::string& label) {
      std::vector<double> s;
      for (const PaperCell& c : table.cells) {
        if (c.env != env || c.label != label) continue;
        for (const ReportRun* r : runs) {
          if (core::Lowercase(r->suite) != "mujoco" || r->env != env || LabelOf(*r) != label ||
              r->status != "done") {
            continue;
          }
          if (auto v = EvalScoreAt(*r, c.paper ? c.paper->env_steps : 100000)) s.push_back(*v);
        }
        break;
      }
      return s;
    };
    const std::string qwr = Resolve(splits, env, options.qwr_label);
    const std::vector<double> x = scores_of(qwr);
    for (const auto& [label, algorithm] : options.columns) {
      if (algorithm != "AWR") continue;
      PaperClaim claim;
      claim.env = env;
      claim.awr_label = Resolve(splits, env, label);
      const std::vector<double> y = scores_of(claim.awr_label);
      claim.n_qwr = static_cast<int>(x.size());
      claim.n_awr = static_cast<int>(y.size());
      if (x.empty() || y.empty()) {
        claim.result.p_improve = kNaN;
        claim.result.p_value = kNaN;
        claim.text =
            fmt::format("pending ({} {} and {} {} runs)", x.size(), qwr, y.size(), claim.awr_label);
      } else {
        claim.result = JudgeClaim(x, y);
        claim.text = claim.result.holds ? "holds" : "does not hold";
      }
      out.push_back(std::move(claim));
    }
  }
  return out;
}

}  // namespace

PaperTable ComputePaperTable(const Runs& runs, const std::vector<ReferenceRow>& reference,
                             const std::vector<ConfigurationSplit>& splits,
                             const PaperTableOptions& options) {
  PaperTable table;
  table.envs = PaperEnvs(reference, options);
  for (const std::string& env : table.envs) {
    for (const auto& [label, algorithm] : options.columns) {
      table.cells.push_back(
          ComputeCell(runs, reference, env, Resolve(splits, env, label), algorithm, options));
    }
  }
  JudgeCells(table, options);
  table.claims = Claims(table, runs, splits, options);
  return table;
}

MinatarRendering RenderMinatar(const Runs& runs, const std::vector<ReferenceRow>& reference,
                               const PaperTableOptions& options) {
  MinatarRendering out;
  out.columns = {"MinAtar game", "label", "n", "ours: mean ± std", "paper (Atari, ALE)"};
  out.csv =
      CsvLine({"env", "label", "n", "mean", "std", "atari_env", "atari_value", "atari_source"});
  std::vector<std::string> envs, labels;
  for (const ReportRun* r : runs) {
    if (core::Lowercase(r->suite) != "minatar" || r->status != "done") continue;
    if (std::find(envs.begin(), envs.end(), r->env) == envs.end()) envs.push_back(r->env);
    if (std::find(labels.begin(), labels.end(), LabelOf(*r)) == labels.end()) {
      labels.push_back(LabelOf(*r));
    }
  }
  for (const std::string& env : envs) {
    for (const std::string& label : labels) {
      std::vector<double> s;
      for (const ReportRun* r : runs) {
        if (core::Lowercase(r->suite) != "minatar" || r->status != "done" || r->env != env ||
            LabelOf(*r) != label) {
          continue;
        }
        if (auto v = EvalScoreAt(*r, r->budget)) s.push_back(*v);
      }
      if (s.empty()) continue;
      const ReferenceRow* atari = nullptr;
      for (const ReferenceRow& row : reference) {
        if (row.source == options.atari_source &&
            core::Lowercase(row.env) == core::Lowercase(env) &&
            core::Lowercase(row.algorithm) == core::Lowercase(label)) {
          atari = &row;
        }
      }
      const Moments m = MomentsOf(s);
      out.rows.push_back({env, label, std::to_string(m.n), PlusMinus(m.mean, m.sd),
                          atari ? CellNumber(atari->value) + " (a different game)" : "—"});
      out.csv += CsvLine({env, label, std::to_string(m.n), CsvNumber(m.mean), CsvNumber(m.sd),
                          atari ? atari->env : "", atari ? CsvNumber(atari->value) : "",
                          atari ? atari->source : ""});
    }
  }
  return out;
}

}  // namespace qwr::reports
