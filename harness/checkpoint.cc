#include "harness/checkpoint.h"

#include <fmt/format.h>

#include "algorithms/nn/gemm.h"
#include "core/error.h"
#include "core/hash.h"
#include "core/process.h"
#include "core/strings.h"

namespace qwr::harness {
namespace {

// Why a checkpoint of GEMM backend `stored` is not resumed under `current`: when only the thread
// count differs, the --threads that resumes it; else the build it needs.
std::string BackendMismatch(const std::string& stored, const std::string& current) {
  constexpr std::string_view kThreads = " threads=";
  const size_t s = stored.rfind(kThreads), c = current.rfind(kThreads);
  if (s != std::string::npos && c != std::string::npos &&
      stored.compare(0, s, current, 0, c) == 0) {
    const std::string threads = stored.substr(s + kThreads.size());
    return fmt::format(
        "checkpoint computed with {} GEMM thread{} (backend '{}'), this run uses {} ('{}'); the "
        "thread count is part of a run's numbers, so a run resumes only with its own: pass "
        "--threads {} to `qwr run` to resume it (a sweep runs its cells with 1)",
        threads, threads == "1" ? "" : "s", stored, current.substr(c + kThreads.size()), current,
        threads);
  }
  return fmt::format(
      "checkpoint computed with GEMM backend '{}', this binary uses '{}'; a run is resumed only "
      "under the backend that started it: use a build with that backend (-DQWR_PORTABLE=ON is "
      "Eigen) on a CPU with the same kernels",
      stored, current);
}

// What follows the format in a checkpoint of format 4 to 6 (inside the checksummed payload), 3
// or 2 (directly, without staged iterations; 2 also without the backend), read into `experiment`.
CheckpointTotals ReadBody(core::Reader& in, const std::string& run_id, uint64_t format,
                          const core::ResultsVersions& current, Experiment& experiment) {
  CheckpointTotals totals;
  const std::string id = in.Str();
  if (id != run_id) in.Fail("checkpoint of run " + id + ", not of run " + run_id);
  // any binary of the same results versions (of the run's components) may resume: the code
  // version is informational
  const std::string version = in.Str();
  const core::ResultsVersions stored = core::StoredResultsVersions(
      format >= 5 ? in.Str() : std::to_string(in.I64()), current.algo, current.suite);
  if (const std::string stale = core::StaleComponents(stored, current); !stale.empty()) {
    in.Fail(
        fmt::format("checkpoint written under results versions {} (by qwr {}), this binary "
                    "computes {} for this run: {}; a run is resumed only under its own results "
                    "versions: use the binary that started it, or `qwr sweep --rerun-stale` "
                    "(which archives the stale results and trains the run again)",
                    stored.unreadable.empty() ? stored.Text() : stored.unreadable, version,
                    current.Text(), stale));
  }
  totals.wall_seconds = in.F64();
  totals.cpu_seconds = in.F64();
  // the same bits need the same matrix-product kernels: resume only under the backend (name,
  // version, kernel ISA, threads) that wrote the checkpoint
  const std::string backend = format == 2 ? std::string(kLegacyGemmBackend) : in.Str();
  if (backend != nn::GemmBackendString())
    in.Fail(BackendMismatch(backend, nn::GemmBackendString()));
  if (format >= 4) totals.staged = ReadStaged(in);
  if (format >= 6) {
    in.Tag("rows");
    totals.stored_iterations = in.I64();
    totals.rows_digest = in.U64();
  }
  experiment.Load(in);
  if (!in.AtEnd()) in.Fail("trailing bytes after the experiment state");
  return totals;
}

}  // namespace

void WriteStaged(core::Writer& out, const Staged& staged) {
  out.Tag("staged");
  out.I64(staged.replace_at);
  out.U64(staged.records.size());
  for (const db::IterationRecord& r : staged.records) {
    out.I64(r.iteration);
    out.I64(r.env_steps);
    out.F64(r.wall_seconds);
    out.F64(r.cpu_seconds);
    out.U8(r.eval.has_value());
    if (r.eval) {
      out.F64(r.eval->mean_return);
      out.F64(r.eval->std_return);
      out.I64(r.eval->episodes);
      out.F64(r.eval->wall_seconds);
    }
    out.U64(r.stats.size());
    for (const db::Stat& st : r.stats) {
      out.Str(st.key);
      out.F64(st.value);
    }
    out.U64(r.episodes.size());
    for (const db::EpisodeRecord& e : r.episodes) {
      out.I64(e.episode);
      out.I64(e.env_steps);
      out.F64(e.episode_return);
      out.I64(e.length);
    }
    out.Str(r.checkpoint_path);
  }
}

Staged ReadStaged(core::Reader& in) {
  in.Tag("staged");
  Staged staged;
  staged.replace_at = in.I64();
  const uint64_t n = in.U64();
  for (uint64_t i = 0; i < n; ++i) {
    db::IterationRecord r;
    r.iteration = in.I64();
    r.env_steps = in.I64();
    r.wall_seconds = in.F64();
    r.cpu_seconds = in.F64();
    if (in.U8() != 0) {
      db::EvalSummary e;
      e.mean_return = in.F64();
      e.std_return = in.F64();
      e.episodes = in.I64();
      e.wall_seconds = in.F64();
      r.eval = e;
    }
    const uint64_t n_stats = in.U64();
    for (uint64_t k = 0; k < n_stats; ++k) {
      db::Stat st;
      st.key = in.Str();
      st.value = in.F64();
      r.stats.push_back(std::move(st));
    }
    const uint64_t n_episodes = in.U64();
    for (uint64_t k = 0; k < n_episodes; ++k) {
      db::EpisodeRecord e;
      e.iteration = r.iteration;
      e.episode = in.I64();
      e.env_steps = in.I64();
      e.episode_return = in.F64();
      e.length = in.I64();
      r.episodes.push_back(e);
    }
    r.checkpoint_path = in.Str();
    staged.records.push_back(std::move(r));
  }
  return staged;
}

// magic and format, a checksum of the payload, then the payload: the run it belongs to, the
// version that wrote it, the run's totals, the staged iterations of a restart, the stored rows
// it belongs with and the whole experiment state
void WriteCheckpoint(const std::string& path, const std::string& run_id,
                     const core::ResultsVersions& versions, const Experiment& experiment,
                     const CheckpointTotals& totals) {
  core::Writer payload;
  payload.Str(run_id);
  payload.Str(core::VersionString());
  payload.Str(versions.Text());
  payload.F64(totals.wall_seconds);
  payload.F64(totals.cpu_seconds);
  payload.Str(nn::GemmBackendString());
  WriteStaged(payload, totals.staged);
  payload.Tag("rows");
  payload.I64(totals.stored_iterations.value_or(0));
  payload.U64(totals.rows_digest);
  experiment.Save(payload);
  core::Writer out;
  out.Tag(kCheckpointMagic);
  out.U64(kCheckpointFormat);
  out.U64(core::Hash64(payload.bytes()));
  out.Str(payload.bytes());
  core::WriteFileAtomic(path, out.bytes());
}

CheckpointTotals ReadCheckpoint(const std::string& path, const std::string& run_id,
                                const core::ResultsVersions& current, Experiment& experiment) {
  const std::string bytes = core::ReadFile(path);
  {
    // formats 2 and 3 had no checksum: still read, so that runs in progress resume
    core::Reader in(bytes, "checkpoint " + path);
    bool ours = true;
    try {
      in.Tag(kCheckpointMagic);
    } catch (const core::RuntimeError&) {
      ours = false;
    }
    if (ours) {
      const uint64_t format = in.U64();
      if (format == 2 || format == 3) {
        return ReadBody(in, run_id, format, current, experiment);
      }
    }
  }
  uint64_t format = 0;
  const std::string payload = CheckpointPayload(bytes, path, &format);
  core::Reader in(payload, "checkpoint " + path);
  return ReadBody(in, run_id, format, current, experiment);
}

std::string CheckpointPayload(std::string_view bytes, const std::string& source,
                              uint64_t* format_out) {
  core::Reader in(bytes, "checkpoint " + source);
  try {
    in.Tag(kCheckpointMagic);
  } catch (const core::RuntimeError&) {
    throw core::RuntimeError(source + " is not a qwr checkpoint");
  }
  const uint64_t format = in.U64();
  if (format != kCheckpointFormat && format != 5 && format != 4) {
    // format 1 predates the results version: its runs computed results version 1
    in.Fail(fmt::format("checkpoint format {} is not this build's format {} (or 5, 4, 3, 2){}",
                        format, kCheckpointFormat,
                        format == 1 ? " (it was written under results version 1, which this "
                                      "binary does not compute; a run is resumed only under its "
                                      "own results versions)"
                                    : ""));
  }
  if (format_out != nullptr) *format_out = format;
  const uint64_t checksum = in.U64();
  std::string payload = in.Str();
  if (!in.AtEnd()) in.Fail("trailing bytes after the checkpoint payload");
  if (core::Hash64(payload) != checksum) {
    in.Fail(fmt::format(
        "checksum mismatch (stored {}, computed {}): the file is damaged; it is refused so that "
        "the run stays reproducible",
        core::Hex64(checksum), core::Hex64(core::Hash64(payload))));
  }
  return payload;
}

}  // namespace qwr::harness
