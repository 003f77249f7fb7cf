// Provenance of a build and a machine: what a report needs to say where a number came from.
#ifndef QWR_CORE_PROVENANCE_H_
#define QWR_CORE_PROVENANCE_H_

#include <string>
#include <utility>
#include <vector>

namespace qwr::core {

// The version of what runs compute. Bumped by every change that alters the numbers a run
// produces for the same settings and seed (and only by those): runs of different results
// versions are never pooled by reports, and a checkpoint is resumed only by a binary of its
// own results version. History:
//   1  runs stored before the constant existed (their provenance has no results_version)
//   2  fidelity fixes: observation normalizer floor and clip (identity for MinAtar), eviction
//      before training, xbpeng's action normalization and epoch minibatches in AWR `peng`, raw
//      actions to the env by default, MinAtar's action injection width 256 without embedding
//      bias, Freeway's end terminal
//   3  ChainGrid starts on a uniformly drawn grid state (the state-determines-action control)
inline constexpr int kResultsVersion = 3;

struct Provenance {
  int results_version = kResultsVersion;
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
