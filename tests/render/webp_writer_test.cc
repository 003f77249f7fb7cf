// Animated WebP files (render/webp_writer.h), read back with libwebp's own demuxer and decoder.
#include "render/webp_writer.h"

#include <catch2/catch.hpp>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/serialize.h"
#include "tests/render/webp_decode.h"
#include "tests/temp_dir.h"

namespace qwr::render {
namespace {

using testing::Decode;
using testing::Decoded;

TEST_CASE("an animated WebP decodes with its frame count, size, timing and colours") {
  testing::TempDir dir("webp");
  const std::string path = (dir.path() / "clip.webp").string();
  AnimatedWebp webp(40, 30, 90);
  const std::vector<Rgb> colours = {{200, 30, 30}, {30, 200, 30}, {30, 30, 200}};
  for (const Rgb& c : colours) webp.Add(Frame(40, 30, c), 25);
  CHECK(webp.frames() == 3);
  webp.Write(path);
  const Decoded d = Decode(path);
  CHECK(d.width == 40);
  CHECK(d.height == 30);
  CHECK(d.frames == 3);
  CHECK(d.loops == 0);
  REQUIRE(d.rgba.size() == 3);
  CHECK(d.timestamps == std::vector<int>{25, 50, 75});  // each frame's end
  for (size_t f = 0; f < colours.size(); ++f) {
    // lossy: near the colour drawn
    const uint8_t* centre = d.rgba[f].data() + 4 * (15 * 40 + 20);
    CHECK(std::abs(centre[0] - colours[f].r) < 12);
    CHECK(std::abs(centre[1] - colours[f].g) < 12);
    CHECK(std::abs(centre[2] - colours[f].b) < 12);
  }
}

TEST_CASE("an animated WebP encoded in memory is the file Write writes") {
  testing::TempDir dir("webp");
  auto clip = [] {
    auto webp = std::make_unique<AnimatedWebp>(20, 10);
    webp->Add(Frame(20, 10, {10, 200, 10}), 40);
    webp->Add(Frame(20, 10, {200, 10, 10}), 40);
    return webp;
  };
  const std::string bytes = clip()->Encode();
  const std::string path = dir / "clip.webp";
  clip()->Write(path);
  CHECK(bytes == core::ReadFile(path));
  CHECK(Decode(path).frames == 2);
  CHECK_THROWS_AS(AnimatedWebp(20, 10).Encode(), core::RuntimeError);
}

TEST_CASE("an animated WebP refuses a frame of another size, and an empty one is not written") {
  testing::TempDir dir("webp");
  AnimatedWebp webp(40, 30);
  CHECK_THROWS_AS(webp.Add(Frame(30, 40), 25), core::RuntimeError);
  const std::string path = (dir.path() / "empty.webp").string();
  CHECK_THROWS_AS(webp.Write(path), core::RuntimeError);
  CHECK_FALSE(std::filesystem::exists(path));
}

}  // namespace
}  // namespace qwr::render
