#pragma once
// SIGINT and SIGTERM as a stop request for a convoy process's loop (agent, supervisor, recorder,
// plant, driver, discovery server, launcher). Not DDS itself, but part of every process's thin
// edge.
//
// The signals are blocked in the calling thread, and so in every thread started after it
// (threads inherit the mask), and taken by one watcher thread with sigwait(). No thread of the
// process ever runs a signal handler, so no blocking call in Fast DDS is interrupted: its
// shared-memory transport (boost::interprocess) throws on EINTR from a semaphore wait, which
// terminated a supervisor given SIGTERM. Call it first in main(), before any DDS entity exists.
#include <atomic>

namespace convoy::dds {

// On the first call blocks SIGINT and SIGTERM and starts the watcher; every call returns the flag
// the watcher sets when one comes.
const std::atomic<bool>& StopOnSignals();

// The signal that set the flag, 0 before one came.
int StopSignalNumber();

// Also calls on_stop(signal number) when a stop signal comes (at once if one already came). It
// must be async-signal-safe (an atomic store): a thread that was started before StopOnSignals and
// has the signals unblocked gets them through a handler, which calls it too.
void CallOnStopSignal(void (*on_stop)(int signal_number));

// For a forked child before exec: the signal mask the process had before StopOnSignals, so that
// the program it runs gets SIGINT and SIGTERM. Async-signal-safe.
void RestoreSignalMaskForExec();

}  // namespace convoy::dds
