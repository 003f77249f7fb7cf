#include "core/provenance.h"

#include <unistd.h>

#include <fstream>
#include <set>
#include <sstream>

namespace qwr::core {
namespace {

std::string CompilerString() {
#if defined(__clang__)
  return "Clang " __clang_version__;
#elif defined(__GNUC__)
  return "GCC " + std::to_string(__GNUC__) + "." + std::to_string(__GNUC_MINOR__) + "." +
         std::to_string(__GNUC_PATCHLEVEL__);
#else
  return "unknown";
#endif
}

}  // namespace

std::vector<std::pair<std::string, std::string>> Provenance::Items() const {
  return {{"results_version", std::to_string(results_version)},
          {"code_version", code_version},
          {"compiler", compiler},
          {"build_flags", build_flags},
          {"mujoco_version", mujoco_version},
          {"cpu_model", cpu_model},
          {"cpu_flags", cpu_flags},
          {"host", host}};
}

Provenance CollectProvenance() {
  Provenance p;
  p.code_version = QWR_GIT_REV;
  p.compiler = CompilerString();
  p.build_flags = QWR_BUILD_FLAGS;
  p.mujoco_version = QWR_MUJOCO_VERSION;
  // the SIMD-relevant subset of the CPU flags, in a fixed order
  static const char* kInteresting[] = {"sse4_2",   "avx",      "avx2",        "fma",     "avx512f",
                                       "avx512bw", "avx512vl", "avx512_vnni", "amx_tile"};
  std::ifstream cpuinfo("/proc/cpuinfo");
  std::string line;
  std::set<std::string> flags;
  while (std::getline(cpuinfo, line)) {
    const auto colon = line.find(':');
    if (colon == std::string::npos) continue;
    std::string key = line.substr(0, colon);
    while (!key.empty() && (key.back() == ' ' || key.back() == '\t')) key.pop_back();
    const std::string value = colon + 2 <= line.size() ? line.substr(colon + 2) : "";
    if (key == "model name" && p.cpu_model.empty()) p.cpu_model = value;
    if (key == "flags" && flags.empty()) {
      std::istringstream ss(value);
      std::string f;
      while (ss >> f) flags.insert(f);
    }
  }
  for (const char* f : kInteresting) {
    if (!flags.count(f)) continue;
    if (!p.cpu_flags.empty()) p.cpu_flags += ' ';
    p.cpu_flags += f;
  }
  char host[256] = {0};
  if (::gethostname(host, sizeof(host) - 1) == 0) p.host = host;
  return p;
}

std::string VersionString() { return std::string(QWR_VERSION) + " (" + QWR_GIT_REV + ")"; }

}  // namespace qwr::core
