// MuJoCo's offscreen renderer (render/mujoco_renderer.h) on Hopper, and the error of a machine
// without OSMesa.
#include "render/mujoco_renderer.h"

#include <stdlib.h>

#include <catch2/catch.hpp>
#include <string>
#include <vector>

#include "core/error.h"
#include "envs/mujoco/mujoco_env.h"
#include "envs/registry.h"

namespace qwr::render {
namespace {

// the share of channel values that differ between two frames of one size
double Changed(const Frame& a, const Frame& b) {
  size_t n = 0;
  for (size_t i = 0; i < a.rgb.size(); ++i) n += a.rgb[i] != b.rgb[i];
  return static_cast<double>(n) / static_cast<double>(a.rgb.size());
}

TEST_CASE("a rendered Hopper frame is not blank and changes between steps") {
  auto env = envs::MakeEnv("Hopper");
  auto& hopper = dynamic_cast<envs::MujocoEnv&>(*env);
  env->Reset(1);
  MujocoRenderer renderer(hopper.model(), 160, 120);
  const Frame first = renderer.Render(hopper.data());
  CHECK(first.width == 160);
  CHECK(first.height == 120);
  CHECK(PixelVariance(first) > 100);
  // the same state gives the same frame
  CHECK(Changed(first, renderer.Render(hopper.data())) == 0);
  // the thigh bends: the body moves in the picture
  const std::vector<double> action = {0.4, -0.4, 0.4};
  for (int i = 0; i < 15; ++i) env->Step(action);
  const Frame later = renderer.Render(hopper.data());
  CHECK(PixelVariance(later) > 100);
  CHECK(Changed(first, later) > 0.005);
}

TEST_CASE("a machine without OSMesa gets an error naming the library and its package") {
  auto env = envs::MakeEnv("Hopper");
  auto& hopper = dynamic_cast<envs::MujocoEnv&>(*env);
  setenv("QWR_OSMESA_LIBRARY", "/nonexistent/libOSMesa.so.8", 1);
  std::string message;
  try {
    MujocoRenderer renderer(hopper.model(), 64, 48);
  } catch (const core::RuntimeError& e) {
    message = e.what();
  }
  unsetenv("QWR_OSMESA_LIBRARY");
  CHECK_THAT(message, Catch::Contains("/nonexistent/libOSMesa.so.8") &&
                          Catch::Contains("cannot be loaded") && Catch::Contains("libosmesa6"));
}

}  // namespace
}  // namespace qwr::render
