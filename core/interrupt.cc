#include "core/interrupt.h"

#include <atomic>
#include <csignal>

namespace qwr::core {
namespace {

std::atomic<int> stop_signal{0};

extern "C" void HandleStop(int signal) { RequestStop(signal); }

}  // namespace

void InstallStopHandlers() {
  struct sigaction action = {};
  action.sa_handler = HandleStop;
  sigemptyset(&action.sa_mask);
  for (int s : {SIGINT, SIGTERM, SIGUSR1}) sigaction(s, &action, nullptr);
}

void RequestStop(int signal) { stop_signal.store(signal == 0 ? -1 : signal); }
void ClearStop() { stop_signal.store(0); }
bool StopRequested() { return stop_signal.load(std::memory_order_relaxed) != 0; }
int StopSignal() { return stop_signal.load(); }

}  // namespace qwr::core
