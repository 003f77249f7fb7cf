// Animated WebP files read back with libwebp's own demuxer and decoder (the writer,
// render/webp_writer.h, links only the encoder): canvas, frame count, loop count, each frame's
// end time and its RGBA pixels.
#ifndef QWR_TESTS_RENDER_WEBP_DECODE_H_
#define QWR_TESTS_RENDER_WEBP_DECODE_H_

#include <webp/demux.h>

#include <catch2/catch.hpp>
#include <cstdint>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace qwr::testing {

struct Decoded {
  int width = 0, height = 0, frames = 0, loops = -1;
  std::vector<int> timestamps;
  std::vector<std::vector<uint8_t>> rgba;
};

inline Decoded Decode(const std::string& path) {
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

}  // namespace qwr::testing

#endif  // QWR_TESTS_RENDER_WEBP_DECODE_H_
