// The state-determines-action verdict as data (reports/degenerate_section.h): each condition of
// the rule on small hand-made run sets, the rendering's CSV and text, and the plot range that
// covers every band (the Theorem 2 check: tests/algorithms/qwr/theorem2_test.cc).
#include "reports/degenerate_section.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "envs/toy/chain.h"
#include "reports/builder.h"
#include "reports/svg.h"
#include "tests/reports/test_util.h"

namespace qwr::reports {
namespace {

ReportRun ChainRun(const std::string& env, const std::string& label, const std::string& algo,
                   uint64_t seed, double final, double agreement = -1,
                   const std::string& settings = "memorizing") {
  ReportRun r;
  r.run_id = env + "/" + label + "/" + std::to_string(seed);
  r.algo = algo;
  r.label = label;
  r.env = env;
  r.suite = "toy";
  r.seed = seed;
  r.status = "done";
  r.settings = settings;
  r.budget = 20000;
  r.evals = {{10000, 0.0, 0, 1}, {20000, final, 0, 2}};
  if (agreement >= 0) {
    r.iteration_stats = {{1, 10000, "buffer_action_agreement", 0.5},
                         {2, 20000, "buffer_action_agreement", agreement}};
  }
  return r;
}

// the memorizing AWR, QWR and the behaviour policy on both chains, 3 seeds each
struct Chains {
  std::vector<ReportRun> runs;
  double premise_awr = 0.0, control_awr = 1.0, agreement = 1.0;
  int seeds = 3;
  std::string control_settings = "memorizing";

  std::vector<const ReportRun*> Make() {
    runs.clear();
    for (int s = 0; s < seeds; ++s) {
      const uint64_t seed = static_cast<uint64_t>(s);
      runs.push_back(
          ChainRun("ChainContinuous", "AWR-memorizing", "awr", seed, premise_awr, agreement));
      runs.push_back(ChainRun("ChainContinuous", "QWR-LSE", "qwr", seed, 1.0));
      runs.push_back(ChainRun("ChainContinuous", "Behaviour", "random", seed, 0.0));
      runs.push_back(
          ChainRun("ChainGrid", "AWR-memorizing", "awr", seed, control_awr, 0.7, control_settings));
      runs.push_back(ChainRun("ChainGrid", "QWR-LSE", "qwr", seed, 1.0));
      runs.push_back(ChainRun("ChainGrid", "Behaviour", "random", seed, 0.3));
    }
    std::vector<const ReportRun*> out;
    for (const ReportRun& r : runs) out.push_back(&r);
    return out;
  }
};

DegenerateOptions FastDegenerate() {
  DegenerateOptions o;
  o.reps = 500;
  o.uniform_returns = test_util::ChainUniformReturns();
  return o;
}

TEST_CASE("The verdict shows the case when AWR clones, stays flat, QWR improves, the control too") {
  Chains c;
  const auto v = ComputeDegenerateVerdicts(c.Make(), FastDegenerate());
  REQUIRE(v.size() == 2);
  CHECK(v[0].env == "ChainContinuous");
  CHECK_FALSE(v[0].control);
  CHECK(v[0].verdict == Verdict::kShows);
  CHECK(v[0].uniform_return == envs::ChainContinuous::UniformReturn());
  CHECK(v[0].agreement == 1.0);
  CHECK(v[0].awr.mean == 0.0);
  CHECK(v[0].qwr.mean == 1.0);
  CHECK(v[0].n_seeds == 3);
  CHECK(v[1].env == "ChainGrid");
  CHECK(v[1].control);
  CHECK(v[1].verdict == Verdict::kShows);
  CHECK(v[1].behaviour.mean == Approx(0.3));
  CHECK(v[1].uniform_return == envs::ChainGrid::UniformReturn());
}

TEST_CASE("The verdict does not show the case when any one condition fails") {
  SECTION("AWR improves where every state has one action") {
    Chains c;
    // U + 0.1 (1 - U) is about 0.115 on ChainContinuous
    c.premise_awr = 0.2;
    const auto v = ComputeDegenerateVerdicts(c.Make(), FastDegenerate());
    CHECK(v[0].verdict == Verdict::kDoesNotShow);
    CHECK(v[1].verdict == Verdict::kShows);
  }
  SECTION("AWR does not clone the buffer") {
    Chains c;
    c.agreement = kCloneAgreement - 0.01;
    CHECK(ComputeDegenerateVerdicts(c.Make(), FastDegenerate())[0].verdict ==
          Verdict::kDoesNotShow);
  }
  SECTION("the control does not control: the same AWR stays flat where states repeat") {
    Chains c;
    c.control_awr = 0.3;
    const auto v = ComputeDegenerateVerdicts(c.Make(), FastDegenerate());
    CHECK(v[0].verdict == Verdict::kDoesNotShow);
    CHECK(v[1].verdict == Verdict::kDoesNotShow);
  }
}

TEST_CASE("The verdict is insufficient with too few seeds or other AWR settings on the control") {
  SECTION("two seeds") {
    Chains c;
    c.seeds = kMinSeeds - 1;
    const auto v = ComputeDegenerateVerdicts(c.Make(), FastDegenerate());
    CHECK(v[0].verdict == Verdict::kInsufficient);
    CHECK(v[1].verdict == Verdict::kInsufficient);
  }
  SECTION("the control's AWR is another AWR") {
    Chains c;
    c.control_settings = "smooth";
    const auto v = ComputeDegenerateVerdicts(c.Make(), FastDegenerate());
    CHECK(v[0].verdict == Verdict::kInsufficient);
    CHECK(v[1].verdict == Verdict::kShows);
  }
  SECTION("no QWR runs") {
    Chains c;
    std::vector<const ReportRun*> runs;
    for (const ReportRun* r : c.Make()) {
      if (r->algo != "qwr") runs.push_back(r);
    }
    CHECK(ComputeDegenerateVerdicts(runs, FastDegenerate())[0].verdict == Verdict::kInsufficient);
  }
}

TEST_CASE("The rendering writes one CSV row per chain and states the verdict in the text") {
  Chains c;
  const auto runs = c.Make();
  const DegenerateRendering r =
      RenderDegenerate(ComputeDegenerateVerdicts(runs, FastDegenerate()), runs, FastDegenerate());
  CHECK(r.verdict_csv.rfind("env,verdict,agreement,awr_return,behaviour_return,qwr_return,n_seeds,",
                            0) == 0);
  CHECK(r.verdict_csv.find("\nChainContinuous,shows,1,0,0,1,3,") != std::string::npos);
  CHECK(r.verdict_csv.find("\nChainGrid,shows,0.7,1,0.3,1,3,") != std::string::npos);
  REQUIRE(r.paragraphs.size() == 3);
  CHECK(r.paragraphs[1].rfind("ChainContinuous (every state has one action): shows.", 0) == 0);
  CHECK(r.figures.size() == 2);

  // the report folder holds the same verdict
  ReportData data;
  for (const ReportRun& run : c.runs) data.runs.push_back(run);
  data.uniform_returns = test_util::ChainUniformReturns();
  data.theorem2 = test_util::SomeTheorem2();
  ReportOptions o;
  o.comparison_reps = 500;
  o.aggregate_reps = 500;
  o.profile_reps = 100;
  const auto dir = test_util::TempDir("verdict");
  BuildReport(data, o, dir.string());
  const auto rows = test_util::ReadCsv(dir / "degenerate_verdict.csv");
  CHECK(test_util::FindRow(rows, {{"env", "ChainContinuous"}}).at("verdict") == "shows");
  const std::string md = test_util::ReadAll(dir / "report.md");
  CHECK(md.find("ChainContinuous (every state has one action): shows.") != std::string::npos);
}

TEST_CASE("A plot's y range covers a band where the mean is missing") {
  PlotSpec spec;
  spec.title = "band";
  const double nan = std::numeric_limits<double>::quiet_NaN();
  spec.series.push_back({"s", {0, 1, 2}, {1, nan, 1}, {0, 0, 0}, {1, 1000, 1}, {}});
  const std::string svg = LinePlotSvg(spec);
  CHECK(svg.find(">1000<") != std::string::npos);
}

}  // namespace
}  // namespace qwr::reports
