// The paper's Table 1 beside ours rendered (paper_table.h): the rule, the grid of envs × labels
// (paper_table.md), one detail row per cell (paper_table.csv) and the claims (paper_claims.csv).
#include <fmt/format.h>

#include <cmath>
#include <string>
#include <vector>

#include "core/strings.h"
#include "reports/cells.h"
#include "reports/paper_table.h"
#include "reports/verdict.h"

namespace qwr::reports {
namespace {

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

// the paragraphs before the table: the rule, the paper's ± and the two scores per run
std::vector<std::string> PaperIntro(const PaperTable& table, const PaperTableOptions& options) {
  std::vector<std::string> intro;
  intro.push_back(fmt::format(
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
  intro.push_back(fmt::format(
      "The paper's ± is read as the std over its 5 runs (the table does not say which); read as "
      "a standard error instead, {} of the {} verdicts would change (paper_table.csv, "
      "verdict_if_se). With the paper's spread alone, a cell can be `reproduced` only when "
      "t × paper std / √5 < δ: a wide paper spread (e.g. Hopper QWR-LSE, 1758 ± 735) leaves "
      "such a cell inconclusive however many runs we add.",
      table.changed_if_se, table.judged));
  intro.push_back(fmt::format(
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

  return intro;
}

// the grid: envs × our labels, shown and as paper_table.md
void PaperGrid(const PaperTable& table, const PaperTableOptions& options,
               PaperTableRendering& out) {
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
}

// a cell's row of the detail table
std::vector<std::string> DetailRow(const PaperCell& c) {
  const bool any = c.ours.n > 0;
  std::string verdict = c.verdict_text + (c.alive_bonus_only ? "; alive bonus only" : "");
  if (c.paper && c.paper->Suspect()) verdict += "; paper value " + c.paper->check;
  return {c.env,
          c.label,
          PaperText(c.paper),
          std::to_string(c.ours.n),
          any ? PlusMinus(c.ours.mean, c.ours.sd) : "—",
          any ? CellNumber(c.median) : "—",
          c.ours.n >= 2 ? fmt::format("[{}, {}]", CellNumber(c.ci.lo), CellNumber(c.ci.hi)) : "—",
          c.train_runs > 0 ? fmt::format("{} (n {})", CellNumber(c.train_mean), c.train_runs) : "—",
          any ? EpLenText(c.ep_len) : "—",
          c.judged ? fmt::format("{} [{}, {}]", CellNumber(c.cmp.diff), CellNumber(c.cmp.ci95.lo),
                                 CellNumber(c.cmp.ci95.hi))
                   : "—",
          c.judged ? CellNumber(c.cmp.p) : "—",
          c.judged ? CellNumber(c.holm_p) : "—",
          verdict};
}

// a cell's line of paper_table.csv
std::string DetailCsvLine(const PaperCell& c) {
  const bool any = c.ours.n > 0;
  const bool paper = c.paper != nullptr;
  return CsvLine({c.env,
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

// the details, one row per cell, shown and as paper_table.csv
void PaperDetails(const PaperTable& table, PaperTableRendering& out) {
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
    out.detail_rows.push_back(DetailRow(c));
    out.csv += DetailCsvLine(c);
  }
}

// the claims, shown and as paper_claims.csv, with their note
void PaperClaims(const PaperTable& table, const PaperTableOptions& options,
                 PaperTableRendering& out) {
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
}

}  // namespace

PaperTableRendering RenderPaperTable(const PaperTable& table, const PaperTableOptions& options) {
  PaperTableRendering out;
  out.intro = PaperIntro(table, options);
  PaperGrid(table, options, out);
  PaperDetails(table, out);
  PaperClaims(table, options, out);
  return out;
}

}  // namespace qwr::reports
