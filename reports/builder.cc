#include "reports/builder.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <utility>

#include "core/error.h"
#include "core/provenance.h"
#include "core/rng.h"
#include "core/serialize.h"
#include "core/strings.h"
#include "reports/cells.h"
#include "reports/configuration.h"
#include "reports/degenerate_section.h"
#include "reports/paper_table.h"
#include "reports/reference.h"
#include "reports/statistics.h"
#include "reports/svg.h"
#include "reports/verdict.h"

namespace qwr::reports {
namespace {

namespace fs = std::filesystem;

// ---------------------------------------------------------------------------------------------
// tables: one model, rendered as HTML, Markdown and CSV

// shown cells: compact numbers; CSV fields: full precision, empty for NaN
std::string Txt(std::string s) { return s; }
std::string Int(int64_t v) { return std::to_string(v); }
std::string Bracket(double lo, double hi) {
  if (std::isnan(lo) || std::isnan(hi)) return "—";
  return fmt::format("[{}, {}]", FormatNumber(lo), FormatNumber(hi));
}
std::string WithCi(const Estimate& e) {
  if (std::isnan(e.point)) return "—";
  return FormatNumber(e.point) + " " + Bracket(e.lo, e.hi);
}

// a table shown on the page and written as <id>.csv: the page shows compact cells with ± and
// intervals, the CSV has ASCII snake_case headers and one value per column
struct Table {
  std::string id;  // file stem of the CSV
  std::string title;
  std::vector<std::string> columns;
  std::vector<std::vector<std::string>> rows;
  std::vector<std::string> csv_columns;
  std::vector<std::vector<std::string>> csv_rows;  // every row (the page may show fewer)
  bool no_csv = false;                             // the page only (its CSV is written another way)
};

using core::CsvField;
using core::CsvLine;

std::string MdEscape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '|' || c == '\\' || c == '*' || c == '_' || c == '`' || c == '<' || c == '[') {
      out += '\\';
    }
    if (c == '\n') {
      out += ' ';
    } else if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) {
      out += core::TerminalSafe(std::string_view(&c, 1));  // no raw control character
    } else {
      out += c;
    }
  }
  return out;
}

std::string SafeFileName(const std::string& s) {
  std::string out;
  for (char c : s) out += std::isalnum(static_cast<unsigned char>(c)) || c == '-' ? c : '_';
  return out.empty() ? std::string("x") : out;
}

// the document being written: HTML and Markdown side by side, plus files
class Document {
 public:
  explicit Document(fs::path dir) : dir_(std::move(dir)) {}

  void Heading(int level, const std::string& text, const std::string& anchor = "") {
    html_ += fmt::format("<h{0}{2}>{1}</h{0}>\n", level, EscapeXml(text),
                         anchor.empty() ? "" : " id=\"" + EscapeXml(anchor) + "\"");
    md_ += std::string(static_cast<size_t>(level), '#') + " " + MdEscape(text) + "\n\n";
  }

  void Paragraph(const std::string& text, const std::string& css_class = "") {
    html_ += fmt::format("<p{}>{}</p>\n", css_class.empty() ? "" : " class=\"" + css_class + "\"",
                         EscapeXml(text));
    md_ += MdEscape(text) + "\n\n";
  }

  void Preformatted(const std::string& text) {
    html_ += "<pre>" + EscapeXml(text) + "</pre>\n";
    md_ += "```\n" + text + (text.empty() || text.back() != '\n' ? "\n" : "") + "```\n\n";
  }

  // renders the table and writes <id>.csv (rows of several calls with the same id are appended)
  void AddTable(const Table& t) {
    if (!t.no_csv) {
      std::string& csv = csv_[t.id];
      if (csv.empty()) csv = CsvLine(t.csv_columns);
      for (const auto& fields : t.csv_rows) csv += CsvLine(fields);
    }
    if (t.rows.empty()) {
      Paragraph(t.title + ": no rows.", "note");
      return;
    }
    html_ += "<table>\n<caption>" + EscapeXml(t.title) + "</caption>\n<thead><tr>";
    for (const auto& c : t.columns) html_ += "<th>" + EscapeXml(c) + "</th>";
    html_ += "</tr></thead>\n<tbody>\n";
    md_ += "**" + MdEscape(t.title) + "**\n\n|";
    for (const auto& c : t.columns) md_ += " " + MdEscape(c) + " |";
    md_ += "\n|";
    for (size_t i = 0; i < t.columns.size(); ++i) md_ += " --- |";
    md_ += "\n";
    for (const std::vector<std::string>& row : t.rows) {
      html_ += "<tr>";
      md_ += "|";
      for (const auto& cell : row) {
        html_ += "<td>" + EscapeXml(cell) + "</td>";
        md_ += " " + MdEscape(cell) + " |";
      }
      html_ += "</tr>\n";
      md_ += "\n";
    }
    html_ += "</tbody>\n</table>\n";
    md_ += "\n";
  }

  // inline in HTML; a file beside report.md
  void AddPlot(const std::string& svg, const std::string& stem, const std::string& title) {
    std::string name = SafeFileName(stem);
    for (int k = 2; plot_names_.count(name); ++k)
      name = SafeFileName(stem) + "_" + std::to_string(k);
    plot_names_.insert(name);
    html_ += "<figure>" + svg + "</figure>\n";
    md_ += "![" + MdEscape(title) + "](" + name + ".svg)\n\n";
    files_.emplace_back(name + ".svg", svg);
  }

  void Warning(const std::string& text) {
    html_ += "<p class=\"warning\">" + EscapeXml(text) + "</p>\n";
    md_ += "> **" + MdEscape(text) + "**\n\n";
  }

  void RawCsv(const std::string& id, const std::string& text) { csv_[id] += text; }
  // a file beside report.md (not linked from the page)
  void RawFile(const std::string& name, const std::string& text) {
    files_.emplace_back(name, text);
  }
  void Html(const std::string& raw) { html_ += raw; }

  std::vector<std::string> Write(const std::string& title) {
    std::error_code ec;
    fs::create_directories(dir_, ec);
    if (ec) {
      throw core::RuntimeError(
          fmt::format("cannot create report directory '{}': {}", dir_.string(), ec.message()));
    }
    std::vector<std::string> written;
    auto put = [&](const std::string& name, const std::string& text) {
      const fs::path p = dir_ / name;
      core::WriteFileAtomic(p.string(), text);
      written.push_back(p.string());
    };
    put("index.html", HtmlPage(title));
    put("report.md", md_);
    for (const auto& [name, text] : files_) put(name, text);
    for (const auto& [id, text] : csv_) put(id + ".csv", text);
    return written;
  }

 private:
  std::string HtmlPage(const std::string& title) const {
    return "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>" +
           EscapeXml(title) +
           "</title>\n<style>\n"
           "body{font-family:sans-serif;max-width:1150px;margin:1em auto;padding:0 1em;"
           "color:#222;line-height:1.4}\n"
           "table{border-collapse:collapse;margin:0.6em 0 1.2em;font-size:13px}\n"
           "caption{text-align:left;font-weight:bold;padding:0.3em 0}\n"
           "th,td{border:1px solid #ccc;padding:2px 7px;text-align:left;vertical-align:top}\n"
           "th{background:#f0f0f0}\ntr:nth-child(even) td{background:#fafafa}\n"
           "figure{margin:0.5em 0}\npre{background:#f6f6f6;padding:0.5em;overflow-x:auto;"
           "font-size:12px}\n.note{color:#555;font-style:italic}\n"
           ".warning{background:#fff3cd;border:1px solid #e0c060;padding:0.6em}\n"
           "</style>\n</head>\n<body>\n" +
           html_ + "</body>\n</html>\n";
  }

  fs::path dir_;
  std::string html_;
  std::string md_;
  std::map<std::string, std::string> csv_;
  std::vector<std::pair<std::string, std::string>> files_;
  std::set<std::string> plot_names_;
};

// ---------------------------------------------------------------------------------------------
// grouping and scores

using Runs = std::vector<const ReportRun*>;

// first-appearance order of a key
template <typename F>
std::vector<std::string> Ordered(const Runs& runs, F key) {
  std::vector<std::string> out;
  for (const ReportRun* r : runs) {
    const std::string k = key(*r);
    if (std::find(out.begin(), out.end(), k) == out.end()) out.push_back(k);
  }
  return out;
}

template <typename F>
Runs Filter(const Runs& runs, F pred) {
  Runs out;
  for (const ReportRun* r : runs) {
    if (pred(*r)) out.push_back(r);
  }
  return out;
}

// mean_return of the last evaluation with env_steps <= step
std::optional<double> ScoreAt(const ReportRun& run, int64_t step) {
  std::optional<double> score;
  for (const EvalPoint& e : run.evals) {
    if (e.env_steps <= step) score = e.mean_return;
  }
  return score;
}

std::vector<double> Scores(const Runs& runs, std::optional<int64_t> step) {
  std::vector<double> out;
  for (const ReportRun* r : runs) {
    if (auto s = ScoreAt(*r, step ? *step : r->budget)) out.push_back(*s);
  }
  return out;
}

// the training-episode scores of `runs` at `step` (each run's budget when unset), and the
// number of episodes behind them
std::pair<std::vector<double>, int64_t> TrainingScores(const Runs& runs,
                                                       std::optional<int64_t> step) {
  std::vector<double> scores;
  int64_t episodes = 0;
  for (const ReportRun* r : runs) {
    if (auto s = TrainingScoreAt(*r, step ? *step : r->budget)) {
      scores.push_back(s->mean);
      episodes += s->episodes;
    }
  }
  return {scores, episodes};
}

std::string ProvenanceValue(const ReportRun& run, const std::string& key) {
  for (const auto& [k, v] : run.provenance) {
    if (k == key) return v;
  }
  return "";
}

std::string Distinct(const Runs& runs, const std::string& key) {
  std::set<std::string> values;
  for (const ReportRun* r : runs) {
    const std::string v = ProvenanceValue(*r, key);
    if (!v.empty()) values.insert(v);
  }
  if (values.empty()) return "unknown";
  return core::Join(std::vector<std::string>(values.begin(), values.end()));
}

std::string Ci(double confidence) { return fmt::format("{:g} %", confidence * 100.0); }

// ---------------------------------------------------------------------------------------------
// the builder

class Builder {
 public:
  Builder(const ReportData& data, const std::vector<ConfigurationSplit>& splits,
          const ReportOptions& options, Document& doc)
      : data_(data), splits_(splits), options_(options), doc_(doc) {
    for (const ReportRun& r : data_.runs) {
      all_.push_back(&r);
      if (r.status == "done") done_.push_back(&r);
    }
    reference_ = LoadReference(options_.reference_path.empty() ? DefaultReferencePath()
                                                               : options_.reference_path);
    palette_ = LabelPalette::InOrder(Ordered(all_, LabelOf), options_.label_order);
  }

  ReportSummary Build() {
    ReportSummary summary;
    summary.runs_total = static_cast<int>(all_.size());
    summary.runs_done = static_cast<int>(done_.size());
    doc_.Heading(1, options_.title);
    // the header: the generating binary's version, then the versions the runs recorded
    std::set<std::string> results_versions;
    for (const ReportRun* r : all_) results_versions.insert(r->results_version);
    doc_.Paragraph(fmt::format(
        "Sweep: {}. Runs: {} ({} done). Generated by qwr {}. The runs were computed by code "
        "version {}, results version {}.",
        data_.sweep.empty() ? "all runs" : data_.sweep, all_.size(), done_.size(),
        core::VersionString(), Distinct(all_, "code_version"),
        results_versions.empty() ? std::string("unknown")
                                 : core::Join(std::vector<std::string>(results_versions.begin(),
                                                                       results_versions.end()))));
    if (all_.empty()) {
      summary.message = "no runs to report" +
                        (data_.sweep.empty() ? std::string() : " in sweep '" + data_.sweep + "'");
      doc_.Warning("Nothing to report: " + summary.message +
                   ". Run a sweep first (qwr sweep FILE).");
      return summary;
    }
    if (done_.empty()) {
      summary.message = fmt::format(
          "none of the {} runs finished (no run has status done); "
          "see the run list for their status and messages",
          all_.size());
      doc_.Warning("No results: " + summary.message + ".");
      Provenance();
      return summary;
    }
    summary.has_results = true;
    paper_ = ComputePaperTable(all_, reference_, splits_, PaperTableOptions{});
    Summary();
    Protocol();
    PaperTableSection();
    FinalScores();
    Runtime();
    Curves();
    Aggregates();
    DegenerateSection();
    Provenance();
    int judged = 0, pending = 0;
    for (const PaperCell& c : paper_.cells) (c.judged ? judged : pending) += 1;
    doc_.RawFile("results_table.md",
                 "| env | label | n | ours: mean ± std | paper | verdict |\n"
                 "| --- | --- | ---: | ---: | ---: | --- |\n" +
                     results_md_ +
                     fmt::format("\nThe paper's Table 1 (MuJoCo): {} of {} cells judged, {} "
                                 "pending (results/table1/report.md).\n",
                                 judged, paper_.cells.size(), pending));
    summary.message = fmt::format("report of {} runs ({} done)", all_.size(), done_.size());
    return summary;
  }

 private:
  core::Rng Stream(const std::string& name) const {
    return core::Rng::Derive(options_.bootstrap_seed, name);
  }

  bool IsRandom(const std::string& label) const { return label == options_.random_label; }
  bool IsBehaviour(const std::string& label) const { return label == options_.behaviour_label; }

  // the first section: what a reviewer reads first
  void Summary() {
    doc_.Heading(2, "Summary", "summary");
    std::vector<std::string> lines;
    for (const std::string& env : paper_.envs) {
      std::map<std::string, int> badges;
      int cells = 0, complete = 0;
      for (const PaperCell& c : paper_.cells) {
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
      for (const ReportRun* r : all_) {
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
    doc_.Paragraph("The paper's Table 1 (MuJoCo), cell by cell (details in the next sections):");
    for (const std::string& l : lines) doc_.Paragraph(l);
    for (const PaperClaim& c : paper_.claims) {
      if (c.text.rfind("pending", 0) == 0) continue;
      doc_.Paragraph(
          fmt::format("{}: \"QWR-LSE beats {}\" {} (P(QWR > AWR) = {}, exact p = {}, "
                      "n {} vs {}).",
                      c.env, c.awr_label, c.text, FormatNumber(c.result.p_improve),
                      FormatNumber(c.result.p_value), c.n_qwr, c.n_awr));
    }
    const std::string sda = DegenerateSentence();
    if (!sda.empty()) doc_.Paragraph(sda);
    for (const ConfigurationSplit& s : splits_) doc_.Warning(s.warning);
  }

  // the state-determines-action verdict in one sentence, with distinct words for the premise
  // (AWR stays at the behaviour policy) and the control (AWR improves)
  std::string DegenerateSentence() {
    const Runs chain = ChainRuns();
    if (chain.empty()) return "";
    DegenerateOptions o = DegenerateOpts();
    const std::vector<ChainVerdict> verdicts = ComputeDegenerateVerdicts(chain, o);
    std::vector<std::string> parts;
    for (const ChainVerdict& v : verdicts) {
      const double flat = v.uniform_return + kFlatFraction * (1.0 - v.uniform_return);
      const double improve = v.uniform_return + kImproveFraction * (1.0 - v.uniform_return);
      if (v.awr.n == 0) {
        parts.push_back(fmt::format("{}: no {} runs", v.env, o.awr_label));
        continue;
      }
      const std::string what =
          v.control ? (v.awr.lo >= improve ? "AWR improves" : "AWR does not improve")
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

  Runs ChainRuns() const {
    return Filter(done_, [&](const ReportRun& r) {
      return core::Lowercase(r.suite) == "toy" &&
             r.env.rfind(options_.degenerate_env_prefix, 0) == 0;
    });
  }

  DegenerateOptions DegenerateOpts() const {
    DegenerateOptions o;
    o.behaviour_label = options_.behaviour_label;
    o.control_envs = options_.degenerate_control_envs;
    o.reps = options_.comparison_reps;
    o.confidence = options_.confidence;
    o.bootstrap_seed = options_.bootstrap_seed;
    o.palette = palette_;
    return o;
  }

  void PaperTableSection() {
    const PaperTableOptions po;
    const PaperTableRendering r = RenderPaperTable(paper_, po);
    doc_.Heading(2, "The paper's Table 1 beside ours (MuJoCo)", "paper-table");
    for (const std::string& p : r.intro) doc_.Paragraph(p);
    Table grid;
    grid.id = "paper_table_grid";
    grid.title = "Table 1 (QWR paper, 100K env steps) and ours: paper; ours (n); verdict";
    grid.columns = r.grid_columns;
    for (const auto& row : r.grid_rows) {
      grid.rows.push_back(row);
    }
    grid.no_csv = true;  // its CSV is written whole below
    doc_.AddTable(grid);
    Table detail;
    detail.id = "paper_table";
    detail.title = "Table 1 cell by cell (paper_table.csv)";
    detail.columns = r.detail_columns;
    for (const auto& row : r.detail_rows) {
      detail.rows.push_back(row);
    }
    detail.no_csv = true;  // its CSV is written whole below
    doc_.AddTable(detail);
    doc_.RawCsv("paper_table", r.csv);
    doc_.RawFile("paper_table.md", r.grid_md);
    Table claims;
    claims.id = "paper_claims";
    claims.title = "The paper's claim per env, from our runs only (paper_claims.csv)";
    claims.columns = r.claim_columns;
    for (const auto& row : r.claim_rows) {
      claims.rows.push_back(row);
    }
    claims.no_csv = true;  // its CSV is written whole below
    doc_.AddTable(claims);
    doc_.RawCsv("paper_claims", r.claims_csv);
    for (const std::string& n : r.notes) doc_.Paragraph(n, "note");

    const MinatarRendering m = RenderMinatar(done_, reference_, po);
    if (!m.rows.empty()) {
      doc_.Heading(3, "MinAtar beside the paper's Atari values: the games differ, no verdicts",
                   "minatar-vs-atari");
      doc_.Paragraph(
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
      doc_.AddTable(t);
      doc_.RawCsv("minatar_vs_atari", m.csv);
    }
  }

  void Protocol() {
    doc_.Heading(2, "Protocol", "protocol");
    doc_.Paragraph(fmt::format(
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
        kTrainingScoreWindow, Ci(options_.confidence), options_.bootstrap_seed,
        options_.aggregate_reps, options_.profile_reps, options_.comparison_reps));
  }

  // the reference algorithm name of a label
  std::string PaperName(const std::string& label, const Runs& runs) const {
    if (auto it = options_.paper_algorithm.find(label); it != options_.paper_algorithm.end()) {
      return it->second;
    }
    return label;
  }

  void FinalScoreTable(std::optional<int64_t> step) {
    for (const std::string& suite : Ordered(done_, [](const ReportRun& r) { return r.suite; })) {
      const Runs in_suite = Filter(done_, [&](const ReportRun& r) { return r.suite == suite; });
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
      for (const std::string& env : Ordered(in_suite, [](const ReportRun& r) { return r.env; })) {
        const Runs in_env = Filter(in_suite, [&](const ReportRun& r) { return r.env == env; });
        for (const std::string& label : Ordered(in_env, LabelOf)) {
          const Runs group =
              Filter(in_env, [&](const ReportRun& r) { return LabelOf(r) == label; });
          const std::vector<double> s = Scores(group, step);
          if (s.empty()) continue;
          std::set<int64_t> budgets;
          for (const ReportRun* r : group) budgets.insert(r->budget);
          const int64_t at = step ? *step : *budgets.rbegin();
          std::string step_text = std::to_string(at);
          if (!step && budgets.size() > 1)
            step_text = "budgets " + std::to_string(*budgets.begin()) + "–" + step_text;
          const double mean = Mean(s), sd = StdDev(s);
          const double q25 = Quantile(s, 0.25), q75 = Quantile(s, 0.75);
          // a t-interval: honest coverage at a few seeds (a percentile bootstrap of 3 values
          // is far too narrow)
          const Interval ci = TInterval(MomentsOf(s), options_.confidence);
          const auto interval = [&]() -> std::string {
            if (s.size() < 2) return "— (n = 1)";
            return fmt::format("[{}, {}]", FormatNumber(ci.lo), FormatNumber(ci.hi));
          };
          std::vector<std::string> row = {Txt(suite),
                                          Txt(env),
                                          Txt(label),
                                          Txt(step_text),
                                          Int(static_cast<int64_t>(s.size())),
                                          PlusMinus(mean, sd),
                                          Txt(fmt::format("{} [{}, {}]", FormatNumber(Median(s)),
                                                          FormatNumber(q25), FormatNumber(q75))),
                                          Txt(interval())};
          const ReferenceRow* ref =
              FindReference(reference_, suite, env, PaperName(label, group), at);
          std::string paper_mean, paper_std, paper_steps, diff, in_ci, source;
          if (ref) {
            row.push_back(Txt(ref->spread ? fmt::format("{} ± {}", FormatNumber(ref->value),
                                                        FormatNumber(*ref->spread))
                                          : FormatNumber(ref->value)));
            row.push_back(Int(ref->env_steps));
            row.push_back(CellNumber(mean - ref->value));
            if (ref->env_steps != at) {
              in_ci = "n/a (steps differ)";
            } else if (s.size() < 2) {
              in_ci = "n/a (n = 1)";
            } else {
              in_ci = ref->value >= ci.lo && ref->value <= ci.hi ? "yes" : "no";
            }
            row.push_back(Txt(in_ci));
            paper_mean = CsvNumber(ref->value);
            paper_std = ref->spread ? CsvNumber(*ref->spread) : "";
            paper_steps = std::to_string(ref->env_steps);
            diff = CsvNumber(mean - ref->value);
            source = ref->source;
          } else {
            for (int k = 0; k < 4; ++k) row.push_back(Txt(k == 0 ? "—" : ""));
          }
          t.rows.push_back(std::move(row));
          if (!step) {
            // the short results table of the README (results_table.md)
            std::string verdict = "—";
            for (const PaperCell& c : paper_.cells) {
              if (core::Lowercase(suite) == "mujoco" && c.env == env && c.label == label) {
                verdict = c.verdict_text;
              }
            }
            results_md_ += fmt::format(
                "| {} | {} | {} | {} ± {} | {} | {} |\n", MdEscape(env), MdEscape(label), s.size(),
                FormatNumber(mean), s.size() > 1 ? FormatNumber(sd) : "—",
                ref ? MdEscape(ref->spread ? fmt::format("{} ± {}", FormatNumber(ref->value),
                                                         FormatNumber(*ref->spread))
                                           : FormatNumber(ref->value))
                    : "—",
                MdEscape(verdict));
          }
          const auto [train, train_episodes] = TrainingScores(group, step);
          t.csv_rows.push_back({suite,
                                env,
                                label,
                                group.front()->config,
                                std::to_string(at),
                                std::to_string(s.size()),
                                CsvNumber(mean),
                                CsvNumber(sd),
                                CsvNumber(Median(s)),
                                CsvNumber(q25),
                                CsvNumber(q75),
                                s.size() < 2 ? "" : CsvNumber(ci.lo),
                                s.size() < 2 ? "" : CsvNumber(ci.hi),
                                paper_mean,
                                paper_std,
                                paper_steps,
                                diff,
                                in_ci,
                                source,
                                train.empty() ? "" : CsvNumber(Mean(train)),
                                train.size() > 1 ? CsvNumber(StdDev(train)) : "",
                                std::to_string(train.size()),
                                std::to_string(train_episodes)});
        }
      }
      doc_.AddTable(t);
      if (core::Lowercase(suite) == "mujoco") {
        doc_.Paragraph(fmt::format(
            "Environment versions: the paper's values are Gym v2 environments on mujoco-py; ours "
            "are Gym v4 semantics on MuJoCo {} (see each env header for the differences).",
            Distinct(in_suite, "mujoco_version")));
      } else if (core::Lowercase(suite) == "minatar") {
        doc_.Paragraph(
            "MinAtar games are not the Atari (ALE) games of the paper's Table 2: no paper value is "
            "set beside them.");
      }
    }
  }

  void FinalScores() {
    doc_.Heading(2, "Final scores", "final-scores");
    doc_.Paragraph(
        "Per environment and label (a label holding several configurations is one row per "
        "configuration): mean ± std over seeds, median [25 %, 75 % quantiles], n seeds, the 95 % "
        "t-interval of the mean over seeds; beside it the published value of the same suite and "
        "environment (reference-results.csv), the difference, and whether the published value "
        "lies in our interval (only when it was measured at the same step).");
    FinalScoreTable(std::nullopt);
    for (int64_t step : options_.extra_steps) FinalScoreTable(step);
  }

  void Runtime() {
    doc_.Heading(2, "Runtime", "runtime");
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
    for (const std::string& env : Ordered(done_, [](const ReportRun& r) { return r.env; })) {
      const Runs in_env = Filter(done_, [&](const ReportRun& r) { return r.env == env; });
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
                              CsvNumber(StdDev(wall)), CsvNumber(Mean(cpu)),
                              CsvNumber(StdDev(cpu))});
      }
    }
    doc_.AddTable(t);
  }

  // one plot of every label's mean curve on env `env` against env steps or wall seconds, and
  // its rows of curves.csv (the rows only when `plot` is false)
  void CurvePlot(const std::string& env, const Runs& in_env, bool wall, bool plot) {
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
    const std::vector<double> grid = LinearGrid(0.0, x_max, options_.curve_points);
    std::string csv;
    for (const std::string& label : palette_.Sorted(Ordered(in_env, LabelOf))) {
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
      core::Rng rng = Stream(fmt::format("curve/{}/{}/{}", env, label, wall ? "wall" : "steps"));
      const CurveBand band =
          BootstrapMeanCurve(curves, options_.comparison_reps, rng, options_.confidence);
      // a cell standing still for the alive bonus says so on its curve (paper_table.h)
      int64_t budget = 0;
      for (const ReportRun* r : g) budget = std::max(budget, r->budget);
      const bool still = core::Lowercase(g.front()->suite) == "mujoco" && AliveBonusOnly(g, budget);
      spec.series.push_back(
          {fmt::format("{} (n={}){}", label, g.size(), still ? ", alive bonus only" : ""), grid,
           band.mean, band.lo, band.hi, palette_.Style(label)});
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
        grid.size(), Ci(options_.confidence), options_.comparison_reps, options_.bootstrap_seed);
    if (plot) {
      doc_.AddPlot(LinePlotSvg(spec), fmt::format("curve_{}_{}", env, wall ? "wall" : "steps"),
                   spec.title);
    }
    if (!curves_header_written_) {
      doc_.RawCsv("curves",
                  CsvLine({"suite", "env", "label", "axis", "x", "mean", "lo", "hi", "n"}));
      curves_header_written_ = true;
    }
    doc_.RawCsv("curves", csv);
  }

  void Curves() {
    doc_.Heading(2, "Learning curves", "curves");
    // a chain of the state-determines-action section has its curves in its one figure there
    const std::vector<std::string> chains =
        Ordered(ChainRuns(), [](const ReportRun& r) { return r.env; });
    for (const std::string& env : Ordered(done_, [](const ReportRun& r) { return r.env; })) {
      const Runs in_env = Filter(done_, [&](const ReportRun& r) { return r.env == env; });
      const bool chain = std::find(chains.begin(), chains.end(), env) != chains.end();
      if (!chain) doc_.Heading(3, env);
      CurvePlot(env, in_env, /*wall=*/false, /*plot=*/!chain);
      // wall-clock plots only when some run lasted more than a minute
      double longest = 0.0;
      for (const ReportRun* r : in_env) longest = std::max(longest, r->wall_seconds);
      if (longest > 60.0) CurvePlot(env, in_env, /*wall=*/true, /*plot=*/!chain);
    }
    if (!chains.empty()) {
      doc_.Paragraph(fmt::format(
          "{}: the curves of every label are in the state-determines-action section (one figure "
          "per chain); their rows are in curves.csv.",
          core::Join(chains)));
    }
  }

  void Aggregates() {
    doc_.Heading(2, "Aggregates across environments", "aggregates");
    for (const std::string& suite : Ordered(done_, [](const ReportRun& r) { return r.suite; })) {
      SuiteAggregates(suite);
    }
  }

  void SuiteAggregates(const std::string& suite) {
    const Runs in_suite = Filter(done_, [&](const ReportRun& r) { return r.suite == suite; });
    const bool mujoco = core::Lowercase(suite) == "mujoco";
    doc_.Heading(3, "Suite " + suite);
    const std::vector<std::string> envs =
        Ordered(in_suite, [](const ReportRun& r) { return r.env; });
    std::vector<std::string> labels;
    for (const std::string& l : Ordered(in_suite, LabelOf)) {
      if (!IsRandom(l) && !IsBehaviour(l)) labels.push_back(l);
    }

    // normalization per env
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
          Scores(Filter(in_env, [&](const ReportRun& r) { return IsRandom(LabelOf(r)); }), {});
      std::optional<double> reference;
      std::string source;
      if (mujoco) {
        reference = BestReference(reference_, "qwr_paper_table1", suite, env, 100000);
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
        notes.push_back(env + ": no " + options_.random_label + " runs");
      } else if (!reference) {
        notes.push_back(env + ": no reference value");
      } else if (*reference == Mean(random)) {
        notes.push_back(env + ": reference equals the random score");
      } else {
        bounds[env] = {Mean(random), *reference};
      }
      norm.rows.push_back({Txt(suite), Txt(env),
                           random.empty() ? Txt("—") : CellNumber(Mean(random)),
                           Int(static_cast<int64_t>(random.size())),
                           reference ? CellNumber(*reference) : Txt("—"), Txt(source)});
      norm.csv_rows.push_back({suite, env, random.empty() ? "" : CsvNumber(Mean(random)),
                               std::to_string(random.size()),
                               reference ? CsvNumber(*reference) : "", source});
    }
    doc_.Paragraph(fmt::format(
        "Normalized score = (score − random) / (reference − random); random = the mean score of "
        "this project's {} runs on the env; reference = {}.",
        options_.random_label,
        mujoco ? "the best 100K value of the paper's Table 1 for that env"
               : "the best label mean on that env in this report"));
    doc_.AddTable(norm);
    if (!notes.empty()) {
      doc_.Paragraph("Left out of the aggregates: " + core::Join(notes, "; ") + ".", "note");
    }
    if (bounds.empty() || labels.empty()) {
      doc_.Paragraph("No environment of this suite can be normalized: no aggregates.", "note");
      PerEnvComparisons(in_suite, envs, labels);
      return;
    }

    // scores[label][task][run], tasks = normalizable envs where the label has scores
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
    auto task_scores = [&](const std::string& l, const std::vector<std::string>& on) {
      TaskScores ts;
      for (const std::string& env : on) ts.push_back(normalized[l][env]);
      return ts;
    };

    // per label: the rliable aggregates over two or more tasks; over one task only the mean
    // (its median and mean over tasks are the task's mean, its IQM a trimmed mean of its runs)
    Table agg;
    agg.id = "aggregates";
    agg.title = fmt::format(
        "Aggregates of normalized scores, suite {} (mean: {} t-interval; IQM, median and "
        "optimality gap: {} stratified percentile bootstrap, {} replicates, seed {})",
        suite, Ci(options_.confidence), Ci(options_.confidence), options_.aggregate_reps,
        options_.bootstrap_seed);
    agg.columns = {"suite", "label", "tasks", "runs", "mean", "IQM", "median", "optimality gap"};
    // long form: one statistic per row, with the method of its interval
    agg.csv_columns = {"suite", "label", "tasks", "envs",  "runs",    "statistic",
                       "value", "ci_lo", "ci_hi", "ci_df", "interval"};
    PlotSpec profile;
    profile.title = "Performance profiles, suite " + suite;
    double tau_max = 1.0;
    for (const auto& [l, per_env] : normalized) {
      for (const auto& [env, v] : per_env) {
        for (double x : v) tau_max = std::max(tau_max, x);
      }
    }
    const std::vector<double> taus = LinearGrid(0.0, tau_max, options_.profile_points);
    std::string profile_csv;
    std::set<std::string> single;  // the envs of the labels with one task
    for (const std::string& l : palette_.Sorted(labels)) {
      std::vector<std::string> on;
      for (const auto& [env, v] : normalized[l]) on.push_back(env);
      if (on.empty()) continue;
      const TaskScores ts = task_scores(l, on);
      size_t runs = 0;
      for (const auto& v : ts) runs += v.size();
      const std::vector<std::string> lead = {suite, l, std::to_string(on.size()),
                                             core::Join(on, ";"), std::to_string(runs)};
      const auto csv_row = [&](std::string_view statistic, double value, double lo, double hi,
                               double df, std::string_view interval) {
        std::vector<std::string> row = lead;
        row.insert(row.end(), {std::string(statistic), CsvNumber(value), CsvNumber(lo),
                               CsvNumber(hi), CsvNumber(df), std::string(interval)});
        agg.csv_rows.push_back(std::move(row));
      };
      const TaskMean m = TaskMeanInterval(ts, options_.confidence);
      std::vector<std::string> row = {Txt(suite), Txt(l), Int(static_cast<int64_t>(on.size())),
                                      Int(static_cast<int64_t>(runs)),
                                      CellNumber(m.mean) + " " + Bracket(m.ci.lo, m.ci.hi)};
      csv_row("mean", m.mean, m.ci.lo, m.ci.hi, m.df, "t");
      if (on.size() == 1) {
        single.insert(on.front());
        for (int k = 0; k < 3; ++k) row.push_back("— (one task)");
      } else {
        for (Aggregate a : {Aggregate::kIqm, Aggregate::kMedian, Aggregate::kOptimalityGap}) {
          core::Rng rng = Stream(fmt::format("aggregate/{}/{}/{}", suite, l, AggregateName(a)));
          const Estimate e =
              BootstrapAggregate(ts, a, options_.aggregate_reps, rng, options_.confidence);
          row.push_back(WithCi(e));
          std::string name = core::Lowercase(std::string(AggregateName(a)));
          std::replace(name.begin(), name.end(), ' ', '_');
          csv_row(name, e.point, e.lo, e.hi, kNaN, "stratified_percentile_bootstrap");
        }
      }
      agg.rows.push_back(std::move(row));
      core::Rng rng = Stream(fmt::format("profile/{}/{}", suite, l));
      const Profile p =
          PerformanceProfile(ts, taus, options_.profile_reps, rng, options_.confidence);
      profile.series.push_back({l, p.tau, p.fraction, p.lo, p.hi, palette_.Style(l)});
      for (size_t i = 0; i < p.tau.size(); ++i) {
        profile_csv += CsvLine({suite, l, fmt::format("{:.10g}", p.tau[i]),
                                fmt::format("{:.10g}", p.fraction[i]),
                                fmt::format("{:.10g}", p.lo[i]), fmt::format("{:.10g}", p.hi[i])});
      }
    }
    doc_.AddTable(agg);
    std::vector<std::string> agg_notes = {fmt::format(
        "Mean: over tasks of the per-task mean, with a {} t-interval (standard error "
        "sqrt(Σ s²/n) / tasks, Welch–Satterthwaite df; honest at a few runs). IQM: 25 % trimmed "
        "mean of all runs × tasks pooled; median: over tasks of the per-task mean; optimality "
        "gap: 1 − mean(min(score, 1)); their intervals are stratified percentile bootstrap "
        "intervals (runs resampled within each task), which are too narrow at a few runs per "
        "task.",
        Ci(options_.confidence))};
    if (!single.empty()) {
      agg_notes.push_back(fmt::format(
          "One task ({}): the median and mean over one task are that task's mean and its IQM is "
          "a trimmed mean of its runs, not three statistics, so a label with one task shows the "
          "mean with its t-interval only.",
          core::Join(std::vector<std::string>(single.begin(), single.end()))));
    }
    doc_.Paragraph(core::Join(agg_notes, " "), "note");

    // probability of improvement per label pair on their common tasks
    Table poi;
    poi.id = "probability_of_improvement";
    poi.title = fmt::format(
        "Probability of improvement P(X > Y), suite {} ({} stratified percentile bootstrap CI, {} "
        "replicates)",
        suite, Ci(options_.confidence), options_.profile_reps);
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
        core::Rng rng = Stream(fmt::format("poi/{}/{}/{}", suite, labels[i], labels[j]));
        const Estimate e = BootstrapProbabilityOfImprovement(
            task_scores(labels[i], common), task_scores(labels[j], common), options_.profile_reps,
            rng, options_.confidence);
        // over one task, the exact two-sided Mann–Whitney p of P(X > Y) = 0.5 (honest at any n)
        double exact = kNaN;
        if (common.size() == 1) {
          const std::vector<double>& x = normalized[labels[i]][common.front()];
          const std::vector<double>& y = normalized[labels[j]][common.front()];
          exact = std::min(1.0, 2.0 * std::min(ExactMannWhitneyP(x, y), ExactMannWhitneyP(y, x)));
        }
        poi.rows.push_back({Txt(suite), Txt(labels[i]), Txt(labels[j]),
                            Int(static_cast<int64_t>(common.size())), WithCi(e),
                            CellNumber(exact)});
        poi.csv_rows.push_back({suite, labels[i], labels[j], std::to_string(common.size()),
                                CsvNumber(e.point), CsvNumber(e.lo), CsvNumber(e.hi),
                                CsvNumber(exact)});
      }
    }
    doc_.AddTable(poi);
    doc_.Paragraph(
        "At a few runs the percentile bootstrap of P(X > Y) is too narrow: [0, 0] or [1, 1] only "
        "says that every resample ordered the runs the same way. Over one common task the exact "
        "two-sided Mann–Whitney p of P(X > Y) = 0.5 (its permutation distribution, mid-ranks for "
        "ties) stands beside it; the paper's claim per env is judged by the exact test too (the "
        "paper table section).",
        "note");

    profile.caption = fmt::format(
        "Fraction of runs with normalized score > τ, averaged over tasks; {} τ values from 0 to "
        "{}; band: {} stratified-bootstrap CI ({} replicates, seed {}).",
        taus.size(), FormatNumber(tau_max), Ci(options_.confidence), options_.profile_reps,
        options_.bootstrap_seed);
    doc_.AddPlot(PerformanceProfileSvg(profile), "profile_" + suite, profile.title);
    if (!profiles_header_written_) {
      doc_.RawCsv("profiles", CsvLine({"suite", "label", "tau", "fraction", "lo", "hi"}));
      profiles_header_written_ = true;
    }
    doc_.RawCsv("profiles", profile_csv);
    PerEnvComparisons(in_suite, envs, labels);
  }

  void PerEnvComparisons(const Runs& in_suite, const std::vector<std::string>& envs,
                         const std::vector<std::string>& labels) {
    Table t;
    t.id = "welch";
    t.title = fmt::format(
        "Per-environment comparisons (Welch's t-test and its {} t-interval of the difference of "
        "means)",
        Ci(options_.confidence));
    t.columns = {"suite", "env", "X", "Y", "n X", "n Y", "mean X − mean Y", "CI", "t", "df", "p"};
    t.csv_columns = {"suite", "env",   "x",     "y", "n_x", "n_y",
                     "diff",  "ci_lo", "ci_hi", "t", "df",  "p"};
    for (const std::string& env : envs) {
      for (size_t i = 0; i < labels.size(); ++i) {
        for (size_t j = i + 1; j < labels.size(); ++j) {
          auto scores = [&](const std::string& l) {
            return Scores(
                Filter(in_suite,
                       [&](const ReportRun& r) { return r.env == env && LabelOf(r) == l; }),
                {});
          };
          const std::vector<double> x = scores(labels[i]), y = scores(labels[j]);
          if (x.size() < 2 || y.size() < 2) continue;
          const WelchResult w = WelchTTest(x, y);
          // the interval of the same test: diff ± t_df se (reports/verdict.h)
          const PaperComparison c = CompareWithPaper(MomentsOf(x), MomentsOf(y));
          const Interval d = DifferenceInterval(c, options_.confidence);
          t.rows.push_back({Txt(in_suite.front()->suite), Txt(env), Txt(labels[i]), Txt(labels[j]),
                            Int(static_cast<int64_t>(x.size())),
                            Int(static_cast<int64_t>(y.size())), CellNumber(c.diff),
                            Bracket(d.lo, d.hi), CellNumber(w.t), CellNumber(w.df),
                            CellNumber(w.p)});
          t.csv_rows.push_back({in_suite.front()->suite, env, labels[i], labels[j],
                                std::to_string(x.size()), std::to_string(y.size()),
                                CsvNumber(c.diff), CsvNumber(d.lo), CsvNumber(d.hi), CsvNumber(w.t),
                                CsvNumber(w.df), CsvNumber(w.p)});
        }
      }
    }
    doc_.AddTable(t);
  }

  // a label's final returns against the behaviour policy's on one chain
  enum class Versus { kNone, kAbove, kBelow, kUnresolved };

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

  bool IsControl(const std::string& env) const {
    const auto& c = options_.degenerate_control_envs;
    return std::find(c.begin(), c.end(), env) != c.end();
  }

  // an awr label whose policy Theorem 1 binds (it can memorize)
  bool IsMemorizing(const std::string& label, const std::string& algo) const {
    const auto& s = options_.degenerate_smooth_labels;
    return core::Lowercase(algo) == "awr" && std::find(s.begin(), s.end(), label) == s.end();
  }

  void DegenerateSection() {
    const Runs chain = Filter(done_, [&](const ReportRun& r) {
      return core::Lowercase(r.suite) == "toy" &&
             r.env.rfind(options_.degenerate_env_prefix, 0) == 0;
    });
    if (chain.empty()) return;
    const std::vector<std::string> envs = Ordered(chain, [](const ReportRun& r) { return r.env; });
    std::vector<std::string> control_envs, premise_envs;
    for (const std::string& env : envs)
      (IsControl(env) ? control_envs : premise_envs).push_back(env);
    doc_.Heading(2, "State determines action (Theorem 1)", "degenerate");
    doc_.Paragraph(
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
        options_.degenerate_smooth_labels.empty() ? std::string("(none)")
                                                  : core::Join(options_.degenerate_smooth_labels),
        options_.behaviour_label));
    doc_.Paragraph(core::Join(setup, " "));
    DegenerateVerdict(chain);
    std::vector<ChainOutcome> outcomes;
    for (const std::string& env : envs) {
      outcomes.push_back(
          ChainEnv(env, Filter(chain, [&](const ReportRun& r) { return r.env == env; })));
    }
    Contrast(outcomes);
  }

  // the verdict and the Theorem 2 check (reports/degenerate_section.h), placed on the page
  void DegenerateVerdict(const Runs& chain) {
    const DegenerateOptions o = DegenerateOpts();
    const DegenerateRendering r = RenderDegenerate(ComputeDegenerateVerdicts(chain, o), chain, o);
    doc_.Heading(3, "Verdict", "degenerate-verdict");
    for (const std::string& p : r.paragraphs) doc_.Paragraph(p);
    Table t;
    t.id = "degenerate_verdict_table";
    t.title = "State determines action: the verdict per chain (degenerate_verdict.csv)";
    t.columns = r.table_columns;
    t.rows = r.table_rows;
    t.no_csv = true;  // degenerate_verdict.csv holds it, one value per column
    doc_.AddTable(t);
    doc_.RawCsv("degenerate_verdict", r.verdict_csv);
    for (const auto& f : r.figures) doc_.AddPlot(f.svg, f.stem, f.title);
    doc_.Heading(3, "Theorem 2: the actor update reaches pi*", "theorem2");
    for (const std::string& p : r.theorem2_paragraphs) doc_.Paragraph(p);
    for (const auto& f : r.theorem2_figures) doc_.AddPlot(f.svg, f.stem, f.title);
    doc_.RawCsv("theorem2_kl", r.theorem2_csv);
  }

  ChainOutcome ChainEnv(const std::string& env, const Runs& runs) {
    ChainOutcome outcome;
    outcome.env = env;
    outcome.control = IsControl(env);
    doc_.Heading(3,
                 env + (outcome.control ? " (control: states repeat)" : " (states never repeat)"));
    const Runs awr =
        Filter(runs, [](const ReportRun& r) { return core::Lowercase(r.algo) == "awr"; });
    const std::vector<std::string> awr_labels = Ordered(awr, LabelOf);

    // per-iteration means of the two statistics, per AWR label
    Table it;
    it.id = "degenerate_iterations";
    it.title = env +
               ": AWR per iteration (mean over runs; long runs thinned here, every "
               "iteration in degenerate_iterations.csv)";
    it.columns = {
        "env", "label", "iteration", "runs", "buffer_action_agreement", "buffer_action_logprob"};
    it.csv_columns = it.columns;
    // (the agreement is plotted once, in the chain's figure of the verdict section)
    std::map<std::string, std::pair<int, double>> last_agreement;  // label → (iteration, mean)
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
      core::Rng rng = Stream("degenerate/" + env + "/" + label + "/iterations");
      const CurveBand a = BootstrapMeanCurve(per_key["buffer_action_agreement"],
                                             options_.comparison_reps, rng, options_.confidence);
      const CurveBand l = BootstrapMeanCurve(per_key["buffer_action_logprob"],
                                             options_.comparison_reps, rng, options_.confidence);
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
    doc_.AddTable(it);

    // final returns of every AWR and QWR label and the behaviour policy
    Table ret;
    ret.id = "degenerate_returns";
    ret.title = fmt::format(
        "{}: final returns ({} percentile bootstrap CI of the mean, as the verdict's rule)", env,
        Ci(options_.confidence));
    ret.columns = {"env",
                   "label",
                   "algo",
                   "role",
                   "n",
                   "mean ± std",
                   "mean " + Ci(options_.confidence) + " CI"};
    ret.csv_columns = {"env", "label", "algo", "role", "n", "mean", "std", "ci_lo", "ci_hi"};
    std::vector<ChainGroup> groups;
    std::optional<ChainGroup> behaviour;
    for (const std::string& label : Ordered(runs, LabelOf)) {
      const Runs g = Filter(runs, [&](const ReportRun& r) { return LabelOf(r) == label; });
      const std::string algo = core::Lowercase(g.front()->algo);
      const bool is_behaviour = IsBehaviour(label);
      if (!is_behaviour && algo != "awr" && algo != "qwr") continue;
      ChainGroup grp{label, algo, Scores(g, {})};
      if (grp.scores.empty()) continue;
      const std::string role = is_behaviour                ? "behaviour"
                               : IsMemorizing(label, algo) ? "memorizing AWR"
                               : algo == "awr"             ? "smooth AWR"
                                                           : "QWR";
      core::Rng rng = Stream("degenerate/" + env + "/" + label);
      const Estimate ci = StratifiedBootstrap(
          {grp.scores}, [](const TaskScores& x) { return Mean(x[0]); }, options_.comparison_reps,
          rng, options_.confidence);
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
    doc_.AddTable(ret);
    doc_.Paragraph(
        Explain(outcome, last_agreement, groups, behaviour ? &behaviour->scores : nullptr));
    return outcome;
  }

  // the generated explanation of one chain, from the numbers; fills `outcome`
  std::string Explain(ChainOutcome& outcome,
                      const std::map<std::string, std::pair<int, double>>& last_agreement,
                      const std::vector<ChainGroup>& groups, const std::vector<double>* behaviour) {
    constexpr double kCloneThreshold = kCloneAgreement;  // the verdict's threshold
    const std::string& env = outcome.env;
    const std::string& behaviour_label = options_.behaviour_label;
    std::vector<std::string> parts;
    bool consistent = true, decided = false;
    outcome.awr_clones = true;
    for (const ChainGroup& g : groups) {
      if (!IsMemorizing(g.label, g.algo)) continue;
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
      core::Rng rng = Stream("degenerate/" + env + "/" + g.label + "/vs-behaviour");
      const Estimate d = BootstrapMeanDifference(g.scores, *behaviour, options_.comparison_reps,
                                                 rng, options_.confidence);
      const bool above = d.lo > 0.0, below = d.hi < 0.0;
      const bool memorizing = IsMemorizing(g.label, g.algo);
      std::string verdict;
      if (memorizing && !outcome.control) {
        decided = true;
        consistent = consistent && !above;
        verdict = above
                      ? g.label + " is above the behaviour policy, which contradicts the prediction"
                      : g.label + " does not exceed the behaviour policy, as predicted";
      } else {
        const std::string who =
            g.label + (memorizing ? ""
                                  : (g.algo == "awr" ? " (smooth, not bound by Theorem 1)"
                                                     : " (not bound by Theorem 1)"));
        verdict = above
                      ? who + " improves on the behaviour policy"
                      : (below ? who + " is below the behaviour policy"
                               : who + "'s improvement over the behaviour policy is not resolved");
      }
      if (memorizing) {
        outcome.compared = true;
        outcome.awr_above = outcome.awr_above || above;
      }
      parts.push_back(fmt::format("{} − {}: {} ({} CI [{}, {}]): {}.", g.label, behaviour_label,
                                  FormatNumber(d.point), Ci(options_.confidence),
                                  FormatNumber(d.lo), FormatNumber(d.hi), verdict));
    }
    if (outcome.control) {
      parts.push_back(env +
                      " is the control: Theorem 1 makes no prediction here; see the contrast "
                      "below.");
    } else if (decided) {
      parts.push_back(consistent
                          ? "The data is consistent with Theorem 1 on " + env + "."
                          : "The data does not show what Theorem 1 predicts on " + env + ".");
    } else {
      parts.push_back("The data is insufficient to check Theorem 1 on " + env + ".");
    }
    return core::Join(parts, " ");
  }

  // the chains side by side: the memorizing AWR should improve only where states repeat
  void Contrast(const std::vector<ChainOutcome>& outcomes) {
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
    doc_.Paragraph(text);
  }

  void Provenance() {
    doc_.Heading(2, "Provenance", "provenance");
    // runs per status
    Table status;
    status.id = "runs_per_status";
    status.title = "Runs per status";
    status.columns = {"status", "runs"};
    status.csv_columns = status.columns;
    for (const std::string& s : Ordered(all_, [](const ReportRun& r) { return r.status; })) {
      const size_t n = Filter(all_, [&](const ReportRun& r) { return r.status == s; }).size();
      status.rows.push_back({Txt(s), Int(static_cast<int64_t>(n))});
    }
    status.csv_rows = status.rows;
    doc_.AddTable(status);

    // every run not done, with its message
    Table bad;
    bad.id = "runs_not_done";
    bad.title = "Runs that did not finish (not in the statistics)";
    bad.columns = {"run_id", "label", "env", "seed", "status", "message"};
    bad.csv_columns = bad.columns;
    for (const ReportRun* r : all_) {
      if (r->status == "done") continue;
      bad.rows.push_back({Txt(r->run_id), Txt(LabelOf(*r)), Txt(r->env),
                          Int(static_cast<int64_t>(r->seed)), Txt(r->status), Txt(r->message)});
    }
    bad.csv_rows = bad.rows;
    doc_.AddTable(bad);

    // build and machine facts: each key with its distinct values
    Table prov;
    prov.id = "provenance";
    prov.title = "Build and machine (distinct values over runs)";
    prov.columns = {"item", "value", "runs"};
    std::vector<std::string> keys;
    for (const ReportRun* r : all_) {
      for (const auto& [k, v] : r->provenance) {
        if (std::find(keys.begin(), keys.end(), k) == keys.end()) keys.push_back(k);
      }
    }
    for (const std::string& k : keys) {
      std::map<std::string, int> counts;
      for (const ReportRun* r : all_) {
        const std::string v = ProvenanceValue(*r, k);
        if (!v.empty()) ++counts[v];
      }
      for (const auto& [v, n] : counts) prov.rows.push_back({Txt(k), Txt(v), Int(n)});
    }
    prov.csv_columns = prov.columns;
    prov.csv_rows = prov.rows;
    doc_.AddTable(prov);

    // resolved settings per label (distinct texts, with the envs they were used on)
    doc_.Heading(3, "Resolved settings per label");
    std::string settings_csv = CsvLine({"label", "algo", "preset", "envs", "settings"});
    for (const std::string& label : Ordered(all_, LabelOf)) {
      const Runs g = Filter(all_, [&](const ReportRun& r) { return LabelOf(r) == label; });
      std::vector<std::string> texts;
      for (const ReportRun* r : g) {
        if (std::find(texts.begin(), texts.end(), r->settings) == texts.end()) {
          texts.push_back(r->settings);
        }
      }
      for (const std::string& text : texts) {
        const Runs same = Filter(g, [&](const ReportRun& r) { return r.settings == text; });
        const std::string envs =
            core::Join(Ordered(same, [](const ReportRun& r) { return r.env; }));
        doc_.Paragraph(fmt::format("{} (algo {}, preset {}; envs: {}):", label, same.front()->algo,
                                   same.front()->preset.empty() ? "none" : same.front()->preset,
                                   envs));
        doc_.Preformatted(text.empty() ? "(no settings recorded)" : text);
        settings_csv += CsvLine({label, same.front()->algo, same.front()->preset, envs, text});
      }
    }
    doc_.RawCsv("settings", settings_csv);

    // every run, one line each
    std::string runs_csv = CsvLine({"run_id", "algo", "label", "preset", "env", "suite", "seed",
                                    "status", "budget", "final_score", "wall_seconds",
                                    "cpu_seconds", "message", "train_score", "train_episodes"});
    for (const ReportRun* r : all_) {
      const auto s = ScoreAt(*r, r->budget);
      const auto train = TrainingScoreAt(*r, r->budget);
      runs_csv += CsvLine(
          {r->run_id, r->algo, LabelOf(*r), r->preset, r->env, r->suite, std::to_string(r->seed),
           r->status, std::to_string(r->budget), s ? fmt::format("{:.10g}", *s) : "",
           fmt::format("{:.10g}", r->wall_seconds), fmt::format("{:.10g}", r->cpu_seconds),
           r->message, train ? fmt::format("{:.10g}", train->mean) : "",
           std::to_string(train ? train->episodes : 0)});
    }
    doc_.RawCsv("runs", runs_csv);
  }

  const ReportData& data_;
  const std::vector<ConfigurationSplit>& splits_;
  const ReportOptions& options_;
  Document& doc_;
  PaperTable paper_;
  std::string results_md_;  // rows of results_table.md
  Runs all_;
  Runs done_;
  std::vector<ReferenceRow> reference_;
  LabelPalette palette_;  // every figure's colours
  bool curves_header_written_ = false;
  bool profiles_header_written_ = false;
};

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
  ReportSummary summary = Builder(split, splits, options, doc).Build();
  summary.files = doc.Write(options.title);
  return summary;
}

}  // namespace qwr::reports
