// Error types shared by every folder; the CLI maps them to exit codes.
#ifndef QWR_CORE_ERROR_H_
#define QWR_CORE_ERROR_H_

#include <stdexcept>
#include <string>

namespace qwr::core {

// Bad input from the user: unknown names, malformed flags or files (exit code 2).
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A failure at run time: I/O, corrupt data, divergence (exit code 1).
class RuntimeError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The run is being trained by another live process: nothing was done (exit code 73).
class BusyError : public RuntimeError {
 public:
  using RuntimeError::RuntimeError;
};

// Exit codes of the `qwr` binary.
inline constexpr int kExitOk = 0;
inline constexpr int kExitRuntime = 1;
inline constexpr int kExitUsage = 2;
inline constexpr int kExitDiverged = 3;      // deterministic: a retry diverges again
inline constexpr int kExitBusy = 73;         // another live trainer holds the run
inline constexpr int kExitInterrupted = 75;  // EX_TEMPFAIL: interrupted, resumable

}  // namespace qwr::core

#endif  // QWR_CORE_ERROR_H_
