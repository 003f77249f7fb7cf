// MinAtar frames: the observation's channel grid as coloured cells, scaled up (each channel a
// colour of its own, a later channel drawn over an earlier one, empty cells black).
#ifndef QWR_RENDER_MINATAR_RENDERER_H_
#define QWR_RENDER_MINATAR_RENDERER_H_

#include <span>

#include "render/frame.h"

namespace qwr::render {

// The colour of `channel` (a fixed palette, repeated beyond its length).
Rgb ChannelColour(int channel);

// The frame of `obs`, a {channels, rows, columns} grid of 0/1 cells (row-major per channel),
// each cell `cell` x `cell` pixels, below a black band `top` pixels high (room for text).
Frame RenderGrid(std::span<const double> obs, int channels, int rows, int columns, int cell,
                 int top = 0);

}  // namespace qwr::render

#endif  // QWR_RENDER_MINATAR_RENDERER_H_
