#include "convoy/dds/stop_signals.hpp"

#include <pthread.h>
#include <signal.h>

#include <thread>

namespace convoy::dds {
namespace {

std::atomic<bool> g_stop_requested{false};
std::atomic<int> g_stop_signal{0};
std::atomic<void (*)(int)> g_on_stop{nullptr};
// Its name in /proc/PID/task/*/comm. While it waits in sigwait the kernel shows the signals as
// unblocked for it: the only thread that may.
constexpr char kWatcherThreadName[] = "stop-signals";
sigset_t g_mask_before;  // written once, before the watcher starts
static_assert(std::atomic<bool>::is_always_lock_free, "set from a signal handler");
static_assert(std::atomic<void (*)(int)>::is_always_lock_free, "read from a signal handler");

void Deliver(int signal_number) {
  int none = 0;
  g_stop_signal.compare_exchange_strong(none, signal_number);
  g_stop_requested.store(true);
  void (*on_stop)(int) = g_on_stop.load();
  if (on_stop != nullptr) on_stop(signal_number);
}

// Only for a thread that existed before the signals were blocked.
extern "C" void OnStopSignal(int signal_number) { Deliver(signal_number); }

sigset_t StopSignals() {
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  return signals;
}

}  // namespace

const std::atomic<bool>& StopOnSignals() {
  static const bool installed = [] {
    struct sigaction action {};
    action.sa_handler = OnStopSignal;
    sigemptyset(&action.sa_mask);
    sigaction(SIGINT, &action, nullptr);
    sigaction(SIGTERM, &action, nullptr);
    const sigset_t signals = StopSignals();
    pthread_sigmask(SIG_BLOCK, &signals, &g_mask_before);
    std::thread([signals] {
      pthread_setname_np(pthread_self(), kWatcherThreadName);
      for (;;) {
        int signal_number = 0;
        if (sigwait(&signals, &signal_number) == 0) Deliver(signal_number);
      }
    }).detach();
    return true;
  }();
  static_cast<void>(installed);
  return g_stop_requested;
}

int StopSignalNumber() { return g_stop_signal.load(); }

void CallOnStopSignal(void (*on_stop)(int signal_number)) {
  g_on_stop.store(on_stop);
  const int already = g_stop_signal.load();
  if (already != 0 && on_stop != nullptr) on_stop(already);
}

void RestoreSignalMaskForExec() {
  // Before StopOnSignals ran, g_mask_before is all zero: an empty mask.
  sigprocmask(SIG_SETMASK, &g_mask_before, nullptr);
}

}  // namespace convoy::dds
