// Rows are configurations (reports/configuration.h), the paper's whole Table 1 with its
// verdicts (reports/paper_table.h) and the summary placed first, through BuildReport.
#include "reports/paper_table.h"

#include <catch2/catch.hpp>
#include <filesystem>
#include <string>
#include <vector>

#include "reports/builder.h"
#include "reports/configuration.h"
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

ReportRun Mujoco(const std::string& env, const std::string& algo, const std::string& label,
                 uint64_t seed, double final, const std::string& settings = "hidden=256\n") {
  ReportRun r;
  r.run_id = env + "-" + label + "-" + settings + std::to_string(seed);
  r.algo = algo;
  r.label = label;
  r.preset = "paper";
  r.env = env;
  r.suite = "mujoco";
  r.seed = seed;
  r.status = "done";
  r.settings = settings;
  r.provenance = {{"code_version", "abc123"}, {"results_version", "3"}};
  r.results_version = "3";
  r.wall_seconds = 30.0;
  r.cpu_seconds = 3600.0;
  r.budget = 100000;
  r.evals = {{0, 0.0, 0.0, 0.0}, {100000, final, 1.0, 30.0}};
  return r;
}

ReportOptions TableReportOptions() {
  ReportOptions o;
  o.aggregate_reps = 200;
  o.profile_reps = 100;
  o.comparison_reps = 100;
  return o;
}

TEST_CASE("Three configurations under one label are three rows, never three seeds") {
  // issue 23: seed 0 of the default, --set clip_actions=true and --set hidden=32, all
  // --preset quick, no --label, into one database
  ReportData d;
  const std::string base = "clip_actions=false\nhidden=64\nlr=0.0003\n";
  const std::vector<std::string> settings = {base, "clip_actions=true\nhidden=64\nlr=0.0003\n",
                                             "clip_actions=false\nhidden=32\nlr=0.0003\n"};
  const std::vector<double> finals = {80.0, 250.0, 160.0};
  for (size_t i = 0; i < 3; ++i) {
    ReportRun r = Mujoco("Hopper", "qwr", "", 0, finals[i], settings[i]);
    r.preset = "quick";
    d.runs.push_back(r);
  }
  // the configuration key is the run id without the seed
  ReportRun seed1 = d.runs[0];
  seed1.seed = 1;
  CHECK(ConfigurationKey(seed1) == ConfigurationKey(d.runs[0]));
  CHECK(ConfigurationKey(d.runs[1]) != ConfigurationKey(d.runs[0]));
  CHECK(ConfigurationId(d.runs[0]).size() == 8);

  const fs::path dir = TempDir("pooled_configurations");
  BuildReport(d, TableReportOptions(), dir.string());
  const auto rows = ReadCsv(dir / "final_scores.csv");
  REQUIRE(rows.size() == 3);
  for (const auto& row : rows) CHECK(row.at("n") == "1");
  CHECK(D(FindRow(rows, {{"label", "qwr {clip_actions=true}"}}), "mean") == 250.0);
  CHECK(D(FindRow(rows, {{"label", "qwr {hidden=32}"}}), "mean") == 160.0);
  CHECK(D(FindRow(rows, {{"label", "qwr {clip_actions=false, hidden=64}"}}), "mean") == 80.0);
  // each row names its configuration
  CHECK(FindRow(rows, {{"label", "qwr {hidden=32}"}}).at("config") == ConfigurationId(d.runs[2]));
  const std::string md = ReadAll(dir / "report.md");
  CHECK(md.find("The label qwr on Hopper holds 3 configurations") != std::string::npos);
  CHECK(md.find("never pooled as seeds") != std::string::npos);
}

TEST_CASE("A label with two configurations: the paper table uses the sweep's") {
  std::vector<ReportRun> runs;
  for (uint64_t s = 0; s < 3; ++s) {
    ReportRun in_sweep = Mujoco("Hopper", "qwr", "QWR-LSE", s, 1700.0 + s);
    in_sweep.sweep = "paper-mujoco";
    runs.push_back(in_sweep);
  }
  for (uint64_t s = 0; s < 4; ++s)
    runs.push_back(Mujoco("Hopper", "qwr", "QWR-LSE", s, 5.0, "x=1\n"));
  const std::vector<ConfigurationSplit> splits = SplitConfigurations(runs);
  REQUIRE(splits.size() == 1);
  CHECK(splits[0].preferred == "QWR-LSE {hidden=256}");  // 3 sweep runs beat 4 others
  std::vector<const ReportRun*> ptrs;
  for (const ReportRun& r : runs) ptrs.push_back(&r);
  const PaperTable t =
      ComputePaperTable(ptrs, LoadReference(DefaultReferencePath()), splits, PaperTableOptions{});
  for (const PaperCell& c : t.cells) {
    if (c.env == "Hopper" && c.paper_algorithm == "QWR-LSE") {
      CHECK(c.label == "QWR-LSE {hidden=256}");
      CHECK(c.ours.n == 3);
      CHECK(c.ours.mean == Approx(1701.0));
    }
  }
}

// Hopper: QWR-LSE at 0 ± 50 (5 seeds), SAC standing still for the alive bonus (5 seeds), AWR
// (matched) with 3 seeds done and one failed (14 core-hours in all), everything else absent
ReportData PaperData() {
  ReportData d;
  const std::vector<double> lse = {-60.0, -40.0, 0.0, 40.0, 60.0};
  for (uint64_t s = 0; s < 5; ++s) {
    ReportRun r = Mujoco("Hopper", "qwr", "QWR-LSE", s, lse[s]);
    r.iteration_stats = {{100, 100000, "eval/mean_length", 80.0}};
    r.episodes = {{95000, 30.0}, {99000, 50.0}, {80000, 1000.0}};  // the last two count
    d.runs.push_back(r);
    ReportRun sac = Mujoco("Hopper", "sac", "SAC", s, 1010.0 + s);
    sac.iteration_stats = {{100, 100000, "eval/mean_length", 1000.0}};
    d.runs.push_back(sac);
  }
  for (uint64_t s = 0; s < 3; ++s) d.runs.push_back(Mujoco("Hopper", "awr", "AWR", s, 20.0 + s));
  ReportRun failed = Mujoco("Hopper", "awr", "AWR", 3, 0.0);
  failed.status = "failed";
  d.runs.push_back(failed);
  return d;
}

TEST_CASE("The paper's whole table: verdicts where there are runs, pending elsewhere") {
  const fs::path dir = TempDir("paper_table");
  BuildReport(PaperData(), TableReportOptions(), dir.string());
  const std::string header = ReadAll(dir / "paper_table.csv").substr(0, 200);
  CHECK(header.rfind("env,label,config,n,mean,std,median,ci_lo,ci_hi,train_mean,ep_len,"
                     "paper_mean,paper_std,paper_n,diff,diff_lo,diff_hi,welch_p,holm_p,verdict,",
                     0) == 0);
  const auto rows = ReadCsv(dir / "paper_table.csv");
  CHECK(rows.size() == 4 * 8);  // 4 envs × 8 labels (the paper's AWR beside three AWR labels)
  const auto lse = FindRow(rows, {{"env", "Hopper"}, {"label", "QWR-LSE"}});
  CHECK(lse.at("n") == "5");
  CHECK(D(lse, "mean") == 0.0);
  CHECK(D(lse, "paper_mean") == 1758.0);
  CHECK(D(lse, "paper_std") == 735.0);
  CHECK(lse.at("paper_n") == "5");
  CHECK(D(lse, "diff") == -1758.0);
  CHECK(D(lse, "ep_len") == 80.0);
  CHECK(D(lse, "train_mean") == 40.0);
  // 3 judged cells (QWR-LSE, AWR, SAC): Holm multiplies the smallest p by at most 3
  CHECK(D(lse, "holm_p") == Approx(3 * D(lse, "welch_p")));
  CHECK(lse.at("verdict") == "lower");
  CHECK(lse.at("alive_bonus_only") == "no");
  const auto sac = FindRow(rows, {{"env", "Hopper"}, {"label", "SAC"}});
  CHECK(sac.at("alive_bonus_only") == "yes");  // 1012 - 1 × 1000 < 10 % of 1012
  const auto awr = FindRow(rows, {{"env", "Hopper"}, {"label", "AWR"}});
  CHECK(awr.at("n") == "3");
  CHECK(awr.at("runs_total") == "4");
  CHECK(awr.at("ep_len") == "");         // not stored
  CHECK(D(awr, "paper_mean") == 110.0);  // the paper's AWR beside our AWR label
  const auto trax = FindRow(rows, {{"env", "Hopper"}, {"label", "AWR-trax"}});
  CHECK(trax.at("verdict") == "pending (0 of 5 seeds)");
  CHECK(D(trax, "paper_mean") == 110.0);
  CHECK(FindRow(rows, {{"env", "Humanoid"}, {"label", "PPO"}}).at("verdict") ==
        "pending (0 of 5 seeds)");
  const std::string md = ReadAll(dir / "report.md");
  CHECK(md.find("not stored") != std::string::npos);
  CHECK(md.find("alive bonus only") != std::string::npos);
  // the curve says so too
  CHECK(ReadAll(dir / "curve_Hopper_steps.svg").find("SAC (n=5), alive bonus only") !=
        std::string::npos);
  // runs of 30 s: no wall-clock plot
  CHECK_FALSE(fs::exists(dir / "curve_Hopper_wall.svg"));
  // the claim from our runs: 5 QWR-LSE runs against 3 AWR runs
  const auto claims = ReadCsv(dir / "paper_claims.csv");
  const auto claim = FindRow(claims, {{"env", "Hopper"}, {"awr_label", "AWR"}});
  CHECK(claim.at("n_qwr") == "5");
  CHECK(claim.at("n_awr") == "3");
  // P(QWR > AWR) = 6 / 15 (QWR 40 and 60 beat all three AWR runs)
  CHECK(D(claim, "p_improve") == Approx(6.0 / 15.0));
  CHECK(claim.at("verdict") == "does not hold");
}

TEST_CASE("The summary is the first section and says the state-determines-action verdict") {
  ReportData d = PaperData();
  auto chain = [](const std::string& env, const std::string& label, const std::string& algo,
                  uint64_t seed, double final, double agreement) {
    ReportRun r = Mujoco(env, algo, label, seed, final, "memorizing");
    r.suite = "toy";
    r.budget = 20000;
    r.evals = {{10000, 0.0, 0, 1}, {20000, final, 0, 2}};
    if (agreement >= 0) r.iteration_stats = {{2, 20000, "buffer_action_agreement", agreement}};
    return r;
  };
  for (uint64_t s = 0; s < 3; ++s) {
    d.runs.push_back(chain("ChainContinuous", "AWR-memorizing", "awr", s, 0.0, 1.0));
    d.runs.push_back(chain("ChainContinuous", "QWR-LSE", "qwr", s, 1.0, -1));
    d.runs.push_back(chain("ChainContinuous", "Behaviour", "random", s, 0.0, -1));
    d.runs.push_back(chain("ChainGrid", "AWR-memorizing", "awr", s, 1.0, 0.7));
    d.runs.push_back(chain("ChainGrid", "QWR-LSE", "qwr", s, 1.0, -1));
    d.runs.push_back(chain("ChainGrid", "Behaviour", "random", s, 0.3, -1));
  }
  d.uniform_returns = test_util::ChainUniformReturns();
  const fs::path dir = TempDir("summary_first");
  BuildReport(d, TableReportOptions(), dir.string());
  const std::string md = ReadAll(dir / "report.md");
  CHECK(md.find("## ") == md.find("## Summary"));
  const size_t summary = md.find("## Summary"), next = md.find("\n## ", summary + 1);
  const std::string first = md.substr(summary, next - summary);
  CHECK(first.find("Hopper: 1 lower, 2 inconclusive, 5 pending; cells done 2 of 8; 14 "
                   "core-hours.") != std::string::npos);
  CHECK(first.find("State determines action (Theorem 1): the verdict is shows.") !=
        std::string::npos);
  CHECK(first.find("ChainContinuous (premise): AWR stays at the behaviour policy") !=
        std::string::npos);
  CHECK(first.find("ChainGrid (control): AWR improves") != std::string::npos);
}

}  // namespace
}  // namespace qwr::reports
