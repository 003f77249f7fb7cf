// MuJoCo's own renderer (mjr_* of libmujoco 2.2.2) into an offscreen OSMesa context: frames of
// a simulation as gym's render_mode="rgb_array" gives them, a camera tracking the torso.
//
// Debian's libmujoco finds its GL functions in an already loaded libOSMesa, libEGL or libGL
// (dl_iterate_phdr). The renderer loads libOSMesa.so.8 (Debian package libosmesa6) with dlopen,
// creates a context and makes it current before mjr_makeContext. $QWR_OSMESA_LIBRARY names
// another file to load instead (a test hides the library this way).
#ifndef QWR_RENDER_MUJOCO_RENDERER_H_
#define QWR_RENDER_MUJOCO_RENDERER_H_

#include <mujoco/mujoco.h>

#include <memory>
#include <vector>

#include "render/frame.h"

namespace qwr::render {

class MujocoRenderer {
 public:
  // Renders `model` (copied: the renderer changes only its copy's visual settings) at
  // width x height. core::RuntimeError naming the library and its package when libOSMesa
  // cannot be loaded or gives no context.
  MujocoRenderer(const mjModel* model, int width, int height);
  ~MujocoRenderer();
  MujocoRenderer(const MujocoRenderer&) = delete;
  MujocoRenderer& operator=(const MujocoRenderer&) = delete;

  // The frame of the simulation state `data` (of the model given; copied, never changed).
  Frame Render(const mjData* data);

 private:
  struct Gl;  // the OSMesa library, its context and its colour buffer
  std::unique_ptr<Gl> gl_;
  int width_, height_;
  mjModel* model_ = nullptr;
  mjData* data_ = nullptr;
  mjvScene scene_;
  mjvCamera camera_;
  mjvOption option_;
  mjrContext context_;
  bool camera_placed_ = false;  // the first frame puts the camera's lookat at the body
  std::vector<unsigned char> pixels_;
};

}  // namespace qwr::render

#endif  // QWR_RENDER_MUJOCO_RENDERER_H_
