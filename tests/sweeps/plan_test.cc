#include "sweeps/plan.h"

#include <catch2/catch.hpp>

#include "core/error.h"
#include "test_util.h"

namespace qwr::sweeps {
namespace {

using testing::FakeResolve;

const char* kGridSweep =
    "name = \"g\"\n"
    "envs = [\"A\", \"B\"]\n"
    "seeds = [3, 5]\n"
    "budget = 100\n"
    "[[entry]]\n"
    "label = \"plain\"\n"
    "algo = \"awr\"\n"
    "[[entry]]\n"
    "label = \"G\"\n"
    "algo = \"qwr\"\n"
    "preset = \"quick\"\n"
    "[entry.overrides]\n"
    "aggregate = \"lse\"\n"
    "[entry.grid]\n"
    "n = [1, 2]\n"
    "m = [\"x\", \"y\", \"z\"]\n";

TEST_CASE("A grid expands to the cartesian product in entries x grid x envs x seeds order") {
  const Plan plan = MakePlan(ParseSpec(kGridSweep, "g.toml"), FakeResolve);
  // 1 plain point + 2 x 3 grid points, each on 2 envs x 2 seeds
  REQUIRE(plan.cells.size() == (1 + 2 * 3) * 2 * 2);
  CHECK(plan.name == "g");
  for (size_t i = 0; i < plan.cells.size(); ++i) CHECK(plan.cells[i].index == static_cast<int>(i));

  // the plain entry first: envs outer, seeds inner
  CHECK(plan.cells[0].label == "plain");
  CHECK(plan.cells[0].env == "A");
  CHECK(plan.cells[0].seed == 3);
  CHECK(plan.cells[1].seed == 5);
  CHECK(plan.cells[2].env == "B");
  CHECK(plan.cells[3].budget_steps == 100);

  // grid axes in key order (m before n), the first one slowest
  const std::vector<std::string> expected_labels = {"G m=x n=1", "G m=x n=2", "G m=y n=1",
                                                    "G m=y n=2", "G m=z n=1", "G m=z n=2"};
  for (size_t p = 0; p < expected_labels.size(); ++p) {
    for (size_t k = 0; k < 4; ++k) {
      const Cell& c = plan.cells[4 + 4 * p + k];
      CHECK(c.label == expected_labels[p]);
      CHECK(c.algo == "qwr");
      CHECK(c.preset == "quick");
      CHECK(c.env == (k < 2 ? "A" : "B"));
      CHECK(c.seed == (k % 2 == 0 ? 3u : 5u));
    }
  }
  const core::Overrides last = {{"aggregate", "lse"}, {"m", "z"}, {"n", "2"}};
  CHECK(plan.cells.back().overrides == last);
}

TEST_CASE("Run ids are core::RunId of the resolved settings, pinned by an independent value") {
  const Plan plan = MakePlan(ParseSpec("name = \"r\"\nenvs = [\"Hopper\"]\nseeds = 2\n"
                                       "budget = 10\n[[entry]]\nlabel = \"Q\"\nalgo = \"qwr\"\n"
                                       "preset = \"quick\"\n[entry.overrides]\n"
                                       "aggregate = \"lse\"\ntemperature = 0.5\n",
                                       "r.toml"),
                             FakeResolve);
  REQUIRE(plan.cells.size() == 2);
  // FNV-1a 64 over (length, bytes) of algo, settings and env, then the seed, splitmix64
  // finalizer; computed by a separate Python implementation of core/hash.cc
  CHECK(plan.cells[1].settings == "preset=quick\naggregate=lse\ntemperature=0.5\n");
  CHECK(plan.cells[1].run_id == "7555e61383ecff60");
  CHECK(plan.cells[0].run_id != plan.cells[1].run_id);
}

TEST_CASE("Expanding the same sweep twice gives the same cells and run ids") {
  const Plan a = MakePlan(ParseSpec(kGridSweep, "g.toml"), FakeResolve);
  const Plan b = MakePlan(ParseSpec(kGridSweep, "g.toml"), FakeResolve);
  REQUIRE(a.cells.size() == b.cells.size());
  for (size_t i = 0; i < a.cells.size(); ++i) {
    CHECK(a.cells[i].run_id == b.cells[i].run_id);
    CHECK(a.cells[i].label == b.cells[i].label);
  }
}

TEST_CASE("Two cells that resolve to the same run are an error naming both") {
  // the resolver ignores presets, so both entries are the same run
  const Resolver ignore_preset = [](const std::string& algo, const std::string&,
                                    const core::Overrides& o, const core::Overrides& eo,
                                    const std::string& env, uint64_t seed) {
    return FakeResolve(algo, "", o, eo, env, seed);
  };
  const Spec spec = ParseSpec(
      "name = \"d\"\nenvs = [\"A\"]\nseeds = 1\nbudget = 1\n"
      "[[entry]]\nlabel = \"one\"\nalgo = \"a\"\npreset = \"p\"\n"
      "[[entry]]\nlabel = \"two\"\nalgo = \"a\"\npreset = \"q\"\n",
      "d.toml");
  CHECK_THROWS_WITH(MakePlan(spec, ignore_preset),
                    Catch::StartsWith("d.toml:9:1: 'two' on A seed 0 resolves to the same run") &&
                        Catch::Contains("'one' on A seed 0"));
}

TEST_CASE("A resolver error is reported at the entry that caused it") {
  const Resolver picky = [](const std::string& algo, const std::string& preset,
                            const core::Overrides& o, const core::Overrides& eo,
                            const std::string& env, uint64_t seed) {
    if (algo == "nope") throw core::UsageError("unknown algorithm 'nope'");
    return FakeResolve(algo, preset, o, eo, env, seed);
  };
  const Spec spec = ParseSpec(
      "name = \"e\"\nenvs = [\"A\"]\nseeds = 1\nbudget = 1\n"
      "[[entry]]\nlabel = \"ok\"\nalgo = \"a\"\n"
      "[[entry]]\nlabel = \"bad\"\nalgo = \"nope\"\n",
      "e.toml");
  CHECK_THROWS_AS(MakePlan(spec, picky), core::UsageError);
  CHECK_THROWS_WITH(MakePlan(spec, picky),
                    "e.toml:8:1: entry 'bad' on A: unknown algorithm 'nope'");
}

TEST_CASE("An entry's env_overrides reach each of its cells and their run ids") {
  const Spec spec = ParseSpec(
      "name = \"e\"\nenvs = [\"A\", \"B\"]\nseeds = 1\nbudget = 1\n"
      "[[entry]]\nlabel = \"plain\"\nalgo = \"a\"\n"
      "[[entry]]\nlabel = \"short\"\nalgo = \"a\"\n"
      "[entry.env_overrides]\ntime_limit = 50\nsticky_prob = 0.0\n",
      "e.toml");
  REQUIRE(spec.entries[1].env_overrides ==
          core::Overrides{{"sticky_prob", "0"}, {"time_limit", "50"}});
  const Plan plan = MakePlan(spec, FakeResolve);
  REQUIRE(plan.cells.size() == 4);
  for (int i = 0; i < 2; ++i) {
    const Cell& plain = plan.cells[i];
    const Cell& env_set = plan.cells[i + 2];
    CHECK(plain.env_overrides.empty());
    CHECK(env_set.env_overrides == spec.entries[1].env_overrides);
    CHECK(env_set.env == plain.env);
    CHECK(env_set.run_id != plain.run_id);
    CHECK_THAT(env_set.settings, Catch::Contains("env.time_limit=50\n"));
  }
  // a manifest names env_overrides only for the cells that have some
  const std::string manifest = ManifestText(plan);
  size_t count = 0;
  for (size_t at = manifest.find("env_overrides"); at != std::string::npos;
       at = manifest.find("env_overrides", at + 1)) {
    ++count;
  }
  CHECK(count == 2);
  CHECK(ParseManifest(manifest, "m").cells[3].env_overrides == spec.entries[1].env_overrides);
  CHECK_THROWS_WITH(ParseSpec("name = \"x\"\nenvs = [\"A\"]\nseeds = 1\nbudget = 1\n"
                              "[[entry]]\nlabel = \"x\"\nalgo = \"a\"\nenv_overrides = 3\n",
                              "x.toml"),
                    Catch::Contains("'env_overrides' must be a table"));
}

TEST_CASE("A manifest round trip keeps every field, including awkward strings") {
  Plan plan = MakePlan(ParseSpec(kGridSweep, "g.toml"), FakeResolve);
  plan.cells[2].label = "quote \" backslash \\ tab \t unicode \xce\xbb";
  plan.cells[2].settings = "a=1\nb=two words\n\"c\"='3'\n";
  plan.cells[2].overrides.emplace_back("k = v", "x\ny");
  plan.cells[4].env_overrides = {{"time_limit", "50"}, {"sticky_prob", "0"}};
  plan.cells[3].seed = 4000000000ULL;
  const Plan back = ParseManifest(ManifestText(plan), "m");
  CHECK(back.name == plan.name);
  REQUIRE(back.cells.size() == plan.cells.size());
  for (size_t i = 0; i < plan.cells.size(); ++i) {
    const Cell& a = plan.cells[i];
    const Cell& b = back.cells[i];
    CHECK(a.index == b.index);
    CHECK(a.label == b.label);
    CHECK(a.algo == b.algo);
    CHECK(a.preset == b.preset);
    CHECK(a.overrides == b.overrides);
    CHECK(a.env_overrides == b.env_overrides);
    CHECK(a.env == b.env);
    CHECK(a.seed == b.seed);
    CHECK(a.budget_steps == b.budget_steps);
    CHECK(a.run_id == b.run_id);
    CHECK(a.settings == b.settings);
  }
}

TEST_CASE("A manifest file is read back by index and rejects bad indices and truncation") {
  testing::TempDir dir("manifest");
  const Plan plan = MakePlan(ParseSpec(kGridSweep, "g.toml"), FakeResolve);
  WriteManifest(plan, dir / "manifest");
  const Cell c = ReadManifestCell(dir / "manifest", 5);
  CHECK(c.index == 5);
  CHECK(c.run_id == plan.cells[5].run_id);
  CHECK_THROWS_AS(ReadManifestCell(dir / "manifest", static_cast<int>(plan.cells.size())),
                  core::UsageError);
  CHECK_THROWS_AS(ReadManifestCell(dir / "manifest", -1), core::UsageError);

  // a manifest cut after its last cell's header claims more cells than it holds
  const std::string text = ManifestText(plan);
  const std::string truncated = text.substr(0, text.rfind("[[cell]]"));
  CHECK_THROWS_WITH(ParseManifest(truncated, "m"), Catch::Contains("truncated"));
  CHECK_THROWS_AS(ParseManifest("format = \"other\"\n", "m"), core::RuntimeError);
  CHECK_THROWS_AS(ReadManifest(dir / "missing"), core::RuntimeError);
}

TEST_CASE("The shipped sweeps expand to the documented number of cells") {
  auto count = [](const char* name) {
    return MakePlan(ParseSpecFile(std::string(QWR_SOURCE_DIR) + "/sweeps/" + name + ".toml"),
                    FakeResolve)
        .cells.size();
  };
  // QWR-LSE on Hopper and the 2 chains, AWR and Random on Hopper, AWR-memorizing and Behaviour on
  // the 2 chains; 3 seeds
  CHECK(count("quick") == (3 + 1 + 1 + 2 + 2) * 3);
  CHECK(count("paper-mujoco") == 9 * 4 * 5);  // 9 labels x 4 MuJoCo envs x 5 seeds
  CHECK(count("clip-actions") == 2 * 2 * 5);  // raw and clipped x 2 envs x 5 seeds
  CHECK(count("minatar") == 6 * 5 * 5);       // 6 labels x 5 games x 5 seeds
  CHECK(count("degenerate") == 4 * 2 * 10);   // 4 entries x 2 chains x 10 seeds
}

TEST_CASE("The dry-run table lists every cell and marks the done ones") {
  const Plan plan = MakePlan(ParseSpec(kGridSweep, "g.toml"), FakeResolve);
  const std::string table = DescribePlan(plan, [](const Cell& c) { return c.index < 3; });
  const auto lines = testing::Lines(table);
  REQUIRE(lines.size() == plan.cells.size() + 2);  // header, cells, summary
  CHECK_THAT(lines[1], Catch::Contains(plan.cells[0].run_id) && Catch::EndsWith("done"));
  CHECK_THAT(lines[4], Catch::EndsWith("todo"));
  CHECK(lines.back() == "sweep 'g': 28 cells, 3 done, 25 to run");
}

TEST_CASE("A sweep of more than 100,000 cells is refused with its count before any expansion") {
  // 4 envs x 100,000 seeds x three 100-value grids: 4e11 cells, which used to be expanded
  std::string text =
      "name = \"huge\"\n"
      "envs = [\"A\", \"B\", \"C\", \"D\"]\n"
      "seeds = 100000\n"
      "budget = 100\n"
      "[[entry]]\n"
      "label = \"G\"\n"
      "algo = \"qwr\"\n"
      "[entry.grid]\n";
  for (const char* key : {"a", "b", "c"}) {
    text += std::string(key) + " = [";
    for (int v = 0; v < 100; ++v) text += (v ? ", " : "") + std::to_string(v);
    text += "]\n";
  }
  const Spec spec = ParseSpec(text, "huge.toml");
  CHECK(CountCells(spec) == 400000000000LL);
  int resolved = 0;
  const Resolver counting = [&](const std::string& algo, const std::string& preset,
                                const core::Overrides& o, const core::Overrides& eo,
                                const std::string& env, uint64_t seed) {
    ++resolved;
    return FakeResolve(algo, preset, o, eo, env, seed);
  };
  try {
    MakePlan(spec, counting);
    FAIL("the sweep was expanded");
  } catch (const core::UsageError& e) {
    CHECK_THAT(std::string(e.what()), Catch::Contains("400000000000 cells"));
    CHECK_THAT(std::string(e.what()), Catch::Contains("100000"));
    CHECK_THAT(std::string(e.what()), Catch::Contains("huge.toml"));
  }
  CHECK(resolved == 0);
  // exactly at the limit is fine to count (and 100,001 is not)
  const Spec at_limit = ParseSpec(
      "name = \"n\"\nenvs = [\"A\"]\nseeds = 100000\nbudget = 1\n[[entry]]\nlabel = \"L\"\n"
      "algo = \"qwr\"\n[[entry]]\nlabel = \"M\"\nalgo = \"awr\"\nseeds = [0]\n",
      "n.toml");
  CHECK(CountCells(at_limit) == 100001);
  CHECK_THROWS_AS(MakePlan(at_limit, counting), core::UsageError);
}

}  // namespace
}  // namespace qwr::sweeps
