// A restored run's policy played as it is evaluated and drawn as an animated WebP: what
// `qwr video` writes to a file and `qwr report --videos` puts into the report. MuJoCo envs are
// rendered by MuJoCo's offscreen renderer (render/mujoco_renderer.h), MinAtar envs as their
// channel grids (render/minatar_renderer.h); the episode, its return and its step are drawn on
// every frame.
#ifndef QWR_APP_VIDEO_CLIP_H_
#define QWR_APP_VIDEO_CLIP_H_

#include <cstdint>
#include <string>
#include <vector>

#include "harness/experiment.h"

namespace qwr::app {

struct ClipOptions {
  int episodes = 1;       // evaluation episodes 0, 1, ..., played one after another
  int64_t max_steps = 0;  // frames of each episode's first max_steps steps only (0: all)
};

struct Clip {
  std::string webp;              // the animated WebP file's bytes
  std::vector<double> returns;   // each whole episode's return (also past max_steps)
  std::vector<int64_t> lengths;  // and its steps
  int frames = 0;
};

// Plays evaluation episodes of `experiment` deterministically. core::UsageError for an env
// without a renderer ("NAME (SUITE) has no renderer"); core::RuntimeError when libOSMesa cannot
// be loaded (naming it and its package) or libwebp fails.
Clip PlayClip(harness::Experiment& experiment, const ClipOptions& options);

}  // namespace qwr::app

#endif  // QWR_APP_VIDEO_CLIP_H_
