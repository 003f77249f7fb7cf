#include "harness/verify.h"

#include <fmt/format.h>

#include <bit>
#include <cmath>
#include <ctime>
#include <map>
#include <string_view>

#include "algorithms/nn/gemm.h"
#include "algorithms/registry.h"
#include "core/clock.h"
#include "core/error.h"
#include "core/provenance.h"
#include "db/store.h"
#include "harness/experiment.h"
#include "harness/run.h"

namespace qwr::harness {
namespace {

// equal as stored: the same double, NaN (stored as NULL) for NaN; SQLite keeps a REAL with an
// integral value as an integer, so -0 reads back as 0
bool Same(double stored, double recomputed) {
  return stored == recomputed || (std::isnan(stored) && std::isnan(recomputed));
}

std::string Bits(double v) { return fmt::format("{} ({:#018x})", v, std::bit_cast<uint64_t>(v)); }

// The same bits need the same results versions (of the run's components: core, its algorithm,
// its env's suite) and the same matrix-product kernels: UsageError otherwise.
void RequireSameBits(const db::RunRecord& run) {
  const core::ResultsVersions current = core::CurrentResultsVersions(run.algo, run.suite);
  const core::ResultsVersions stored = core::StoredResultsVersions(
      core::ProvenanceField(run.provenance, "results_version"), run.algo, run.suite);
  if (const std::string stale = core::StaleComponents(stored, current); !stale.empty()) {
    throw core::UsageError(fmt::format(
        "run {} was computed under results versions {}, this binary computes {} for it ({}): "
        "nothing to compare bit for bit; verify it with a binary of its own versions",
        run.run_id, stored.unreadable.empty() ? stored.Text() : stored.unreadable, current.Text(),
        stale));
  }
  const std::string backend = core::ProvenanceField(run.provenance, "gemm_backend")
                                  .value_or(std::string(kLegacyGemmBackend));
  if (backend != nn::GemmBackendString()) {
    throw core::UsageError(fmt::format(
        "run {} was computed with GEMM backend '{}', this binary uses '{}': another backend or "
        "kernel choice gives other bits; verify it with a build of that backend on a CPU that "
        "picks the same kernels",
        run.run_id, backend, nn::GemmBackendString()));
  }
}

// A run's stored rows by iteration, as recomputed iterations are compared with them.
struct StoredIterations {
  std::vector<db::IterationRow> rows;
  std::map<int64_t, db::EvalRecord> eval_of;
  std::map<int64_t, std::vector<db::StatRecord>> stats_of;  // without the time/ statistics
  std::map<int64_t, std::vector<db::EpisodeRecord>> episodes_of;
  int eval_episodes = 10;  // of the first evaluation

  // UsageError when the run has no stored iteration
  static StoredIterations Read(db::Store& store, const std::string& run_id) {
    StoredIterations out;
    out.rows = store.Iterations(run_id);
    if (out.rows.empty()) {
      throw core::UsageError(fmt::format("run {} has no stored iterations to verify", run_id));
    }
    const std::vector<db::EvalRecord> evals = store.Evals(run_id);
    for (const db::EvalRecord& e : evals) out.eval_of[e.iteration] = e;
    for (db::StatRecord& s : store.IterationStats(run_id)) {
      if (s.key.rfind("time/", 0) != 0) out.stats_of[s.iteration].push_back(std::move(s));
    }
    for (const db::EpisodeRecord& e : store.Episodes(run_id)) {
      out.episodes_of[e.iteration].push_back(e);
    }
    if (!evals.empty()) out.eval_episodes = static_cast<int>(evals.front().episodes);
    return out;
  }

  // how recomputed iteration i differs from the stored one ("" when equal); counts what it
  // compared in `out`
  std::string Compare(int64_t i, const IterationResult& r, VerifyResult& out) const {
    const db::IterationRow& row = rows[static_cast<size_t>(i - 1)];
    if (row.iteration != i) {
      return fmt::format("the database has no row of it (its next is iteration {})", row.iteration);
    }
    if (row.env_steps != r.env_steps) {
      return fmt::format("env steps stored {}, recomputed {}", row.env_steps, r.env_steps);
    }
    std::string why = CompareEval(i, r, out);
    if (why.empty()) why = CompareStats(i, r, out);
    if (why.empty()) why = CompareEpisodes(i, r, out);
    return why;
  }

  std::string CompareEval(int64_t i, const IterationResult& r, VerifyResult& out) const {
    const auto e = eval_of.find(i);
    if (e == eval_of.end()) return "";
    ++out.evaluations;
    const db::EvalRecord& s = e->second;
    if (!Same(s.mean_return, r.eval.mean_return)) {
      return "evaluation mean return stored " + Bits(s.mean_return) + ", recomputed " +
             Bits(r.eval.mean_return);
    }
    if (!Same(s.std_return, r.eval.std_return)) {
      return "evaluation std stored " + Bits(s.std_return) + ", recomputed " +
             Bits(r.eval.std_return);
    }
    if (s.episodes != r.eval.episodes) {
      return fmt::format("evaluation episodes stored {}, recomputed {}", s.episodes,
                         r.eval.episodes);
    }
    return "";
  }

  std::string CompareStats(int64_t i, const IterationResult& r, VerifyResult& out) const {
    const auto stored = stats_of.find(i);
    if (stored == stats_of.end()) return "";
    const std::map<std::string, double> recomputed(r.stats.begin(), r.stats.end());
    for (const db::StatRecord& s : stored->second) {
      const auto it = recomputed.find(s.key);
      if (it == recomputed.end()) {
        return fmt::format("statistic {} is stored but not computed by this binary", s.key);
      }
      if (!Same(s.value, it->second)) {
        return fmt::format("statistic {} stored {}, recomputed {}", s.key, Bits(s.value),
                           Bits(it->second));
      }
      ++out.statistics;
      if (s.key == kParameterHashStat) ++out.parameter_hashes;
    }
    return "";
  }

  std::string CompareEpisodes(int64_t i, const IterationResult& r, VerifyResult& out) const {
    static const std::vector<db::EpisodeRecord> kNone;
    const auto found = episodes_of.find(i);
    const std::vector<db::EpisodeRecord>& stored =
        found == episodes_of.end() ? kNone : found->second;
    if (stored.size() != r.episodes.size()) {
      return fmt::format("{} training episodes stored, {} recomputed", stored.size(),
                         r.episodes.size());
    }
    for (size_t k = 0; k < stored.size(); ++k) {
      const db::EpisodeRecord& s = stored[k];
      const db::EpisodeRecord& e = r.episodes[k];
      if (s.episode != e.episode || s.env_steps != e.env_steps || s.length != e.length ||
          !Same(s.episode_return, e.episode_return)) {
        return fmt::format(
            "training episode {} stored (index {}, end {}, length {}, return {}), recomputed "
            "(index {}, end {}, length {}, return {})",
            k, s.episode, s.env_steps, s.length, Bits(s.episode_return), e.episode, e.env_steps,
            e.length, Bits(e.episode_return));
      }
      ++out.episodes;
    }
    return "";
  }
};

}  // namespace

std::string FindRunId(const std::string& db_path, const std::string& text) {
  if (text.empty()) throw core::UsageError("a run id (or a unique prefix of one) is needed");
  db::StoreOptions read_only;
  read_only.read_only = true;
  return db::Store::Open(db_path, read_only).FindRunId(text);
}

VerifyResult VerifyRun(const VerifyOptions& options) {
  VerifyResult out;
  out.run_id = FindRunId(options.db_path, options.run);
  db::StoreOptions read_only;
  read_only.read_only = true;
  db::Store store = db::Store::Open(options.db_path, read_only);
  const db::RunRecord run = *store.GetRun(out.run_id);
  RequireSameBits(run);
  const StoredIterations stored = StoredIterations::Read(store, out.run_id);
  out.iterations_stored = static_cast<int64_t>(stored.rows.size());
  const int64_t wanted = options.iterations.value_or(out.iterations_stored);
  if (wanted < 1) {
    throw core::UsageError(
        fmt::format("--iterations must be at least 1 (or 'all'), got {}", wanted));
  }
  out.iterations_checked = std::min(wanted, out.iterations_stored);

  const algorithms::AlgoConfig config{run.algo, run.preset, run.env, run.suite, run.settings, 0};
  auto experiment = BuildExperiment(config, run.seed, run.budget_steps, stored.eval_episodes);
  const double cpu0 = core::ProcessCpuSeconds();
  for (int64_t i = 1; i <= out.iterations_checked && out.ok(); ++i) {
    const IterationResult r = experiment->RunIteration();
    if (const std::string why = stored.Compare(i, r, out); !why.empty()) {
      out.difference = fmt::format("iteration {}: {}", i, why);
      break;
    }
    if (!options.quiet) {
      std::fprintf(stderr, "verify %s: iteration %lld/%lld equal (%.1f CPU-s so far)\n",
                   out.run_id.c_str(), static_cast<long long>(i),
                   static_cast<long long>(out.iterations_checked),
                   core::ProcessCpuSeconds() - cpu0);
    }
  }
  out.cpu_seconds = core::ProcessCpuSeconds() - cpu0;
  return out;
}

std::string DescribeVerify(const VerifyResult& r) {
  if (!r.ok()) return fmt::format("run {} differs at {}", r.run_id, r.difference);
  return fmt::format(
      "run {}: iterations 1-{} of {} retrained and equal bit for bit: {} evaluations, {} "
      "statistics ({} parameter hashes), {} training episodes ({:.1f} CPU-s)",
      r.run_id, r.iterations_checked, r.iterations_stored, r.evaluations, r.statistics,
      r.parameter_hashes, r.episodes, r.cpu_seconds);
}

}  // namespace qwr::harness
