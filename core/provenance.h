// Provenance of a build and a machine: what a report needs to say where a number came from.
#ifndef QWR_CORE_PROVENANCE_H_
#define QWR_CORE_PROVENANCE_H_

#include <string>
#include <utility>
#include <vector>

namespace qwr::core {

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
