#include "convoy/dds/realtime_scheduling.hpp"

#include <sched.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace convoy::dds {

std::string RealtimeScheduling::Describe(int priority) const {
  std::string text =
      fifo ? "SCHED_FIFO priority " + std::to_string(priority) : std::string("normal scheduling");
  text += locked ? ", memory locked" : ", memory not locked";
  if (!problem.empty()) text += " (" + problem + ")";
  return text;
}

RealtimeScheduling EnterRealtimeScheduling(int priority) {
  const int min = sched_get_priority_min(SCHED_FIFO);
  const int max = sched_get_priority_max(SCHED_FIFO);
  if (priority < min || priority > max) {
    throw std::invalid_argument("real-time priority: expected " + std::to_string(min) + ".." +
                                std::to_string(max) + ", got " + std::to_string(priority));
  }
  RealtimeScheduling result;
  sched_param param{};
  param.sched_priority = priority;
  // pid 0: the calling thread; threads it creates later inherit the policy (glibc's default
  // PTHREAD_INHERIT_SCHED).
  if (sched_setscheduler(0, SCHED_FIFO, &param) == 0) {
    result.fifo = true;
  } else {
    result.problem = std::string("SCHED_FIFO refused: ") + std::strerror(errno);
  }
  // With a finite RLIMIT_MEMLOCK (and no CAP_IPC_LOCK: not root), MCL_FUTURE would make every
  // later allocation past the limit fail: lock only without a limit.
  rlimit limit{};
  const bool unlimited =
      geteuid() == 0 || (getrlimit(RLIMIT_MEMLOCK, &limit) == 0 && limit.rlim_cur == RLIM_INFINITY);
  if (!unlimited) {
    result.problem += (result.problem.empty() ? "" : "; ") +
                      std::string("mlockall not tried: RLIMIT_MEMLOCK is ") +
                      std::to_string(limit.rlim_cur) + " bytes";
  } else if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
    result.locked = true;
  } else {
    result.problem += (result.problem.empty() ? "" : "; ") + std::string("mlockall refused: ") +
                      std::strerror(errno);
  }
  return result;
}

}  // namespace convoy::dds
