// A report folder is replaced whole (reports/report_folder.h): nothing of an older report
// survives, a folder holding other files is refused untouched, a failed write leaves the old
// report as it was, and temporary folders of dead processes are removed, nothing else.
#include "reports/report_folder.h"

#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <optional>
#include <set>
#include <string>

#include "core/error.h"
#include "core/process.h"
#include "tests/reports/test_util.h"

namespace qwr::reports {
namespace {

namespace fs = std::filesystem;
using test_util::ReadAll;

void PutFile(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << text;
}

// the names in `dir`
std::set<std::string> Names(const fs::path& dir) {
  std::set<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) out.insert(e.path().filename().string());
  return out;
}

// a report writer: index.html and report.md with `tag`, and each of `extra`
std::function<void(const std::string&)> Writer(const std::string& tag,
                                               const std::set<std::string>& extra = {}) {
  return [tag, extra](const std::string& folder) {
    PutFile(fs::path(folder) / "index.html", "<html>" + tag);
    PutFile(fs::path(folder) / "report.md", "# " + tag);
    for (const std::string& name : extra) PutFile(fs::path(folder) / name, tag);
  };
}

// a pid that no process has any more: a child that exited and was reaped
int64_t DeadPid() {
  const pid_t child = ::fork();
  if (child == 0) ::_exit(0);
  int status = 0;
  ::waitpid(child, &status, 0);
  return child;
}

// QWR_TEST_REPORT_SWAP=rename for one scope
struct RenameSwap {
  RenameSwap() { ::setenv("QWR_TEST_REPORT_SWAP", "rename", 1); }
  ~RenameSwap() { ::unsetenv("QWR_TEST_REPORT_SWAP"); }
};

TEST_CASE("A report replaces its whole folder: no file of the older report survives") {
  const bool rename = GENERATE(false, true);
  std::optional<RenameSwap> swap;
  if (rename) swap.emplace();
  INFO((rename ? "two renames" : "one exchange"));
  const fs::path dir = test_util::TempDir("report_folder_whole");
  const fs::path out = dir / "report";
  WriteReportFolder(out.string(), Writer("A", {"degenerate_verdict.csv", "curve_Chain.svg"}));
  CHECK(Names(out) == std::set<std::string>{kReportMarker, "index.html", "report.md",
                                            "degenerate_verdict.csv", "curve_Chain.svg"});
  CHECK(ReadAll(out / kReportMarker) == kReportMarkerText);

  // a report of another database: the files it does not write are gone with the old folder
  WriteReportFolder(out.string(), Writer("B", {"curve_PointMass.svg"}));
  CHECK(Names(out) ==
        std::set<std::string>{kReportMarker, "index.html", "report.md", "curve_PointMass.svg"});
  CHECK(ReadAll(out / "index.html") == "<html>B");
  // and nothing is left beside it
  CHECK(Names(dir) == std::set<std::string>{"report"});
}

TEST_CASE("A report folder holding files no report wrote is refused and left as it was") {
  const fs::path dir = test_util::TempDir("report_folder_foreign");
  const fs::path out = dir / "mine";
  PutFile(out / "notes.txt", "keep me");
  PutFile(out / "index.html", "my page");
  PutFile(out / "report.md", "my notes");
  try {
    WriteReportFolder(out.string(), Writer("A"));
    FAIL("a folder with notes.txt was replaced");
  } catch (const core::UsageError& e) {
    const std::string what = e.what();
    INFO(what);
    CHECK(what.find("notes.txt") != std::string::npos);
    CHECK(what.find(kReportMarker) != std::string::npos);
  }
  CHECK(ReadAll(out / "notes.txt") == "keep me");
  CHECK(ReadAll(out / "index.html") == "my page");
  CHECK(Names(dir) == std::set<std::string>{"mine"});

  // a report a user added a file to: the file is kept, so the report is refused
  const fs::path marked = dir / "marked";
  WriteReportFolder(marked.string(), Writer("A"));
  PutFile(marked / "data.sqlite", "mine");
  CHECK_THROWS_WITH(WriteReportFolder(marked.string(), Writer("B")),
                    Catch::Contains("holds files that no report wrote (data.sqlite)"));
  CHECK(ReadAll(marked / "index.html") == "<html>A");

  // a file, a folder without a report, and the current folder are refused too
  PutFile(dir / "file", "x");
  CHECK_THROWS_AS(WriteReportFolder((dir / "file").string(), Writer("A")), core::UsageError);
  PutFile(dir / "nested" / "sub" / "index.html", "x");
  CHECK_THROWS_AS(WriteReportFolder((dir / "nested").string(), Writer("A")), core::UsageError);
  CHECK(fs::exists(dir / "nested" / "sub" / "index.html"));
  const fs::path here = fs::current_path();
  fs::create_directories(dir / "cwd" / "inner");
  fs::current_path(dir / "cwd" / "inner");
  CHECK_THROWS_AS(WriteReportFolder((dir / "cwd").string(), Writer("A")), core::UsageError);
  fs::current_path(here);
  CHECK(fs::exists(dir / "cwd" / "inner"));
}

TEST_CASE("An empty folder and an older report without the marker are replaced") {
  const fs::path dir = test_util::TempDir("report_folder_older");
  fs::create_directories(dir / "empty");
  WriteReportFolder((dir / "empty").string(), Writer("A"));
  CHECK(ReadAll(dir / "empty" / "index.html") == "<html>A");
  // what qwr report wrote before the marker: report files only
  const fs::path old = dir / "old";
  for (const char* name : {"index.html", "report.md", "runs.csv", "curve_X.svg", "paper_table.md"})
    PutFile(old / name, "old");
  WriteReportFolder(old.string(), Writer("B"));
  CHECK(Names(old) == std::set<std::string>{kReportMarker, "index.html", "report.md"});
  // and a report with a folder of clips
  WriteReportFolder(old.string(), Writer("C", {"videos/Hopper.webp"}));
  CHECK(fs::exists(old / "videos" / "Hopper.webp"));
  WriteReportFolder(old.string(), Writer("D"));
  CHECK(Names(old) == std::set<std::string>{kReportMarker, "index.html", "report.md"});
}

TEST_CASE("A failed report write leaves the old report as it was and no folder beside it") {
  const fs::path dir = test_util::TempDir("report_folder_failed");
  const fs::path out = dir / "report";
  WriteReportFolder(out.string(), Writer("A", {"runs.csv"}));
  try {
    WriteReportFolder(out.string(), [](const std::string& folder) {
      PutFile(fs::path(folder) / "index.html", "half");
      throw core::RuntimeError("cannot write " + folder + "/runs.csv: disk full");
    });
    FAIL("the failure was swallowed");
  } catch (const core::RuntimeError& e) {
    INFO(e.what());
    CHECK(std::string(e.what()).find(out.string() + " is unchanged") != std::string::npos);
  }
  CHECK(ReadAll(out / "index.html") == "<html>A");
  CHECK(ReadAll(out / "runs.csv") == "A");
  CHECK(Names(dir) == std::set<std::string>{"report"});
}

TEST_CASE("The temporary folders of dead report writers are removed, nothing else is") {
  const fs::path dir = test_util::TempDir("report_folder_leftovers");
  const fs::path out = dir / "report";
  const std::string host = core::HostName();
  const int64_t dead = DeadPid();
  const fs::path killed_new = dir / ("report.qwr-new." + host + "." + std::to_string(dead));
  const fs::path killed_old = dir / ("report.qwr-old." + host + "." + std::to_string(dead));
  PutFile(killed_new / kReportMarker, kReportMarkerText);
  PutFile(killed_new / "index.html", "half");
  PutFile(killed_old / kReportMarker, kReportMarkerText);
  // a live process's, another host's, and a user's folder that happens to match the pattern
  const fs::path live = dir / ("report.qwr-new." + host + "." + std::to_string(::getppid()));
  const fs::path other_host = dir / ("report.qwr-new.elsewhere." + std::to_string(dead));
  const fs::path user = dir / ("report.qwr-old." + host + "." + std::to_string(dead + 1000000));
  PutFile(live / kReportMarker, kReportMarkerText);
  PutFile(other_host / kReportMarker, kReportMarkerText);
  PutFile(user / "thesis.tex", "keep");
  WriteReportFolder(out.string(), Writer("A"));
  CHECK_FALSE(fs::exists(killed_new));
  CHECK_FALSE(fs::exists(killed_old));
  CHECK(fs::exists(live / kReportMarker));
  CHECK(fs::exists(other_host / kReportMarker));
  CHECK(ReadAll(user / "thesis.tex") == "keep");
}

TEST_CASE("A report through a symbolic link replaces the folder it points to; the link stays") {
  const fs::path dir = test_util::TempDir("report_folder_link");
  const fs::path real = dir / "real";
  WriteReportFolder(real.string(), Writer("A", {"old.csv"}));
  fs::create_directory_symlink(real, dir / "link");
  WriteReportFolder((dir / "link").string(), Writer("B"));
  CHECK(fs::is_symlink(dir / "link"));
  CHECK(ReadAll(dir / "link" / "index.html") == "<html>B");
  CHECK_FALSE(fs::exists(real / "old.csv"));
  CHECK(Names(dir) == std::set<std::string>{"link", "real"});
}

}  // namespace
}  // namespace qwr::reports
