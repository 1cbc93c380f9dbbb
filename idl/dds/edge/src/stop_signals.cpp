#include "convoy/dds/stop_signals.hpp"

#include <signal.h>

namespace convoy::dds {
namespace {

std::atomic<bool> g_stop_requested{false};
static_assert(std::atomic<bool>::is_always_lock_free, "set from a signal handler");

extern "C" void OnStopSignal(int /*signal*/) { g_stop_requested.store(true); }

}  // namespace

const std::atomic<bool>& StopOnSignals() {
  static const bool installed = [] {
    struct sigaction action {};
    action.sa_handler = OnStopSignal;
    sigemptyset(&action.sa_mask);
    sigaction(SIGINT, &action, nullptr);
    sigaction(SIGTERM, &action, nullptr);
    return true;
  }();
  static_cast<void>(installed);
  return g_stop_requested;
}

}  // namespace convoy::dds
