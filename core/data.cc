#include "core/data.h"

#include <cstdlib>
#include <filesystem>

#include "core/error.h"

namespace qwr::core {

namespace fs = std::filesystem;

std::vector<std::string> DataDirs() {
  if (const char* dir = std::getenv(kDataDirVariable); dir != nullptr && *dir != '\0') {
    return {dir};
  }
  std::vector<std::string> out;
  std::error_code ec;
  // the binary's real location: a symlink to it finds the data beside the target
  const fs::path self = fs::canonical("/proc/self/exe", ec);
  if (ec) return out;
  for (fs::path dir = self.parent_path(); !dir.empty(); dir = dir.parent_path()) {
    out.push_back((dir / "share" / "qwr").string());
    if (dir == dir.root_path()) break;
  }
  return out;
}

std::string FindData(std::string_view relative) {
  std::string tried;
  for (const std::string& dir : DataDirs()) {
    const fs::path path = fs::path(dir) / relative;
    std::error_code ec;
    if (fs::exists(path, ec)) return path.string();
    tried += (tried.empty() ? "" : ", ") + path.string();
  }
  throw RuntimeError(
      "data file '" + std::string(relative) + "' not found; looked at " +
      (tried.empty() ? std::string("nothing (the binary's location is unknown)") : tried) +
      ". Install qwr (cmake --install BUILD --prefix PREFIX puts it in "
      "PREFIX/share/qwr), run the build's build/bin/qwr, or set " +
      kDataDirVariable +
      " to the folder holding models/ and "
      "reference-results.csv");
}

}  // namespace qwr::core
