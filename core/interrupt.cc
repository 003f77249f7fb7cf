#include "core/interrupt.h"

#include <atomic>
#include <csignal>

namespace qwr::core {
namespace {

std::atomic<int> stop_signal{0};

extern "C" void HandleStop(int signal) { RequestStop(signal); }

constexpr int kStopSignals[] = {SIGINT, SIGTERM, SIGHUP, SIGUSR1};

}  // namespace

void InstallStopHandlers() {
  struct sigaction action = {};
  action.sa_handler = HandleStop;
  sigemptyset(&action.sa_mask);
  sigset_t stops;
  sigemptyset(&stops);
  for (int s : kStopSignals) {
    sigaction(s, &action, nullptr);
    sigaddset(&stops, s);
  }
  sigprocmask(SIG_UNBLOCK, &stops, nullptr);
}

void RestoreDefaultStopHandlers() {
  for (int s : kStopSignals) std::signal(s, SIG_DFL);
  const int pending = stop_signal.load();
  if (pending > 0) std::raise(pending);
}

void RequestStop(int signal) { stop_signal.store(signal == 0 ? -1 : signal); }
void ClearStop() { stop_signal.store(0); }
bool StopRequested() { return stop_signal.load(std::memory_order_relaxed) != 0; }
int StopSignal() { return stop_signal.load(); }

}  // namespace qwr::core
