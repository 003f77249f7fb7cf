// Each picked run restored and played, or the reason it cannot be.
#include "app/report_videos.h"

#include <fmt/format.h>

#include <memory>

#include "app/video_clip.h"
#include "core/error.h"
#include "harness/restore.h"
#include "reports/videos.h"

namespace qwr::app {
namespace {

// plays `clip`'s run into it, or sets why it cannot be shown
void PlayPick(db::Store& store, const ReportVideoOptions& video, reports::VideoClip& clip) {
  const db::RunRecord run = *store.GetRun(clip.run_id);
  const std::string path = harness::StoredCheckpoint(run, video.checkpoints);
  std::unique_ptr<harness::Experiment> experiment;
  try {
    experiment = harness::RestoreRun(run, path, /*eval_episodes=*/1, /*use=*/"play");
  } catch (const harness::NoCheckpointError&) {
    clip.reason = path.empty() ? "the run records no checkpoint (--checkpoints DIR names a "
                                 "folder of RUN_ID.ckpt files)"
                               : "no checkpoint at " + path;
    return;
  } catch (const core::RuntimeError& e) {
    clip.reason = std::string("unreadable checkpoint: ") + e.what();
    return;
  }
  ClipOptions options;
  options.max_steps = video.max_steps;
  try {
    const Clip played = PlayClip(*experiment, options);
    clip.webp = played.webp;
    const int64_t length = played.lengths.front();
    clip.caption = fmt::format(
        "evaluation episode 0 after {} env steps of training: return {:.1f} in {} steps{}",
        experiment->env_steps(), played.returns.front(), length,
        length > video.max_steps ? fmt::format(" (the clip: its first {})", video.max_steps)
                                 : std::string());
  } catch (const core::UsageError& e) {
    clip.reason = e.what();  // an env without a renderer
  } catch (const core::RuntimeError& e) {
    clip.reason = std::string("cannot render: ") + e.what();  // no OSMesa, libwebp
  }
}

}  // namespace

reports::VideoSection ReportVideos(db::Store& store, const reports::ReportData& data,
                                   const reports::ReportOptions& options,
                                   const ReportVideoOptions& video) {
  reports::VideoSection section;
  section.max_steps = video.max_steps;
  section.clips = reports::PickVideoRuns(data, options);
  for (reports::VideoClip& clip : section.clips) PlayPick(store, video, clip);
  return section;
}

}  // namespace qwr::app
