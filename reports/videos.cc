// The Videos section: which run of each label is shown (the median seed), and the section that
// shows the clips the application played, with the runs it could not show and why.
#include "reports/videos.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <tuple>
#include <utility>

#include "core/strings.h"
#include "reports/cells.h"
#include "reports/configuration.h"
#include "reports/document.h"
#include "reports/sections.h"
#include "reports/svg.h"

namespace qwr::reports {
namespace {

using core::CsvLine;

// the median-seed clip of `runs` (one label on one env), if any has a final score
std::optional<VideoClip> MedianSeed(const Runs& runs) {
  std::vector<std::pair<double, const ReportRun*>> ranked;
  for (const ReportRun* r : runs) {
    const std::optional<double> score = ScoreAt(*r, r->budget);
    if (score && std::isfinite(*score)) ranked.emplace_back(*score, r);
  }
  if (ranked.empty()) return std::nullopt;
  std::sort(ranked.begin(), ranked.end(), [](const auto& a, const auto& b) {
    return std::tie(a.first, a.second->seed, a.second->run_id) <
           std::tie(b.first, b.second->seed, b.second->run_id);
  });
  const auto& [score, run] = ranked[(ranked.size() - 1) / 2];
  VideoClip clip;
  clip.env = run->env;
  clip.label = LabelOf(*run);
  clip.run_id = run->run_id;
  clip.seed = run->seed;
  clip.score = score;
  clip.runs = static_cast<int>(ranked.size());
  return clip;
}

// "seed 2, final score 812.3, the median of 3 runs"
std::string Chosen(const VideoClip& c) {
  return fmt::format("seed {}, final score {}, the median of {} run{}", c.seed,
                     FormatNumber(c.score), c.runs, c.runs == 1 ? "" : "s");
}

}  // namespace

std::vector<VideoClip> PickVideoRuns(const ReportData& data, const ReportOptions& options) {
  // the labels the report shows: configurations split as BuildReport splits them
  std::vector<ReportRun> split = data.runs;
  SplitConfigurations(split);
  Runs done;
  for (const ReportRun& r : split) {
    if (r.status == "done") done.push_back(&r);
  }
  std::vector<VideoClip> clips;
  for (const std::string& env : Ordered(done, [](const ReportRun& r) { return r.env; })) {
    const Runs on_env = Filter(done, [&](const ReportRun& r) { return r.env == env; });
    for (const std::string& label : Ordered(on_env, LabelOf)) {
      if (label == options.random_label || label == options.behaviour_label) continue;
      if (auto clip = MedianSeed(SelectRuns(on_env, env, label))) clips.push_back(*clip);
    }
  }
  return clips;
}

void VideosSection(ReportContext& ctx) {
  const VideoSection& videos = *ctx.data.videos;
  ctx.doc.Heading(2, "Videos", "videos");
  ctx.doc.Paragraph(fmt::format(
      "The final policy of the median seed of each label on each env, played from the run's "
      "checkpoint as it is evaluated (deterministic, on evaluation episode 0), at most its first "
      "{} env steps. The median seed: the label's done runs ordered by final score, ties by "
      "seed, then run id; of n runs the one at position (n - 1) / 2 from the lowest, counting "
      "from 0 (for even n the lower of the two middle runs). The clips are not part of any "
      "byte-identical check: they are drawn by this machine's renderer.",
      videos.max_steps));
  std::string csv =
      CsvLine({"env", "label", "run_id", "seed", "final_score", "runs", "file", "reason"});
  Table missing;
  missing.id = "videos_not_shown";
  missing.title = "Runs whose clip could not be shown";
  missing.columns = {"env", "label", "run", "reason"};
  missing.no_csv = true;  // videos.csv lists every clip
  std::string env;
  for (const VideoClip& c : videos.clips) {
    std::string file;
    if (c.reason.empty()) {
      if (c.env != env) ctx.doc.Heading(3, c.env, "videos-" + c.env);
      env = c.env;
      file = ctx.doc.AddClip(
          c.env + "_" + c.label + "_" + c.run_id, c.webp, c.label + " on " + c.env,
          fmt::format("{} on {}: run {}, {}; {}.", c.label, c.env, c.run_id, Chosen(c), c.caption));
    } else {
      missing.rows.push_back({Txt(c.env), Txt(c.label),
                              Txt(fmt::format("{} ({})", c.run_id, Chosen(c))), Txt(c.reason)});
    }
    csv += CsvLine({c.env, c.label, c.run_id, std::to_string(c.seed), CsvNumber(c.score),
                    std::to_string(c.runs), file, c.reason});
  }
  if (videos.clips.empty()) {
    ctx.doc.Paragraph("No label other than the random and behaviour ones has a finished run.",
                      "note");
  }
  if (!missing.rows.empty()) ctx.doc.AddTable(missing);
  ctx.doc.RawCsv("videos", csv);
}

}  // namespace qwr::reports
