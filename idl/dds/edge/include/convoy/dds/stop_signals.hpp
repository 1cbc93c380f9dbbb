#pragma once
// SIGINT and SIGTERM as a stop request for a convoy process's loop (agent, supervisor, recorder,
// launcher): the handler only stores into a lock-free atomic, which is async-signal-safe, and
// the loop polls the flag. Not DDS itself, but part of every process's thin edge.
#include <atomic>

namespace convoy::dds {

// Installs the handlers (on the first call; later calls only return the flag) and returns the
// flag they set.
const std::atomic<bool>& StopOnSignals();

}  // namespace convoy::dds
