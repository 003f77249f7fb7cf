// The report builder: the page in order (header, summary, protocol, the paper table, each
// section of sections.h, provenance), written through the document model (document.h).
#include "reports/builder.h"

#include <fmt/format.h>

#include <map>
#include <set>
#include <utility>

#include "core/error.h"
#include "core/provenance.h"
#include "core/strings.h"
#include "reports/cells.h"
#include "reports/configuration.h"
#include "reports/document.h"
#include "reports/paper_table.h"
#include "reports/sections.h"

namespace qwr::reports {
namespace {

using core::CsvLine;

// the first section: what a reviewer reads first
void Summary(ReportContext& ctx) {
  ctx.doc.Heading(2, "Summary", "summary");
  std::vector<std::string> lines;
  for (const std::string& env : ctx.paper.envs) {
    std::map<std::string, int> badges;
    int cells = 0, complete = 0;
    for (const PaperCell& c : ctx.paper.cells) {
      if (c.env != env) continue;
      ++cells;
      complete += c.ours.n >= PaperTableOptions{}.seeds ? 1 : 0;
      const std::string badge = !c.judged
                                    ? "pending"
                                    : std::string(c.verdict == PaperVerdict::kInconclusive
                                                      ? "inconclusive"
                                                      : PaperVerdictText(c.verdict, c.ours.n));
      ++badges[badge];
    }
    double cpu = 0.0;
    for (const ReportRun* r : ctx.all) {
      if (core::Lowercase(r->suite) == "mujoco" && r->env == env) cpu += r->cpu_seconds;
    }
    std::vector<std::string> parts;
    for (const std::string b : {"reproduced", "lower", "higher", "inconclusive", "pending"}) {
      if (badges.count(b)) parts.push_back(fmt::format("{} {}", badges[b], b));
    }
    lines.push_back(fmt::format("{}: {}; cells done {} of {}; {} core-hours.", env,
                                core::Join(parts, ", "), complete, cells,
                                FormatNumber(cpu / 3600.0)));
  }
  ctx.doc.Paragraph("The paper's Table 1 (MuJoCo), cell by cell (details in the next sections):");
  for (const std::string& l : lines) ctx.doc.Paragraph(l);
  for (const PaperClaim& c : ctx.paper.claims) {
    if (c.text.rfind("pending", 0) == 0) continue;
    ctx.doc.Paragraph(
        fmt::format("{}: \"QWR-LSE beats {}\" {} (P(QWR > AWR) = {}, exact p = {}, "
                    "n {} vs {}).",
                    c.env, c.awr_label, c.text, FormatNumber(c.result.p_improve),
                    FormatNumber(c.result.p_value), c.n_qwr, c.n_awr));
  }
  const std::string sda = DegenerateSentence(ctx);
  if (!sda.empty()) ctx.doc.Paragraph(sda);
  for (const ConfigurationSplit& s : ctx.splits) ctx.doc.Warning(s.warning);
}

// the state-determines-action verdict in one sentence, with distinct words for the premise

void PaperTableSection(ReportContext& ctx) {
  const PaperTableOptions po;
  const PaperTableRendering r = RenderPaperTable(ctx.paper, po);
  ctx.doc.Heading(2, "The paper's Table 1 beside ours (MuJoCo)", "paper-table");
  for (const std::string& p : r.intro) ctx.doc.Paragraph(p);
  Table grid;
  grid.id = "paper_table_grid";
  grid.title = "Table 1 (QWR paper, 100K env steps) and ours: paper; ours (n); verdict";
  grid.columns = r.grid_columns;
  for (const auto& row : r.grid_rows) {
    grid.rows.push_back(row);
  }
  grid.no_csv = true;  // its CSV is written whole below
  ctx.doc.AddTable(grid);
  Table detail;
  detail.id = "paper_table";
  detail.title = "Table 1 cell by cell (paper_table.csv)";
  detail.columns = r.detail_columns;
  for (const auto& row : r.detail_rows) {
    detail.rows.push_back(row);
  }
  detail.no_csv = true;  // its CSV is written whole below
  ctx.doc.AddTable(detail);
  ctx.doc.RawCsv("paper_table", r.csv);
  ctx.doc.RawFile("paper_table.md", r.grid_md);
  Table claims;
  claims.id = "paper_claims";
  claims.title = "The paper's claim per env, from our runs only (paper_claims.csv)";
  claims.columns = r.claim_columns;
  for (const auto& row : r.claim_rows) {
    claims.rows.push_back(row);
  }
  claims.no_csv = true;  // its CSV is written whole below
  ctx.doc.AddTable(claims);
  ctx.doc.RawCsv("paper_claims", r.claims_csv);
  for (const std::string& n : r.notes) ctx.doc.Paragraph(n, "note");

  const MinatarRendering m = RenderMinatar(ctx.done, ctx.reference, po);
  if (!m.rows.empty()) {
    ctx.doc.Heading(3, "MinAtar beside the paper's Atari values: the games differ, no verdicts",
                    "minatar-vs-atari");
    ctx.doc.Paragraph(
        "MinAtar games are small re-implementations, not the Atari (ALE) games of the paper's "
        "Table 2: scores are on different scales and are shown side by side for orientation "
        "only; no cell is judged.");
    Table t;
    t.id = "minatar_vs_atari";
    t.title = "MinAtar (ours) beside Atari (QWR paper Table 2)";
    t.columns = m.columns;
    for (const auto& row : m.rows) {
      t.rows.push_back(row);
    }
    t.no_csv = true;  // its CSV is written whole below
    ctx.doc.AddTable(t);
    ctx.doc.RawCsv("minatar_vs_atari", m.csv);
  }
}

void Protocol(ReportContext& ctx) {
  ctx.doc.Heading(2, "Protocol", "protocol");
  ctx.doc.Paragraph(fmt::format(
      "Only runs with status done enter the statistics; all others are counted and listed in "
      "the provenance section. A run's score at step S is the mean return of its last "
      "evaluation at or before S; at the budget, each run's own budget is used. A second "
      "score, in final_scores.csv (train_*) and runs.csv (train_score, train_episodes), is "
      "CleanRL's: the mean return of the run's training episodes whose last step lies in "
      "(S - {}, S], with their count. Intervals that must be honest at a few seeds are "
      "t-intervals: one label's mean (final scores, the paper table), ours − paper, the mean "
      "normalized score (aggregates) and the per-environment differences (Welch). The others "
      "are {} percentile bootstrap intervals, too narrow at a few seeds: IQM, median and "
      "optimality gap over two or more tasks, probability of improvement, performance "
      "profiles, curve bands, and the state-determines-action rule (its own fixed rule); "
      "bootstrap seed {}, {} replicates for aggregates, {} for performance profiles and "
      "probability of improvement, {} for the chains' returns and curve bands. Quantiles use "
      "linear interpolation (numpy's default); std uses n - 1.",
      kTrainingScoreWindow, Ci(ctx.options.confidence), ctx.options.bootstrap_seed,
      ctx.options.aggregate_reps, ctx.options.profile_reps, ctx.options.comparison_reps));
}

void Provenance(ReportContext& ctx) {
  ctx.doc.Heading(2, "Provenance", "provenance");
  // runs per status
  Table status;
  status.id = "runs_per_status";
  status.title = "Runs per status";
  status.columns = {"status", "runs"};
  status.csv_columns = status.columns;
  for (const std::string& s : Ordered(ctx.all, [](const ReportRun& r) { return r.status; })) {
    const size_t n = Filter(ctx.all, [&](const ReportRun& r) { return r.status == s; }).size();
    status.rows.push_back({Txt(s), Int(static_cast<int64_t>(n))});
  }
  status.csv_rows = status.rows;
  ctx.doc.AddTable(status);

  // every run not done, with its message
  Table bad;
  bad.id = "runs_not_done";
  bad.title = "Runs that did not finish (not in the statistics)";
  bad.columns = {"run_id", "label", "env", "seed", "status", "message"};
  bad.csv_columns = bad.columns;
  for (const ReportRun* r : ctx.all) {
    if (r->status == "done") continue;
    bad.rows.push_back({Txt(r->run_id), Txt(LabelOf(*r)), Txt(r->env),
                        Int(static_cast<int64_t>(r->seed)), Txt(r->status), Txt(r->message)});
  }
  bad.csv_rows = bad.rows;
  ctx.doc.AddTable(bad);

  // build and machine facts: each key with its distinct values
  Table prov;
  prov.id = "provenance";
  prov.title = "Build and machine (distinct values over runs)";
  prov.columns = {"item", "value", "runs"};
  std::vector<std::string> keys;
  for (const ReportRun* r : ctx.all) {
    for (const auto& [k, v] : r->provenance) {
      if (std::find(keys.begin(), keys.end(), k) == keys.end()) keys.push_back(k);
    }
  }
  for (const std::string& k : keys) {
    std::map<std::string, int> counts;
    for (const ReportRun* r : ctx.all) {
      const std::string v = ProvenanceValue(*r, k);
      if (!v.empty()) ++counts[v];
    }
    for (const auto& [v, n] : counts) prov.rows.push_back({Txt(k), Txt(v), Int(n)});
  }
  prov.csv_columns = prov.columns;
  prov.csv_rows = prov.rows;
  ctx.doc.AddTable(prov);

  // resolved settings per label (distinct texts, with the envs they were used on)
  ctx.doc.Heading(3, "Resolved settings per label");
  std::string settings_csv = CsvLine({"label", "algo", "preset", "envs", "settings"});
  for (const std::string& label : Ordered(ctx.all, LabelOf)) {
    const Runs g = Filter(ctx.all, [&](const ReportRun& r) { return LabelOf(r) == label; });
    std::vector<std::string> texts;
    for (const ReportRun* r : g) {
      if (std::find(texts.begin(), texts.end(), r->settings) == texts.end()) {
        texts.push_back(r->settings);
      }
    }
    for (const std::string& text : texts) {
      const Runs same = Filter(g, [&](const ReportRun& r) { return r.settings == text; });
      const std::string envs = core::Join(Ordered(same, [](const ReportRun& r) { return r.env; }));
      ctx.doc.Paragraph(fmt::format("{} (algo {}, preset {}; envs: {}):", label, same.front()->algo,
                                    same.front()->preset.empty() ? "none" : same.front()->preset,
                                    envs));
      ctx.doc.Preformatted(text.empty() ? "(no settings recorded)" : text);
      settings_csv += CsvLine({label, same.front()->algo, same.front()->preset, envs, text});
    }
  }
  ctx.doc.RawCsv("settings", settings_csv);

  // every run, one line each
  std::string runs_csv = CsvLine({"run_id", "algo", "label", "preset", "env", "suite", "seed",
                                  "status", "budget", "final_score", "wall_seconds", "cpu_seconds",
                                  "message", "train_score", "train_episodes"});
  for (const ReportRun* r : ctx.all) {
    const auto s = ScoreAt(*r, r->budget);
    const auto train = TrainingScoreAt(*r, r->budget);
    runs_csv += CsvLine(
        {r->run_id, r->algo, LabelOf(*r), r->preset, r->env, r->suite, std::to_string(r->seed),
         r->status, std::to_string(r->budget), s ? fmt::format("{:.10g}", *s) : "",
         fmt::format("{:.10g}", r->wall_seconds), fmt::format("{:.10g}", r->cpu_seconds),
         r->message, train ? fmt::format("{:.10g}", train->mean) : "",
         std::to_string(train ? train->episodes : 0)});
  }
  ctx.doc.RawCsv("runs", runs_csv);
}

// the page in order: header, summary, protocol, the sections, provenance
ReportSummary Build(ReportContext& ctx) {
  ReportSummary summary;
  summary.runs_total = static_cast<int>(ctx.all.size());
  summary.runs_done = static_cast<int>(ctx.done.size());
  ctx.doc.Heading(1, ctx.options.title);
  // the header: the generating binary's version, then the versions the runs recorded
  std::set<std::string> results_versions;
  for (const ReportRun* r : ctx.all) results_versions.insert(r->results_version);
  ctx.doc.Paragraph(fmt::format(
      "Sweep: {}. Runs: {} ({} done). Generated by qwr {}. The runs were computed by code "
      "version {}, results version {}.",
      ctx.data.sweep.empty() ? "all runs" : ctx.data.sweep, ctx.all.size(), ctx.done.size(),
      core::VersionString(), Distinct(ctx.all, "code_version"),
      results_versions.empty() ? std::string("unknown")
                               : core::Join(std::vector<std::string>(results_versions.begin(),
                                                                     results_versions.end()))));
  if (ctx.all.empty()) {
    summary.message =
        "no runs to report" +
        (ctx.data.sweep.empty() ? std::string() : " in sweep '" + ctx.data.sweep + "'");
    ctx.doc.Warning("Nothing to report: " + summary.message +
                    ". Run a sweep first (qwr sweep FILE).");
    return summary;
  }
  if (ctx.done.empty()) {
    summary.message = fmt::format(
        "none of the {} runs finished (no run has status done); "
        "see the run list for their status and messages",
        ctx.all.size());
    ctx.doc.Warning("No results: " + summary.message + ".");
    Provenance(ctx);
    return summary;
  }
  summary.has_results = true;
  ctx.paper = ComputePaperTable(ctx.all, ctx.reference, ctx.splits, PaperTableOptions{});
  Summary(ctx);
  Protocol(ctx);
  PaperTableSection(ctx);
  FinalScores(ctx);
  Runtime(ctx);
  Curves(ctx);
  if (ctx.data.videos) VideosSection(ctx);
  Aggregates(ctx);
  DegenerateSection(ctx);
  Provenance(ctx);
  int judged = 0, pending = 0;
  for (const PaperCell& c : ctx.paper.cells) (c.judged ? judged : pending) += 1;
  ctx.doc.RawFile("results_table.md",
                  "| env | label | n | ours: mean ± std | paper | verdict |\n"
                  "| --- | --- | ---: | ---: | ---: | --- |\n" +
                      ctx.results_md +
                      fmt::format("\nThe paper's Table 1 (MuJoCo): {} of {} cells judged, {} "
                                  "pending (results/table1/report.md).\n",
                                  judged, ctx.paper.cells.size(), pending));
  summary.message = fmt::format("report of {} runs ({} done)", ctx.all.size(), ctx.done.size());
  return summary;
}

}  // namespace

std::optional<TrainingScore> TrainingScoreAt(const ReportRun& run, int64_t step, int64_t window) {
  TrainingScore score;
  double sum = 0;
  for (const TrainingEpisode& e : run.episodes) {
    if (e.env_steps <= step - window || e.env_steps > step) continue;
    sum += e.ret;
    ++score.episodes;
  }
  if (score.episodes == 0) return std::nullopt;
  score.mean = sum / static_cast<double>(score.episodes);
  return score;
}

ReportSummary BuildReport(const ReportData& data, const ReportOptions& options,
                          const std::string& out_dir) {
  if (options.confidence <= 0.0 || options.confidence >= 1.0) {
    throw core::UsageError(fmt::format("confidence must be in (0, 1), got {}", options.confidence));
  }
  if (options.aggregate_reps < 1 || options.profile_reps < 1 || options.comparison_reps < 1) {
    throw core::UsageError("bootstrap replicate counts must be positive");
  }
  // a row is a configuration: labels holding several are split before anything is grouped
  ReportData split = data;
  const std::vector<ConfigurationSplit> splits = SplitConfigurations(split.runs);
  Document doc(out_dir);
  ReportContext ctx(split, splits, options, doc);
  ReportSummary summary = Build(ctx);
  summary.files = doc.Write(options.title);
  return summary;
}

}  // namespace qwr::reports
