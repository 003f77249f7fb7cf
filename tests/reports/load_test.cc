// The database → report path: a fixed database written through db::Store, read by
// LoadReportData and built into a report; final-score numbers against golden_load.py (numpy),
// the field mapping, sweeps, escaping, the empty database and the `qwr report` exit codes.
#include "reports/load.h"

#include <sys/wait.h>

#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "core/error.h"
#include "core/provenance.h"
#include "db/store.h"
#include "reports/builder.h"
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

constexpr char kOddLabel[] = "A&W<R>";

// the curves of golden_load.py: (env, label) → per seed, returns at 1000, 2000, 3000 steps
const std::map<std::pair<std::string, std::string>, std::vector<std::vector<double>>>& Curves() {
  static const std::map<std::pair<std::string, std::string>, std::vector<std::vector<double>>>
      curves = {
          {{"Ring", "QWR-LSE"}, {{1.0, 4.0, 9.5}, {2.0, 5.5, 12.25}, {0.5, 3.0, 7.0}}},
          {{"Maze", "QWR-LSE"}, {{10, 20, 31}, {12, 18, 27.5}, {9, 25, 40}}},
          {{"Ring", kOddLabel}, {{1, 2, 3.5}, {0.5, 1.5, 2.0}, {2, 2.5, 6.0}}},
          {{"Maze", kOddLabel}, {{5, 6, 8}, {4, 7, 11}, {6, 6.5, 7.25}}},
          {{"Ring", "Random"}, {{0.2, 0.3, 0.25}, {0.1, 0.4, 0.5}, {0.3, 0.2, 0.35}}},
          {{"Maze", "Random"}, {{1, 2, 1.5}, {2, 1, 2.5}, {0.5, 1.5, 1.0}}},
      };
  return curves;
}

std::string AlgoOf(const std::string& label) {
  if (label == "QWR-LSE") return "qwr";
  return label == "Random" ? "random" : "awr";
}

// one run with evaluations `returns` at 1000, 2000, ... steps, each iteration also recording a
// statistic, then the final status
void AddRun(db::Store& store, const std::string& env, const std::string& label, uint64_t seed,
            const std::vector<double>& returns, db::RunStatus status, const std::string& sweep,
            const std::string& message = "") {
  db::RunRecord r;
  r.run_id = env + "-" + label + "-" + std::to_string(seed);
  r.algo = AlgoOf(label);
  r.preset = "quick";
  r.label = label;
  r.env = env;
  r.suite = "toy";
  r.seed = seed;
  r.settings = "algo=" + r.algo + "\nlr=0.001\n";
  r.budget_steps = 3000;
  r.sweep = sweep;
  store.UpsertRun(r);
  store.SetProvenance(r.run_id,
                      "results_version=" + std::to_string(core::kCoreResultsVersion) +
                          "\ncode_version=abc123\nflags=-O2 -DX=1\n\ncpu_model=TestCPU\n");
  store.SetStatus(r.run_id, db::RunStatus::kRunning);
  for (size_t i = 0; i < returns.size(); ++i) {
    db::IterationRecord it;
    it.iteration = static_cast<int64_t>(i + 1);
    it.env_steps = 1000 * it.iteration;
    it.wall_seconds = 10.0 * it.iteration + static_cast<double>(seed);
    it.cpu_seconds = 8.0 * it.iteration;
    it.eval = db::EvalSummary{returns[i], 0.5, 5, it.wall_seconds};
    it.stats = {{"loss", 1.0 / static_cast<double>(i + 1)}, {"entropy", 0.5}};
    store.RecordIteration(r.run_id, it);
  }
  store.SetStatus(r.run_id, status, message);
}

// the fixed database: 2 labels x 2 envs x 3 seeds, Random runs, one failed run in sweep
// "golden", and one run of another sweep
void WriteGolden(const fs::path& path) {
  fs::remove(path);
  db::Store store = db::Store::Open(path.string());
  store.UpsertSweep({"golden", "sweeps/golden.toml", "name = \"golden\"\n", 0});
  store.UpsertSweep({"other", "sweeps/other.toml", "name = \"other\"\n", 0});
  for (const auto& [key, seeds] : Curves()) {
    for (size_t s = 0; s < seeds.size(); ++s) {
      AddRun(store, key.first, key.second, s, seeds[s], db::RunStatus::kDone, "golden");
    }
  }
  AddRun(store, "Ring", "QWR-LSE", 3, {100.0, 200.0}, db::RunStatus::kFailed, "golden",
         "loss is <nan> & \"diverged\"");
  AddRun(store, "Ring", "QWR-LSE", 9, {500.0, 600.0, 700.0}, db::RunStatus::kDone, "other");
}

ReportOptions LoadOptions() {
  ReportOptions o;
  o.aggregate_reps = 500;
  o.profile_reps = 200;
  o.comparison_reps = 200;
  o.bootstrap_seed = 5;
  o.extra_steps = {2000};
  return o;
}

TEST_CASE("Provenance text is split into name and value pairs at the first equals sign") {
  const auto p = SplitProvenance("a=1\nflags=-O2 -DX=1\r\n\nbare\n");
  REQUIRE(p.size() == 3);
  CHECK(p[0] == std::pair<std::string, std::string>{"a", "1"});
  CHECK(p[1] == std::pair<std::string, std::string>{"flags", "-O2 -DX=1"});
  CHECK(p[2] == std::pair<std::string, std::string>{"bare", ""});
  CHECK(SplitProvenance("").empty());
  const auto json = SplitProvenance("{\"a\": 1}");
  REQUIRE(json.size() == 1);
  CHECK(json[0].first == "provenance");
}

TEST_CASE("The loader maps every stored field of a run") {
  const fs::path dir = TempDir("load_fields");
  fs::create_directories(dir);
  WriteGolden(dir / "golden.sqlite");
  db::Store store = db::Store::Open((dir / "golden.sqlite").string());
  const ReportData data = LoadReportData(store, std::string("golden"));
  CHECK(data.sweep == "golden");
  REQUIRE(data.runs.size() == 19);
  // ordered by suite, env, label, seed
  CHECK(data.runs.front().run_id == "Maze-A&W<R>-0");
  CHECK(data.runs[3].run_id == "Maze-QWR-LSE-0");
  CHECK(data.runs.back().run_id == "Ring-Random-2");
  const ReportRun* failed = nullptr;
  const ReportRun* maze = nullptr;
  for (const ReportRun& r : data.runs) {
    if (r.run_id == "Ring-QWR-LSE-3") failed = &r;
    if (r.run_id == "Maze-QWR-LSE-1") maze = &r;
  }
  REQUIRE(failed != nullptr);
  REQUIRE(maze != nullptr);
  CHECK(failed->status == "failed");
  CHECK(failed->message == "loss is <nan> & \"diverged\"");
  CHECK(failed->evals.size() == 2);
  CHECK(maze->status == "done");
  CHECK(maze->algo == "qwr");
  CHECK(maze->label == "QWR-LSE");
  CHECK(maze->preset == "quick");
  CHECK(maze->env == "Maze");
  CHECK(maze->suite == "toy");
  CHECK(maze->seed == 1);
  CHECK(maze->settings == "algo=qwr\nlr=0.001\n");
  CHECK(maze->budget == 3000);
  CHECK(maze->wall_seconds == 31.0);
  CHECK(maze->cpu_seconds == 24.0);
  const std::vector<std::pair<std::string, std::string>> provenance = {
      {"results_version", std::to_string(core::kCoreResultsVersion)},
      {"code_version", "abc123"},
      {"flags", "-O2 -DX=1"},
      {"cpu_model", "TestCPU"}};
  CHECK(maze->provenance == provenance);
  CHECK(maze->results_version == std::to_string(core::kCoreResultsVersion));
  REQUIRE(maze->evals.size() == 3);
  CHECK(maze->evals[1].env_steps == 2000);
  CHECK(maze->evals[1].mean_return == 18.0);
  CHECK(maze->evals[1].std_return == 0.5);
  CHECK(maze->evals[1].wall_seconds == 21.0);
  REQUIRE(maze->iteration_stats.size() == 6);
  for (size_t i = 1; i < maze->iteration_stats.size(); ++i) {
    CHECK(maze->iteration_stats[i - 1].iteration <= maze->iteration_stats[i].iteration);
  }
  const IterationStat& last = maze->iteration_stats.back();
  CHECK(last.iteration == 3);
  CHECK(last.env_steps == 3000);
  CHECK((last.key == "loss" || last.key == "entropy"));
  CHECK(last.value == (last.key == "loss" ? Approx(1.0 / 3.0) : Approx(0.5)));
}

TEST_CASE("The loader filters by sweep and names the valid sweeps for an unknown one") {
  const fs::path dir = TempDir("load_sweeps");
  fs::create_directories(dir);
  WriteGolden(dir / "golden.sqlite");
  db::Store store = db::Store::Open((dir / "golden.sqlite").string());
  CHECK(LoadReportData(store, std::nullopt).runs.size() == 20);
  CHECK(LoadReportData(store, std::string("other")).runs.size() == 1);
  try {
    LoadReportData(store, std::string("goldne"));
    FAIL("no error for an unknown sweep");
  } catch (const core::UsageError& e) {
    const std::string what = e.what();
    CHECK(what.find("goldne") != std::string::npos);
    CHECK(what.find("golden, other") != std::string::npos);
  }
}

TEST_CASE("The final-score tables of a stored sweep match numpy's mean, std, median and IQR") {
  const fs::path dir = TempDir("load_golden");
  fs::create_directories(dir);
  WriteGolden(dir / "golden.sqlite");
  db::Store store = db::Store::Open((dir / "golden.sqlite").string());
  const ReportSummary s =
      BuildReport(LoadReportData(store, std::string("golden")), LoadOptions(), dir.string());
  CHECK(s.has_results);
  CHECK(s.runs_total == 19);
  CHECK(s.runs_done == 18);
  const auto rows = ReadCsv(dir / "final_scores.csv");
  struct Expected {
    int step;
    std::string env, label;
    double mean, std, median, q25, q75;
  };
  // printed by golden_load.py
  const std::vector<Expected> expected = {
      {3000, "Ring", "QWR-LSE", 9.58333333333333, 2.62599187609812, 9.5, 8.25, 10.875},
      {3000, "Maze", "QWR-LSE", 32.8333333333333, 6.4485140407177, 31, 29.25, 35.5},
      {3000, "Ring", "A&W<R>", 3.83333333333333, 2.02072594216369, 3.5, 2.75, 4.75},
      {3000, "Maze", "A&W<R>", 8.75, 1.98431348329844, 8, 7.625, 9.5},
      {3000, "Ring", "Random", 0.366666666666667, 0.125830573921179, 0.35, 0.3, 0.425},
      {3000, "Maze", "Random", 1.66666666666667, 0.763762615825973, 1.5, 1.25, 2},
      {2000, "Ring", "QWR-LSE", 4.16666666666667, 1.25830573921179, 4, 3.5, 4.75},
      {2000, "Maze", "QWR-LSE", 21, 3.60555127546399, 20, 19, 22.5},
      {2000, "Ring", "A&W<R>", 2, 0.5, 2, 1.75, 2.25},
      {2000, "Maze", "A&W<R>", 6.5, 0.5, 6.5, 6.25, 6.75},
      {2000, "Ring", "Random", 0.3, 0.1, 0.3, 0.25, 0.35},
      {2000, "Maze", "Random", 1.5, 0.5, 1.5, 1.25, 1.75},
  };
  CHECK(rows.size() == expected.size());
  for (const Expected& e : expected) {
    INFO(e.step << " " << e.env << " " << e.label);
    const auto row =
        FindRow(rows, {{"env", e.env}, {"label", e.label}, {"step", std::to_string(e.step)}});
    CHECK(row.at("n") == "3");
    CHECK(D(row, "mean") == Approx(e.mean));
    CHECK(D(row, "std") == Approx(e.std));
    CHECK(D(row, "median") == Approx(e.median));
    CHECK(D(row, "q25") == Approx(e.q25));
    CHECK(D(row, "q75") == Approx(e.q75));
  }
  // the failed run is listed, not counted
  const auto bad = ReadCsv(dir / "runs_not_done.csv");
  REQUIRE(bad.size() == 1);
  CHECK(bad[0].at("run_id") == "Ring-QWR-LSE-3");
  // names with HTML specials are escaped in the page
  const std::string html = ReadAll(dir / "index.html");
  CHECK(html.find("A&W<R>") == std::string::npos);
  CHECK(html.find("A&amp;W&lt;R&gt;") != std::string::npos);
  CHECK(html.find("<nan>") == std::string::npos);
  CHECK(html.find("loss is &lt;nan&gt; &amp; &quot;diverged&quot;") != std::string::npos);
}

// `qwr report ARGS` with stdout and stderr in files; returns the exit code
int Qwr(const std::string& args, const fs::path& dir) {
  const std::string qwr = std::string(QWR_BINARY_DIR) + "/bin/qwr";
  REQUIRE(fs::exists(qwr));
  const std::string command = qwr + " report " + args + " > " + (dir / "stdout").string() + " 2> " +
                              (dir / "stderr").string();
  const int status = std::system(command.c_str());
  REQUIRE(WIFEXITED(status));
  return WEXITSTATUS(status);
}

TEST_CASE("The training-episode score covers the episodes that ended in the last 10,000 steps") {
  // issue 22: CleanRL scores the training episodes (charts/episodic_return), so every run also
  // gets the mean return of the episodes whose last step lies in (budget - 10000, budget]
  const fs::path dir = TempDir("load_training_score");
  fs::create_directories(dir);
  const fs::path path = dir / "train.sqlite";
  {
    db::Store store = db::Store::Open(path.string());
    // (run, episodes as (end step, return)); the budget is 30,000 steps, the window (20000, 30000]
    const std::vector<std::pair<std::string, std::vector<std::pair<int64_t, double>>>> runs = {
        {"a", {{15000, 100}, {20000, 100}, {20001, 2}, {25000, 4}, {30000, 6}, {30500, 100}}},
        {"b", {{19999, 100}, {29000, 10}}},
        {"c", {{5000, 100}}},  // no episode in the window
    };
    int64_t next_episode = 0;
    for (const auto& [id, episodes] : runs) {
      db::RunRecord r;
      r.run_id = id;
      r.algo = "sac";
      r.preset = "cleanrl";
      r.label = "SAC";
      r.env = "Ring";
      r.suite = "toy";
      r.settings = "x=1\n";
      r.budget_steps = 30000;
      store.UpsertRun(r);
      store.SetProvenance(id,
                          "results_version=" + std::to_string(core::kCoreResultsVersion) + "\n");
      store.SetStatus(id, db::RunStatus::kRunning);
      db::IterationRecord it;
      it.iteration = 1;
      it.env_steps = 30000;
      it.eval = db::EvalSummary{1.0, 0.0, 10, 1.0};
      for (const auto& [end, ret] : episodes) {
        it.episodes.push_back({next_episode++, end, ret, 10});
      }
      store.RecordIteration(id, it);
      store.SetStatus(id, db::RunStatus::kDone);
    }
  }
  db::Store store = db::Store::Open(path.string());
  const ReportData data = LoadReportData(store, std::nullopt);
  REQUIRE(data.runs.size() == 3);
  REQUIRE(data.runs[0].episodes.size() == 6);
  CHECK(data.runs[0].episodes[2].env_steps == 20001);
  CHECK(data.runs[0].episodes[2].ret == 2.0);
  const auto a = TrainingScoreAt(data.runs[0], 30000);
  REQUIRE(a.has_value());
  CHECK(a->mean == Approx(4.0));
  CHECK(a->episodes == 3);
  CHECK_FALSE(TrainingScoreAt(data.runs[2], 30000).has_value());

  BuildReport(data, LoadOptions(), dir.string());
  const auto rows = ReadCsv(dir / "final_scores.csv");
  const auto row = FindRow(rows, {{"env", "Ring"}, {"label", "SAC"}, {"step", "30000"}});
  CHECK(D(row, "train_mean") == Approx(7.0));  // mean of 4 and 10
  CHECK(D(row, "train_std") == Approx(4.242640687119285));
  CHECK(row.at("train_runs") == "2");
  CHECK(row.at("train_episodes") == "4");
  const auto per_run = ReadCsv(dir / "runs.csv");
  CHECK(D(FindRow(per_run, {{"run_id", "b"}}), "train_score") == Approx(10.0));
  CHECK(FindRow(per_run, {{"run_id", "b"}}).at("train_episodes") == "1");
  CHECK(FindRow(per_run, {{"run_id", "c"}}).at("train_score").empty());
  CHECK(FindRow(per_run, {{"run_id", "c"}}).at("train_episodes") == "0");
}

TEST_CASE("qwr report writes the report and exits 1 or 2 with a clear message otherwise") {
  const fs::path dir = TempDir("load_cli");
  fs::create_directories(dir);
  const fs::path golden = dir / "golden.sqlite";
  WriteGolden(golden);
  const std::string out = (dir / "rep").string();

  // a report of one sweep: the path of index.html, then a summary line
  CHECK(Qwr("--db " + golden.string() + " --out " + out + " --sweep golden --reps 200", dir) == 0);
  const std::string stdout_text = ReadAll(dir / "stdout");
  CHECK(stdout_text.rfind((fs::path(out) / "index.html").string() + "\n", 0) == 0);
  CHECK(stdout_text.find("19 runs (18 done)") != std::string::npos);
  CHECK(fs::exists(fs::path(out) / "final_scores.csv"));

  // an unknown sweep names the valid ones
  CHECK(Qwr("--db " + golden.string() + " --out " + out + " --sweep nope", dir) == 2);
  CHECK(ReadAll(dir / "stderr").find("valid: golden, other") != std::string::npos);

  // a missing database names the path and creates nothing
  const fs::path missing = dir / "missing.sqlite";
  CHECK(Qwr("--db " + missing.string() + " --out " + out, dir) == 1);
  CHECK(ReadAll(dir / "stderr").find(missing.string()) != std::string::npos);
  CHECK_FALSE(fs::exists(missing));

  // a database without runs: the page says so, a warning, exit 1
  const fs::path empty = dir / "empty.sqlite";
  db::Store::Open(empty.string());
  const std::string empty_out = (dir / "empty_rep").string();
  CHECK(Qwr("--db " + empty.string() + " --out " + empty_out, dir) == 1);
  CHECK(ReadAll(dir / "stderr").find("warning: no runs to report") != std::string::npos);
  CHECK(ReadAll(fs::path(empty_out) / "index.html").find("Nothing to report") != std::string::npos);
}

TEST_CASE("Runs of another results version form groups of their own, labelled by version") {
  const fs::path dir = TempDir("load_versions");
  fs::create_directories(dir);
  db::Store store = db::Store::Open((dir / "versions.sqlite").string());
  AddRun(store, "Ring", "QWR-LSE", 0, {1, 2, 3}, db::RunStatus::kDone, "v");
  AddRun(store, "Ring", "QWR-LSE", 1, {1, 2, 4}, db::RunStatus::kDone, "v");
  // stored before the results version existed: no results_version in its provenance
  store.SetProvenance("Ring-QWR-LSE-1", "code_version=old\n");
  const ReportData data = LoadReportData(store, std::nullopt);
  REQUIRE(data.runs.size() == 2);
  std::map<std::string, std::string> labels;
  for (const ReportRun& r : data.runs) labels[r.run_id] = r.label;
  CHECK(labels["Ring-QWR-LSE-0"] == "QWR-LSE");
  CHECK(labels["Ring-QWR-LSE-1"] == "QWR-LSE [results v1]");
}

TEST_CASE("Runs of different GEMM backends or precisions are labelled apart, one backend is not") {
  const fs::path dir = TempDir("load_backends");
  fs::create_directories(dir);
  const std::string version = "results_version=" + std::to_string(core::kCoreResultsVersion) + "\n";
  {
    db::Store store = db::Store::Open((dir / "one.sqlite").string());
    for (uint64_t seed : {0, 1}) {
      AddRun(store, "Ring", "QWR-LSE", seed, {1, 2, 3}, db::RunStatus::kDone, "v");
      store.SetProvenance("Ring-QWR-LSE-" + std::to_string(seed),
                          version + "gemm_backend=libxsmm 1.17 cpx threads=1\n");
    }
    for (const ReportRun& r : LoadReportData(store, std::nullopt).runs) CHECK(r.label == "QWR-LSE");
  }
  db::Store store = db::Store::Open((dir / "mixed.sqlite").string());
  for (uint64_t seed : {0, 1, 2}) {
    AddRun(store, "Ring", "QWR-LSE", seed, {1, 2, 3}, db::RunStatus::kDone, "v");
  }
  store.SetProvenance("Ring-QWR-LSE-0", version + "gemm_backend=libxsmm 1.17 cpx threads=1\n");
  store.SetProvenance("Ring-QWR-LSE-1", version);  // stored before the backend was recorded
  store.SetProvenance("Ring-QWR-LSE-2", version + "gemm_backend=libxsmm 1.17 cpx threads=1\n");
  // the same cell computed with precision = bf16 (its own run id)
  db::RunRecord bf16 = *store.GetRun("Ring-QWR-LSE-2");
  bf16.run_id = "Ring-QWR-LSE-2-bf16";
  bf16.settings += "precision=bf16\n";
  store.UpsertRun(bf16);
  store.SetProvenance(bf16.run_id, version + "gemm_backend=libxsmm 1.17 cpx threads=1\n");
  std::map<std::string, std::string> labels;
  for (const ReportRun& r : LoadReportData(store, std::nullopt).runs) labels[r.run_id] = r.label;
  CHECK(labels["Ring-QWR-LSE-0"] == "QWR-LSE [libxsmm 1.17 cpx threads=1]");
  CHECK(labels["Ring-QWR-LSE-1"] == "QWR-LSE [eigen (unrecorded)]");
  CHECK(labels["Ring-QWR-LSE-2"] == "QWR-LSE [libxsmm 1.17 cpx threads=1]");
  CHECK(labels["Ring-QWR-LSE-2-bf16"] == "QWR-LSE [libxsmm 1.17 cpx threads=1, bf16]");
}

}  // namespace
}  // namespace qwr::reports
