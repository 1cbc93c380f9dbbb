// dds::StopOnSignals: SIGINT and SIGTERM become a stop flag without any thread of the process
// running a signal handler, so that a blocking wait in another thread (Fast DDS's shared-memory
// transport waits on boost::interprocess semaphores, which throw on EINTR) is never interrupted;
// and a child forked for exec gets the signals back. Each case runs in a forked child, since the
// blocking is process-wide and for good.
#include <pthread.h>
#include <semaphore.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <ctime>
#include <thread>

#include "convoy/dds/stop_signals.hpp"

namespace convoy::dds {
namespace {

// Exit codes of the child, one per failed check (0: all held).
enum ChildResult : int {
  kPassed = 0,
  kThreadDoesNotBlock = 10,
  kWaitInterrupted = 11,
  kNoFlag = 12,
  kWrongSignal = 13,
  kNoCallback = 14,
  kExecChildKeptTheMask = 15,
};

// Runs `body` in a forked child and returns its exit status (or -signal if it was killed).
template <typename Body>
int InChild(Body body) {
  const pid_t pid = fork();
  if (pid == 0) _exit(body());
  int status = 0;
  EXPECT_EQ(waitpid(pid, &status, 0), pid);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
}

std::atomic<int> g_callback_signal{0};
void RecordCallback(int signal_number) { g_callback_signal.store(signal_number); }

bool WaitFor(const std::atomic<bool>& flag, std::chrono::milliseconds limit) {
  const auto deadline = std::chrono::steady_clock::now() + limit;
  while (!flag.load() && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return flag.load();
}

TEST(DdsStopSignals, ASigtermSetsTheFlagAndInterruptsNoWaitOfAThreadStartedAfterwards) {
  const int result = InChild([] {
    const std::atomic<bool>& stop = StopOnSignals();
    CallOnStopSignal(RecordCallback);
    sem_t never_posted;
    sem_init(&never_posted, 0, 0);
    std::atomic<int> wait_errno{0};
    std::atomic<bool> blocks{false};
    std::atomic<bool> waiting{false};
    std::thread waiter([&] {
      sigset_t mask;
      pthread_sigmask(SIG_BLOCK, nullptr, &mask);
      blocks = sigismember(&mask, SIGTERM) == 1 && sigismember(&mask, SIGINT) == 1;
      timespec until{};
      clock_gettime(CLOCK_REALTIME, &until);
      until.tv_sec += 1;
      waiting = true;
      // What boost::interprocess does under Fast DDS's SHM transport; EINTR is what killed it.
      const int returned = sem_timedwait(&never_posted, &until);
      wait_errno = returned == 0 ? 0 : errno;
    });
    while (!waiting.load()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    kill(getpid(), SIGTERM);  // process-directed, as systemd and the launcher send it
    waiter.join();
    if (!blocks.load()) return kThreadDoesNotBlock;
    if (wait_errno.load() != ETIMEDOUT) return kWaitInterrupted;
    if (!WaitFor(stop, std::chrono::milliseconds(2000))) return kNoFlag;
    if (StopSignalNumber() != SIGTERM) return kWrongSignal;
    if (g_callback_signal.load() != SIGTERM) return kNoCallback;
    return kPassed;
  });
  EXPECT_EQ(result, kPassed);
}

TEST(DdsStopSignals, ACallbackSetAfterTheSignalIsCalledAtOnce) {
  const int result = InChild([] {
    const std::atomic<bool>& stop = StopOnSignals();
    kill(getpid(), SIGINT);
    if (!WaitFor(stop, std::chrono::milliseconds(2000))) return kNoFlag;
    if (StopSignalNumber() != SIGINT) return kWrongSignal;
    CallOnStopSignal(RecordCallback);
    return g_callback_signal.load() == SIGINT ? kPassed : kNoCallback;
  });
  EXPECT_EQ(result, kPassed);
}

TEST(DdsStopSignals, AProgramExecutedFromAForkGetsSigtermAgain) {
  const int result = InChild([] {
    StopOnSignals();
    const pid_t pid = fork();
    if (pid == 0) {
      RestoreSignalMaskForExec();
      // Killed by its own SIGTERM unless the signal is still blocked, then exit 3.
      execl("/bin/sh", "sh", "-c", "kill -TERM $$; exit 3", static_cast<char*>(nullptr));
      _exit(127);
    }
    int status = 0;
    waitpid(pid, &status, 0);
    return WIFSIGNALED(status) && WTERMSIG(status) == SIGTERM ? kPassed : kExecChildKeptTheMask;
  });
  EXPECT_EQ(result, kPassed);
}

}  // namespace
}  // namespace convoy::dds
