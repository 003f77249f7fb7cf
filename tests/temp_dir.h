// One fresh folder per use, unique across processes and checkouts (mkdtemp), removed with
// everything in it when the object goes. Tests that ran in fixed folders under /tmp collided
// when two checkouts ran the suite at the same time.
#ifndef QWR_TESTS_TEMP_DIR_H_
#define QWR_TESTS_TEMP_DIR_H_

#include <stdlib.h>

#include <filesystem>
#include <stdexcept>
#include <string>
#include <system_error>

namespace qwr::testing {

class TempDir {
 public:
  // the folder is <temp>/qwr_<tag>_XXXXXX
  explicit TempDir(const std::string& tag = "test") {
    std::string pattern =
        (std::filesystem::temp_directory_path() / ("qwr_" + tag + "_XXXXXX")).string();
    if (mkdtemp(pattern.data()) == nullptr) {
      throw std::runtime_error("mkdtemp failed for " + pattern);
    }
    path_ = pattern;
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  std::string operator/(const std::string& name) const { return (path_ / name).string(); }
  std::string str() const { return path_.string(); }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

}  // namespace qwr::testing

#endif  // QWR_TESTS_TEMP_DIR_H_
