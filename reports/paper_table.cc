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

using core::CsvField;
using core::CsvLine;

std::string MdCell(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '|' || c == '\\' || c == '*' || c == '_' || c == '`' || c == '<' || c == '[') {
      out += '\\';
    }
    out += c == '\n' ? ' ' : c;
  }
  return out;
}

std::string PaperText(const ReferenceRow* ref) {
  if (ref == nullptr) return "—";
  return ref->spread ? PlusMinus(ref->value, *ref->spread) : CellNumber(ref->value);
}

std::string EpLenText(double len) { return std::isnan(len) ? "not stored" : CellNumber(len); }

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

PaperTable ComputePaperTable(const Runs& runs, const std::vector<ReferenceRow>& reference,
                             const std::vector<ConfigurationSplit>& splits,
                             const PaperTableOptions& options) {
  PaperTable table;
  for (const ReferenceRow& row : reference) {
    if (row.source == options.source &&
        std::find(table.envs.begin(), table.envs.end(), row.env) == table.envs.end()) {
      table.envs.push_back(row.env);
    }
  }
  auto resolve = [&](const std::string& env, const std::string& label) {
    for (const ConfigurationSplit& s : splits) {
      if (core::Lowercase(s.suite) == "mujoco" && s.env == env && s.label == label)
        return s.preferred;
    }
    return label;
  };
  for (const std::string& env : table.envs) {
    for (const auto& [label, algorithm] : options.columns) {
      PaperCell c;
      c.env = env;
      c.label = resolve(env, label);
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
        if (core::Lowercase(r->suite) != "mujoco" || r->env != env || LabelOf(*r) != c.label)
          continue;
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
      c.ep_len = lens.empty() || std::any_of(lens.begin(), lens.end(),
                                             [](double v) { return std::isnan(v); })
                     ? kNaN
                     : Mean(lens);
      c.alive_bonus_only = AliveBonusOnly(done, step);
      c.judged =
          c.paper != nullptr && c.paper->spread && c.paper->runs && c.ours.n >= kMinJudgedRuns;
      if (c.judged) {
        const Moments paper{c.paper->value, *c.paper->spread, *c.paper->runs};
        c.cmp = CompareWithPaper(c.ours, paper);
      }
      table.cells.push_back(std::move(c));
    }
  }
  // Holm over every judged cell, for each reading of the paper's ±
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
  // the claim per env and AWR label, from our runs only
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
    const std::string qwr = resolve(env, options.qwr_label);
    const std::vector<double> x = scores_of(qwr);
    for (const auto& [label, algorithm] : options.columns) {
      if (algorithm != "AWR") continue;
      PaperClaim claim;
      claim.env = env;
      claim.awr_label = resolve(env, label);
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
      table.claims.push_back(std::move(claim));
    }
  }
  return table;
}

PaperTableRendering RenderPaperTable(const PaperTable& table, const PaperTableOptions& options) {
  PaperTableRendering out;
  out.intro.push_back(fmt::format(
      "Each cell: the paper's Table 1 value (QWR paper, 100K env steps, mean ± std over {} runs) "
      "and ours (evaluation return at the same step: n, mean ± std, median, mean evaluation "
      "episode length), ours − paper with its 95 % Welch t-interval, and a verdict. The rule, "
      "fixed in reports/verdict.h before the campaign's cells were merged: margin δ = "
      "max({:g} × |paper mean|, {:g}); `lower` or `higher` when Welch's t-test of ours against "
      "the paper's mean ± std gives a Holm-corrected p < {:g} over the {} judged cells of the "
      "table; `reproduced` when the {:g} % t-interval of ours − paper lies within ±δ; otherwise "
      "`inconclusive (n = k)`; a cell with fewer than {} of our runs is `pending (k of {} "
      "seeds)`. Our mean's interval is a 95 % t-interval (honest coverage at small n, unlike the "
      "percentile bootstrap).",
      options.seeds, kMarginFraction, kMarginFloor, kVerdictAlpha, table.judged,
      kEquivalenceLevel * 100.0, kMinJudgedRuns, options.seeds));
  out.intro.push_back(fmt::format(
      "The paper's ± is read as the std over its 5 runs (the table does not say which); read as "
      "a standard error instead, {} of the {} verdicts would change (paper_table.csv, "
      "verdict_if_se). With the paper's spread alone, a cell can be `reproduced` only when "
      "t × paper std / √5 < δ: a wide paper spread (e.g. Hopper QWR-LSE, 1758 ± 735) leaves "
      "such a cell inconclusive however many runs we add.",
      table.changed_if_se, table.judged));
  out.intro.push_back(fmt::format(
      "Two scores per run (the fidelity issue): the evaluation return, the score the QWR paper "
      "reports and the one judged here; and the training-episode score, CleanRL's (mean return "
      "of the training episodes ending in the last {} steps), in the train_mean column. A cell "
      "whose evaluation episodes all reach the time limit ({} steps) and whose mean return minus "
      "alive bonus × length is below {:g} % of its return is marked `alive bonus only`; "
      "`not stored`: runs older than the eval/mean_length statistic. Every paper value is "
      "`unverified` (not checked against the paper's text from here; reference-results.csv "
      "names the version and table of each); a value that looks like a transcription error "
      "(AWR HalfCheetah -0.4 ± 0: a spread of exactly 0 over 5 runs) is marked suspect and "
      "kept out of normalisation.",
      kTrainingScoreWindow, kMujocoTimeLimit, kStandStillFraction * 100.0));

  // the grid: envs × our labels
  out.grid_columns = {"env"};
  for (const auto& [label, algorithm] : options.columns) {
    out.grid_columns.push_back(label == algorithm ? label : label + " (paper: " + algorithm + ")");
  }
  for (const std::string& env : table.envs) {
    std::vector<std::string> row = {env};
    for (const PaperCell& c : table.cells) {
      if (c.env != env) continue;
      std::string text = "paper " + PaperText(c.paper) + "; ours ";
      text += c.ours.n == 0 ? std::string("—")
                            : fmt::format("{} (n {})", PlusMinus(c.ours.mean, c.ours.sd), c.ours.n);
      text += "; " + c.verdict_text;
      if (c.alive_bonus_only) text += "; alive bonus only";
      if (c.paper && c.paper->Suspect()) text += "; paper value " + c.paper->check;
      row.push_back(text);
    }
    out.grid_rows.push_back(std::move(row));
  }
  out.grid_md = "|";
  for (const std::string& c : out.grid_columns) out.grid_md += " " + MdCell(c) + " |";
  out.grid_md += "\n|";
  for (size_t i = 0; i < out.grid_columns.size(); ++i) out.grid_md += " --- |";
  out.grid_md += "\n";
  for (const auto& row : out.grid_rows) {
    out.grid_md += "|";
    for (const std::string& c : row) out.grid_md += " " + MdCell(c) + " |";
    out.grid_md += "\n";
  }

  // the details, one row per cell
  out.detail_columns = {"env",
                        "label",
                        "paper",
                        "ours: n",
                        "ours: mean ± std (evaluation; QWR paper's score)",
                        "median",
                        "mean 95 % t-interval",
                        "training episodes (CleanRL's score)",
                        "eval episode length",
                        "ours − paper [95 % t-interval]",
                        "Welch p",
                        "Holm p",
                        "verdict"};
  out.csv = CsvLine({"env",
                     "label",
                     "config",
                     "n",
                     "mean",
                     "std",
                     "median",
                     "ci_lo",
                     "ci_hi",
                     "train_mean",
                     "ep_len",
                     "paper_mean",
                     "paper_std",
                     "paper_n",
                     "diff",
                     "diff_lo",
                     "diff_hi",
                     "welch_p",
                     "holm_p",
                     "verdict",
                     "paper_algorithm",
                     "paper_source",
                     "runs_total",
                     "train_runs",
                     "delta",
                     "verdict_if_se",
                     "alive_bonus_only",
                     "paper_table",
                     "paper_check"});
  for (const PaperCell& c : table.cells) {
    const bool any = c.ours.n > 0;
    std::string verdict = c.verdict_text + (c.alive_bonus_only ? "; alive bonus only" : "");
    if (c.paper && c.paper->Suspect()) verdict += "; paper value " + c.paper->check;
    out.detail_rows.push_back(
        {c.env, c.label, PaperText(c.paper), std::to_string(c.ours.n),
         any ? PlusMinus(c.ours.mean, c.ours.sd) : "—", any ? CellNumber(c.median) : "—",
         c.ours.n >= 2 ? fmt::format("[{}, {}]", CellNumber(c.ci.lo), CellNumber(c.ci.hi)) : "—",
         c.train_runs > 0 ? fmt::format("{} (n {})", CellNumber(c.train_mean), c.train_runs) : "—",
         any ? EpLenText(c.ep_len) : "—",
         c.judged ? fmt::format("{} [{}, {}]", CellNumber(c.cmp.diff), CellNumber(c.cmp.ci95.lo),
                                CellNumber(c.cmp.ci95.hi))
                  : "—",
         c.judged ? CellNumber(c.cmp.p) : "—", c.judged ? CellNumber(c.holm_p) : "—", verdict});
    const bool paper = c.paper != nullptr;
    out.csv += CsvLine({c.env,
                        c.label,
                        c.config,
                        std::to_string(c.ours.n),
                        any ? CsvNumber(c.ours.mean) : "",
                        any ? CsvNumber(c.ours.sd) : "",
                        any ? CsvNumber(c.median) : "",
                        any ? CsvNumber(c.ci.lo) : "",
                        any ? CsvNumber(c.ci.hi) : "",
                        c.train_runs > 0 ? CsvNumber(c.train_mean) : "",
                        any ? CsvNumber(c.ep_len) : "",
                        paper ? CsvNumber(c.paper->value) : "",
                        paper && c.paper->spread ? CsvNumber(*c.paper->spread) : "",
                        paper && c.paper->runs ? std::to_string(*c.paper->runs) : "",
                        c.judged ? CsvNumber(c.cmp.diff) : "",
                        c.judged ? CsvNumber(c.cmp.ci95.lo) : "",
                        c.judged ? CsvNumber(c.cmp.ci95.hi) : "",
                        c.judged ? CsvNumber(c.cmp.p) : "",
                        c.judged ? CsvNumber(c.holm_p) : "",
                        c.verdict_text,
                        c.paper_algorithm,
                        paper ? c.paper->source : "",
                        std::to_string(c.runs_total),
                        std::to_string(c.train_runs),
                        paper ? CsvNumber(VerdictMargin(c.paper->value)) : "",
                        c.judged ? c.verdict_if_se : "",
                        c.alive_bonus_only ? "yes" : "no",
                        paper ? c.paper->table : "",
                        paper ? c.paper->check : ""});
  }

  // the claims
  out.claim_columns = {"env", "claim", "n", "P(QWR > AWR)", "exact one-sided p", "verdict"};
  out.claims_csv = CsvLine(
      {"env", "qwr_label", "awr_label", "n_qwr", "n_awr", "p_improve", "p_value", "verdict"});
  for (const PaperClaim& c : table.claims) {
    out.claim_rows.push_back({c.env, options.qwr_label + " beats " + c.awr_label,
                              fmt::format("{} vs {}", c.n_qwr, c.n_awr),
                              CellNumber(c.result.p_improve), CellNumber(c.result.p_value),
                              c.text});
    out.claims_csv += CsvLine({c.env, options.qwr_label, c.awr_label, std::to_string(c.n_qwr),
                               std::to_string(c.n_awr), CsvNumber(c.result.p_improve),
                               CsvNumber(c.result.p_value), c.text});
  }
  out.notes.push_back(
      "The claim is judged from our runs only: it holds when the lower 95 % bound of "
      "P(QWR-LSE > AWR) exceeds 0.5, decided by the exact one-sided Mann–Whitney test at 2.5 % "
      "(the permutation distribution of U, mid-ranks for ties; honest at any n). It cannot hold "
      "with fewer than 4 runs per label.");
  return out;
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
