#include "core/provenance.h"

#include <unistd.h>

#include <algorithm>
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
  return {{"code_version", code_version},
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

int ComponentResultsVersion(std::string_view component) {
  if (component == "core") return kCoreResultsVersion;
  for (const ComponentVersion& c : kComponentResultsVersions) {
    if (component == c.component) return c.version;
  }
  return 0;
}

std::string ResultsVersions::Text() const {
  return "core:" + std::to_string(core) + "," + algo + ":" + std::to_string(algo_version) + "," +
         suite + ":" + std::to_string(suite_version);
}

ResultsVersions CurrentResultsVersions(std::string_view algo, std::string_view suite) {
  ResultsVersions v;
  v.algo = algo;
  v.suite = suite;
  v.core = kCoreResultsVersion;
  v.algo_version = ComponentResultsVersion(algo);
  v.suite_version = ComponentResultsVersion(suite);
  return v;
}

namespace {

// a positive version number, or 0
int ParseVersion(std::string_view text) {
  if (text.empty() || text.size() > 6) return 0;
  int n = 0;
  for (const char c : text) {
    if (c < '0' || c > '9') return 0;
    n = n * 10 + (c - '0');
  }
  return n;
}

}  // namespace

ResultsVersions StoredResultsVersions(const std::optional<std::string>& value,
                                      std::string_view algo, std::string_view suite) {
  ResultsVersions v;
  v.algo = algo;
  v.suite = suite;
  if (!value) {
    v.core = v.algo_version = v.suite_version = 1;
    return v;
  }
  if (const int n = ParseVersion(*value); n > 0) {
    v.core = v.algo_version = v.suite_version = n;
    return v;
  }
  std::string_view rest = *value;
  bool any = false;
  while (!rest.empty()) {
    const size_t end = std::min(rest.find(','), rest.size());
    const std::string_view item = rest.substr(0, end);
    rest.remove_prefix(std::min(end + 1, rest.size()));
    const size_t colon = item.find(':');
    const int n = colon == std::string_view::npos ? 0 : ParseVersion(item.substr(colon + 1));
    if (n == 0) {
      any = false;
      break;
    }
    any = true;
    const std::string_view name = item.substr(0, colon);
    if (name == "core") v.core = n;
    if (name == algo) v.algo_version = n;
    if (name == suite) v.suite_version = n;
  }
  if (!any) {
    v.core = v.algo_version = v.suite_version = 0;
    v.unreadable = *value;
  }
  return v;
}

std::string StaleComponents(const ResultsVersions& stored, const ResultsVersions& current) {
  if (!stored.unreadable.empty()) {
    return "results_version '" + stored.unreadable + "' is unreadable (this binary computes " +
           current.Text() + ")";
  }
  std::string out;
  auto check = [&](const std::string& name, int was, int now) {
    if (was == now) return;
    if (!out.empty()) out += ", ";
    out += name + " " + (was == 0 ? std::string("unversioned") : std::to_string(was)) +
           " (this binary computes " + (now == 0 ? std::string("none") : std::to_string(now)) + ")";
  };
  check("core", stored.core, current.core);
  check(current.algo, stored.algo_version, current.algo_version);
  check(current.suite, stored.suite_version, current.suite_version);
  return out;
}

std::optional<std::string> ProvenanceField(std::string_view text, std::string_view key) {
  while (!text.empty()) {
    const size_t end = std::min(text.find('\n'), text.size());
    std::string_view line = text.substr(0, end);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (line.size() > key.size() && line.substr(0, key.size()) == key && line[key.size()] == '=') {
      return std::string(line.substr(key.size() + 1));
    }
    text.remove_prefix(std::min(end + 1, text.size()));
  }
  return std::nullopt;
}

std::string VersionString() { return std::string(QWR_VERSION) + " (" + QWR_GIT_REV + ")"; }

}  // namespace qwr::core
