// qwr video RUN: the policy of a run's latest checkpoint (or --checkpoint), played as it is
// evaluated (deterministic, on the evaluation episodes' seeds), written as an animated WebP with
// the episode, its return and its step drawn on every frame. MuJoCo envs are rendered by
// MuJoCo's offscreen renderer (render/mujoco_renderer.h), MinAtar envs as their channel grids
// (render/minatar_renderer.h).
//
// Exit codes: 0 written; 2 for a bad flag, an unknown run or an env that has no renderer; 1 for
// a run without a checkpoint, a damaged checkpoint or a machine without OSMesa.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "app/commands.h"
#include "core/error.h"
#include "core/provenance.h"
#include "core/strings.h"
#include "db/store.h"
#include "envs/minatar/minatar_env.h"
#include "envs/mujoco/mujoco_env.h"
#include "harness/checkpoint.h"
#include "harness/experiment.h"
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

// the flags of qwr video
struct VideoFlags {
  std::string run;
  std::string db = "results.sqlite";
  std::string episodes = "1";
  std::string out;         // default: RUN_ID.webp
  std::string checkpoint;  // default: the run's own
};

// the run's experiment restored from its checkpoint, ready to play
struct RestoredRun {
  db::RunRecord run;
  std::unique_ptr<harness::Experiment> experiment;
};

RestoredRun RestoreForVideo(const VideoFlags& flags) {
  db::Store store = OpenExisting(flags.db);
  RestoredRun out{*store.GetRun(store.FindRunId(flags.run)), nullptr};
  const db::RunRecord& run = out.run;
  const std::string path = flags.checkpoint.empty() ? run.checkpoint_path : flags.checkpoint;
  if (path.empty() || !std::filesystem::exists(path)) {
    throw core::RuntimeError(
        "run " + run.run_id + " has no checkpoint to play" +
        (path.empty() ? std::string(" (it records none)") : " (expected at " + path + ")") +
        "; give one with --checkpoint PATH");
  }
  const algorithms::AlgoConfig config{run.algo, run.preset, run.env, run.suite, run.settings, 0};
  out.experiment = harness::BuildExperiment(config, run.seed, run.budget_steps, 1);
  harness::ReadCheckpoint(path, run.run_id, core::CurrentResultsVersions(run.algo, run.suite),
                          *out.experiment);
  return out;
}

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
  // a frame every stride steps, and the episode's last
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

int RunVideo(const VideoFlags& flags) {
  const int episodes =
      static_cast<int>(ParseIntFlag("--episodes", flags.episodes, /*lo=*/1, /*hi=*/1000));
  RestoredRun restored = RestoreForVideo(flags);
  const std::string out = flags.out.empty() ? restored.run.run_id + ".webp" : flags.out;
  std::optional<EnvFrames> frames;
  std::optional<render::AnimatedWebp> webp;
  std::string returns;
  for (int e = 0; e < episodes; ++e) {
    const double ret = restored.experiment->PlayEvalEpisode(
        e, [&](const envs::Env& env, int step, double so_far, bool done) {
          if (!frames) {
            frames.emplace(env);
            webp.emplace(frames->width(), frames->height());
          }
          if (!frames->Shows(step, done)) return;
          render::Frame frame = frames->Draw(env);
          DrawOverlay(frame, e, episodes, so_far, step);
          webp->Add(frame, frames->frame_ms());
        });
    returns += fmt::format("{}{:.1f}", e ? ", " : "", ret);
  }
  webp->Write(out);
  fmt::print("{}: {} {} seed {} after {} env steps, {} episode{} (return {}), {} frames\n", out,
             core::TerminalSafe(restored.run.label), core::TerminalSafe(restored.run.env),
             restored.run.seed, restored.experiment->env_steps(), episodes, episodes > 1 ? "s" : "",
             returns, webp->frames());
  return 0;
}

}  // namespace

void AddVideoCommands(CLI::App& app) {
  CLI::App* sub = app.add_subcommand(
      "video", "write an animated WebP of a run's checkpointed policy, played as evaluated");
  auto flags = std::make_shared<VideoFlags>();
  sub->add_option("run", flags->run, "run id, or a unique prefix of one")->required();
  sub->add_option("--db", flags->db, "SQLite database (opened read-only)")->capture_default_str();
  sub->add_option("--episodes", flags->episodes, "evaluation episodes to play, one after another")
      ->capture_default_str()
      ->type_name("INT");
  sub->add_option("--out", flags->out, "the WebP file (default: RUN_ID.webp)");
  sub->add_option("--checkpoint", flags->checkpoint,
                  "a checkpoint of the run to play instead of its latest");
  AddCommand(app, sub, [flags] { return RunVideo(*flags); });
}

}  // namespace qwr::app
