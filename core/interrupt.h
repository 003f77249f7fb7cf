// Cooperative interruption: a signal handler requests a stop; long loops poll it and throw
// Interrupted, which the harness turns into status `interrupted` and exit code 75. The state
// of the interrupted iteration is abandoned: the run resumes from its last checkpoint, which
// makes the continuation bit-identical.
#ifndef QWR_CORE_INTERRUPT_H_
#define QWR_CORE_INTERRUPT_H_

#include <stdexcept>

namespace qwr::core {

class Interrupted : public std::runtime_error {
 public:
  Interrupted() : std::runtime_error("interrupted by a signal") {}
};

// Installs handlers of SIGINT, SIGTERM, SIGHUP and SIGUSR1 that request a stop, then unblocks
// those signals (a parent may have started the process with them blocked), so that one that
// is already pending is taken now. Called first thing in main(), before any work.
void InstallStopHandlers();
// Gives SIGINT, SIGTERM, SIGHUP and SIGUSR1 back their default action (for commands that never
// poll for a stop); a stop already requested re-raises its signal.
void RestoreDefaultStopHandlers();
// Async-signal-safe: what the handlers call.
void RequestStop(int signal);
void ClearStop();
bool StopRequested();
// The signal that requested the stop (0 if none; -1 if requested without a signal).
int StopSignal();
// Throws Interrupted if a stop was requested.
inline void ThrowIfStopRequested() {
  if (StopRequested()) throw Interrupted();
}

}  // namespace qwr::core

#endif  // QWR_CORE_INTERRUPT_H_
