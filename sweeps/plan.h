// The plan of a sweep: its cells in a stable order (entries × grid points × envs × seeds), each
// with its run id and resolved settings, plus the manifest file that carries a plan to Slurm
// array tasks (index → cell).
#ifndef QWR_SWEEPS_PLAN_H_
#define QWR_SWEEPS_PLAN_H_

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "core/params.h"
#include "sweeps/spec.h"

namespace qwr::sweeps {

// One run of a sweep: what `qwr run` needs plus the identity of the run.
struct Cell {
  int index = 0;      // position in the plan (the Slurm array task id)
  std::string label;  // display label, grid values appended ("QWR-LSE temperature=0.5")
  std::string algo;
  std::string preset;             // empty: the algorithm's defaults
  core::Overrides overrides;      // entry overrides, then grid values
  core::Overrides env_overrides;  // the entry's environment options (`qwr run --env-set`)
  std::string env;
  uint64_t seed = 0;
  int64_t budget_steps = 0;
  std::string run_id;    // core::RunId of algo, settings, env, seed
  std::string settings;  // canonical resolved settings text (one key=value line each)
};

// What the application's resolver returns for one cell.
struct ResolvedCell {
  std::string settings;  // canonical resolved settings text
  std::string run_id;
};

// Resolves a cell's settings and run id; the application wires it to the algorithm registry.
// It throws core::UsageError for unknown algorithms, presets or parameters.
using Resolver = std::function<ResolvedCell(
    const std::string& algo, const std::string& preset, const core::Overrides& overrides,
    const core::Overrides& env_overrides, const std::string& env, uint64_t seed)>;

// An expanded sweep.
struct Plan {
  std::string name;
  std::vector<Cell> cells;
};

// The most cells a sweep may have.
inline constexpr int64_t kMaxCells = 100000;

// The number of cells a spec expands to (saturating at INT64_MAX), counted without expanding.
int64_t CountCells(const Spec& spec);

// Expands a spec into cells in the order entries × grid points (first grid key slowest) × envs
// × seeds. Resolver errors are rethrown as core::UsageError prefixed with the entry's position;
// two cells with the same run id are an error too, and so is a spec of more than kMaxCells
// cells (counted before anything is expanded).
Plan MakePlan(const Spec& spec, const Resolver& resolve);

// The manifest: a TOML file (format "qwr-manifest", version 1) with one [[cell]] per index (a
// cell's env_overrides only when it has some, so that older manifests read alike).
std::string ManifestText(const Plan& plan);
// Parses manifest text; throws core::RuntimeError naming `source` and the problem.
Plan ParseManifest(std::string_view text, std::string_view source);
// Writes the manifest atomically.
void WriteManifest(const Plan& plan, const std::string& path);
// Reads a manifest file; throws core::RuntimeError when it is missing or malformed.
Plan ReadManifest(const std::string& path);
// One cell of a manifest file by index; throws core::UsageError when out of range.
Cell ReadManifestCell(const std::string& path, int index);

// A human-readable table of the cells (index, label, env, seed, budget, run id, and "done" for
// the cells `is_done` accepts when it is set): what `qwr sweep --dry-run` prints.
std::string DescribePlan(const Plan& plan, const std::function<bool(const Cell&)>& is_done = {});

// The same table with a free-form status per cell ("done", "running 37/100", "partial 3/100",
// "stale", "todo"); the closing line counts the cells by the status's first word (todo aside)
// and says how many are left to run (every cell not done).
std::string DescribePlanStates(const Plan& plan,
                               const std::function<std::string(const Cell&)>& state);

}  // namespace qwr::sweeps

#endif  // QWR_SWEEPS_PLAN_H_
