// Provenance of a build and a machine: what a report needs to say where a number came from.
#ifndef QWR_CORE_PROVENANCE_H_
#define QWR_CORE_PROVENANCE_H_

#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace qwr::core {

// The versions of what runs compute, one per component: `core` (nn, replay and the experiment
// loop), each algorithm and each env suite. A component's version is bumped by every change to
// it that alters the numbers a run produces for the same settings and seed (and only by those);
// a fix that changes only some presets of an algorithm is a declared parameter those presets
// set (their run ids change by design), not a bump. A run uses three components — core, its
// algorithm, its env's suite — and is current when all three stored versions are this binary's;
// otherwise it is stale: never pooled with current runs by reports, never counted done by a
// sweep, refused by `qwr verify`, and its checkpoint is not resumed. A run stores its versions
// in its provenance as `results_version=core:3,qwr:3,mujoco:3`.
//
// History (until the split one number covered every component; a stored `results_version=N`,
// in provenance or a checkpoint of format 4 or older, stands for every component at N, and no
// results_version at all for every component at 1):
//   1  runs stored before the constant existed (their provenance has no results_version)
//   2  fidelity fixes: observation normalizer floor and clip (identity for MinAtar), eviction
//      before training, xbpeng's action normalization and epoch minibatches in AWR `peng`, raw
//      actions to the env by default, MinAtar's action injection width 256 without embedding
//      bias, Freeway's end terminal
//   3  ChainGrid starts on a uniformly drawn grid state (the state-determines-action control)
//   the split into components (no result changed): every component at 3
inline constexpr int kCoreResultsVersion = 3;

// Every component but core with its version; a name missing here has no version in this
// binary (a run of it is stale). Algorithm and suite names never collide (a test checks).
struct ComponentVersion {
  const char* component;
  int version;
};
inline constexpr ComponentVersion kComponentResultsVersions[] = {
    // algorithms
    {"awr", 3},
    {"ppo", 3},
    {"qwr", 3},
    {"random", 3},
    {"sac", 3},
    // env suites
    {"minatar", 3},
    {"mujoco", 3},
    {"toy", 3},
};

// This binary's version of a component ("core", an algorithm or a suite); 0 when it has none.
int ComponentResultsVersion(std::string_view component);

// The results versions of one run: its three components and their versions.
struct ResultsVersions {
  std::string algo, suite;
  int core = 0, algo_version = 0, suite_version = 0;  // 0: unknown
  std::string unreadable;  // a stored value that is neither form (then every version is 0)
  // "core:3,qwr:3,mujoco:3": what provenance stores
  std::string Text() const;
  friend bool operator==(const ResultsVersions&, const ResultsVersions&) = default;
};

// This binary's versions for a run of `algo` on an env of `suite`.
ResultsVersions CurrentResultsVersions(std::string_view algo, std::string_view suite);

// The versions a stored `results_version` value stands for: nullopt (absent) is every
// component at 1, "N" every component at N, "core:A,<algo>:B,<suite>:C" (any order) itself; a
// component the list lacks is 0, and so is every one of a value of neither form.
ResultsVersions StoredResultsVersions(const std::optional<std::string>& value,
                                      std::string_view algo, std::string_view suite);

// The components whose stored version differs from this binary's, e.g. "qwr 2 (this binary
// computes 3)"; empty when `stored` is current.
std::string StaleComponents(const ResultsVersions& stored, const ResultsVersions& current);

// The value of `key` in key=value provenance text (the first line `key=...`), if any.
std::optional<std::string> ProvenanceField(std::string_view text, std::string_view key);

// The build's provenance (the results versions are a run's: ResultsVersions).
struct Provenance {
  std::string code_version;    // git describe of the source tree at configure time
  std::string compiler;        // e.g. "GCC 12.2.0"
  std::string build_flags;     // build type flags and the ISA level
  std::string mujoco_version;  // the MuJoCo the binary was built against
  std::string cpu_model;       // /proc/cpuinfo "model name"
  std::string cpu_flags;       // the SIMD flags of the CPU (sse4_2 avx avx2 fma avx512f ...)
  std::string host;            // hostname
  // name → value, in a fixed order, for storage and printing
  std::vector<std::pair<std::string, std::string>> Items() const;
};

// The build's provenance plus the current machine's CPU and host name.
Provenance CollectProvenance();

// The project version, e.g. "0.1.0 (abc123def456)".
std::string VersionString();

}  // namespace qwr::core

#endif  // QWR_CORE_PROVENANCE_H_
