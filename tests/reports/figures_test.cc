// The report's figures and files as a reader meets them (issue 23): one colour per label across
// every figure, legends and captions that are never cut, no plot drawn twice, wall-clock plots
// only for runs longer than a minute, plain CSV headers, and aggregates over one task shown as
// one statistic with a t-interval.
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <map>
#include <regex>
#include <set>
#include <string>
#include <vector>

#include "core/provenance.h"
#include "reports/builder.h"
#include "reports/statistics.h"
#include "reports/svg.h"
#include "reports/verdict.h"
#include "tests/reports/test_util.h"

namespace qwr::reports {
namespace {

namespace fs = std::filesystem;
using Catch::Detail::Approx;
using test_util::D;
using test_util::FindRow;
using test_util::ReadAll;
using test_util::ReadCsv;
using test_util::ReadCsvRows;
using test_util::TempDir;

ReportRun MixedRun(const std::string& env, const std::string& suite, const std::string& algo,
                   const std::string& label, uint64_t seed, double final, double wall = 100.0) {
  ReportRun r = test_util::MakeRun(env, suite, algo, label, seed, final / 2, final, wall);
  r.results_version = "3";
  return r;
}

// MuJoCo labels that appear in a different order on each env (Walker2d has no QWR-LSE), and the
// two chains of the state-determines-action section
ReportData MixedData() {
  ReportData d;
  const std::vector<std::pair<std::string, std::vector<std::string>>> envs = {
      {"Hopper", {"AWR-Peng", "QWR-LSE", "QWR-MAX", "Random"}},
      {"Walker2d", {"Random", "QWR-MAX", "AWR-Peng"}}};
  for (const auto& [env, labels] : envs) {
    for (const std::string& label : labels) {
      const std::string algo =
          label == "Random" ? "random" : (label.rfind("AWR", 0) == 0 ? "awr" : "qwr");
      for (uint64_t s = 0; s < 3; ++s) {
        const double base = label == "Random" ? 20 : (label == "AWR-Peng" ? 200 : 1500);
        d.runs.push_back(
            MixedRun(env, "mujoco", algo, label, s, base + 37.0 * static_cast<double>(s)));
      }
    }
  }
  for (const std::string env : {"ChainContinuous", "ChainGrid"}) {
    for (uint64_t s = 0; s < 3; ++s) {
      const double sd = static_cast<double>(s);
      ReportRun awr = MixedRun(env, "toy", "awr", "AWR-memorizing", s, 0.1 + 0.01 * sd, 20.0);
      ReportRun smooth = MixedRun(env, "toy", "awr", "AWR-smooth", s, 0.8 + 0.01 * sd, 20.0);
      for (int i = 1; i <= 10; ++i) {
        awr.iteration_stats.push_back({i, 1000 * i, "buffer_action_agreement", 0.97});
        smooth.iteration_stats.push_back({i, 1000 * i, "buffer_action_agreement", 0.5});
      }
      d.runs.push_back(awr);
      d.runs.push_back(smooth);
      d.runs.push_back(MixedRun(env, "toy", "qwr", "QWR-LSE", s, 0.9 + 0.01 * sd, 20.0));
      d.runs.push_back(MixedRun(env, "toy", "random", "Behaviour", s, 0.1 + 0.01 * sd, 20.0));
    }
  }
  d.uniform_returns = test_util::ChainUniformReturns();
  d.theorem2 = test_util::SomeTheorem2();
  return d;
}

ReportOptions FigureOptions() {
  ReportOptions o;
  o.aggregate_reps = 300;
  o.profile_reps = 100;
  o.comparison_reps = 100;
  return o;
}

// one plot of an SVG file (a side-by-side figure holds two)
struct Plot {
  std::string file;
  std::string title, x_label, y_label;
  std::vector<std::pair<std::string, SeriesStyle>> legend;  // entry, style
  int width = 0;
};

std::string TextOfClass(const std::string& svg, const std::string& cls) {
  const std::regex re("<text class=\"" + cls + "\"[^>]*>([^<]*)</text>");
  std::smatch m;
  return std::regex_search(svg, m, re) ? m[1].str() : "";
}

std::vector<Plot> ReadPlots(const fs::path& dir) {
  std::vector<Plot> plots;
  const std::regex legend(
      "<line [^>]*stroke=\"(#[0-9A-Fa-f]{6})\" stroke-width=\"3\"(?: "
      "stroke-dasharray=\"([^\"]*)\")?"
      "/><text class=\"legend\"[^>]*>([^<]*)</text>");
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.path().extension() != ".svg") continue;
    const std::string text = ReadAll(entry.path());
    // every <svg ...> opens a plot, but the wrapper of a side-by-side figure holds no title
    for (size_t pos = text.find("<svg"); pos != std::string::npos;) {
      const size_t next = text.find("<svg", pos + 1);
      const std::string chunk = text.substr(pos, next == std::string::npos ? next : next - pos);
      pos = next;
      Plot p;
      p.file = entry.path().filename().string();
      p.title = TextOfClass(chunk, "title");
      if (p.title.empty()) continue;
      p.x_label = TextOfClass(chunk, "x-label");
      p.y_label = TextOfClass(chunk, "y-label");
      p.width = std::stoi(chunk.substr(chunk.find(" width=\"") + 8));
      for (auto it = std::sregex_iterator(chunk.begin(), chunk.end(), legend);
           it != std::sregex_iterator(); ++it) {
        p.legend.push_back({(*it)[3].str(), SeriesStyle{(*it)[1].str(), (*it)[2].str()}});
      }
      plots.push_back(p);
    }
  }
  return plots;
}

// the label of a legend entry such as "QWR-LSE (n=3)" or "QWR-LSE (n=3), alive bonus only"
std::string LabelOfEntry(const std::string& entry) { return entry.substr(0, entry.find(" (n=")); }

TEST_CASE("A label has one colour in every figure of the report") {
  const fs::path dir = TempDir("figures_colours");
  BuildReport(MixedData(), FigureOptions(), dir.string());
  const std::vector<Plot> plots = ReadPlots(dir);
  // Hopper (steps, wall), Walker2d (steps, wall), the profile, two chains of two panels, KL
  REQUIRE(plots.size() == 10);
  std::map<std::string, std::set<std::pair<std::string, std::string>>> styles;
  std::map<std::string, int> figures;
  for (const Plot& p : plots) {
    INFO(p.file << ": " << p.title);
    std::set<std::pair<std::string, std::string>> in_plot;
    for (const auto& [entry, style] : p.legend) {
      // within a plot no two entries look alike
      CHECK(in_plot.insert({style.color, style.dash}).second);
      if (entry.find(" (n=") == std::string::npos && p.title.rfind("Performance", 0) != 0) {
        continue;  // a reference line (U, the clone line, 0.01 nats), not a label
      }
      styles[LabelOfEntry(entry)].insert({style.color, style.dash});
      ++figures[LabelOfEntry(entry)];
    }
  }
  for (const auto& [label, s] : styles) {
    INFO(label);
    CHECK(s.size() == 1);
  }
  // QWR-MAX is third on Hopper, second on Walker2d; QWR-LSE is on Hopper (steps and wall), in
  // the profile and in the return panels of both chains
  CHECK(figures["QWR-MAX"] == 5);
  CHECK(figures["QWR-LSE"] == 5);
  CHECK(figures["AWR-memorizing"] == 4);
  // the fixed order of ReportOptions::label_order: QWR-LSE takes the first colour
  CHECK(*styles["QWR-LSE"].begin() == std::pair<std::string, std::string>("#0072B2", ""));
  // distinct labels have distinct styles
  std::set<std::pair<std::string, std::string>> all;
  for (const auto& [label, s] : styles) all.insert(*s.begin());
  CHECK(all.size() == styles.size());
}

TEST_CASE("The palette numbers labels in its order and dashes them after eight colours") {
  const LabelPalette p = LabelPalette::InOrder({"b", "x", "a", "QWR-LSE"}, {"QWR-LSE", "a", "z"});
  CHECK(p.labels() == std::vector<std::string>{"QWR-LSE", "a", "b", "x"});
  CHECK(p.Style("QWR-LSE").color == "#0072B2");
  CHECK(p.Style("x").color == "#CC79A7");
  CHECK(p.Style("unknown").color == kUnknownLabelColor);
  CHECK(p.Sorted({"x", "new", "QWR-LSE"}) == std::vector<std::string>{"QWR-LSE", "x", "new"});
  std::vector<std::string> many;
  for (int i = 0; i < 17; ++i) many.push_back("l" + std::to_string(i));
  const LabelPalette wide(many);
  CHECK(wide.Style("l0").dash.empty());
  CHECK(wide.Style("l8").color == wide.Style("l0").color);
  CHECK_FALSE(wide.Style("l8").dash.empty());
  CHECK(wide.Style("l16").dash != wide.Style("l8").dash);
  CHECK(ReferenceStyle(0).color != wide.Style("l0").color);
}

TEST_CASE("Text widths follow DejaVu Sans and count other characters as one em") {
  CHECK(TextWidth("W", 10) == Approx(9.89));
  CHECK(TextWidth("i", 10) == Approx(2.78));
  CHECK(TextWidth("a b", 11) == Approx((0.613 + 0.318 + 0.635) * 11));
  CHECK(TextWidth("\xe2\x88\x92", 11) == Approx(11));  // U+2212 minus: one em
  CHECK(TextWidth("ab", 10, /*bold=*/true) == Approx(1.1 * TextWidth("ab", 10)));
}

TEST_CASE("A 30-character legend entry is written whole and the plot is wide enough for it") {
  for (const std::string name : {"AWR-memorizing agreement (n=3)", "WWWWWWWWWWWWWWWWWWWWWWWWWWWWWW",
                                 "a label of sixty characters, which needs a wider plot area"}) {
    INFO(name);
    PlotSpec spec;
    spec.title = "t";
    spec.series.push_back({name, {0, 1}, {0, 1}, {}, {}, {}});
    spec.series.push_back({"short", {0, 1}, {1, 0}, {}, {}, {}});
    const std::string svg = LinePlotSvg(spec);
    const size_t entry = svg.find(">" + name + "</text>");
    REQUIRE(entry != std::string::npos);
    const std::string open = "<text class=\"legend\" x=\"";
    const size_t x = svg.rfind(open, entry);
    REQUIRE(x != std::string::npos);
    const int width = std::stoi(svg.substr(svg.find(" width=\"") + 8));
    CHECK(std::stod(svg.substr(x + open.size())) + TextWidth(name, 11) <= width);
    // the plot area keeps its least width
    const size_t rect = svg.find("<rect x=\"64\"");
    REQUIRE(rect != std::string::npos);
    CHECK(std::stod(svg.substr(svg.find("width=\"", rect) + 7)) >= 360);
  }
  // a long title widens the plot; a long caption is wrapped inside it
  PlotSpec spec;
  spec.title = std::string(120, 'M');
  spec.caption = std::string(300, 'x') + " " + std::string(40, 'y');
  const std::string svg = LinePlotSvg(spec);
  const int width = std::stoi(svg.substr(svg.find(" width=\"") + 8));
  CHECK(width >= 64 + TextWidth(spec.title, 13, true));
  CHECK(svg.find(">" + std::string(40, 'y') + "</text>") != std::string::npos);
}

TEST_CASE("No figure is drawn twice: a chain has one figure, curves are not repeated") {
  const fs::path dir = TempDir("figures_unique");
  BuildReport(MixedData(), FigureOptions(), dir.string());
  std::map<std::string, std::string> seen;  // env | x | y | label → file
  for (const Plot& p : ReadPlots(dir)) {
    const std::string env = p.title.substr(0, p.title.find(':'));
    for (const auto& [entry, style] : p.legend) {
      const std::string key =
          env + " | " + p.x_label + " | " + p.y_label + " | " + LabelOfEntry(entry);
      const auto [it, fresh] = seen.emplace(key, p.file);
      INFO(key << " in " << p.file << " and " << it->second);
      CHECK(fresh);
    }
  }
  // the chains' curves are in their figures, their rows still in curves.csv
  CHECK_FALSE(fs::exists(dir / "curve_ChainGrid_steps.svg"));
  CHECK(fs::exists(dir / "degenerate_verdict_ChainGrid.svg"));
  bool chain_rows = false;
  for (const auto& row : ReadCsv(dir / "curves.csv")) chain_rows |= row.at("env") == "ChainGrid";
  CHECK(chain_rows);
  // the chain figure shows every label of the chain and every AWR label's agreement
  const std::string figure = ReadAll(dir / "degenerate_verdict_ChainGrid.svg");
  for (const std::string label :
       {"AWR-memorizing (n=3)", "AWR-smooth (n=3)", "QWR-LSE (n=3)", "Behaviour (n=3)"}) {
    CHECK(figure.find(">" + label + "</text>") != std::string::npos);
  }
}

TEST_CASE("Wall-clock plots only when some run of the env lasted more than a minute") {
  ReportData d = MixedData();
  for (ReportRun& r : d.runs) {
    if (r.env == "Walker2d") r.wall_seconds = 59.0;
  }
  const fs::path dir = TempDir("figures_wall");
  BuildReport(d, FigureOptions(), dir.string());
  CHECK(fs::exists(dir / "curve_Hopper_wall.svg"));
  CHECK_FALSE(fs::exists(dir / "curve_Walker2d_wall.svg"));
  CHECK(fs::exists(dir / "curve_Walker2d_steps.svg"));
}

TEST_CASE("Every CSV of the report has an ASCII snake_case header and one value per column") {
  ReportData d = MixedData();
  ReportRun failed = MixedRun("Hopper", "mujoco", "qwr", "QWR-LSE", 9, 1.0);
  failed.status = "failed";
  failed.message = "out of memory, \"quoted\"";
  d.runs.push_back(failed);
  for (uint64_t s = 0; s < 2; ++s)
    d.runs.push_back(MixedRun("Breakout", "minatar", "qwr", "QWR-LSE", s, 5));
  const fs::path dir = TempDir("figures_csv");
  BuildReport(d, FigureOptions(), dir.string());
  const std::regex header("^[a-z0-9_]+(,[a-z0-9_]+)*$");
  int files = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.path().extension() != ".csv") continue;
    ++files;
    const std::string text = ReadAll(entry.path());
    const std::string first = text.substr(0, text.find('\n'));
    INFO(entry.path().filename().string() << ": " << first);
    CHECK(std::regex_match(first, header));
    // one value per column: distinct column names, every row as many fields, and no cell
    // packs "a ± b"
    const std::vector<std::vector<std::string>> rows = ReadCsvRows(entry.path());
    REQUIRE_FALSE(rows.empty());
    CHECK(std::set<std::string>(rows[0].begin(), rows[0].end()).size() == rows[0].size());
    for (const auto& row : rows) {
      CHECK(row.size() == rows[0].size());
      for (const std::string& v : row) CHECK(v.find("\xc2\xb1") == std::string::npos);
    }
  }
  // every table of the page and the raw ones (runs, settings, curves, verdicts, Theorem 2)
  CHECK(files >= 20);
  // MinAtar beside the paper's Atari value, under a heading that says the games differ, without
  // a verdict
  const auto minatar = ReadCsv(dir / "minatar_vs_atari.csv");
  REQUIRE(minatar.size() == 1);
  CHECK(D(minatar[0], "atari_value") == 8.0);
  CHECK(minatar[0].count("verdict") == 0);
  CHECK(ReadAll(dir / "report.md")
            .find("MinAtar beside the paper's Atari values: the games "
                  "differ, no verdicts") != std::string::npos);
  CHECK(fs::exists(dir / "degenerate_returns.csv"));
  CHECK_FALSE(fs::exists(dir / "degenerate_verdict_table.csv"));  // degenerate_verdict.csv
  const auto runtime = ReadCsv(dir / "runtime.csv");
  CHECK(D(FindRow(runtime, {{"env", "Hopper"}, {"label", "QWR-LSE"}}), "wall_seconds_mean") ==
        100.0);
  const auto iterations = ReadCsv(dir / "degenerate_iterations.csv");
  CHECK(iterations.size() == 2 * 2 * 10);  // every iteration, though the page is thinned
}

TEST_CASE("Over one task the aggregates are one statistic, the mean with its t-interval") {
  ReportData d;
  for (const ReportRun& r : MixedData().runs) {
    if (r.env == "Hopper") d.runs.push_back(r);
  }
  const fs::path dir = TempDir("figures_one_task");
  BuildReport(d, FigureOptions(), dir.string());
  const auto agg = ReadCsv(dir / "aggregates.csv");
  REQUIRE(agg.size() == 3);  // AWR-Peng, QWR-LSE, QWR-MAX: no IQM, median or optimality gap
  // normalized by Random's mean 20 + 37 and the best 100K value of Table 1 on Hopper, 1758
  const double random = 20.0 + 37.0, reference = 1758.0;
  for (const auto& row : agg) {
    INFO(row.at("label"));
    CHECK(row.at("statistic") == "mean");
    CHECK(row.at("interval") == "t");
    CHECK(row.at("tasks") == "1");
    CHECK(row.at("envs") == "Hopper");
    const double base = row.at("label") == "AWR-Peng" ? 200 : 1500;
    std::vector<double> x;
    for (int s = 0; s < 3; ++s) x.push_back((base + 37.0 * s - random) / (reference - random));
    const Interval ci = TInterval(MomentsOf(x), 0.95);
    CHECK(D(row, "value") == Approx(Mean(x)));
    CHECK(D(row, "ci_lo") == Approx(ci.lo));
    CHECK(D(row, "ci_hi") == Approx(ci.hi));
    CHECK(D(row, "ci_df") == Approx(2));
  }
  const std::string md = ReadAll(dir / "report.md");
  CHECK(md.find("One task (Hopper): the median and mean over one task are that task") !=
        std::string::npos);
  CHECK(md.find("— (one task)") != std::string::npos);

  // over two tasks: the mean's t-interval (Welch–Satterthwaite) and the bootstrap aggregates
  const fs::path two = TempDir("figures_two_tasks");
  BuildReport(MixedData(), FigureOptions(), two.string());
  const auto rows = ReadCsv(two / "aggregates.csv");
  const auto mean = FindRow(rows, {{"label", "QWR-MAX"}, {"statistic", "mean"}});
  CHECK(mean.at("tasks") == "2");
  CHECK(mean.at("interval") == "t");
  // both tasks hold 1500, 1537, 1574 before normalization: s² / n per task, summed, over 2
  std::vector<double> hopper, walker;
  for (int s = 0; s < 3; ++s) {
    hopper.push_back((1500 + 37.0 * s - 57.0) / (1758.0 - 57.0));
    walker.push_back((1500 + 37.0 * s - 57.0) / (1301.0 - 57.0));
  }
  const double vh = std::pow(StdDev(hopper), 2) / 3, vw = std::pow(StdDev(walker), 2) / 3;
  const double df = (vh + vw) * (vh + vw) / (vh * vh / 2 + vw * vw / 2);
  const double h = StudentTQuantile(0.975, df) * std::sqrt(vh + vw) / 2;
  const double m = (Mean(hopper) + Mean(walker)) / 2;
  CHECK(D(mean, "value") == Approx(m));
  CHECK(D(mean, "ci_df") == Approx(df));
  CHECK(D(mean, "ci_lo") == Approx(m - h));
  CHECK(D(mean, "ci_hi") == Approx(m + h));
  for (const std::string s : {"iqm", "median", "optimality_gap"}) {
    CHECK(FindRow(rows, {{"label", "QWR-MAX"}, {"statistic", s}}).at("interval") ==
          "stratified_percentile_bootstrap");
  }
  // AWR-Peng holds Walker2d too, QWR-LSE only Hopper
  CHECK(FindRow(rows, {{"label", "QWR-LSE"}}).at("tasks") == "1");

  // P(X > Y) over one common task carries the exact Mann–Whitney p: 3 runs below 3 runs is one
  // ordering of C(6, 3) = 20, two-sided 2 / 20; over two tasks there is none
  const auto poi = ReadCsv(dir / "probability_of_improvement.csv");
  const auto one_task = FindRow(poi, {{"x", "AWR-Peng"}, {"y", "QWR-LSE"}});
  CHECK(D(one_task, "p_improve") == 0.0);
  CHECK(D(one_task, "mann_whitney_p") == Approx(0.1));
  CHECK(D(FindRow(poi, {{"x", "AWR-Peng"}, {"y", "QWR-MAX"}}), "mann_whitney_p") == Approx(0.1));
  const auto two_poi = ReadCsv(two / "probability_of_improvement.csv");
  const auto both = FindRow(two_poi, {{"x", "AWR-Peng"}, {"y", "QWR-MAX"}});
  CHECK(both.at("common_tasks") == "2");
  CHECK(both.at("mann_whitney_p").empty());
}

TEST_CASE("Per-env differences carry Welch's t-interval, the header the code versions") {
  const fs::path dir = TempDir("figures_welch");
  BuildReport(MixedData(), FigureOptions(), dir.string());
  const auto w =
      FindRow(ReadCsv(dir / "welch.csv"), {{"env", "Hopper"}, {"x", "AWR-Peng"}, {"y", "QWR-LSE"}});
  // equal spreads (37 apart, n = 3): se = sqrt(2 · 37² / 3), df = 4
  const double se = std::sqrt(2.0 * 37.0 * 37.0 / 3.0);
  CHECK(D(w, "diff") == Approx(-1300));
  CHECK(D(w, "df") == Approx(4));
  CHECK(D(w, "ci_lo") == Approx(-1300 - StudentTQuantile(0.975, 4) * se));
  CHECK(D(w, "ci_hi") == Approx(-1300 + StudentTQuantile(0.975, 4) * se));
  const std::string md = ReadAll(dir / "report.md");
  CHECK(md.find("Generated by qwr " + core::VersionString() +
                ". The runs were computed by code version abc123, results version 3.") !=
        std::string::npos);
}

}  // namespace
}  // namespace qwr::reports
