// `qwr report --videos` end to end with the real binary (issue 28): on a database of two short
// QWR-LSE runs and one AWR run on Hopper, the report's Videos section shows the median seed's
// clip (which decodes, at the size and frame count of what it shows), names the run whose
// checkpoint is gone and why; --checkpoints DIR is where checkpoints are then looked for; a run
// that records no checkpoint and a machine without OSMesa are named as such; without --videos
// the report has no Videos section and no videos/ folder.
#include <sqlite3.h>
#include <sys/wait.h>

#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <regex>
#include <string>
#include <vector>

#include "core/serialize.h"
#include "tests/render/webp_decode.h"
#include "tests/reports/test_util.h"
#include "tests/temp_dir.h"

namespace qwr {
namespace {

namespace fs = std::filesystem;

const std::string& Qwr() {
  static const std::string qwr = std::string(QWR_BINARY_DIR) + "/bin/qwr";
  return qwr;
}

// `command` through the shell; its exit code
int Shell(const std::string& command) {
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// a JSON string field of `json`
std::string Field(const std::string& json, const std::string& key) {
  std::smatch m;
  REQUIRE(std::regex_search(json, m, std::regex("\"" + key + "\":\"([^\"]*)\"")));
  return m[1];
}

std::map<std::string, std::string> Row(const fs::path& csv, const std::string& label) {
  for (const auto& row : reports::test_util::ReadCsv(csv)) {
    if (row.at("label") == label) return row;
  }
  FAIL("no row of " << label << " in " << csv);
  return {};
}

// the number of frames a clip of `shown` steps has: every third step (Hopper's 8 ms steps shown
// as 24 ms frames) from step 0, and the last one
int HopperFrames(int shown) { return shown / 3 + 1 + (shown % 3 != 0 ? 1 : 0); }

class Fixture {
 public:
  Fixture() : db_(dir_ / "runs.sqlite") {}

  // trains a short run on Hopper; its final JSON record
  std::string Train(const std::string& args) {
    const std::string out = dir_ / "train.json";
    REQUIRE(Shell(Qwr() + " run --env Hopper --preset quick --steps 400 --quiet --json --db " +
                  db_ + " " + args + " > " + out + " 2> " + (dir_ / "train.err")) == 0);
    return core::ReadFile(out);
  }
  // `qwr report ARGS --out DIR` (DIR under the fixture's folder); the exit code
  int Report(const std::string& out, const std::string& args, const std::string& env = "") {
    return Shell(env + " " + Qwr() + " report --db " + db_ + " --out " + (dir_ / out) + " " + args +
                 " > " + (dir_ / "report.out") + " 2> " + (dir_ / "report.err"));
  }
  std::string Read(const std::string& name) const { return core::ReadFile(dir_ / name); }
  fs::path Path(const std::string& name) const { return dir_.path() / name; }
  void Sql(const std::string& statement) const {
    sqlite3* db = nullptr;
    REQUIRE(sqlite3_open(db_.c_str(), &db) == SQLITE_OK);
    const int rc = sqlite3_exec(db, statement.c_str(), nullptr, nullptr, nullptr);
    sqlite3_close(db);
    REQUIRE(rc == SQLITE_OK);
  }

 private:
  testing::TempDir dir_{"report_videos"};
  std::string db_;
};

// what a clip shows, from its caption in report.md: the steps of its episode, at most `max`
int ShownSteps(const std::string& md, const std::string& run_id, int max) {
  std::smatch m;
  REQUIRE(std::regex_search(md, m, std::regex("run " + run_id + ",[^\\n]* in ([0-9]+) steps")));
  return std::min(std::stoi(m[1]), max);
}

// a number field of a JSON record
double Number(const std::string& json, const std::string& key) {
  std::smatch m;
  REQUIRE(std::regex_search(json, m, std::regex("\"" + key + "\":([-+0-9.eE]+)")));
  return std::stod(m[1]);
}

// the clip at `file` inside report folder `dir`: 480 x 360, the frames of `steps` steps
void CheckClip(const fs::path& dir, const std::string& file, int steps) {
  REQUIRE(file.rfind("videos/", 0) == 0);
  const testing::Decoded clip = testing::Decode((dir / file).string());
  CHECK(clip.width == 480);
  CHECK(clip.height == 360);
  CHECK(clip.frames == HopperFrames(steps));
}

TEST_CASE("qwr report --videos shows the median seed's clip and names what it cannot show") {
  Fixture f;
  const std::string qwr0 = f.Train("--algo qwr --label QWR-LSE --seed 0");
  const std::string qwr1 = f.Train("--algo qwr --label QWR-LSE --seed 1");
  const std::string awr = f.Train("--algo awr --label AWR --seed 0");
  // the median of two: the one with the lower final score, seed 0 on a tie
  const std::string median = Number(qwr1, "last_eval") < Number(qwr0, "last_eval")
                                 ? Field(qwr1, "run_id")
                                 : Field(qwr0, "run_id");
  const std::string awr_id = Field(awr, "run_id"), awr_ckpt = Field(awr, "checkpoint");
  // AWR's checkpoint moves to another folder
  fs::create_directories(f.Path("elsewhere"));
  fs::rename(awr_ckpt, f.Path("elsewhere") / (awr_id + ".ckpt"));

  REQUIRE(f.Report("with", "--videos --video-steps 60") == 0);
  const std::string md = f.Read("with/report.md");
  CHECK(md.find("## Videos\n") != std::string::npos);
  const auto shown = Row(f.Path("with/videos.csv"), "QWR-LSE");
  CHECK(shown.at("run_id") == median);
  CHECK(shown.at("runs") == "2");
  CHECK(shown.at("reason").empty());
  CheckClip(f.Path("with"), shown.at("file"), ShownSteps(md, median, 60));
  CHECK(f.Read("with/index.html").find("<img src=\"" + shown.at("file") + "\"") !=
        std::string::npos);
  const auto gone = Row(f.Path("with/videos.csv"), "AWR");
  CHECK(gone.at("run_id") == awr_id);
  CHECK(gone.at("file").empty());
  CHECK(gone.at("reason") == "no checkpoint at " + awr_ckpt);
  CHECK(f.Read("with/index.html").find("no checkpoint at " + awr_ckpt) != std::string::npos);
  CHECK(f.Read("report.out").find("videos: 1 of 2 clips shown") != std::string::npos);

  // without --videos: no section, no clips
  REQUIRE(f.Report("without", "") == 0);
  CHECK(f.Read("without/report.md").find("Videos") == std::string::npos);
  CHECK(f.Read("without/index.html").find("Videos") == std::string::npos);
  CHECK_FALSE(fs::exists(f.Path("without/videos")));
  CHECK_FALSE(fs::exists(f.Path("without/videos.csv")));

  // --checkpoints DIR: every run's checkpoint is looked for there
  REQUIRE(f.Report("moved",
                   "--videos --video-steps 30 --checkpoints " + f.Path("elsewhere").string()) == 0);
  const auto moved = Row(f.Path("moved/videos.csv"), "AWR");
  CHECK(moved.at("reason").empty());
  CheckClip(f.Path("moved"), moved.at("file"), ShownSteps(f.Read("moved/report.md"), awr_id, 30));
  CHECK(Row(f.Path("moved/videos.csv"), "QWR-LSE").at("reason") ==
        "no checkpoint at " + (f.Path("elsewhere") / (median + ".ckpt")).string());

  // a machine without OSMesa: the runs are listed with the missing library
  REQUIRE(f.Report("nogl", "--videos", "QWR_OSMESA_LIBRARY=/nonexistent/libOSMesa.so.8") == 0);
  const std::string nogl = Row(f.Path("nogl/videos.csv"), "QWR-LSE").at("reason");
  CHECK(nogl.find("cannot render: ") == 0);
  CHECK(nogl.find("libOSMesa.so.8 cannot be loaded") != std::string::npos);
  CHECK_FALSE(fs::exists(f.Path("nogl/videos")));

  // a run that records no checkpoint (as in a merged database such as results/table1.sqlite)
  f.Sql("UPDATE runs SET checkpoint_path = '' WHERE run_id = '" + median + "'");
  REQUIRE(f.Report("merged", "--videos") == 0);
  CHECK(Row(f.Path("merged/videos.csv"), "QWR-LSE").at("reason") ==
        "the run records no checkpoint (--checkpoints DIR names a folder of RUN_ID.ckpt files)");

  // bad flags: exit 2
  CHECK(f.Report("bad", "--checkpoints " + f.Path("elsewhere").string()) == 2);
  CHECK(f.Report("bad", "--videos --checkpoints " + f.Path("nowhere").string()) == 2);
  CHECK(f.Read("report.err").find("--checkpoints must name a folder") != std::string::npos);
  CHECK(f.Report("bad", "--videos --video-steps 0") == 2);
}

}  // namespace
}  // namespace qwr
