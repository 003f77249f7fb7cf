// Helpers shared by the sweeps tests: temporary folders, files, a fake resolver.
#ifndef QWR_TESTS_SWEEPS_TEST_UTIL_H_
#define QWR_TESTS_SWEEPS_TEST_UTIL_H_

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "core/hash.h"
#include "sweeps/plan.h"
#include "tests/temp_dir.h"

namespace qwr::sweeps::testing {

using TempDir = qwr::testing::TempDir;

inline std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

inline void Spit(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

inline std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

// A resolver standing in for the algorithm registry: the settings text is the preset, the
// overrides and the env options (as env.key=value), one line each; the run id is core::RunId of
// it.
inline ResolvedCell FakeResolve(const std::string& algo, const std::string& preset,
                                const core::Overrides& overrides,
                                const core::Overrides& env_overrides, const std::string& env,
                                uint64_t seed) {
  std::string settings = "preset=" + preset + "\n";
  for (const auto& [k, v] : overrides) settings += k + "=" + v + "\n";
  for (const auto& [k, v] : env_overrides) settings += "env." + k + "=" + v + "\n";
  return {settings, core::RunId(algo, settings, env, seed)};
}

}  // namespace qwr::sweeps::testing

#endif  // QWR_TESTS_SWEEPS_TEST_UTIL_H_
