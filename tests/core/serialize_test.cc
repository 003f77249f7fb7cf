#include "core/serialize.h"

#include <catch2/catch.hpp>
#include <filesystem>

#include "core/error.h"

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
  const auto dir = std::filesystem::temp_directory_path() / "qwr_atomic_test";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "f.bin").string();
  WriteFileAtomic(path, "one");
  WriteFileAtomic(path, "two");
  CHECK(ReadFile(path) == "two");
  int files = 0;
  for (auto& e : std::filesystem::directory_iterator(dir)) files += e.is_regular_file();
  CHECK(files == 1);
  CHECK_THROWS_AS(ReadFile((dir / "missing").string()), RuntimeError);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace qwr::core
