// qwr report: database → ReportData (reports/load.h), plus the numbers the report shows but
// does not compute (each chain's uniform-policy return, envs/toy/chain.h; the Theorem 2 check,
// algorithms/qwr/theorem2.h) → index.html, report.md and CSV files (reports/builder.h).
//
// Exit codes: 0 when the report has results; 1 when the database file is missing (the message
// names the path) or cannot be read whole (a -wal file in a folder this user cannot write), or
// when it has no finished run to compare (no runs at all, or none done: the page that says so is
// still written and its path printed, with a warning on stderr); 2 for an unknown --sweep (the
// message lists the valid sweep names), an --out holding files no report wrote, or a bad flag.
// --sweep NAME shows the sweep's recorded members and every cell of its plan the database holds
// (StoredSweepCells, the sweep's own lookup). The folder is replaced whole
// (reports/report_folder.h). With --videos (app/report_videos.h) the report gets a Videos
// section; a run whose clip cannot be made is listed there with the reason, which is not an error.
#include <fmt/format.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "algorithms/qwr/theorem2.h"
#include "app/commands.h"
#include "app/report_videos.h"
#include "core/error.h"
#include "db/store.h"
#include "envs/toy/chain.h"
#include "reports/builder.h"
#include "reports/load.h"
#include "reports/report_folder.h"

namespace qwr::app {
namespace {

// the flags of qwr report
struct ReportFlags {
  std::string db = "results.sqlite";
  std::string out = "report";
  std::string sweep;
  std::vector<std::string> at_steps;
  std::string bootstrap_seed = "0";
  std::string reps;  // empty: the builder's defaults
  bool videos = false;
  std::string checkpoints;  // --checkpoints DIR: where the clips' checkpoints are
  std::string video_steps = "300";
};

// the Theorem 2 check on the toy chain's grid, as the report shows it
reports::Theorem2Numbers Theorem2() {
  algorithms::qwr::Theorem2Options o;
  o.states = envs::Chain::kGoalIndex;
  const algorithms::qwr::Theorem2Result r = algorithms::qwr::RunTheorem2(o);
  reports::Theorem2Numbers out;
  out.gamma = o.gamma;
  out.beta = o.beta;
  out.mu_right = o.mu_right;
  out.actor_lr = o.actor_lr;
  out.actor_steps = o.actor_steps;
  out.kl = r.kl;
  out.pi_star_right = r.pi_star_right;
  return out;
}

// --checkpoints and --video-steps, checked
ReportVideoOptions VideoOptions(const ReportFlags& flags) {
  ReportVideoOptions out;
  out.max_steps = ParseIntFlag("--video-steps", flags.video_steps, /*lo=*/1, /*hi=*/100000);
  if (!flags.checkpoints.empty() && !std::filesystem::is_directory(flags.checkpoints)) {
    throw core::UsageError(
        "--checkpoints must name a folder of RUN_ID.ckpt files; '" + flags.checkpoints + "' is " +
        (std::filesystem::exists(flags.checkpoints) ? "not a folder" : "not there"));
  }
  out.checkpoints = flags.checkpoints;
  return out;
}

// "videos: 2 of 6 clips shown (...)"
void PrintVideos(const reports::VideoSection& videos) {
  size_t shown = 0;
  for (const reports::VideoClip& c : videos.clips) shown += c.reason.empty() ? 1 : 0;
  fmt::print("videos: {} of {} clips shown{}\n", shown, videos.clips.size(),
             shown < videos.clips.size()
                 ? " (the Videos section says why the others are not; videos.csv)"
                 : "");
}

int RunReport(const ReportFlags& flags) {
  if (flags.db.empty()) throw core::UsageError("--db must name a database file, got ''");
  if (flags.out.empty()) throw core::UsageError("--out must name a folder, got ''");
  std::vector<int64_t> at_steps;
  for (const std::string& s : flags.at_steps) {
    at_steps.push_back(
        ParseIntFlag("--at-steps", s, /*lo=*/1, std::numeric_limits<int64_t>::max()));
  }
  const uint64_t bootstrap_seed = ParseSeedFlag("--bootstrap-seed", flags.bootstrap_seed);
  const int reps =
      flags.reps.empty()
          ? 0
          : static_cast<int>(ParseIntFlag("--reps", flags.reps, /*lo=*/100, /*hi=*/10000000));
  const std::optional<ReportVideoOptions> video =
      flags.videos ? std::optional<ReportVideoOptions>(VideoOptions(flags)) : std::nullopt;
  if (!std::filesystem::exists(flags.db)) {
    throw core::RuntimeError("no database at '" + flags.db +
                             "' (pass --db, or create one with `qwr run` or `qwr sweep`)");
  }
  db::StoreOptions store_options;
  store_options.read_only = true;
  db::Store store = db::Store::Open(flags.db, store_options);
  const std::optional<std::string> sweep =
      flags.sweep.empty() ? std::nullopt : std::optional<std::string>(flags.sweep);
  reports::ReportData data = reports::LoadReportData(
      store, sweep, sweep ? StoredSweepCells(store, *sweep) : std::map<std::string, std::string>{});
  data.uniform_returns = {{"ChainContinuous", envs::ChainContinuous::UniformReturn()},
                          {"ChainGrid", envs::ChainGrid::UniformReturn()}};
  data.theorem2 = Theorem2();

  reports::ReportOptions options;
  options.bootstrap_seed = bootstrap_seed;
  options.extra_steps = at_steps;
  if (reps > 0) {
    options.aggregate_reps = reps;
    options.profile_reps = reps;
    options.comparison_reps = reps;
  }
  if (video) data.videos = ReportVideos(store, data, options, *video);
  // written whole into a new folder that then replaces flags.out (reports/report_folder.h)
  reports::ReportSummary summary;
  reports::WriteReportFolder(flags.out, [&](const std::string& folder) {
    summary = reports::BuildReport(data, options, folder);
    for (std::string& f : summary.files) {
      f = (std::filesystem::path(flags.out) / std::filesystem::path(f).lexically_relative(folder))
              .string();
    }
  });
  const std::string index = summary.files.empty() ? flags.out : summary.files.front();
  fmt::print("{}\n", index);
  if (!summary.has_results) {
    std::fprintf(stderr, "qwr: warning: %s (database %s); the page says so: %s\n",
                 summary.message.c_str(), flags.db.c_str(), index.c_str());
    return core::kExitRuntime;
  }
  fmt::print("{}; {} files in {}\n", summary.message, summary.files.size(), flags.out);
  if (data.videos) PrintVideos(*data.videos);
  return core::kExitOk;
}

}  // namespace

void AddReportCommands(CLI::App& app) {
  CLI::App* sub = app.add_subcommand(
      "report",
      "write an HTML + Markdown + CSV report of a database's runs (exit 1 if there is nothing to "
      "compare: missing database, no runs, or no finished run)");
  auto flags = std::make_shared<ReportFlags>();
  sub->add_option("--db", flags->db, "SQLite database")->capture_default_str();
  sub->add_option("--out", flags->out,
                  "output folder, replaced whole: new, empty, or an earlier report (marked by its "
                  "file .qwr-report); refused if it holds other files")
      ->capture_default_str();
  sub->add_option("--sweep", flags->sweep, "only the runs of this sweep (default: every run)");
  sub->add_option("--at-steps", flags->at_steps,
                  "also tabulate final scores at these env steps (repeatable)")
      ->type_name("INT");
  sub->add_option("--bootstrap-seed", flags->bootstrap_seed, "seed of every bootstrap")
      ->capture_default_str()
      ->type_name("INT");
  sub->add_option("--reps", flags->reps,
                  "bootstrap replicates of every statistic, at least 100 (default: 50000 for "
                  "aggregates, 2000 for the others)")
      ->type_name("INT");
  CLI::Option* videos = sub->add_flag(
      "--videos", flags->videos,
      "add a Videos section: per env, a clip of the final policy of each label's median seed, "
      "played from its checkpoint (files in OUT/videos/)");
  sub->add_option("--checkpoints", flags->checkpoints,
                  "read the clips' checkpoints from this folder (RUN_ID.ckpt, e.g. a campaign's "
                  "table1.sqlite.checkpoints/) instead of the paths the runs record")
      ->needs(videos)
      ->type_name("DIR");
  sub->add_option("--video-steps", flags->video_steps, "env steps each clip shows at most")
      ->needs(videos)
      ->capture_default_str()
      ->type_name("INT");
  AddCommand(app, sub, [flags] { return RunReport(*flags); });
}

}  // namespace qwr::app
