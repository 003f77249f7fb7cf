#include "reports/load.h"

#include <fmt/format.h>

#include <algorithm>
#include <map>
#include <set>
#include <tuple>

#include "core/error.h"
#include "core/provenance.h"
#include "core/strings.h"

namespace qwr::reports {
namespace {

// every sweep name the database knows: the sweeps table and the sweeps runs belong to
std::vector<std::string> SweepNames(db::Store& store) {
  std::set<std::string> names;
  for (const db::SweepRecord& s : store.Sweeps()) names.insert(s.name);
  for (const db::SweepMember& m : store.SweepMembers()) names.insert(m.sweep);
  return {names.begin(), names.end()};
}

// what a run was computed with, as a label suffix: empty for this binary's results versions
std::string StaleTag(const std::vector<std::pair<std::string, std::string>>& provenance,
                     const db::RunRecord& in) {
  std::optional<std::string> value;
  for (const auto& [k, v] : provenance) {
    if (k == "results_version") value = v;
  }
  const core::ResultsVersions stored = core::StoredResultsVersions(value, in.algo, in.suite);
  if (core::StaleComponents(stored, core::CurrentResultsVersions(in.algo, in.suite)).empty()) {
    return "";
  }
  // one number (older code, or none at all: 1) reads as before the split, "results v2"
  const bool single = !value || value->find(':') == std::string::npos;
  return single ? "results v" + value.value_or("1") : "results " + *value;
}

// `evals`, `stats` and `episodes` are the run's rows (live or archived)
ReportRun Convert(const db::RunRecord& in, const std::vector<db::EvalRecord>& evals,
                  const std::vector<db::StatRecord>& stats,
                  const std::vector<db::EpisodeRecord>& episodes) {
  ReportRun out;
  out.run_id = in.run_id;
  out.algo = in.algo;
  out.label = in.label;
  out.sweep = in.sweep.value_or("");
  out.preset = in.preset;
  out.env = in.env;
  out.suite = in.suite;
  out.seed = in.seed;
  out.status = std::string(db::StatusName(in.status));
  out.message = in.message;
  out.settings = in.settings;
  out.provenance = SplitProvenance(in.provenance);
  // runs of other results versions (of any of the run's components: core, its algorithm, its
  // env's suite) never pool with this binary's: they form groups of their own, labelled with
  // their versions (runs stored before the version existed are version 1)
  out.results_version = "1";
  for (const auto& [k, v] : out.provenance) {
    if (k == "results_version") out.results_version = v;
  }
  if (const std::string tag = StaleTag(out.provenance, in); !tag.empty()) {
    out.label = fmt::format("{} [{}]", LabelOf(out), tag);
  }
  out.wall_seconds = in.wall_seconds;
  out.cpu_seconds = in.cpu_seconds;
  out.budget = in.budget_steps;
  for (const db::EvalRecord& e : evals) {
    out.evals.push_back({e.env_steps, e.mean_return, e.std_return, e.wall_seconds});
  }
  std::stable_sort(out.evals.begin(), out.evals.end(), [](const EvalPoint& a, const EvalPoint& b) {
    return a.env_steps < b.env_steps;
  });
  for (const db::StatRecord& s : stats) {
    out.iteration_stats.push_back({static_cast<int>(s.iteration), s.env_steps, s.key, s.value});
  }
  std::stable_sort(
      out.iteration_stats.begin(), out.iteration_stats.end(),
      [](const IterationStat& a, const IterationStat& b) { return a.iteration < b.iteration; });
  for (const db::EpisodeRecord& e : episodes)
    out.episodes.push_back({e.env_steps, e.episode_return});
  return out;
}

ReportRun Convert(db::Store& store, const db::RunRecord& in) {
  return Convert(in, store.Evals(in.run_id), store.IterationStats(in.run_id),
                 store.Episodes(in.run_id));
}

}  // namespace

std::vector<std::pair<std::string, std::string>> SplitProvenance(std::string_view text) {
  std::vector<std::pair<std::string, std::string>> out;
  const size_t first = text.find_first_not_of(" \t\r\n");
  if (first == std::string_view::npos) return out;
  if (text[first] == '{') {
    out.emplace_back("provenance", std::string(text));
    return out;
  }
  size_t pos = 0;
  while (pos <= text.size()) {
    size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(pos, end - pos);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (!line.empty()) {
      const size_t eq = line.find('=');
      if (eq == std::string_view::npos) {
        out.emplace_back(std::string(line), "");
      } else {
        out.emplace_back(std::string(line.substr(0, eq)), std::string(line.substr(eq + 1)));
      }
    }
    pos = end + 1;
  }
  return out;
}

ReportData LoadReportData(db::Store& store, const std::optional<std::string>& sweep,
                          const std::map<std::string, std::string>& planned) {
  ReportData data;
  const std::vector<db::RunRecord> all = store.Runs();
  // the members of the sweep, each under the label it has there (a run started by hand and
  // adopted by the sweep keeps its own label in `runs`)
  std::map<std::string, std::string> label_in_sweep;
  if (sweep) {
    for (db::SweepMember& m : store.SweepMembers(sweep)) label_in_sweep[m.run_id] = m.label;
    // cells of the sweep's plan made after it recorded its members (by hand, by another sweep)
    for (const auto& [run_id, label] : planned) label_in_sweep.emplace(run_id, label);
    const std::vector<std::string> names = SweepNames(store);
    if (std::find(names.begin(), names.end(), *sweep) == names.end()) {
      if (names.empty()) {
        throw core::UsageError("unknown sweep '" + *sweep + "': " + store.path() +
                               " has no sweeps (omit --sweep to report every run)");
      }
      core::ThrowUnknown("sweep", *sweep, names);
    }
    data.sweep = *sweep;
  }
  for (const db::RunRecord& r : all) {
    if (!sweep) {
      data.runs.push_back(Convert(store, r));
      continue;
    }
    const auto member = label_in_sweep.find(r.run_id);
    if (member == label_in_sweep.end()) continue;
    db::RunRecord as_member = r;
    as_member.label = member->second;
    data.runs.push_back(Convert(store, as_member));
  }
  // archived attempts (a stale run's rows, moved aside before it was trained again) are shown
  // apart: labelled as archived with their versions, under a run id of their own
  for (const db::ArchivedRun& a : store.ArchivedRuns()) {
    db::RunRecord run = a.run;
    if (sweep) {
      const auto member = label_in_sweep.find(run.run_id);
      if (member == label_in_sweep.end()) continue;
      run.label = member->second;
    }
    ReportRun out = Convert(run, store.ArchivedEvals(run.run_id, a.archive),
                            store.ArchivedIterationStats(run.run_id, a.archive),
                            store.ArchivedEpisodes(run.run_id, a.archive));
    // the stale tag already names the versions; an archive of current versions says so too
    out.label = fmt::format("{} [archived {}]", LabelOf(out), a.archive);
    out.run_id = run.run_id + "@" + a.archive;
    data.runs.push_back(std::move(out));
  }
  // runs computed with different matrix-product kernels or precision do not pool: when the
  // loaded runs used more than one, every run's label names its own (runs stored before the
  // backend was recorded computed with Eigen)
  auto compute_of = [](const ReportRun& run) {
    std::string backend = "eigen (unrecorded)";
    for (const auto& [k, v] : run.provenance) {
      if (k == "gemm_backend") backend = v;
    }
    const bool bf16 = run.settings.find("precision=bf16") != std::string::npos;
    return backend + (bf16 ? ", bf16" : "");
  };
  std::set<std::string> computes;
  for (const ReportRun& run : data.runs) computes.insert(compute_of(run));
  if (computes.size() > 1) {
    for (ReportRun& run : data.runs) {
      run.label = fmt::format("{} [{}]", LabelOf(run), compute_of(run));
    }
  }
  // the builder lists envs and labels in first-appearance order: make it readable and stable
  std::stable_sort(data.runs.begin(), data.runs.end(), [](const ReportRun& a, const ReportRun& b) {
    return std::tie(a.suite, a.env, LabelOf(a), a.seed, a.run_id) <
           std::tie(b.suite, b.env, LabelOf(b), b.seed, b.run_id);
  });
  return data;
}

}  // namespace qwr::reports
