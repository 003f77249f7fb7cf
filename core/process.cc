#include "core/process.h"

#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace qwr::core {

std::string HostName() {
  char host[256] = {0};
  if (::gethostname(host, sizeof(host) - 1) != 0 || host[0] == '\0') return "localhost";
  return host;
}

bool ProcessIsGone(int64_t pid) {
  if (pid <= 0) return false;
  if (::kill(static_cast<pid_t>(pid), 0) == -1 && errno == ESRCH) return true;
  // kill() succeeds on a zombie: its state in /proc/<pid>/stat is Z (zombie) or X (dead); the
  // state follows the command name, which ends at the last ')'
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  if (!in) return false;  // no /proc: trust kill()
  std::stringstream text;
  text << in.rdbuf();
  const std::string stat = text.str();
  const size_t close = stat.rfind(')');
  if (close == std::string::npos || close + 2 >= stat.size()) return false;
  const char state = stat[close + 2];
  return state == 'Z' || state == 'X' || state == 'x';
}

std::string TempPathFor(const std::string& path) {
  return path + ".tmp." + HostName() + "." + std::to_string(::getpid());
}

int RemoveStaleTemps(const std::string& path) {
  namespace fs = std::filesystem;
  const fs::path target(path);
  const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
  const std::string prefix = target.filename().string() + ".tmp." + HostName() + ".";
  std::error_code ec;
  int removed = 0;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (name.size() <= prefix.size() || name.compare(0, prefix.size(), prefix) != 0) continue;
    // the rest must be a pid, nothing else (a host name may itself hold dots)
    const std::string_view rest = std::string_view(name).substr(prefix.size());
    int64_t pid = 0;
    const auto [end, err] = std::from_chars(rest.data(), rest.data() + rest.size(), pid);
    if (err != std::errc() || end != rest.data() + rest.size() || pid <= 0) continue;
    if (pid == ::getpid() || !ProcessIsGone(pid)) continue;
    std::error_code rm;
    if (fs::remove(entry.path(), rm)) ++removed;
  }
  return removed;
}

}  // namespace qwr::core
