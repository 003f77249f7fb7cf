// The report builder on a small fixed ReportData: table numbers against golden.py (numpy),
// escaping, the degenerate inputs, and a render in headless Chromium.
#include "reports/builder.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "reports/reference.h"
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
using test_util::TempDir;

// MakeRun with the provenance and settings the report shows, CPU time below the wall time
ReportRun Run(const std::string& env, const std::string& suite, const std::string& algo,
              const std::string& label, uint64_t seed, double half, double final) {
  ReportRun r = test_util::MakeRun(env, suite, algo, label, seed, half, final, 100.0 + seed);
  r.settings += "lr = 0.0003\n";
  r.provenance = {
      {"code_version", "abc123"}, {"mujoco_version", "2.2.2"}, {"cpu_model", "TestCPU"}};
  r.cpu_seconds = 90.0 + seed;
  r.evals[1].wall_seconds = 50.0 + seed;
  return r;
}

// the fixed data set of golden.py plus a failed run and a state-determines-action env
ReportData GoldenData() {
  ReportData d;
  d.sweep = "golden";
  const std::map<std::pair<std::string, std::string>, std::vector<double>> final = {
      {{"Hopper", "QWR-LSE"}, {1500, 1900, 1620}},  {{"Hopper", "QWR-MAX"}, {1700, 1400, 1650}},
      {{"Hopper", "AWR"}, {100, 160, 90}},          {{"Hopper", "Random"}, {20, 30}},
      {{"Walker2d", "QWR-LSE"}, {1200, 1350, 990}}, {{"Walker2d", "QWR-MAX"}, {1000, 1400, 1100}},
      {{"Walker2d", "AWR"}, {60, 75, 40}},          {{"Walker2d", "Random"}, {5, 15}}};
  for (const auto& [key, scores] : final) {
    const std::string& label = key.second;
    const std::string algo = label == "AWR" ? "awr" : (label == "Random" ? "random" : "qwr");
    for (size_t s = 0; s < scores.size(); ++s) {
      d.runs.push_back(Run(key.first, "mujoco", algo, label, s, scores[s] / 2, scores[s]));
    }
  }
  ReportRun failed = Run("Hopper", "mujoco", "qwr", "QWR-LSE", 7, 1.0, 2.0);
  failed.status = "failed";
  failed.message = "<b>diverged</b> at step 5, \"nan\"";
  failed.evals.resize(2);
  d.runs.push_back(failed);

  // the chain: AWR clones (agreement → 1, return = behaviour's), QWR improves
  const std::vector<std::vector<double>> agreement = {{0.5, 0.9, 1.0}, {0.6, 0.95, 1.0}};
  const std::vector<std::vector<double>> logprob = {{-2.0, -1.0, -0.2}, {-1.8, -0.9, -0.1}};
  for (uint64_t s = 0; s < 2; ++s) {
    ReportRun awr = Run("ChainCont", "toy", "awr", "AWR", s, 8.0, 10.0 + s);
    for (int i = 0; i < 3; ++i) {
      awr.iteration_stats.push_back(
          {i + 1, 1000 * (i + 1), "buffer_action_agreement", agreement[s][i]});
      awr.iteration_stats.push_back(
          {i + 1, 1000 * (i + 1), "buffer_action_logprob", logprob[s][i]});
    }
    d.runs.push_back(awr);
    d.runs.push_back(Run("ChainCont", "toy", "qwr", "QWR-LSE", s, 20.0, 30.0 + 2 * s));
    d.runs.push_back(Run("ChainCont", "toy", "behaviour", "Behaviour", s, 10.0 + s, 10.0 + s));
  }
  d.theorem2 = test_util::SomeTheorem2();
  return d;
}

ReportOptions FastOptions() {
  ReportOptions o;
  o.aggregate_reps = 2000;
  o.profile_reps = 500;
  o.comparison_reps = 500;
  o.bootstrap_seed = 17;
  return o;
}

TEST_CASE("XML escaping replaces every markup character") {
  CHECK(EscapeXml("<a href='x'>&\"</a>") == "&lt;a href=&#39;x&#39;&gt;&amp;&quot;&lt;/a&gt;");
  CHECK(EscapeXml("plain") == "plain");
}

TEST_CASE("XML escaping replaces control characters and broken UTF-8 by U+FFFD") {
  const std::string bad = "\xef\xbf\xbd";
  // ESC, BEL and NUL are not allowed in XML 1.0, not even as &#27;
  CHECK(EscapeXml(std::string("a\x1b[31mb\x07"
                              "c\0d",
                              11)) == "a" + bad + "[31mb" + bad + "c" + bad + "d");
  // tab, LF and CR are allowed
  CHECK(EscapeXml("a\tb\nc\rd") == "a\tb\nc\rd");
  // well-formed UTF-8 stays; a lone continuation byte, an overlong form and a surrogate do not
  CHECK(EscapeXml("\xc3\xa9\xe2\x82\xac\xf0\x9f\x98\x80") ==
        "\xc3\xa9\xe2\x82\xac\xf0\x9f\x98\x80");
  CHECK(EscapeXml("\x80") == bad);
  CHECK(EscapeXml("\xc0\xaf") == bad + bad);
  CHECK(EscapeXml("\xed\xa0\x80") == bad + bad + bad);
  CHECK(EscapeXml("\xe2\x82") == bad + bad);
}

TEST_CASE("Plot labels print whole numbers in full and round ticks") {
  CHECK(FormatNumber(20000.0) == "20000");
  CHECK(FormatNumber(1673.3333) == "1673");
  CHECK(FormatNumber(0.93280391) == "0.9328");
  CHECK(NiceTicks(0.0, 100000.0) == std::vector<double>{0, 20000, 40000, 60000, 80000, 100000});
  // range 1.1 / 5 = 0.22 rounds up to the step 0.5
  CHECK(NiceTicks(-0.05, 1.05) == std::vector<double>{0, 0.5, 1});
}

TEST_CASE("The reference file matches on suite and env and never sets MinAtar beside Atari") {
  const auto rows = LoadReference(DefaultReferencePath());
  const ReferenceRow* hopper = FindReference(rows, "mujoco", "Hopper", "QWR-LSE", 100000);
  REQUIRE(hopper != nullptr);
  CHECK(hopper->value == 1758.0);
  CHECK(*hopper->spread == 735.0);
  CHECK(FindReference(rows, "minatar", "Breakout", "QWR-LSE", 100000) == nullptr);
  CHECK(FindReference(rows, "atari", "Breakout", "QWR-LSE", 100000)->value == 8.0);
  // SAC: the 100K paper row, not CleanRL's 1M row
  CHECK(FindReference(rows, "mujoco", "Hopper", "SAC", 100000)->value == 1197.0);
  CHECK(*BestReference(rows, "qwr_paper_table1", "mujoco", "Walker2d", 100000) == 1301.0);
  // every row names its version and table; the AWR HalfCheetah -0.4 ± 0 is flagged and kept out
  // of normalisation (BestReference), every other value is unverified
  for (const ReferenceRow& r : rows) {
    INFO(r.source << " " << r.env << " " << r.algorithm);
    CHECK_FALSE(r.table.empty());
    CHECK(r.check == (r.env == "HalfCheetah" && r.algorithm == "AWR" ? "suspect: a spread of "
                                                                       "exactly 0 over 5 runs"
                                                                     : "unverified"));
  }
  std::vector<ReferenceRow> only_awr = {
      *FindReference(rows, "mujoco", "HalfCheetah", "AWR", 100000)};
  CHECK_FALSE(BestReference(only_awr, "qwr_paper_table1", "mujoco", "HalfCheetah", 100000));
  only_awr[0].check = "unverified";
  CHECK(*BestReference(only_awr, "qwr_paper_table1", "mujoco", "HalfCheetah", 100000) == -0.4);
  std::vector<ReferenceRow> copy = rows;
  CHECK_THROWS_WITH(ApplyReferenceChecks(copy,
                                         "source,env,algorithm,table,check\n"
                                         "qwr_paper_table1,*,*,t,maybe\n",
                                         "bad.csv"),
                    Catch::Contains("bad.csv:2: check must be verified, unverified or"));
}

TEST_CASE("The final-score table matches independently computed numbers") {
  const fs::path dir = TempDir("golden");
  const ReportSummary s = BuildReport(GoldenData(), FastOptions(), dir.string());
  CHECK(s.has_results);
  CHECK(s.runs_total == 29);
  CHECK(s.runs_done == 28);
  const auto rows = ReadCsv(dir / "final_scores.csv");
  // golden.py
  struct Expected {
    std::string env, label;
    double mean, std, median, q25, q75;
  };
  const std::vector<Expected> expected = {
      {"Hopper", "QWR-LSE", 1673.33333333333, 205.264057577875, 1620, 1560, 1760},
      {"Hopper", "QWR-MAX", 1583.33333333333, 160.727512683216, 1650, 1525, 1675},
      {"Hopper", "AWR", 116.666666666667, 37.8593889720018, 100, 95, 130},
      {"Walker2d", "QWR-LSE", 1180, 180.831413200251, 1200, 1095, 1275},
      {"Walker2d", "AWR", 58.3333333333333, 17.5594229214212, 60, 50, 67.5},
      {"Walker2d", "Random", 10, 7.07106781186548, 10, 7.5, 12.5}};
  for (const Expected& e : expected) {
    INFO(e.env << " " << e.label);
    const auto row = FindRow(rows, {{"env", e.env}, {"label", e.label}});
    CHECK(row.at("n") == (e.label == "Random" ? "2" : "3"));
    CHECK(D(row, "mean") == Approx(e.mean));
    CHECK(D(row, "std") == Approx(e.std));
    CHECK(D(row, "median") == Approx(e.median));
    CHECK(D(row, "q25") == Approx(e.q25));
    CHECK(D(row, "q75") == Approx(e.q75));
    CHECK(D(row, "ci_lo") <= e.mean);
    CHECK(D(row, "ci_hi") >= e.mean);
  }
  // the paper's Table 1 beside ours, with the difference and the CI check
  const auto lse = FindRow(rows, {{"env", "Hopper"}, {"label", "QWR-LSE"}});
  CHECK(D(lse, "paper_mean") == 1758.0);
  CHECK(D(lse, "paper_std") == 735.0);
  CHECK(D(lse, "diff") == Approx(1673.33333333333 - 1758.0));
  // the 95 % t-interval of the mean: golden.py, t_{0.975, 2} = 4.302652729749464
  CHECK(D(lse, "ci_lo") ==
        Approx(1673.33333333333 - 4.302652729749464 * 205.264057577875 / std::sqrt(3.0)));
  CHECK(D(lse, "ci_hi") ==
        Approx(1673.33333333333 + 4.302652729749464 * 205.264057577875 / std::sqrt(3.0)));
  const bool inside = D(lse, "ci_lo") <= 1758.0 && 1758.0 <= D(lse, "ci_hi");
  CHECK(lse.at("paper_in_ci") == (inside ? "yes" : "no"));
  const auto awr = FindRow(rows, {{"env", "Walker2d"}, {"label", "AWR"}});
  CHECK(D(awr, "paper_mean") == 67.0);
  // the failed run is not in the statistics
  const auto runs = ReadCsv(dir / "runs.csv");
  CHECK(runs.size() == 29);
}

TEST_CASE("The aggregates, probability of improvement and Welch tests match golden values") {
  const fs::path dir = TempDir("aggregates");
  BuildReport(GoldenData(), FastOptions(), dir.string());
  const auto agg = ReadCsv(dir / "aggregates.csv");
  struct Expected {
    std::string label;
    double iqm, median, mean, gap;
  };
  // golden.py: normalized by Random (own runs) and the best 100K value of Table 1
  for (const Expected& e : std::vector<Expected>{
           {"QWR-LSE", 0.932803916143678, 0.928709328448881, 0.928709328448881, 0.0912729895473851},
           {"QWR-MAX", 0.885485224844377, 0.897578840833509, 0.897578840833509, 0.115201949251696},
           {"AWR", 0.0424657500571, 0.0451667327432479, 0.0451667327432479, 0.954833267256752}}) {
    INFO(e.label);
    // one row per statistic (aggregates.csv is in long form)
    const auto row = [&](const std::string& statistic) {
      return FindRow(agg, {{"suite", "mujoco"}, {"label", e.label}, {"statistic", statistic}});
    };
    CHECK(D(row("iqm"), "value") == Approx(e.iqm));
    CHECK(D(row("median"), "value") == Approx(e.median));
    CHECK(D(row("mean"), "value") == Approx(e.mean));
    CHECK(D(row("optimality_gap"), "value") == Approx(e.gap));
    CHECK(D(row("iqm"), "ci_lo") <= e.iqm);
    CHECK(D(row("iqm"), "ci_hi") >= e.iqm);
    CHECK(D(row("mean"), "ci_lo") <= e.mean);
    CHECK(D(row("mean"), "ci_hi") >= e.mean);
    CHECK(row("mean").at("tasks") == "2");
    CHECK(row("mean").at("envs") == "Hopper;Walker2d");
  }
  const auto poi = ReadCsv(dir / "probability_of_improvement.csv");
  CHECK(D(FindRow(poi, {{"x", "QWR-LSE"}, {"y", "QWR-MAX"}}), "p_improve") == Approx(0.5));
  CHECK(D(FindRow(poi, {{"x", "AWR"}, {"y", "QWR-LSE"}}), "p_improve") == 0.0);
  const auto welch = ReadCsv(dir / "welch.csv");
  const auto w = FindRow(welch, {{"env", "Hopper"}, {"x", "QWR-LSE"}, {"y", "QWR-MAX"}});
  CHECK(D(w, "t") == Approx(0.597936618796748));
  CHECK(D(w, "df") == Approx(3.78245124347172));
  CHECK(D(w, "p") == Approx(0.583832086133502).epsilon(1e-6));
  CHECK(D(w, "diff") == Approx(1673.33333333333 - 1583.33333333333));
  // Welch's t-interval of the difference: diff ± t_{0.975, df} diff / t
  const double se = (1673.33333333333 - 1583.33333333333) / 0.597936618796748;
  CHECK(D(w, "ci_hi") - D(w, "diff") == Approx(StudentTQuantile(0.975, 3.78245124347172) * se));
  CHECK(D(w, "diff") - D(w, "ci_lo") == Approx(D(w, "ci_hi") - D(w, "diff")));
  const auto norm = ReadCsv(dir / "normalization.csv");
  CHECK(D(FindRow(norm, {{"env", "Hopper"}}), "reference") == 1758.0);
  CHECK(D(FindRow(norm, {{"env", "Hopper"}}), "random") == 25.0);
}

TEST_CASE("Curves are written for every env and label on both axes") {
  const fs::path dir = TempDir("curves");
  BuildReport(GoldenData(), FastOptions(), dir.string());
  const auto curves = ReadCsv(dir / "curves.csv");
  // Hopper QWR-LSE at 50000 steps: mean of the halves of 1500, 1900, 1620
  bool found = false;
  for (const auto& row : curves) {
    if (row.at("env") == "Hopper" && row.at("label") == "QWR-LSE" &&
        row.at("axis") == "env_steps" && std::stod(row.at("x")) == 50000.0) {
      found = true;
      CHECK(std::stod(row.at("mean")) == Approx((750.0 + 950.0 + 810.0) / 3.0));
      CHECK(row.at("n") == "3");
    }
  }
  // the step grid is linspace(0, 100000, 60) and holds no point at exactly 50000 unless odd;
  // use an 11-point grid where it does
  CHECK_FALSE(found);
  ReportOptions o = FastOptions();
  o.curve_points = 11;
  BuildReport(GoldenData(), o, dir.string());
  for (const auto& row : ReadCsv(dir / "curves.csv")) {
    if (row.at("env") == "Hopper" && row.at("label") == "QWR-LSE" &&
        row.at("axis") == "env_steps" && std::stod(row.at("x")) == 50000.0) {
      found = true;
      CHECK(std::stod(row.at("mean")) == Approx((750.0 + 950.0 + 810.0) / 3.0));
    }
  }
  CHECK(found);
  CHECK(fs::exists(dir / "curve_Hopper_steps.svg"));
  CHECK(fs::exists(dir / "curve_Walker2d_wall.svg"));
}

TEST_CASE("The state-determines-action section reports AWR cloning the behaviour policy") {
  const fs::path dir = TempDir("degenerate");
  BuildReport(GoldenData(), FastOptions(), dir.string());
  const auto it = ReadCsv(dir / "degenerate_iterations.csv");
  const auto second = FindRow(it, {{"env", "ChainCont"}, {"iteration", "2"}});
  CHECK(D(second, "buffer_action_agreement") == Approx((0.9 + 0.95) / 2));
  CHECK(D(second, "buffer_action_logprob") == Approx((-1.0 - 0.9) / 2));
  const std::string md = ReadAll(dir / "report.md");
  CHECK(md.find("AWR clones the buffer as predicted") != std::string::npos);
  CHECK(md.find("AWR does not exceed the behaviour policy, as predicted") != std::string::npos);
  CHECK(md.find("QWR-LSE (not bound by Theorem 1) improves on the behaviour policy") !=
        std::string::npos);
  CHECK(md.find("The data is consistent with Theorem 1 on ChainCont.") != std::string::npos);
}

// the degenerate sweep's labels on both chains; AWR's final return on ChainGrid is `grid_awr`
ReportData ChainsData(double grid_awr) {
  ReportData d;
  for (const std::string env : {"ChainContinuous", "ChainGrid"}) {
    for (uint64_t s = 0; s < 3; ++s) {
      const double sd = static_cast<double>(s);
      ReportRun awr =
          Run(env, "toy", "awr", "AWR", s, 0.1, env == "ChainGrid" ? grid_awr : 0.1 + 0.01 * sd);
      for (int i = 1; i <= 20; ++i) {
        awr.iteration_stats.push_back(
            {i, 1000 * i, "buffer_action_agreement", env == "ChainGrid" ? 0.6 : 0.97});
      }
      d.runs.push_back(awr);
      d.runs.push_back(Run(env, "toy", "awr", "AWR-smooth", s, 0.5, 0.9 + 0.01 * sd));
      d.runs.push_back(Run(env, "toy", "qwr", "QWR-LSE", s, 0.5, 1.0));
      d.runs.push_back(Run(env, "toy", "random", "Behaviour", s, 0.1, 0.1 + 0.01 * sd));
    }
  }
  d.uniform_returns = test_util::ChainUniformReturns();
  d.theorem2 = test_util::SomeTheorem2();
  return d;
}

TEST_CASE("The Theorem 1 section treats ChainGrid as the control and contrasts the chains") {
  const fs::path dir = TempDir("chains");
  BuildReport(ChainsData(/*grid_awr=*/0.9), FastOptions(), dir.string());
  const std::string md = ReadAll(dir / "report.md");
  CHECK(md.find("ChainContinuous (states never repeat)") != std::string::npos);
  CHECK(md.find("ChainGrid (control: states repeat)") != std::string::npos);
  // the memorizing AWR on the continuous chain: cloning, no improvement
  CHECK(md.find("AWR clones the buffer as predicted") != std::string::npos);
  CHECK(md.find("AWR does not exceed the behaviour policy, as predicted") != std::string::npos);
  CHECK(md.find("The data is consistent with Theorem 1 on ChainContinuous.") != std::string::npos);
  // the smooth AWR and QWR are not bound by the theorem
  CHECK(md.find("AWR-smooth (smooth, not bound by Theorem 1) improves on the behaviour policy") !=
        std::string::npos);
  // the control: no verdict, then the contrast
  CHECK(md.find("states repeat here with both actions, so cloning is not forced") !=
        std::string::npos);
  CHECK(md.find("ChainGrid is the control: Theorem 1 makes no prediction here") !=
        std::string::npos);
  CHECK(md.find("The data is consistent with Theorem 1 on ChainGrid") == std::string::npos);
  CHECK(md.find("where states repeat (ChainGrid) but not where they never repeat "
                "(ChainContinuous): the contrast Theorem 1 predicts") != std::string::npos);
  const auto roles = ReadCsv(dir / "degenerate_returns.csv");
  CHECK(FindRow(roles, {{"env", "ChainGrid"}, {"label", "AWR-smooth"}}).at("role") == "smooth AWR");
  CHECK(FindRow(roles, {{"env", "ChainGrid"}, {"label", "AWR"}}).at("role") == "memorizing AWR");
  // 20 iterations: every one in the CSV, the page thinned to every third and the last
  CHECK(ReadCsv(dir / "degenerate_iterations.csv").size() == 40);
  const std::string html = ReadAll(dir / "index.html");
  CHECK(html.find("<td>ChainGrid</td><td>AWR</td><td>19</td>") != std::string::npos);
  CHECK(html.find("<td>ChainGrid</td><td>AWR</td><td>20</td>") != std::string::npos);
  CHECK(html.find("<td>ChainGrid</td><td>AWR</td><td>2</td>") == std::string::npos);

  // AWR flat on the control too: the contrast is missing
  const fs::path flat = TempDir("chains_flat");
  BuildReport(ChainsData(/*grid_awr=*/0.1), FastOptions(), flat.string());
  CHECK(ReadAll(flat / "report.md").find("improves on the behaviour policy on neither chain") !=
        std::string::npos);
}

TEST_CASE("An AWR that beats the behaviour policy is reported as contradicting Theorem 1") {
  ReportData d = GoldenData();
  for (ReportRun& r : d.runs) {
    if (r.env == "ChainCont" && r.algo == "awr") r.evals.back().mean_return += 50.0;
  }
  const fs::path dir = TempDir("degenerate_bad");
  BuildReport(d, FastOptions(), dir.string());
  const std::string md = ReadAll(dir / "report.md");
  CHECK(md.find("contradicts the prediction") != std::string::npos);
  CHECK(md.find("The data does not show what Theorem 1 predicts on ChainCont.") !=
        std::string::npos);
}

TEST_CASE("Names from the data are escaped in the HTML and failed runs are listed") {
  ReportData d = GoldenData();
  for (ReportRun& r : d.runs) {
    if (r.label == "QWR-MAX") r.label = "<script>alert(1)</script>";
  }
  const fs::path dir = TempDir("escape");
  BuildReport(d, FastOptions(), dir.string());
  const std::string html = ReadAll(dir / "index.html");
  CHECK(html.find("<script") == std::string::npos);
  CHECK(html.find("&lt;script&gt;alert(1)&lt;/script&gt;") != std::string::npos);
  CHECK(html.find("<b>diverged</b>") == std::string::npos);
  CHECK(html.find("&lt;b&gt;diverged&lt;/b&gt; at step 5, &quot;nan&quot;") != std::string::npos);
  const auto bad = ReadCsv(dir / "runs_not_done.csv");
  REQUIRE(bad.size() == 1);
  CHECK(bad[0].at("run_id") == "Hopper-QWR-LSE-7");
  CHECK(bad[0].at("message") == "<b>diverged</b> at step 5, \"nan\"");
}

TEST_CASE("An empty ReportData writes a page that says there is nothing to report") {
  const fs::path dir = TempDir("empty");
  ReportData d;
  d.sweep = "nothing";
  const ReportSummary s = BuildReport(d, FastOptions(), dir.string());
  CHECK_FALSE(s.has_results);
  CHECK(s.message.find("no runs") != std::string::npos);
  const std::string html = ReadAll(dir / "index.html");
  CHECK(html.find("Nothing to report: no runs to report in sweep &#39;nothing&#39;") !=
        std::string::npos);
  CHECK(html.find("</html>") != std::string::npos);
}

TEST_CASE("A sweep with failed runs only lists them and says there are no results") {
  ReportData d;
  ReportRun r = Run("Hopper", "mujoco", "qwr", "QWR-LSE", 0, 1.0, 2.0);
  r.status = "failed";
  r.message = "out of memory";
  d.runs = {r, r};
  d.runs[1].run_id = "second";
  d.runs[1].status = "diverged";
  d.runs[1].message = "NaN loss at iteration 3";
  const fs::path dir = TempDir("failed");
  const ReportSummary s = BuildReport(d, FastOptions(), dir.string());
  CHECK_FALSE(s.has_results);
  const std::string md = ReadAll(dir / "report.md");
  CHECK(md.find("No results: none of the 2 runs finished") != std::string::npos);
  CHECK(md.find("out of memory") != std::string::npos);
  CHECK(md.find("NaN loss at iteration 3") != std::string::npos);
  CHECK(ReadCsv(dir / "runs_per_status.csv").size() == 2);
}

// runs a shell command, returns its exit status
int Shell(const std::string& command) { return std::system(command.c_str()); }

TEST_CASE("The HTML report renders in headless Chromium with every plot and no console error") {
  const std::string chromium = "/usr/bin/chromium";
  REQUIRE(fs::exists(chromium));  // installed by scripts/setup.sh
  const fs::path dir = TempDir("chromium");
  // a label of 30 characters, whose legend entries must not be cut
  const std::string long_label = "QWR-MAX with a long label name";
  REQUIRE(long_label.size() == 30);
  ReportData data = GoldenData();
  for (ReportRun& r : data.runs) {
    if (r.label == "QWR-MAX") r.label = long_label;
  }
  BuildReport(data, FastOptions(), (dir / "report").string());
  size_t plots = 0;
  std::string svgs_inline;
  for (const auto& entry : fs::directory_iterator(dir / "report")) {
    if (entry.path().extension() != ".svg") continue;
    ++plots;
    svgs_inline += "<div>" + ReadAll(entry.path()) + "</div>\n";
  }
  // 2 envs × 2 axes + 1 profile + the chain's one figure (its curves are not repeated) + the
  // Theorem 2 KL
  CHECK(plots == 7);
  const std::string url = "file://" + fs::absolute(dir / "report" / "index.html").string();
  const std::string flags =
      " --headless --no-sandbox --disable-gpu --disable-background-networking"
      " --disable-component-update --disable-sync --no-first-run --enable-logging=stderr --v=0"
      " --user-data-dir=" +
      (dir / "profile").string();
  const fs::path shot = dir / "screenshot.png";
  const int shot_rc =
      Shell(chromium + flags + " --screenshot=" + shot.string() + " --window-size=1200,3000 " +
            url + " > " + (dir / "shot.out").string() + " 2> " + (dir / "shot.err").string());
  CHECK(shot_rc == 0);
  REQUIRE(fs::exists(shot));
  CHECK(fs::file_size(shot) > 10000);
  const int dom_rc = Shell(chromium + flags + " --dump-dom " + url + " > " +
                           (dir / "dom.html").string() + " 2> " + (dir / "dom.err").string());
  CHECK(dom_rc == 0);
  const std::string dom = ReadAll(dir / "dom.html");
  size_t svgs = 0;
  for (size_t pos = dom.find("<svg class=\"plot\""); pos != std::string::npos;
       pos = dom.find("<svg class=\"plot\"", pos + 1)) {
    ++svgs;
  }
  CHECK(svgs == plots);
  CHECK(dom.find("Final scores") != std::string::npos);
  // the summary is the first section of the DOM and holds the one-sentence verdict
  const size_t summary = dom.find("<h2");
  REQUIRE(summary != std::string::npos);
  CHECK(dom.compare(summary, 29, "<h2 id=\"summary\">Summary</h2>") == 0);
  const std::string first = dom.substr(summary, dom.find("<h2", summary + 1) - summary);
  CHECK(first.find("State determines action (Theorem 1): the verdict is ") != std::string::npos);
  CHECK(first.find("Hopper: ") != std::string::npos);
  CHECK(dom.find(">" + long_label + " (n=3)</text>") != std::string::npos);

  // no text of any plot is cut: measured by Chromium's layout, every <text> lies inside its
  // <svg> viewport (a test page with a script; the report itself has none)
  const fs::path page = dir / "measure.html";
  {
    std::ofstream out(page);
    out << "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"></head><body>\n"
        << svgs_inline
        << "<script>\n"
           "const cut = [];\n"
           "const texts = document.querySelectorAll('svg text');\n"
           "for (const t of texts) {\n"
           "  const r = t.getBoundingClientRect(), v = t.ownerSVGElement.getBoundingClientRect();\n"
           "  if (r.width === 0) continue;\n"
           "  if (r.left < v.left - 0.5 || r.right > v.right + 0.5 || r.top < v.top - 0.5 ||\n"
           "      r.bottom > v.bottom + 0.5) cut.push(t.textContent);\n"
           "}\n"
           "const pre = document.createElement('pre');\n"
           "pre.id = 'measured';\n"
           "pre.textContent = 'texts=' + texts.length + ' cut=' + cut.length + ' [' + "
           "cut.join(' | ') + ']';\n"
           "document.body.appendChild(pre);\n"
           "</script>\n</body></html>\n";
  }
  const int measure_rc =
      Shell(chromium + flags + " --dump-dom file://" + page.string() + " > " +
            (dir / "measure.out").string() + " 2> " + (dir / "measure.err").string());
  CHECK(measure_rc == 0);
  const std::string measured = ReadAll(dir / "measure.out");
  const size_t at = measured.find("<pre id=\"measured\">");
  REQUIRE(at != std::string::npos);
  const std::string result = measured.substr(at, measured.find("</pre>", at) - at);
  INFO(result);
  CHECK(result.find(" cut=0 ") != std::string::npos);
  CHECK(std::stoi(result.substr(result.find("texts=") + 6)) > 100);
  for (const std::string log : {"shot.err", "dom.err"}) {
    const std::string err = ReadAll(dir / log);
    INFO(err);
    CHECK(err.find("Uncaught") == std::string::npos);
    CHECK(err.find("ERROR:CONSOLE") == std::string::npos);
  }
}

}  // namespace
}  // namespace qwr::reports
