#pragma once
// Real-time scheduling for a process of a real-time run (the plant's wall-clock tick, the agents
// that must answer within it): SCHED_FIFO at a given priority for the calling thread and every
// thread created after it (Fast DDS's receive threads, where an agent's control step runs,
// inherit it: call this before the DDS participant is created), and mlockall(MCL_CURRENT |
// MCL_FUTURE) so that no page fault stalls a tick.
//
// Where it is not permitted (no CAP_SYS_NICE / RLIMIT_RTPRIO, no CAP_IPC_LOCK / RLIMIT_MEMLOCK,
// a systemd unit with RestrictRealtime=yes), the process runs on as it was: the result says what
// was refused and why (the errno text), for one log line.
#include <string>

namespace convoy::dds {

struct RealtimeScheduling {
  bool fifo = false;    // SCHED_FIFO is in force
  bool locked = false;  // memory is locked
  std::string problem;  // what was refused and why ("" when both are in force)
  // "SCHED_FIFO priority 30, memory locked" or what is missing, for a log line.
  std::string Describe(int priority) const;
};

// priority: 1..99 (sched_get_priority_min/max of SCHED_FIFO); out of range is an
// std::invalid_argument.
RealtimeScheduling EnterRealtimeScheduling(int priority);

}  // namespace convoy::dds
