#include "core/serialize.h"

#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>

#include "core/error.h"
#include "core/process.h"
#include "core/strings.h"
#include "tests/temp_dir.h"

namespace qwr::core {
namespace {

TEST_CASE("Writer and Reader round-trip values, strings, arrays and tags") {
  Writer w;
  w.Tag("section");
  w.U64(123);
  w.F64(-0.5);
  w.Str("text");
  w.Vec(std::vector<float>{1.5f, 2.5f});
  Reader r(w.bytes(), "mem");
  r.Tag("section");
  CHECK(r.U64() == 123);
  CHECK(r.F64() == -0.5);
  CHECK(r.Str() == "text");
  CHECK(r.Vec<float>() == std::vector<float>{1.5f, 2.5f});
  CHECK(r.AtEnd());
}

TEST_CASE("Reader rejects truncated data and wrong tags with the source named") {
  Writer w;
  w.Tag("a");
  w.U64(1);
  const std::string bytes = w.bytes();
  Reader wrong(bytes, "ckpt.bin");
  CHECK_THROWS_WITH(wrong.Tag("b"), Catch::Contains("ckpt.bin") && Catch::Contains("'b'"));
  Reader cut(std::string_view(bytes).substr(0, bytes.size() - 3), "ckpt.bin");
  cut.Tag("a");
  CHECK_THROWS_AS(cut.U64(), RuntimeError);
}

TEST_CASE("WriteFileAtomic replaces a file and leaves no temporary behind") {
  const testing::TempDir dir("atomic");
  const std::string path = dir / "f.bin";
  WriteFileAtomic(path, "one");
  WriteFileAtomic(path, "two");
  CHECK(ReadFile(path) == "two");
  int files = 0;
  for (auto& e : std::filesystem::directory_iterator(dir.path())) files += e.is_regular_file();
  CHECK(files == 1);
  CHECK_THROWS_AS(ReadFile(dir / "missing"), RuntimeError);
}

TEST_CASE("Terminal-safe text shows control characters as \\xHH") {
  CHECK(TerminalSafe("plain text") == "plain text");
  CHECK(TerminalSafe("a\x1b]0;x\x07"
                     "b") == "a\\x1b]0;x\\x07b");
  CHECK(TerminalSafe(std::string("\0\n\x7f", 3)) == "\\x00\\x0a\\x7f");
  CHECK(TerminalSafe("\xc3\xa9") == "\xc3\xa9");
  // issue 26, item 10: C1 controls and bidirectional overrides, isolates and marks
  CHECK(TerminalSafe("a\u202eb\u2066c\u2069d\u200fe\u061cf") ==
        "a\\u202eb\\u2066c\\u2069d\\u200fe\\u061cf");
  CHECK(TerminalSafe("x\u009b31m\u0085") == "x\\u009b31m\\u0085");
  // other characters of the same lead bytes stay: an en dash, a section sign, an ellipsis, and
  // a lead byte cut off at the end
  CHECK(TerminalSafe("\u2013 \u00a7 \u2026") == "\u2013 \u00a7 \u2026");
  CHECK(TerminalSafe("end\xe2\x80") == "end\xe2\x80");
}

TEST_CASE("CSV-safe text keeps numbers and defuses formulas") {
  for (const char* formula :
       {"=1+1", "+cmd", "-cmd|' /C calc'!A0", "@SUM(A1)", "\tx", "\rx", "-", "+"}) {
    INFO(formula);
    CHECK(CsvSafe(formula) == std::string("'") + formula);
  }
  for (const char* text : {"-3.5", "+2", "-1e-9", "-inf", "plain", "", "a=b", "0"}) {
    INFO(text);
    CHECK(CsvSafe(text) == text);
  }
}

TEST_CASE("A zombie or a reaped pid is gone; a live one is not") {
  CHECK_FALSE(ProcessIsGone(::getpid()));
  const pid_t child = ::fork();
  REQUIRE(child >= 0);
  if (child == 0) ::_exit(0);
  siginfo_t info{};
  REQUIRE(::waitid(P_PID, child, &info, WEXITED | WNOWAIT) == 0);
  CHECK(ProcessIsGone(child));  // a zombie: kill(pid, 0) still succeeds
  ::waitpid(child, nullptr, 0);
  CHECK(ProcessIsGone(child));
}

TEST_CASE("WriteFileAtomic writes under a temporary name that names host and pid") {
  const testing::TempDir dir("tmpname");
  const std::string path = dir / "f.ckpt";
  CHECK(TempPathFor(path) == path + ".tmp." + HostName() + "." + std::to_string(::getpid()));
  WriteFileAtomic(path, "x");
  CHECK(ReadFile(path) == "x");
  CHECK_FALSE(std::filesystem::exists(TempPathFor(path)));
  // stale temporaries: this host's dead pid goes, a live pid and another host's stay
  const pid_t child = ::fork();
  REQUIRE(child >= 0);
  if (child == 0) ::_exit(0);
  ::waitpid(child, nullptr, 0);
  const std::string dead = path + ".tmp." + HostName() + "." + std::to_string(child);
  const std::string live = TempPathFor(path);
  const std::string other = path + ".tmp.elsewhere.example." + std::to_string(child);
  const std::string not_ours = path + ".tmp." + HostName() + ".12x";
  for (const std::string& f : {dead, live, other, not_ours}) std::ofstream(f) << "partial";
  CHECK(RemoveStaleTemps(path) == 1);
  CHECK_FALSE(std::filesystem::exists(dead));
  CHECK(std::filesystem::exists(live));
  CHECK(std::filesystem::exists(other));
  CHECK(std::filesystem::exists(not_ours));
}

}  // namespace
}  // namespace qwr::core
