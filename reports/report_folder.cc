#include "reports/report_folder.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <signal.h>
#include <stdio.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string_view>
#include <vector>

#include "core/error.h"
#include "core/process.h"
#include "core/serialize.h"

namespace qwr::reports {
namespace {

namespace fs = std::filesystem;

// what an existing path is to a report
enum class FolderKind { kMissing, kEmpty, kReport, kOlderReport, kForeign, kNotAFolder };

// the test hooks of report_folder.h: a kill at a named point
void KillAt(std::string_view point) {
  const char* at = std::getenv("QWR_TEST_KILL_REPORT");
  if (at != nullptr && point == at) ::raise(SIGKILL);
}

// the files a report writes: its pages, tables, plots and clips
bool IsReportFileName(const fs::path& name) {
  const std::string ext = name.extension().string();
  return name == kReportMarker || ext == ".html" || ext == ".md" || ext == ".csv" ||
         ext == ".svg" || ext == ".webp";
}

// adds to `others` the entries of `dir` that no report writes (as "sub/name"): anything but
// regular files with a report's names, and folders (one level) holding only such files
void ListOthers(const fs::path& dir, const std::string& prefix, bool top,
                std::vector<std::string>* others) {
  std::error_code ec;
  for (const fs::directory_entry& e : fs::directory_iterator(dir, ec)) {
    const fs::path name = e.path().filename();
    std::error_code type_ec;
    const fs::file_type type = e.symlink_status(type_ec).type();
    if (type == fs::file_type::directory && top) {
      ListOthers(e.path(), prefix + name.string() + "/", /*top=*/false, others);
    } else if (type != fs::file_type::regular || !IsReportFileName(name)) {
      others->push_back(prefix + name.string() + (type == fs::file_type::directory ? "/" : ""));
    }
  }
  if (ec) {
    throw core::RuntimeError(
        fmt::format("cannot list the report folder {}: {}", dir.string(), ec.message()));
  }
}

// what `dir` holds; `foreign` gets the entries no report writes (when it is kForeign)
FolderKind Classify(const fs::path& dir, std::vector<std::string>* foreign = nullptr) {
  std::error_code ec;
  const fs::file_status status = fs::symlink_status(dir, ec);
  if (ec || status.type() == fs::file_type::not_found) return FolderKind::kMissing;
  if (status.type() != fs::file_type::directory) return FolderKind::kNotAFolder;
  if (fs::is_empty(dir, ec) && !ec) return FolderKind::kEmpty;
  std::vector<std::string> others;
  ListOthers(dir, "", /*top=*/true, &others);
  auto has = [&](const char* name) { return fs::is_regular_file(dir / name, ec); };
  const bool marked = has(kReportMarker), older = has("index.html") && has("report.md");
  if (others.empty() && marked) return FolderKind::kReport;
  if (others.empty() && older) return FolderKind::kOlderReport;
  if (foreign != nullptr) {
    std::sort(others.begin(), others.end());
    *foreign = others;  // empty: report files only, but neither marker nor index.html and report.md
  }
  return FolderKind::kForeign;
}

// the folder the report goes to: absolute, without a trailing '/', a link followed
fs::path Resolve(const std::string& out) {
  fs::path target = fs::absolute(out).lexically_normal();
  if (target.filename().empty()) target = target.parent_path();
  std::error_code ec;
  if (fs::symlink_status(target, ec).type() == fs::file_type::symlink) {
    target = fs::canonical(target, ec);
    if (ec) throw core::UsageError(fmt::format("--out {}: {}", out, ec.message()));
  }
  if (target.filename().empty() || target == target.root_path()) {
    throw core::UsageError(fmt::format("--out {}: a report needs a folder below another one", out));
  }
  return target;
}

// refuses a target that may not be replaced: a file, a folder with files no report wrote, the
// current folder (or one holding it)
void CheckReplaceable(const std::string& out, const fs::path& target) {
  std::vector<std::string> foreign;
  switch (Classify(target, &foreign)) {
    case FolderKind::kMissing:
      return;
    case FolderKind::kNotAFolder:
      throw core::UsageError(fmt::format("--out {}: is a file, not a folder", out));
    case FolderKind::kForeign: {
      const size_t shown = std::min<size_t>(foreign.size(), 5);
      const std::string what =
          foreign.empty() ? fmt::format(
                                "holds no report (neither its marker file {} nor index.html and "
                                "report.md)",
                                kReportMarker)
                          : fmt::format("holds files that no report wrote ({}{})",
                                        fmt::join(foreign.begin(), foreign.begin() + shown, ", "),
                                        foreign.size() > shown
                                            ? fmt::format(" and {} more", foreign.size() - shown)
                                            : "");
      throw core::UsageError(fmt::format(
          "--out {} {}: a report replaces its whole folder, so it writes only into a new or "
          "empty folder or one holding a report (marked by its file {}); nothing was changed. "
          "Pass another --out, or move those files away",
          out, what, kReportMarker));
    }
    default:
      break;
  }
  std::error_code ec;
  const fs::path here = fs::current_path(ec);
  if (!ec &&
      std::mismatch(target.begin(), target.end(), here.begin(), here.end()).first == target.end()) {
    throw core::UsageError(fmt::format(
        "--out {} is the current folder or holds it: a report replaces its whole folder; run "
        "qwr report from another folder",
        out));
  }
}

// the temporary folders beside `target` of this process: "new" and "old"
fs::path TempFolder(const fs::path& target, std::string_view kind) {
  return target.parent_path() / fmt::format("{}.qwr-{}.{}.{}", target.filename().string(), kind,
                                            core::HostName(), ::getpid());
}

// removes the temporary folders beside `target` that dead processes of this host left, when they
// hold a report (or nothing): those of live processes, other hosts and anything else are kept
void RemoveLeftovers(const fs::path& target) {
  std::error_code ec;
  for (const fs::directory_entry& e : fs::directory_iterator(target.parent_path(), ec)) {
    const std::string name = e.path().filename().string();
    for (const std::string_view kind : {"new", "old"}) {
      const std::string prefix =
          fmt::format("{}.qwr-{}.{}.", target.filename().string(), kind, core::HostName());
      if (name.size() <= prefix.size() || name.compare(0, prefix.size(), prefix) != 0) continue;
      const std::string_view rest = std::string_view(name).substr(prefix.size());
      int64_t pid = 0;
      const auto [end, err] = std::from_chars(rest.data(), rest.data() + rest.size(), pid);
      if (err != std::errc() || end != rest.data() + rest.size() || pid <= 0) continue;
      if (pid == ::getpid() || !core::ProcessIsGone(pid)) continue;
      FolderKind k = FolderKind::kForeign;
      try {
        k = Classify(e.path());
      } catch (const core::RuntimeError&) {
        continue;  // unreadable: not proven a report, kept
      }
      if (k == FolderKind::kEmpty || k == FolderKind::kReport || k == FolderKind::kOlderReport) {
        std::error_code rm;
        fs::remove_all(e.path(), rm);
      }
    }
  }
}

// makes the renames in `dir` durable
void SyncFolder(const fs::path& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

// `what` failed with `err`; `state` says where the old report is
[[noreturn]] void SwapFailed(const fs::path& target, const std::string& what, int err,
                             const std::string& state = "it is unchanged") {
  throw core::RuntimeError(
      fmt::format("cannot put the new report in place of {}: {} failed ({}); {}", target.string(),
                  what, std::strerror(err), state));
}

// puts the folder `fresh` at `target`, an existing folder: exchanged in one step where the file
// system can, else `target` is set aside first (and put back if the second rename fails);
// returns where the old folder is now
fs::path Swap(const fs::path& fresh, const fs::path& target) {
  const char* mode = std::getenv("QWR_TEST_REPORT_SWAP");
  const bool exchange = mode == nullptr || std::string_view(mode) != "rename";
#ifdef RENAME_EXCHANGE
  if (exchange) {
    if (::renameat2(AT_FDCWD, fresh.c_str(), AT_FDCWD, target.c_str(), RENAME_EXCHANGE) == 0) {
      return fresh;
    }
    if (errno != EINVAL && errno != ENOSYS) SwapFailed(target, "the exchange", errno);
  }
#else
  (void)exchange;
#endif
  const fs::path old = TempFolder(target, "old");
  if (::rename(target.c_str(), old.c_str()) != 0) SwapFailed(target, "setting it aside", errno);
  if (::rename(fresh.c_str(), target.c_str()) != 0) {
    const int err = errno;
    const bool back = ::rename(old.c_str(), target.c_str()) == 0;
    SwapFailed(target, "the rename of " + fresh.string(), err,
               back ? "it is unchanged" : "the old report is at " + old.string());
  }
  return old;
}

// the new folder: removed unless it took the old one's place
class NewFolder {
 public:
  explicit NewFolder(fs::path path) : path_(std::move(path)) {
    std::error_code ec;
    fs::remove_all(path_, ec);
    if (!fs::create_directory(path_, ec) || ec) {
      throw core::RuntimeError(fmt::format("cannot create the report folder {}: {}", path_.string(),
                                           ec ? ec.message() : "it exists"));
    }
    core::WriteFileAtomic((path_ / kReportMarker).string(), kReportMarkerText);
  }
  ~NewFolder() {
    if (!placed_) {
      std::error_code ec;
      fs::remove_all(path_, ec);
    }
  }
  NewFolder(const NewFolder&) = delete;
  NewFolder& operator=(const NewFolder&) = delete;
  const fs::path& path() const { return path_; }
  void Placed() { placed_ = true; }

 private:
  fs::path path_;
  bool placed_ = false;
};

}  // namespace

void WriteReportFolder(const std::string& out,
                       const std::function<void(const std::string&)>& write) {
  const fs::path target = Resolve(out);
  CheckReplaceable(out, target);
  std::error_code ec;
  fs::create_directories(target.parent_path(), ec);
  if (ec) {
    throw core::RuntimeError(fmt::format("cannot create the folder of --out {}: {}",
                                         target.parent_path().string(), ec.message()));
  }
  RemoveLeftovers(target);
  const bool existed = Classify(target) != FolderKind::kMissing;
  NewFolder fresh(TempFolder(target, "new"));
  try {
    write(fresh.path().string());
  } catch (const core::RuntimeError& e) {
    throw core::RuntimeError(fmt::format("{} ({} is unchanged)", e.what(), out));
  }
  SyncFolder(fresh.path());
  KillAt("written");
  if (!existed) {
    if (::rename(fresh.path().c_str(), target.c_str()) != 0) {
      SwapFailed(target, "the rename of " + fresh.path().string(), errno, "nothing was written");
    }
    fresh.Placed();
    SyncFolder(target.parent_path());
    return;
  }
  const fs::path old = Swap(fresh.path(), target);
  fresh.Placed();
  SyncFolder(target.parent_path());
  KillAt("swapped");
  // the old report, now at `old` (after an exchange, the new folder's former name)
  fs::remove_all(old, ec);
}

}  // namespace qwr::reports
