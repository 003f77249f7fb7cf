// An RGB image (the frames of `qwr video`) and what is drawn on it: filled rectangles and text
// in a small built-in bitmap font (digits, a few lowercase letters and punctuation).
#ifndef QWR_RENDER_FRAME_H_
#define QWR_RENDER_FRAME_H_

#include <cstdint>
#include <string_view>
#include <vector>

namespace qwr::render {

struct Rgb {
  uint8_t r = 0, g = 0, b = 0;
};

// Row-major, top row first, three bytes per pixel.
struct Frame {
  int width = 0, height = 0;
  std::vector<uint8_t> rgb;

  Frame() = default;
  Frame(int w, int h, Rgb fill = {});
  Rgb At(int x, int y) const;
  void Set(int x, int y, Rgb c);  // pixels outside the frame are ignored
};

// Fills the rectangle [x, x + w) x [y, y + h), clipped to the frame.
void FillRect(Frame& frame, int x, int y, int w, int h, Rgb c);

// Draws `text` with its top left corner at (x, y), each font pixel a `scale` x `scale` square;
// characters the font lacks are drawn as blanks. Returns the width drawn.
int DrawText(Frame& frame, int x, int y, std::string_view text, int scale, Rgb c);

// The width DrawText takes for `text`.
int TextWidth(std::string_view text, int scale);

// The variance of every channel value of the frame (a blank frame has 0).
double PixelVariance(const Frame& frame);

}  // namespace qwr::render

#endif  // QWR_RENDER_FRAME_H_
