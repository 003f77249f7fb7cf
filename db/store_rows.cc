// Store, the rows of a run's iterations: recording an iteration (its iterations row,
// evaluation, statistics and episodes), replacing or cutting back a run's iterations, reading
// them live or archived, and the rows digest.
#include <fmt/format.h>

#include <cstdint>
#include <iterator>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "core/hash.h"
#include "core/serialize.h"
#include "db/schema.h"
#include "db/statement.h"
#include "db/store.h"

namespace qwr::db {
namespace {

// rows of kIterationRows, kEvalRows, kStatRows and kEpisodeRows (their columns in order)
IterationRow ReadIteration(Statement& s) {
  return {s.Int(0), s.Int(1), s.Real(2), s.Real(3), s.Real(4)};
}
EvalRecord ReadEval(Statement& s) {
  return {s.Int(0), s.Int(1), s.RealOrNan(2), s.RealOrNan(3), s.Int(4), s.Real(5)};
}
StatRecord ReadStat(Statement& s) { return {s.Int(0), s.Int(1), s.Text(2), s.RealOrNan(3)}; }
EpisodeRecord ReadEpisode(Statement& s) {
  EpisodeRecord e;
  e.iteration = s.Int(0);
  e.episode = s.Int(1);
  e.env_steps = s.Int(2);
  e.episode_return = s.RealOrNan(3);
  e.length = s.Int(4);
  return e;
}

}  // namespace

void Store::RecordIteration(const std::string& run_id, const IterationRecord& r) {
  Transaction tx(*this);
  const double now = Now();
  // a trainer that lost its lease writes nothing: the check and the writes are one transaction
  if (!r.lease_host.empty()) {
    Statement s = Query("SELECT lease_host, lease_pid FROM runs WHERE run_id = ?1", run_id);
    if (!s.Step()) Fail(fmt::format("no run {} to record an iteration of", run_id));
    if (s.Text(0) != r.lease_host || s.Int(1) != r.lease_pid) {
      throw LeaseLost(fmt::format(
          "run {}: the lease of host {} pid {} was taken over by host {} pid {}; this trainer "
          "stops without recording iteration {}",
          run_id, r.lease_host, r.lease_pid, s.Text(0).empty() ? "(none)" : s.Text(0), s.Int(1),
          r.iteration));
    }
  }
  const int changed =
      Query(
          "UPDATE runs SET env_steps = ?2, iterations = ?3, wall_seconds = ?4, cpu_seconds = ?5, "
          "lease_heartbeat = CASE WHEN lease_host = '' THEN lease_heartbeat ELSE ?6 END, "
          "checkpoint_path = CASE WHEN ?7 = '' THEN checkpoint_path ELSE ?7 END "
          "WHERE run_id = ?1",
          run_id, r.env_steps, r.iteration, r.wall_seconds, r.cpu_seconds, now, r.checkpoint_path)
          .Run();
  if (changed != 1) Fail(fmt::format("no run {} to record an iteration of", run_id));
  Query(
      "INSERT OR IGNORE INTO iterations (run_id, iteration, env_steps, wall_seconds, "
      "cpu_seconds, recorded) VALUES (?1, ?2, ?3, ?4, ?5, ?6)",
      run_id, r.iteration, r.env_steps, r.wall_seconds, r.cpu_seconds, now)
      .Run();
  if (r.eval) {
    Query(
        "INSERT OR IGNORE INTO evals (run_id, iteration, env_steps, mean_return, std_return, "
        "episodes, wall_seconds) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)",
        run_id, r.iteration, r.env_steps, r.eval->mean_return, r.eval->std_return, r.eval->episodes,
        r.eval->wall_seconds)
        .Run();
  }
  for (const Stat& stat : r.stats) {
    Query(
        "INSERT OR IGNORE INTO iteration_stats (run_id, iteration, env_steps, key, value) "
        "VALUES (?1, ?2, ?3, ?4, ?5)",
        run_id, r.iteration, r.env_steps, stat.key, stat.value)
        .Run();
  }
  // every episode under the record's iteration
  for (const EpisodeRecord& e : r.episodes) {
    Query(
        "INSERT OR IGNORE INTO episodes (run_id, iteration, episode, env_steps, return, length) "
        "VALUES (?1, ?2, ?3, ?4, ?5, ?6)",
        run_id, r.iteration, e.episode, e.env_steps, e.episode_return, e.length)
        .Run();
  }
  tx.Commit();
}

void Store::ReplaceIterations(const std::string& run_id,
                              const std::vector<IterationRecord>& records,
                              const std::optional<std::string>& provenance) {
  if (records.empty()) Fail(fmt::format("no iterations to replace those of run {} with", run_id));
  Transaction tx(*this);
  if (!records.front().lease_host.empty()) {
    // the lease check of RecordIteration, before anything is deleted
    Statement s = Query("SELECT lease_host, lease_pid FROM runs WHERE run_id = ?1", run_id);
    if (!s.Step()) Fail(fmt::format("no run {} to replace the iterations of", run_id));
    if (s.Text(0) != records.front().lease_host || s.Int(1) != records.front().lease_pid) {
      throw LeaseLost(fmt::format("run {}: the lease was taken over by host {} pid {}", run_id,
                                  s.Text(0), s.Int(1)));
    }
  }
  for (const char* table : {"evals", "iteration_stats", "episodes", "iterations"}) {
    Query(fmt::format("DELETE FROM {} WHERE run_id = ?1", table), run_id).Run();
  }
  for (const IterationRecord& r : records) RecordIteration(run_id, r);
  if (provenance) SetProvenance(run_id, *provenance);
  tx.Commit();
}

void Store::DeleteAfterIteration(const std::string& run_id, int64_t iteration) {
  Transaction tx(*this);
  for (const char* table : {"evals", "iteration_stats", "episodes", "iterations"}) {
    Query(fmt::format("DELETE FROM {} WHERE run_id = ?1 AND iteration > ?2", table), run_id,
          iteration)
        .Run();
  }
  // the run's totals become those of the last iteration kept (zero if none)
  const IterationRow last =
      Query(
          "SELECT iteration, env_steps, wall_seconds, cpu_seconds, recorded FROM iterations "
          "WHERE run_id = ?1 ORDER BY iteration DESC LIMIT 1",
          run_id)
          .First(ReadIteration)
          .value_or(IterationRow{});
  Query(
      "UPDATE runs SET iterations = ?2, env_steps = ?3, wall_seconds = ?4, cpu_seconds = ?5 "
      "WHERE run_id = ?1",
      run_id, last.iteration, last.env_steps, last.wall_seconds, last.cpu_seconds)
      .Run();
  tx.Commit();
}

Statement Store::RowsOf(const RowTable& table, const std::string& run_id,
                        const std::string* archive) {
  if (archive == nullptr) {
    return Query(fmt::format("SELECT {} FROM {} WHERE run_id = ?1 ORDER BY {}", table.columns,
                             table.name, table.order),
                 run_id);
  }
  return Query(fmt::format("SELECT {} FROM archived_{} WHERE run_id = ?1 AND archive = ?2 "
                           "ORDER BY {}",
                           table.columns, table.name, table.order),
               run_id, *archive);
}

std::vector<IterationRow> Store::Iterations(const std::string& run_id) {
  return RowsOf(kIterationRows, run_id, nullptr).Rows(ReadIteration);
}
std::vector<EvalRecord> Store::Evals(const std::string& run_id) {
  return RowsOf(kEvalRows, run_id, nullptr).Rows(ReadEval);
}
std::vector<StatRecord> Store::IterationStats(const std::string& run_id) {
  return RowsOf(kStatRows, run_id, nullptr).Rows(ReadStat);
}
std::vector<EpisodeRecord> Store::Episodes(const std::string& run_id) {
  return RowsOf(kEpisodeRows, run_id, nullptr).Rows(ReadEpisode);
}
// a database before the archive tables (schema 3) has no archived rows
std::vector<EvalRecord> Store::ArchivedEvals(const std::string& run_id,
                                             const std::string& archive) {
  if (schema_ < 3) return {};
  return RowsOf(kEvalRows, run_id, &archive).Rows(ReadEval);
}
std::vector<StatRecord> Store::ArchivedIterationStats(const std::string& run_id,
                                                      const std::string& archive) {
  if (schema_ < 3) return {};
  return RowsOf(kStatRows, run_id, &archive).Rows(ReadStat);
}
std::vector<EpisodeRecord> Store::ArchivedEpisodes(const std::string& run_id,
                                                   const std::string& archive) {
  if (schema_ < 3) return {};
  return RowsOf(kEpisodeRows, run_id, &archive).Rows(ReadEpisode);
}

uint64_t Store::FoldRows(uint64_t digest, const std::string& run_id, int64_t first, int64_t last) {
  // every row of iterations first..last, encoded under the iteration it belongs to
  std::map<int64_t, core::Writer> rows;
  for (size_t t = 0; t < std::size(kRowTables); ++t) {
    const RowTable& table = *kRowTables[t];
    Statement s =
        Query(fmt::format(
                  "SELECT {} FROM {} WHERE run_id = ?1 AND iteration BETWEEN ?2 AND ?3 ORDER BY {}",
                  table.columns, table.name, table.order),
              run_id, first, last);
    while (s.Step()) {
      core::Writer& out = rows[s.Int(0)];
      out.U8(static_cast<uint8_t>(t + 1));
      for (int c = 0; c < s.Columns(); ++c) {
        if ((table.reals >> c & 1) != 0) {
          out.U8(s.IsNull(c) ? 0 : 1);
          if (!s.IsNull(c)) out.F64(s.Real(c));
        } else if (s.IsText(c)) {
          out.Str(s.Text(c));
        } else {
          out.I64(s.Int(c));
        }
      }
    }
  }
  for (const auto& [iteration, bytes] : rows) {
    core::Writer next;
    next.U64(digest);
    next.Raw(bytes.bytes().data(), bytes.bytes().size());
    digest = core::Hash64(next.bytes());
  }
  return digest;
}

uint64_t Store::RowsDigest(const std::string& run_id, int64_t through) {
  return FoldRows(kEmptyRowsDigest, run_id, std::numeric_limits<int64_t>::min(), through);
}

uint64_t Store::ExtendRowsDigest(uint64_t digest, const std::string& run_id, int64_t iteration) {
  return FoldRows(digest, run_id, iteration, iteration);
}

}  // namespace qwr::db
