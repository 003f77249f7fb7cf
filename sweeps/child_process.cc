#include "sweeps/child_process.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <signal.h>
#include <sys/prctl.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <cstring>

#include "core/error.h"

namespace qwr::sweeps::internal {
namespace {

std::string ShellQuote(const std::string& s) {
  bool plain = !s.empty();
  for (char c : s) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || std::strchr("._-/=:,+@%", c))) {
      plain = false;
    }
  }
  if (plain) return s;
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

}  // namespace

std::string CommandLine(const std::vector<std::string>& argv) {
  std::string line;
  for (const std::string& a : argv) line += (line.empty() ? "" : " ") + ShellQuote(a);
  return line;
}

void WriteAll(int fd, const std::string& text) {
  size_t off = 0;
  while (off < text.size()) {
    const ssize_t n = ::write(fd, text.data() + off, text.size() - off);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return;
    off += static_cast<size_t>(n);
  }
}

pid_t SpawnLogged(const std::vector<std::string>& argv, int log_fd) {
  const int devnull = ::open("/dev/null", O_RDONLY | O_CLOEXEC);

  // everything the child needs is prepared before fork
  std::vector<char*> cargv;
  for (const std::string& a : argv) cargv.push_back(const_cast<char*>(a.c_str()));
  cargv.push_back(nullptr);
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid < 0) {
    const int err = errno;
    if (devnull >= 0) ::close(devnull);
    throw core::RuntimeError(fmt::format("fork failed: {}", std::strerror(err)));
  }
  if (pid == 0) {
    // child: own process group, SIGTERM when the runner dies (re-check the parent afterwards
    // to close the race with a runner that died before prctl)
    ::setpgid(0, 0);
    ::prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (::getppid() != parent) ::_exit(core::kExitInterrupted);
    if (devnull >= 0) ::dup2(devnull, STDIN_FILENO);
    ::dup2(log_fd, STDOUT_FILENO);
    ::dup2(log_fd, STDERR_FILENO);
    // default dispositions and an empty mask, whatever the runner inherited
    for (int s : {SIGINT, SIGTERM, SIGHUP, SIGUSR1, SIGPIPE, SIGCHLD, SIGQUIT}) {
      ::signal(s, SIG_DFL);
    }
    sigset_t none;
    sigemptyset(&none);
    ::sigprocmask(SIG_SETMASK, &none, nullptr);
    ::execvp(cargv[0], cargv.data());
    const char* why = std::strerror(errno);
    const char* msg = "qwr sweep: cannot execute the cell's command: ";
    [[maybe_unused]] ssize_t n = ::write(STDERR_FILENO, msg, std::strlen(msg));
    n = ::write(STDERR_FILENO, why, std::strlen(why));
    n = ::write(STDERR_FILENO, "\n", 1);
    ::_exit(kExecFailedCode);
  }
  ::setpgid(pid, pid);  // both sides set it, so it holds before either continues
  if (devnull >= 0) ::close(devnull);
  return pid;
}

}  // namespace qwr::sweeps::internal
