// The OSMesa context loaded at run time, the model's visual settings and the tracking camera.
#include "render/mujoco_renderer.h"

#include <GL/osmesa.h>
#include <dlfcn.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <string>

#include "core/error.h"

namespace qwr::render {
namespace {

constexpr const char* kOsMesaLibrary = "libOSMesa.so.8";
constexpr int kMaxGeoms = 2000;

using CreateContextFn = OSMesaContext (*)(GLenum, GLint, GLint, GLint, OSMesaContext);
using MakeCurrentFn = GLboolean (*)(OSMesaContext, void*, GLenum, GLsizei, GLsizei);
using DestroyContextFn = void (*)(OSMesaContext);

[[noreturn]] void NoGl(const std::string& library, const std::string& why) {
  throw core::RuntimeError("cannot render MuJoCo frames: " + library + " " + why +
                           "; rendering needs OSMesa (Debian package libosmesa6, installed by " +
                           "scripts/setup.sh through libosmesa6-dev)");
}

// the body the camera follows: the torso, else the first body after the world
int TrackedBody(const mjModel* model) {
  const int torso = mj_name2id(model, mjOBJ_BODY, "torso");
  return torso >= 0 ? torso : std::min(1, model->nbody - 1);
}

// marks across the floor every half metre around the tracked body, so that a tracking camera
// shows the body moving over the ground (the models' floors carry no texture)
void AddFloorMarks(const mjData* data, int body, mjvScene& scene) {
  constexpr double kSpacing = 0.5;
  constexpr int kMarks = 12;
  const double centre = std::floor(data->xpos[3 * body] / kSpacing) * kSpacing;
  const mjtNum size[3] = {0.02, 3.0, 0.001};
  const float rgba[4] = {0.2f, 0.22f, 0.28f, 1.0f};
  for (int k = -kMarks; k <= kMarks && scene.ngeom < scene.maxgeom; ++k) {
    const mjtNum pos[3] = {centre + k * kSpacing, 0.0, 0.0};
    mjv_initGeom(&scene.geoms[scene.ngeom++], mjGEOM_BOX, size, pos, nullptr, rgba);
  }
}

}  // namespace

struct MujocoRenderer::Gl {
  void* library = nullptr;
  OSMesaContext context = nullptr;
  DestroyContextFn destroy = nullptr;
  std::vector<unsigned char> buffer;  // OSMesa's own colour buffer (the window framebuffer)

  Gl(int width, int height) {
    const char* chosen = std::getenv("QWR_OSMESA_LIBRARY");
    const std::string name = chosen != nullptr && *chosen != 0 ? chosen : kOsMesaLibrary;
    // global, so that libmujoco finds it among the loaded libraries
    library = dlopen(name.c_str(), RTLD_NOW | RTLD_GLOBAL);
    if (library == nullptr) NoGl(name, std::string("cannot be loaded (") + dlerror() + ")");
    auto create = reinterpret_cast<CreateContextFn>(dlsym(library, "OSMesaCreateContextExt"));
    auto make_current = reinterpret_cast<MakeCurrentFn>(dlsym(library, "OSMesaMakeCurrent"));
    destroy = reinterpret_cast<DestroyContextFn>(dlsym(library, "OSMesaDestroyContext"));
    if (create == nullptr || make_current == nullptr || destroy == nullptr) {
      NoGl(name, "lacks the OSMesa functions");
    }
    context = create(OSMESA_RGBA, 24, 8, 0, nullptr);
    if (context == nullptr) NoGl(name, "gives no OSMesa context");
    buffer.resize(static_cast<size_t>(width) * height * 4);
    if (!make_current(context, buffer.data(), GL_UNSIGNED_BYTE, width, height)) {
      NoGl(name, "cannot make its context current");
    }
  }
  ~Gl() { destroy(context); }
  Gl(const Gl&) = delete;
  Gl& operator=(const Gl&) = delete;
};

MujocoRenderer::MujocoRenderer(const mjModel* model, int width, int height)
    : gl_(std::make_unique<Gl>(width, height)), width_(width), height_(height) {
  model_ = mj_copyModel(nullptr, model);
  data_ = mj_makeData(model_);
  // the offscreen buffer of the frame size; light, as the models declare none
  model_->vis.global.offwidth = width;
  model_->vis.global.offheight = height;
  model_->vis.headlight.ambient[0] = model_->vis.headlight.ambient[1] =
      model_->vis.headlight.ambient[2] = 0.4f;
  model_->vis.headlight.diffuse[0] = model_->vis.headlight.diffuse[1] =
      model_->vis.headlight.diffuse[2] = 0.6f;
  // the bodies in gym's tan, the floor a blue-grey
  for (int g = 0; g < model_->ngeom; ++g) {
    const bool floor = model_->geom_type[g] == mjGEOM_PLANE;
    const float rgba[4] = {floor ? 0.35f : 0.8f, floor ? 0.4f : 0.6f, floor ? 0.5f : 0.4f, 1.0f};
    std::copy(rgba, rgba + 4, model_->geom_rgba + 4 * g);
  }
  mjv_defaultScene(&scene_);
  mjv_defaultOption(&option_);
  mjr_defaultContext(&context_);
  mjv_makeScene(model_, &scene_, kMaxGeoms);
  mjr_makeContext(model_, &context_, mjFONTSCALE_100);
  mjr_setBuffer(mjFB_OFFSCREEN, &context_);
  if (context_.currentBuffer != mjFB_OFFSCREEN) {
    NoGl(kOsMesaLibrary, "gives no offscreen framebuffer");
  }
  // gym v4's walker cameras: tracking, 3 m away (further for larger models), 20 degrees down
  mjv_defaultCamera(&camera_);
  camera_.type = mjCAMERA_TRACKING;
  camera_.trackbodyid = TrackedBody(model_);
  camera_.distance = std::max(3.0, 1.2 * model_->stat.extent);
  camera_.elevation = -20;
  pixels_.resize(static_cast<size_t>(width) * height * 3);
}

MujocoRenderer::~MujocoRenderer() {
  mjr_freeContext(&context_);
  mjv_freeScene(&scene_);
  mj_deleteData(data_);
  mj_deleteModel(model_);
}

Frame MujocoRenderer::Render(const mjData* data) {
  mj_copyData(data_, model_, data);
  // MuJoCo's tracking camera follows the body through a low-pass filter: it starts at the body
  if (!camera_placed_) {
    std::copy_n(data_->subtree_com + 3 * camera_.trackbodyid, 3, camera_.lookat);
    camera_placed_ = true;
  }
  mjv_updateScene(model_, data_, &option_, nullptr, &camera_, mjCAT_ALL, &scene_);
  AddFloorMarks(data_, camera_.trackbodyid, scene_);
  const mjrRect viewport = {0, 0, width_, height_};
  mjr_render(viewport, &scene_, &context_);
  mjr_readPixels(pixels_.data(), nullptr, viewport, &context_);
  // OpenGL's rows start at the bottom
  Frame frame(width_, height_);
  const size_t row = static_cast<size_t>(width_) * 3;
  for (int y = 0; y < height_; ++y) {
    std::copy_n(pixels_.data() + (height_ - 1 - y) * row, row, frame.rgb.data() + y * row);
  }
  return frame;
}

}  // namespace qwr::render
