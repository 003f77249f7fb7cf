// Frames, rectangles and the 3x5 bitmap font.
#include "render/frame.h"

#include <algorithm>
#include <array>

namespace qwr::render {
namespace {

constexpr int kGlyphWidth = 3, kGlyphHeight = 5;

struct Glyph {
  char c;
  // five rows of three bits, the leftmost pixel the highest bit
  std::array<uint8_t, kGlyphHeight> rows;
};

// the characters of the overlay ("return 123.4  step 56"), digits and a little more
constexpr std::array<Glyph, 31> kGlyphs = {{
    {'0', {7, 5, 5, 5, 7}}, {'1', {2, 6, 2, 2, 7}}, {'2', {7, 1, 7, 4, 7}}, {'3', {7, 1, 7, 1, 7}},
    {'4', {5, 5, 7, 1, 1}}, {'5', {7, 4, 7, 1, 7}}, {'6', {7, 4, 7, 5, 7}}, {'7', {7, 1, 1, 1, 1}},
    {'8', {7, 5, 7, 5, 7}}, {'9', {7, 5, 7, 1, 7}}, {'.', {0, 0, 0, 0, 2}}, {'-', {0, 0, 7, 0, 0}},
    {':', {0, 2, 0, 2, 0}}, {'/', {1, 1, 2, 4, 4}}, {'a', {0, 7, 1, 7, 7}}, {'d', {1, 1, 7, 5, 7}},
    {'e', {7, 5, 7, 4, 7}}, {'i', {2, 0, 2, 2, 2}}, {'l', {6, 2, 2, 2, 7}}, {'n', {0, 6, 5, 5, 5}},
    {'o', {0, 7, 5, 5, 7}}, {'p', {7, 5, 7, 4, 4}}, {'r', {0, 7, 4, 4, 4}}, {'s', {0, 3, 4, 1, 6}},
    {'t', {4, 7, 4, 4, 7}}, {'u', {0, 5, 5, 5, 7}}, {'v', {0, 5, 5, 5, 2}}, {'c', {0, 7, 4, 4, 7}},
    {'m', {0, 7, 7, 5, 5}}, {'x', {0, 5, 2, 2, 5}}, {'=', {0, 7, 0, 7, 0}},
}};

const Glyph* Find(char c) {
  for (const Glyph& g : kGlyphs) {
    if (g.c == c) return &g;
  }
  return nullptr;
}

}  // namespace

Frame::Frame(int w, int h, Rgb fill) : width(w), height(h), rgb(static_cast<size_t>(w) * h * 3) {
  for (size_t i = 0; i < rgb.size(); i += 3) {
    rgb[i] = fill.r;
    rgb[i + 1] = fill.g;
    rgb[i + 2] = fill.b;
  }
}

Rgb Frame::At(int x, int y) const {
  const size_t i = (static_cast<size_t>(y) * width + x) * 3;
  return {rgb[i], rgb[i + 1], rgb[i + 2]};
}

void Frame::Set(int x, int y, Rgb c) {
  if (x < 0 || y < 0 || x >= width || y >= height) return;
  const size_t i = (static_cast<size_t>(y) * width + x) * 3;
  rgb[i] = c.r;
  rgb[i + 1] = c.g;
  rgb[i + 2] = c.b;
}

void FillRect(Frame& frame, int x, int y, int w, int h, Rgb c) {
  const int x0 = std::max(x, 0), x1 = std::min(x + w, frame.width);
  const int y0 = std::max(y, 0), y1 = std::min(y + h, frame.height);
  for (int yy = y0; yy < y1; ++yy) {
    for (int xx = x0; xx < x1; ++xx) frame.Set(xx, yy, c);
  }
}

int TextWidth(std::string_view text, int scale) {
  return static_cast<int>(text.size()) * (kGlyphWidth + 1) * scale;
}

int DrawText(Frame& frame, int x, int y, std::string_view text, int scale, Rgb c) {
  int cx = x;
  for (char ch : text) {
    if (const Glyph* g = Find(ch)) {
      for (int row = 0; row < kGlyphHeight; ++row) {
        for (int col = 0; col < kGlyphWidth; ++col) {
          if ((g->rows[row] >> (kGlyphWidth - 1 - col)) & 1) {
            FillRect(frame, cx + col * scale, y + row * scale, scale, scale, c);
          }
        }
      }
    }
    cx += (kGlyphWidth + 1) * scale;
  }
  return cx - x;
}

double PixelVariance(const Frame& frame) {
  if (frame.rgb.empty()) return 0;
  double sum = 0, sq = 0;
  for (uint8_t v : frame.rgb) {
    sum += v;
    sq += static_cast<double>(v) * v;
  }
  const double n = static_cast<double>(frame.rgb.size());
  const double mean = sum / n;
  return sq / n - mean * mean;
}

}  // namespace qwr::render
