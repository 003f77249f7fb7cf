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

  // the same bits need the same results versions (of the run's components: core, its algorithm,
  // its env's suite) and the same matrix-product kernels
  const core::ResultsVersions current = core::CurrentResultsVersions(run.algo, run.suite);
  const core::ResultsVersions stored = core::StoredResultsVersions(
      core::ProvenanceField(run.provenance, "results_version"), run.algo, run.suite);
  if (const std::string stale = core::StaleComponents(stored, current); !stale.empty()) {
    throw core::UsageError(fmt::format(
        "run {} was computed under results versions {}, this binary computes {} for it ({}): "
        "nothing to compare bit for bit; verify it with a binary of its own versions",
        out.run_id, stored.unreadable.empty() ? stored.Text() : stored.unreadable, current.Text(),
        stale));
  }
  const std::string backend = core::ProvenanceField(run.provenance, "gemm_backend")
                                  .value_or(std::string(kLegacyGemmBackend));
  if (backend != nn::GemmBackendString()) {
    throw core::UsageError(fmt::format(
        "run {} was computed with GEMM backend '{}', this binary uses '{}': another backend or "
        "kernel choice gives other bits; verify it with a build of that backend on a CPU that "
        "picks the same kernels",
        out.run_id, backend, nn::GemmBackendString()));
  }

  const std::vector<db::IterationRow> rows = store.Iterations(out.run_id);
  const std::vector<db::EvalRecord> evals = store.Evals(out.run_id);
  if (rows.empty()) {
    throw core::UsageError(fmt::format("run {} has no stored iterations to verify", out.run_id));
  }
  out.iterations_stored = static_cast<int64_t>(rows.size());
  const int64_t wanted = options.iterations.value_or(out.iterations_stored);
  if (wanted < 1) {
    throw core::UsageError(
        fmt::format("--iterations must be at least 1 (or 'all'), got {}", wanted));
  }
  out.iterations_checked = std::min(wanted, out.iterations_stored);

  // stored rows by iteration
  std::map<int64_t, db::EvalRecord> eval_of;
  for (const db::EvalRecord& e : evals) eval_of[e.iteration] = e;
  std::map<int64_t, std::vector<db::StatRecord>> stats_of;
  for (db::StatRecord& s : store.IterationStats(out.run_id)) {
    if (s.key.rfind("time/", 0) != 0) stats_of[s.iteration].push_back(std::move(s));
  }
  std::map<int64_t, std::vector<db::EpisodeRecord>> episodes_of;
  for (const db::EpisodeRecord& e : store.Episodes(out.run_id))
    episodes_of[e.iteration].push_back(e);
  const int eval_episodes = evals.empty() ? 10 : static_cast<int>(evals.front().episodes);

  const algorithms::AlgoConfig config{run.algo, run.preset, run.env, run.suite, run.settings, 0};
  auto experiment = BuildExperiment(config, run.seed, run.budget_steps, eval_episodes);
  const double cpu0 = core::ProcessCpuSeconds();
  for (int64_t i = 1; i <= out.iterations_checked && out.ok(); ++i) {
    const IterationResult r = experiment->RunIteration();
    const db::IterationRow& row = rows[static_cast<size_t>(i - 1)];
    auto differ = [&](const std::string& what) {
      out.difference = fmt::format("iteration {}: {}", i, what);
    };
    if (row.iteration != i) {
      differ(
          fmt::format("the database has no row of it (its next is iteration {})", row.iteration));
      break;
    }
    if (row.env_steps != r.env_steps) {
      differ(fmt::format("env steps stored {}, recomputed {}", row.env_steps, r.env_steps));
      break;
    }
    if (const auto e = eval_of.find(i); e != eval_of.end()) {
      const db::EvalRecord& s = e->second;
      if (!Same(s.mean_return, r.eval.mean_return)) {
        differ("evaluation mean return stored " + Bits(s.mean_return) + ", recomputed " +
               Bits(r.eval.mean_return));
      } else if (!Same(s.std_return, r.eval.std_return)) {
        differ("evaluation std stored " + Bits(s.std_return) + ", recomputed " +
               Bits(r.eval.std_return));
      } else if (s.episodes != r.eval.episodes) {
        differ(fmt::format("evaluation episodes stored {}, recomputed {}", s.episodes,
                           r.eval.episodes));
      }
      ++out.evaluations;
    }
    if (!out.ok()) break;
    std::map<std::string, double> recomputed(r.stats.begin(), r.stats.end());
    for (const db::StatRecord& s : stats_of[i]) {
      const auto it = recomputed.find(s.key);
      if (it == recomputed.end()) {
        differ(fmt::format("statistic {} is stored but not computed by this binary", s.key));
        break;
      }
      if (!Same(s.value, it->second)) {
        differ(fmt::format("statistic {} stored {}, recomputed {}", s.key, Bits(s.value),
                           Bits(it->second)));
        break;
      }
      ++out.statistics;
      if (s.key == kParameterHashStat) ++out.parameter_hashes;
    }
    if (!out.ok()) break;
    const std::vector<db::EpisodeRecord>& stored_episodes = episodes_of[i];
    if (stored_episodes.size() != r.episodes.size()) {
      differ(fmt::format("{} training episodes stored, {} recomputed", stored_episodes.size(),
                         r.episodes.size()));
      break;
    }
    for (size_t k = 0; k < stored_episodes.size(); ++k) {
      const db::EpisodeRecord& s = stored_episodes[k];
      const EpisodeRecord& e = r.episodes[k];
      if (s.episode != e.index || s.env_steps != e.end_env_steps || s.length != e.length ||
          !Same(s.episode_return, e.ret)) {
        differ(fmt::format(
            "training episode {} stored (index {}, end {}, length {}, return {}), recomputed "
            "(index {}, end {}, length {}, return {})",
            k, s.episode, s.env_steps, s.length, Bits(s.episode_return), e.index, e.end_env_steps,
            e.length, Bits(e.ret)));
        break;
      }
      ++out.episodes;
    }
    if (!options.quiet && out.ok()) {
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
