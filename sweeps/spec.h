// Sweep files: a declarative TOML description of entries (algorithm + preset + overrides + label)
// crossed with environments and seeds, parsed into a Spec. The format:
//
//   name = "quick"                      # sweep name (required)
//   description = "..."                 # optional free text
//   envs = ["Hopper", "ChainContinuous"]
//   seeds = 2                           # a count n (seeds 0..n-1) or a list [0, 3, 7]
//   budget = 10000                      # environment steps per cell
//
//   [[entry]]
//   label = "QWR-LSE"                   # display label (required, unique)
//   algo = "qwr"                        # algorithm name (required)
//   preset = "quick"                    # optional; omitted or "" = "defaults", the preset
//                                       # every algorithm has: its declared defaults
//   envs = [...], seeds = ..., budget = ...   # optional per-entry replacements
//   [entry.overrides]                   # optional; key = string | integer | float | bool | [ints]
//   aggregate = "lse"
//   [entry.grid]                        # optional; key = [v1, v2, ...]: the cartesian product
//   temperature = [0.5, 1.0]            # labels become "QWR-LSE temperature=0.5"
//   [entry.env_overrides]               # optional; the environment's options, as
//   time_limit = 500                    # `qwr run --env-set` (see `qwr envs NAME`)
//
// Parameter names inside overrides, env_overrides and grids are validated by the application when
// it resolves a cell, not here. Errors are core::UsageError with "file:line:column: message".
#ifndef QWR_SWEEPS_SPEC_H_
#define QWR_SWEEPS_SPEC_H_

#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/params.h"

namespace qwr::sweeps {

// One grid axis: a parameter name and the values (as override text) it takes.
struct GridAxis {
  std::string key;
  std::vector<std::string> values;
};

// One [[entry]] of a sweep file, with the sweep-level defaults already filled in.
struct Entry {
  std::string label;
  std::string algo;
  std::string preset;             // never empty: core::kDefaultsPreset if the file names none
  core::Overrides overrides;      // in key order, values as text
  core::Overrides env_overrides;  // the environment options, in key order, values as text
  std::vector<GridAxis> grid;     // in key order; empty when the entry has no grid
  std::vector<std::string> envs;
  std::vector<uint64_t> seeds;
  int64_t budget_steps = 0;
  std::string where;  // "file:line:column" of the entry, for later error messages
};

// A parsed sweep file.
struct Spec {
  std::string name;
  std::string description;
  std::string source;  // the path (or name) the text came from
  std::vector<Entry> entries;
};

// Parses sweep text; `source` names it in error messages. Throws core::UsageError.
Spec ParseSpec(std::string_view text, std::string_view source);

// Reads and parses a sweep file. Throws core::UsageError (also when it cannot be read).
Spec ParseSpecFile(const std::string& path);

}  // namespace qwr::sweeps

#endif  // QWR_SWEEPS_SPEC_H_
