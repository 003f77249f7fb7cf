// Frames, the bitmap font and MinAtar's grids (render/frame.h, render/minatar_renderer.h).
#include "render/frame.h"

#include <catch2/catch.hpp>
#include <vector>

#include "envs/minatar/minatar_env.h"
#include "envs/registry.h"
#include "render/minatar_renderer.h"

namespace qwr::render {
namespace {

bool Same(Rgb a, Rgb b) { return a.r == b.r && a.g == b.g && a.b == b.b; }

int CountColour(const Frame& frame, Rgb c) {
  int n = 0;
  for (int y = 0; y < frame.height; ++y) {
    for (int x = 0; x < frame.width; ++x) n += Same(frame.At(x, y), c);
  }
  return n;
}

TEST_CASE("frames are filled, clipped and blank frames have no variance") {
  Frame frame(8, 4, {10, 20, 30});
  CHECK(frame.rgb.size() == 8 * 4 * 3);
  CHECK(Same(frame.At(7, 3), {10, 20, 30}));
  CHECK(PixelVariance(frame) > 0);  // three different channel values
  Frame black(8, 4);
  CHECK(PixelVariance(black) == 0);
  FillRect(black, 6, 2, 10, 10, {255, 0, 0});  // clipped at the frame's edge
  CHECK(CountColour(black, {255, 0, 0}) == 2 * 2);
  black.Set(-1, 100, {1, 1, 1});  // outside: ignored
  CHECK(CountColour(black, {1, 1, 1}) == 0);
}

TEST_CASE("text is drawn in the font, scaled, and unknown characters are blanks") {
  Frame frame(64, 16);
  const int width = DrawText(frame, 1, 1, "1", 2, {255, 255, 255});
  CHECK(width == TextWidth("1", 2));
  // the glyph of '1' has 1 + 2 + 1 + 1 + 3 = 8 pixels, each 2 x 2
  CHECK(CountColour(frame, {255, 255, 255}) == 8 * 4);
  Frame other(64, 16);
  DrawText(other, 1, 1, "return 12.5  step 3", 1, {255, 255, 255});
  CHECK(CountColour(other, {255, 255, 255}) > 40);
  Frame blank(64, 16);
  DrawText(blank, 1, 1, "#?", 2, {255, 255, 255});
  CHECK(PixelVariance(blank) == 0);
}

TEST_CASE("a MinAtar grid is drawn as coloured cells of the expected size") {
  auto env = envs::MakeEnv("Breakout");
  env->Reset(3);
  const std::vector<int>& shape = env->spec().obs_shape;
  REQUIRE(shape.size() == 3);
  const int cell = 8;
  const Frame frame = RenderGrid(env->obs(), shape[0], shape[1], shape[2], cell);
  CHECK(frame.width == shape[2] * cell);
  CHECK(frame.height == shape[1] * cell);
  // every set cell of the last channel that draws it is its channel's colour, the rest black
  std::vector<int> expected(shape[0], 0);
  int empty = 0;
  for (int r = 0; r < shape[1]; ++r) {
    for (int x = 0; x < shape[2]; ++x) {
      int top = -1;
      for (int c = 0; c < shape[0]; ++c) {
        if (env->obs()[(c * shape[1] + r) * shape[2] + x] != 0) top = c;
      }
      const Rgb pixel = frame.At(x * cell + cell / 2, r * cell + cell / 2);
      if (top < 0) {
        ++empty;
        CHECK(Same(pixel, {0, 0, 0}));
      } else {
        ++expected[top];
        CHECK(Same(pixel, ChannelColour(top)));
      }
    }
  }
  CHECK(empty < shape[1] * shape[2]);  // Breakout starts with bricks, a paddle and a ball
  CHECK(CountColour(frame, {0, 0, 0}) == empty * cell * cell);
  // a band on top: the grid moves down by its height
  const Frame banded = RenderGrid(env->obs(), shape[0], shape[1], shape[2], cell, 5);
  CHECK(banded.height == 5 + shape[1] * cell);
  CHECK(CountColour(banded, {0, 0, 0}) == empty * cell * cell + 5 * banded.width);
  for (int c = 0; c < shape[0]; ++c) {
    CHECK(CountColour(frame, ChannelColour(c)) == expected[c] * cell * cell);
  }
}

}  // namespace
}  // namespace qwr::render
