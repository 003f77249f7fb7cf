// Animated WebP files (render/webp_writer.h), read back with libwebp's own demuxer and decoder.
#include "render/webp_writer.h"

#include <webp/demux.h>

#include <catch2/catch.hpp>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "core/error.h"
#include "tests/temp_dir.h"

namespace qwr::render {
namespace {

struct Decoded {
  int width = 0, height = 0, frames = 0, loops = -1;
  std::vector<int> timestamps;
  std::vector<std::vector<uint8_t>> rgba;
};

Decoded Decode(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  const std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)), {});
  const WebPData data = {bytes.data(), bytes.size()};
  WebPAnimDecoderOptions options;
  REQUIRE(WebPAnimDecoderOptionsInit(&options));
  options.color_mode = MODE_RGBA;
  WebPAnimDecoder* decoder = WebPAnimDecoderNew(&data, &options);
  REQUIRE(decoder != nullptr);
  WebPAnimInfo info;
  REQUIRE(WebPAnimDecoderGetInfo(decoder, &info));
  Decoded out;
  out.width = static_cast<int>(info.canvas_width);
  out.height = static_cast<int>(info.canvas_height);
  out.frames = static_cast<int>(info.frame_count);
  out.loops = static_cast<int>(info.loop_count);
  while (WebPAnimDecoderHasMoreFrames(decoder)) {
    uint8_t* pixels = nullptr;
    int timestamp = 0;
    REQUIRE(WebPAnimDecoderGetNext(decoder, &pixels, &timestamp));
    out.timestamps.push_back(timestamp);
    out.rgba.emplace_back(pixels, pixels + 4 * out.width * out.height);
  }
  WebPAnimDecoderDelete(decoder);
  return out;
}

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
