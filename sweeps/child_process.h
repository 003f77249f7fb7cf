// Starting one cell's child process (private to sweeps/runner.cc): in a process group of its
// own, its output appended to the cell's log, SIGTERM when the runner dies.
#ifndef QWR_SWEEPS_CHILD_PROCESS_H_
#define QWR_SWEEPS_CHILD_PROCESS_H_

#include <sys/types.h>

#include <string>
#include <vector>

namespace qwr::sweeps::internal {

// The exit code of a child whose command could not be executed (as a shell's).
inline constexpr int kExecFailedCode = 127;

// argv as one line a shell would run again: words quoted only where they need it.
std::string CommandLine(const std::vector<std::string>& argv);

// Writes all of `text` to `fd`, retrying short and interrupted writes (an error drops the rest).
void WriteAll(int fd, const std::string& text);

// Forks and executes argv[0] (looked up on PATH) with stdin from /dev/null and stdout and stderr
// on `log_fd`, in a process group of its own, with default signal dispositions and an empty
// signal mask. The child gets SIGTERM when the runner dies, and exits 127 after a line on its log
// when argv cannot be executed. Returns the child's pid; core::RuntimeError when fork fails.
pid_t SpawnLogged(const std::vector<std::string>& argv, int log_fd);

}  // namespace qwr::sweeps::internal

#endif  // QWR_SWEEPS_CHILD_PROCESS_H_
