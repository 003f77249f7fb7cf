// `qwr verify`: a stored run retrained in memory compares equal, and any change to what the
// database holds (an evaluation, a statistic, a training episode, the parameter hash) is found
// and named; runs of another results version or backend are refused before anything is
// compared.
#include "harness/verify.h"

#include <sqlite3.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "algorithms/registry.h"
#include "core/error.h"
#include "core/rng.h"
#include "db/store.h"
#include "envs/registry.h"
#include "harness/experiment.h"
#include "harness/run.h"
#include "tests/temp_dir.h"

namespace qwr::harness {
namespace {

namespace fs = std::filesystem;

using qwr::testing::TempDir;

void Sql(const std::string& db, const std::string& sql) {
  sqlite3* raw = nullptr;
  REQUIRE(sqlite3_open(db.c_str(), &raw) == SQLITE_OK);
  char* error = nullptr;
  const int rc = sqlite3_exec(raw, sql.c_str(), nullptr, nullptr, &error);
  const std::string message = error ? error : "";
  sqlite3_free(error);
  sqlite3_close(raw);
  INFO(sql << ": " << message);
  REQUIRE(rc == SQLITE_OK);
}

// three iterations of a small QWR on ChainGrid (500 env steps each)
RunOptions SmallRun(const std::string& db) {
  RunOptions o;
  o.algo = "qwr";
  o.env = "ChainGrid";
  o.preset = "quick";
  o.overrides = {{"n_critic_steps", "30"}, {"n_actor_steps", "30"}};
  o.seed = 5;
  o.db_path = db;
  o.budget_steps = 1500;
  o.eval_episodes = 2;
  o.quiet = true;
  return o;
}

VerifyResult Verify(const std::string& db, const std::string& run,
                    std::optional<int64_t> iterations = std::nullopt) {
  VerifyOptions o;
  o.db_path = db;
  o.run = run;
  o.iterations = iterations;
  o.quiet = true;
  return VerifyRun(o);
}

TEST_CASE("verify retrains a stored run and finds every kind of changed row", "[verify]") {
  TempDir dir;
  const std::string db = dir / "runs.sqlite";
  const RunOptions run = SmallRun(db);
  REQUIRE(TrainRun(run) == 0);
  const std::string id = ResolveRun(run).run_id;

  const VerifyResult all = Verify(db, id);
  INFO(DescribeVerify(all));
  REQUIRE(all.ok());
  CHECK(all.iterations_checked == 3);
  CHECK(all.iterations_stored == 3);
  CHECK(all.evaluations == 3);
  CHECK(all.parameter_hashes == 3);
  CHECK(all.statistics > 3 * 5);
  CHECK(all.episodes > 0);
  // a unique prefix names the run; --iterations stops early
  const VerifyResult one = Verify(db, id.substr(0, 5), 1);
  CHECK(one.ok());
  CHECK(one.iterations_checked == 1);
  CHECK(one.run_id == id);
  // timings are not results
  Sql(db, "UPDATE iteration_stats SET value = value + 1 WHERE key LIKE 'time/%'");
  CHECK(Verify(db, id).ok());

  SECTION("an evaluation return") {
    Sql(db,
        "UPDATE evals SET mean_return = mean_return * (1 + 1e-15) + 1e-300 WHERE iteration = 2");
    const VerifyResult r = Verify(db, id);
    CHECK_FALSE(r.ok());
    CHECK_THAT(r.difference, Catch::StartsWith("iteration 2: evaluation mean return stored"));
    // the first iteration alone is still equal
    CHECK(Verify(db, id, 1).ok());
  }
  SECTION("a training statistic") {
    Sql(db,
        "UPDATE iteration_stats SET value = value + 1e-9 WHERE key = 'critic_loss' AND "
        "iteration = 3");
    const VerifyResult r = Verify(db, id);
    CHECK_FALSE(r.ok());
    CHECK_THAT(r.difference, Catch::StartsWith("iteration 3: statistic critic_loss stored"));
  }
  SECTION("the parameter hash") {
    Sql(db, std::string("UPDATE iteration_stats SET value = value + 1 WHERE key = '") +
                kParameterHashStat + "' AND iteration = 1");
    CHECK_THAT(Verify(db, id).difference,
               Catch::StartsWith(std::string("iteration 1: statistic ") + kParameterHashStat));
  }
  SECTION("a training episode") {
    Sql(db, "UPDATE episodes SET length = length + 1 WHERE episode = 0");
    CHECK_THAT(Verify(db, id).difference, Catch::Contains("training episode 0 stored"));
  }
  SECTION("another results version is refused, naming it") {
    // as older code stored it: one number for every component
    Sql(db,
        "UPDATE runs SET provenance = replace(provenance, 'results_version=core:3,', "
        "'results_version=2\nold=')");
    CHECK_THROWS_WITH(Verify(db, id), Catch::Contains("was computed under results versions "
                                                      "core:2,qwr:2,"));
  }
  SECTION("another version of one component is refused, naming the component") {
    Sql(db,
        "UPDATE runs SET provenance = replace(provenance, ',qwr:3,', "
        "',qwr:2,')");
    CHECK_THROWS_WITH(Verify(db, id), Catch::Contains("qwr 2 (this binary computes 3)"));
  }
  SECTION("the single results version of older code stands for every component") {
    Sql(db,
        "UPDATE runs SET provenance = replace(provenance, 'results_version=core:3,', "
        "'results_version=3\nold=')");
    CHECK(Verify(db, id).difference.empty());
  }
  SECTION("another backend is refused") {
    Sql(db,
        "UPDATE runs SET provenance = replace(provenance, 'gemm_backend=', "
        "'gemm_backend=other ')");
    CHECK_THROWS_WITH(Verify(db, id), Catch::Contains("was computed with GEMM backend 'other "));
  }
  SECTION("an unknown or ambiguous run id") {
    CHECK_THROWS_AS(Verify(db, "zzzz"), core::UsageError);
    CHECK_THROWS_WITH(Verify(db, ""), Catch::Contains("a run id"));
  }
}

TEST_CASE("the evaluation's mean episode length is stored with every iteration", "[verify]") {
  TempDir dir;
  const std::string db = dir / "runs.sqlite";
  const RunOptions run = SmallRun(db);
  REQUIRE(TrainRun(run) == 0);
  const ResolvedRun r = ResolveRun(run);
  std::vector<double> stored;
  {
    db::Store store = db::Store::Open(db);
    for (const db::StatRecord& s : store.IterationStats(r.run_id)) {
      if (s.key == "eval/mean_length") stored.push_back(s.value);
    }
  }
  REQUIRE(stored.size() == 3);
  // recomputed apart from the loop: after each iteration, the deterministic policy on a fresh
  // env from the same per-episode seeds ("eval/<e>" of the run seed), steps counted by hand
  const algorithms::AlgoConfig config{r.algo, r.preset, r.env, r.suite, r.settings, 0};
  auto experiment = BuildExperiment(config, r.seed, r.budget_steps, run.eval_episodes);
  auto env = envs::MakeEnv(r.env);
  std::vector<double> action(env->spec().action.size());
  std::vector<float> dist(experiment->agent().dist_param_size());
  for (int i = 0; i < 3; ++i) {
    experiment->RunIteration();
    int64_t steps = 0;
    for (int e = 0; e < run.eval_episodes; ++e) {
      const uint64_t seed = core::Rng::Derive(r.seed, "eval/" + std::to_string(e)).NextU64();
      std::span<const double> obs = env->Reset(seed);
      while (true) {
        experiment->agent().Act(obs, algorithms::ActMode::kDeterministic, action, dist);
        const envs::StepResult step = env->Step(action);
        ++steps;
        obs = step.obs;
        if (step.terminated || step.truncated) break;
      }
    }
    INFO("iteration " << i + 1);
    CHECK(stored[static_cast<size_t>(i)] ==
          static_cast<double>(steps) / static_cast<double>(run.eval_episodes));
  }
}

}  // namespace
}  // namespace qwr::harness
