// qwr video RUN: the policy of a run's latest checkpoint (or --checkpoint), played as it is
// evaluated (deterministic, on the evaluation episodes' seeds), written as an animated WebP with
// the episode, its return and its step drawn on every frame (app/video_clip.h).
//
// Exit codes: 0 written; 2 for a bad flag, an unknown run or an env that has no renderer; 1 for
// a run without a checkpoint, a damaged checkpoint or a machine without OSMesa.
#include <fmt/format.h>

#include <memory>
#include <string>

#include "app/commands.h"
#include "app/video_clip.h"
#include "core/error.h"
#include "core/serialize.h"
#include "core/strings.h"
#include "db/store.h"
#include "harness/restore.h"

namespace qwr::app {
namespace {

// the flags of qwr video
struct VideoFlags {
  std::string run;
  std::string db = "results.sqlite";
  std::string episodes = "1";
  std::string out;         // default: RUN_ID.webp
  std::string checkpoint;  // default: the run's own
};

int RunVideo(const VideoFlags& flags) {
  const int episodes =
      static_cast<int>(ParseIntFlag("--episodes", flags.episodes, /*lo=*/1, /*hi=*/1000));
  db::Store store = OpenExisting(flags.db);
  const db::RunRecord run = *store.GetRun(store.FindRunId(flags.run));
  std::unique_ptr<harness::Experiment> experiment;
  try {
    experiment = harness::RestoreRun(
        run, flags.checkpoint.empty() ? harness::StoredCheckpoint(run) : flags.checkpoint,
        /*eval_episodes=*/1, /*use=*/"play");
  } catch (const harness::NoCheckpointError& e) {
    throw core::RuntimeError(std::string(e.what()) + "; give one with --checkpoint PATH");
  }
  ClipOptions options;
  options.episodes = episodes;
  const Clip clip = PlayClip(*experiment, options);
  const std::string out = flags.out.empty() ? run.run_id + ".webp" : flags.out;
  core::WriteFileAtomic(out, clip.webp);
  std::string returns;
  for (size_t e = 0; e < clip.returns.size(); ++e) {
    returns += fmt::format("{}{:.1f}", e ? ", " : "", clip.returns[e]);
  }
  fmt::print("{}: {} {} seed {} after {} env steps, {} episode{} (return {}), {} frames\n", out,
             core::TerminalSafe(run.label), core::TerminalSafe(run.env), run.seed,
             experiment->env_steps(), episodes, episodes > 1 ? "s" : "", returns, clip.frames);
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
