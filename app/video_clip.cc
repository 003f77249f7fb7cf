// The frames of a played policy: one renderer per env kind, the text band, the WebP encoder.
#include "app/video_clip.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <optional>

#include "core/error.h"
#include "envs/minatar/minatar_env.h"
#include "envs/mujoco/mujoco_env.h"
#include "render/frame.h"
#include "render/minatar_renderer.h"
#include "render/mujoco_renderer.h"
#include "render/webp_writer.h"

namespace qwr::app {
namespace {

constexpr int kVideoWidth = 480, kVideoHeight = 360;  // MuJoCo frames
constexpr int kGridCell = 32;                         // MinAtar: 10 x 10 cells of 32 pixels
constexpr int kMinFrameMs = 20;                       // browsers slow shorter frames down
constexpr int kMinAtarStepMs = 100;
// the text band on top of every frame: 5-pixel glyphs at scale 3 between two margins
constexpr int kTextScale = 3, kTextMargin = 6;
constexpr int kBandHeight = 5 * kTextScale + 2 * kTextMargin;

// one env's frames: its renderer, and how often and how long a frame is shown
class EnvFrames {
 public:
  explicit EnvFrames(const envs::Env& env) {
    if (const auto* mujoco = dynamic_cast<const envs::MujocoEnv*>(&env)) {
      renderer_ =
          std::make_unique<render::MujocoRenderer>(mujoco->model(), kVideoWidth, kVideoHeight);
      const double step_ms = 1000 * mujoco->dt();
      stride_ = std::max(1, static_cast<int>(std::ceil(kMinFrameMs / step_ms)));
      frame_ms_ = static_cast<int>(std::lround(stride_ * step_ms));
      width_ = kVideoWidth;
      height_ = kVideoHeight;
    } else if (dynamic_cast<const envs::MinAtarEnv*>(&env) != nullptr) {
      frame_ms_ = kMinAtarStepMs;
      // the text goes above the grid, not over its top row
      width_ = envs::kMinAtarGrid * kGridCell;
      height_ = kBandHeight + width_;
    } else {
      throw core::UsageError("qwr video renders MuJoCo and MinAtar envs; " + env.spec().name +
                             " (" + env.spec().suite + ") has no renderer");
    }
  }

  int width() const { return width_; }
  int height() const { return height_; }
  int frame_ms() const { return frame_ms_; }
  // a frame every stride steps, and the last of what is shown
  bool Shows(int step, bool last) const { return last || step % stride_ == 0; }

  render::Frame Draw(const envs::Env& env) const {
    if (renderer_) return renderer_->Render(dynamic_cast<const envs::MujocoEnv&>(env).data());
    const std::vector<int>& shape = env.spec().obs_shape;
    return render::RenderGrid(env.obs(), shape[0], shape[1], shape[2], kGridCell, kBandHeight);
  }

 private:
  std::unique_ptr<render::MujocoRenderer> renderer_;
  int stride_ = 1, frame_ms_ = kMinAtarStepMs, width_ = 0, height_ = 0;
};

// "ep 1/2  return 123.4  step 56" on a dark band at the top
void DrawOverlay(render::Frame& frame, int episode, int episodes, double ret, int step) {
  const std::string text = episodes > 1 ? fmt::format("ep {}/{}  return {:.1f}  step {}",
                                                      episode + 1, episodes, ret, step)
                                        : fmt::format("return {:.1f}  step {}", ret, step);
  render::FillRect(frame, 0, 0, frame.width, kBandHeight, {0, 0, 0});
  render::DrawText(frame, kTextMargin, kTextMargin, text, kTextScale, {255, 255, 255});
}

}  // namespace

Clip PlayClip(harness::Experiment& experiment, const ClipOptions& options) {
  std::optional<EnvFrames> frames;
  std::optional<render::AnimatedWebp> webp;
  Clip clip;
  for (int e = 0; e < options.episodes; ++e) {
    int64_t length = 0;
    const double ret = experiment.PlayEvalEpisode(
        e, [&](const envs::Env& env, int step, double so_far, bool done) {
          length = step;
          if (!frames) {
            frames.emplace(env);
            webp.emplace(frames->width(), frames->height());
          }
          // past max_steps the episode is played on for its return, without frames
          const bool cut = options.max_steps > 0 && step >= options.max_steps;
          if ((cut && step > options.max_steps) || !frames->Shows(step, done || cut)) return;
          render::Frame frame = frames->Draw(env);
          DrawOverlay(frame, e, options.episodes, so_far, step);
          webp->Add(frame, frames->frame_ms());
        });
    clip.returns.push_back(ret);
    clip.lengths.push_back(length);
  }
  clip.frames = webp->frames();
  clip.webp = webp->Encode();
  return clip;
}

}  // namespace qwr::app
