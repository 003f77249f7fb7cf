// The Videos section (qwr report --videos): which run of each label is picked (the median seed
// by final score, ties by seed), that the random and behaviour labels and unfinished or
// unscored runs are left out, and what the section shows and writes; without videos the report
// has no such section and no videos/ folder.
#include "reports/videos.h"

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "reports/builder.h"
#include "tests/reports/test_util.h"

namespace qwr::reports {
namespace {

namespace fs = std::filesystem;
using test_util::FindRow;
using test_util::MakeRun;
using test_util::ReadAll;
using test_util::ReadCsv;
using test_util::TempDir;

// Hopper runs of `label` (algo qwr), one per final score, seeds 0, 1, ...
std::vector<ReportRun> HopperRuns(const std::string& label, const std::vector<double>& finals) {
  std::vector<ReportRun> out;
  for (size_t s = 0; s < finals.size(); ++s) {
    out.push_back(MakeRun("Hopper", "mujoco", label == "Random" ? "random" : "qwr", label, s,
                          /*half=*/0, finals[s], /*wall=*/10));
  }
  return out;
}

void Append(std::vector<ReportRun>& to, const std::vector<ReportRun>& runs) {
  to.insert(to.end(), runs.begin(), runs.end());
}

ReportOptions VideoOptionsForTest() {
  ReportOptions o;
  o.aggregate_reps = o.profile_reps = o.comparison_reps = 200;
  return o;
}

TEST_CASE("the videos show each label's median seed by final score, ties by seed") {
  ReportData data;
  // sorted: 1 (seed 1), 3 (seed 2), 3 (seed 3), 5 (seed 0), 9 (seed 4): position 2 is seed 3
  Append(data.runs, HopperRuns("QWR-LSE", {5, 1, 3, 3, 9}));
  // even: 2 (seed 3), 4 (seed 1), 6 (seed 0), 8 (seed 2): the lower middle one, seed 1
  Append(data.runs, HopperRuns("AWR", {6, 4, 8, 2}));
  Append(data.runs, HopperRuns("Random", {1, 2, 3}));
  std::vector<ReportRun> awr_more = HopperRuns("AWR", {0, 0, 0, 100});
  awr_more[0].status = "failed";                        // not done
  awr_more[1].evals.back().mean_return = std::nan("");  // no finite score
  awr_more[2].evals.clear();                            // no score at all
  for (size_t i = 0; i < awr_more.size(); ++i) {
    awr_more[i].seed = 10 + i;
    awr_more[i].run_id = "extra-" + std::to_string(i);
  }
  Append(data.runs, awr_more);  // the 100 of seed 13 joins: 2 4 6 8 100, the median 6 (seed 0)
  const std::vector<VideoClip> clips = PickVideoRuns(data, VideoOptionsForTest());
  REQUIRE(clips.size() == 2);  // Random has no trained policy
  CHECK(clips[0].label == "QWR-LSE");
  CHECK(clips[0].env == "Hopper");
  CHECK(clips[0].seed == 3);
  CHECK(clips[0].run_id == "Hopper-QWR-LSE-3");
  CHECK(clips[0].score == 3);
  CHECK(clips[0].runs == 5);
  CHECK(clips[1].label == "AWR");
  CHECK(clips[1].seed == 0);
  CHECK(clips[1].runs == 5);

  // the even case alone
  ReportData even;
  Append(even.runs, HopperRuns("AWR", {6, 4, 8, 2}));
  const std::vector<VideoClip> e = PickVideoRuns(even, VideoOptionsForTest());
  REQUIRE(e.size() == 1);
  CHECK(e[0].seed == 1);
  CHECK(e[0].score == 4);
}

TEST_CASE("a label with two configurations gets a clip per configuration, as the report rows") {
  ReportData data;
  std::vector<ReportRun> a = HopperRuns("QWR-LSE", {1, 2, 3});
  std::vector<ReportRun> b = HopperRuns("QWR-LSE", {10, 20, 30});
  for (ReportRun& r : b) {
    r.settings += "hidden=32\n";
    r.run_id += "-wide";
  }
  Append(data.runs, a);
  Append(data.runs, b);
  const std::vector<VideoClip> clips = PickVideoRuns(data, VideoOptionsForTest());
  REQUIRE(clips.size() == 2);
  CHECK(clips[0].label != clips[1].label);
  CHECK(clips[0].score + clips[1].score == 22);  // 2 and 20
}

// two labels on Hopper: QWR-LSE's clip shown, AWR's not (no checkpoint)
ReportData WithVideos() {
  ReportData data;
  Append(data.runs, HopperRuns("QWR-LSE", {5, 1, 3}));
  Append(data.runs, HopperRuns("AWR", {6, 4}));
  VideoSection videos;
  videos.max_steps = 300;
  videos.clips = PickVideoRuns(data, VideoOptionsForTest());
  REQUIRE(videos.clips.size() == 2);
  videos.clips[0].webp = "RIFF-not-a-real-clip";
  videos.clips[0].caption = "return 12.5 in 40 steps";
  videos.clips[1].reason = "no checkpoint at /nowhere/Hopper-AWR-1.ckpt";
  data.videos = videos;
  return data;
}

TEST_CASE("the Videos section shows the clips and names the runs it could not show") {
  const fs::path dir = TempDir("videos_section");
  const ReportSummary s = BuildReport(WithVideos(), VideoOptionsForTest(), dir.string());
  REQUIRE(s.has_results);
  const std::string clip = "videos/Hopper_QWR-LSE_Hopper-QWR-LSE-2.webp";
  CHECK(ReadAll(dir / clip) == "RIFF-not-a-real-clip");
  CHECK(std::find(s.files.begin(), s.files.end(), (dir / clip).string()) != s.files.end());
  const std::string md = ReadAll(dir / "report.md");
  CHECK(md.find("## Videos\n") != std::string::npos);
  CHECK(md.find("![QWR-LSE on Hopper](" + clip + ")") != std::string::npos);
  CHECK(md.find("seed 2, final score 3, the median of 3 runs; return 12.5 in 40 steps") !=
        std::string::npos);
  CHECK(md.find("no checkpoint at /nowhere/Hopper-AWR-1.ckpt") != std::string::npos);
  const std::string html = ReadAll(dir / "index.html");
  CHECK(html.find("<h2 id=\"videos\">Videos</h2>") != std::string::npos);
  CHECK(html.find("<img src=\"" + clip + "\" alt=\"QWR-LSE on Hopper\">") != std::string::npos);
  CHECK(html.find("no checkpoint at /nowhere/Hopper-AWR-1.ckpt") != std::string::npos);
  // every clip in videos.csv, shown or not
  const auto rows = ReadCsv(dir / "videos.csv");
  REQUIRE(rows.size() == 2);
  const auto shown = FindRow(rows, {{"label", "QWR-LSE"}});
  CHECK(shown.at("file") == clip);
  CHECK(shown.at("seed") == "2");
  CHECK(shown.at("reason").empty());
  const auto not_shown = FindRow(rows, {{"label", "AWR"}});
  CHECK(not_shown.at("file").empty());
  CHECK(not_shown.at("seed") == "1");
  CHECK(not_shown.at("reason") == "no checkpoint at /nowhere/Hopper-AWR-1.ckpt");
}

TEST_CASE("without videos the report has no Videos section and no videos folder") {
  ReportData data = WithVideos();
  const fs::path with = TempDir("videos_with"), without = TempDir("videos_without");
  BuildReport(data, VideoOptionsForTest(), with.string());
  data.videos.reset();
  BuildReport(data, VideoOptionsForTest(), without.string());
  CHECK_FALSE(fs::exists(without / "videos"));
  CHECK_FALSE(fs::exists(without / "videos.csv"));
  const std::string md = ReadAll(without / "report.md");
  CHECK(md.find("Videos") == std::string::npos);
  CHECK(ReadAll(without / "index.html").find("Videos") == std::string::npos);
  // the section is all that --videos adds to the page: cut out, the rest is the same bytes
  std::string cut = ReadAll(with / "report.md");
  const size_t from = cut.find("## Videos\n");
  REQUIRE(from != std::string::npos);
  cut.erase(from, cut.find("\n## ", from) + 1 - from);
  CHECK(cut == md);
}

}  // namespace
}  // namespace qwr::reports
