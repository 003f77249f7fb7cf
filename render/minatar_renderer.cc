// The palette and the grid.
#include "render/minatar_renderer.h"

#include <array>

namespace qwr::render {

Rgb ChannelColour(int channel) {
  // distinct, bright on black
  constexpr std::array<Rgb, 10> kPalette = {{{230, 25, 75},
                                             {60, 180, 75},
                                             {255, 225, 25},
                                             {0, 130, 200},
                                             {245, 130, 48},
                                             {145, 30, 180},
                                             {70, 240, 240},
                                             {240, 50, 230},
                                             {210, 245, 60},
                                             {250, 190, 212}}};
  return kPalette[static_cast<size_t>(channel) % kPalette.size()];
}

Frame RenderGrid(std::span<const double> obs, int channels, int rows, int columns, int cell,
                 int top) {
  Frame frame(columns * cell, top + rows * cell);
  for (int c = 0; c < channels; ++c) {
    for (int r = 0; r < rows; ++r) {
      for (int x = 0; x < columns; ++x) {
        if (obs[(static_cast<size_t>(c) * rows + r) * columns + x] != 0) {
          FillRect(frame, x * cell, top + r * cell, cell, cell, ChannelColour(c));
        }
      }
    }
  }
  return frame;
}

}  // namespace qwr::render
