// The demo's state-determines-action cells, end to end: the chain cells of sweeps/quick.toml
// (planned by the sweep code, trained by `qwr run`'s TrainRun into a fresh database, loaded by
// the report's loader) must give the verdict `shows` on ChainContinuous and on the control
// ChainGrid, under the rule of reports/degenerate_section.h.
#include <catch2/catch.hpp>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "db/store.h"
#include "envs/toy/chain.h"
#include "harness/run.h"
#include "reports/degenerate_section.h"
#include "reports/load.h"
#include "sweeps/plan.h"
#include "sweeps/spec.h"
#include "tests/temp_dir.h"

namespace qwr::testing {
namespace {

namespace fs = std::filesystem;

TEST_CASE("The demo sweep's chain cells show the state-determines-action case") {
  const sweeps::Spec spec = sweeps::ParseSpecFile(QWR_SOURCE_DIR "/sweeps/quick.toml");
  const sweeps::Plan plan = sweeps::MakePlan(
      spec, [](const std::string& algo, const std::string& preset, const core::Overrides& o,
               const core::Overrides& eo, const std::string& env, uint64_t seed) {
        const harness::ResolvedRun r =
            harness::ResolveRun(harness::CellRunOptions(algo, preset, o, eo, env, seed));
        return sweeps::ResolvedCell{r.settings, r.run_id};
      });
  const qwr::testing::TempDir dir("degenerate_demo");
  const std::string db = dir / "results.sqlite";
  int cells = 0;
  for (const sweeps::Cell& c : plan.cells) {
    if (c.env.rfind("Chain", 0) != 0) continue;
    harness::RunOptions o =
        harness::CellRunOptions(c.algo, c.preset, c.overrides, c.env_overrides, c.env, c.seed);
    o.db_path = db;
    o.budget_steps = c.budget_steps;
    o.label = c.label;
    o.sweep = plan.name;
    o.quiet = true;
    INFO(c.label << " " << c.env << " seed " << c.seed);
    REQUIRE(harness::TrainRun(o) == 0);
    ++cells;
  }
  // memorizing AWR, QWR and the behaviour policy on both chains, at least 3 seeds each
  CHECK(cells >= 3 * 2 * reports::kMinSeeds);

  db::Store store = db::Store::Open(db);
  const reports::ReportData data = reports::LoadReportData(store, plan.name);
  std::vector<const reports::ReportRun*> chain;
  for (const reports::ReportRun& r : data.runs) {
    if (r.status == "done" && r.env.rfind("Chain", 0) == 0) chain.push_back(&r);
  }
  // the chains' exact uniform returns, as `qwr report` passes them
  reports::DegenerateOptions options;
  options.uniform_returns = {{"ChainContinuous", envs::ChainContinuous::UniformReturn()},
                             {"ChainGrid", envs::ChainGrid::UniformReturn()}};
  const auto verdicts = reports::ComputeDegenerateVerdicts(chain, options);
  REQUIRE(verdicts.size() == 2);
  for (const reports::ChainVerdict& v : verdicts) {
    std::string reasons;
    for (const std::string& r : v.reasons) reasons += r + "\n";
    INFO(v.env << ": " << reasons);
    CHECK(v.verdict == reports::Verdict::kShows);
    CHECK(v.n_seeds >= reports::kMinSeeds);
  }
}

}  // namespace
}  // namespace qwr::testing
