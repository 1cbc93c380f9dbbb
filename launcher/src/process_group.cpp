#include "process_group.hpp"

#include <fcntl.h>
#include <linux/close_range.h>
#include <sched.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <fstream>
#include <thread>

#include "convoy/dds/stop_signals.hpp"
#include "convoy/launcher/shm_segments.hpp"

namespace convoy::launcher {
namespace {

using Clock = std::chrono::steady_clock;
// A data-sharing segment is mapped within its creator's call that makes it: one unmapped for
// this long belongs to no live participant.
constexpr std::chrono::seconds kOrphanedSegmentMinAge{10};

std::string ErrnoText(const std::string& what, int error) {
  return what + ": " + std::strerror(error);
}

}  // namespace

std::string DescribeExit(int wait_status) {
  if (WIFEXITED(wait_status)) return "exit status " + std::to_string(WEXITSTATUS(wait_status));
  if (WIFSIGNALED(wait_status)) {
    return std::string("killed by signal ") + std::to_string(WTERMSIG(wait_status)) + " (" +
           strsignal(WTERMSIG(wait_status)) + ")";
  }
  return "status " + std::to_string(wait_status);
}

// The last `count` non-empty lines of a child's log (its stderr: the cause of its death, e.g.
// "cannot write DIR/ticks.csv: No space left on device"), indented for a report; "" if none.
std::string LogTail(const std::filesystem::path& log_file, std::size_t count) {
  std::ifstream log(log_file);
  std::deque<std::string> lines;
  for (std::string line; std::getline(log, line);) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    lines.push_back(line);
    if (lines.size() > count) lines.pop_front();
  }
  std::string tail;
  for (const std::string& line : lines) tail += "\n    " + line;
  return tail.empty() ? tail : "; its log ends:" + tail;
}

bool ExitedCleanly(int wait_status) {
  return WIFEXITED(wait_status) && WEXITSTATUS(wait_status) == 0;
}

ProcessGroup::~ProcessGroup() {
  for (Child& child : children_) {
    if (!child.running) continue;
    kill(child.pid, SIGKILL);
    waitpid(child.pid, nullptr, 0);
  }
}

ProcessGroup::Id ProcessGroup::Add(Spec spec) {
  children_.push_back({std::move(spec)});
  return children_.size() - 1;
}

bool ProcessGroup::Start(Id id, std::string* error) {
  Child& child = children_[id];
  // Everything the child needs is prepared here: between fork and exec only async-signal-safe
  // calls are allowed (the launcher has DDS threads).
  std::vector<char*> argv;
  for (std::string& arg : child.spec.argv) argv.push_back(arg.data());
  argv.push_back(nullptr);
  const std::string log = child.spec.log_file.string();
  const int log_fd = open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (log_fd < 0) {
    *error = ErrnoText(log, errno);
    return false;
  }
  const int null_fd = open("/dev/null", O_RDONLY | O_CLOEXEC);
  int netns_fd = -1;
  if (!child.spec.netns_path.empty()) {
    netns_fd = open(child.spec.netns_path.c_str(), O_RDONLY | O_CLOEXEC);
    if (netns_fd < 0) {
      *error = ErrnoText(child.spec.netns_path, errno);
      close(log_fd);
      if (null_fd >= 0) close(null_fd);
      return false;
    }
  }
  // The exec's errno comes back through this pipe; a successful exec closes it (O_CLOEXEC).
  int exec_errno_pipe[2];
  if (pipe2(exec_errno_pipe, O_CLOEXEC) != 0) {
    *error = ErrnoText("pipe", errno);
    close(log_fd);
    if (null_fd >= 0) close(null_fd);
    if (netns_fd >= 0) close(netns_fd);
    return false;
  }
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid == 0) {
    setpgid(0, 0);
    dds::RestoreSignalMaskForExec();  // the launcher's stop signals are blocked for its watcher
    prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (getppid() != parent) _exit(127);  // the launcher died before the prctl
    if (null_fd >= 0) dup2(null_fd, STDIN_FILENO);
    dup2(log_fd, STDOUT_FILENO);
    dup2(log_fd, STDERR_FILENO);
    // Nothing else of the launcher's goes into the child: its DDS participant's UDP sockets
    // (Fast DDS opens them without O_CLOEXEC) were held by every process it started (a
    // restarted agent too). Close-on-exec rather than closed: netns_fd and the errno pipe are
    // still needed here.
    close_range(3, ~0U, CLOSE_RANGE_CLOEXEC);
    if (netns_fd >= 0 && setns(netns_fd, CLONE_NEWNET) != 0) {
      const int setns_errno = errno;
      [[maybe_unused]] const ssize_t written =
          write(exec_errno_pipe[1], &setns_errno, sizeof setns_errno);
      _exit(127);
    }
    execv(argv[0], argv.data());
    const int exec_errno = errno;
    [[maybe_unused]] const ssize_t written =
        write(exec_errno_pipe[1], &exec_errno, sizeof exec_errno);
    _exit(127);
  }
  const int fork_errno = errno;
  close(exec_errno_pipe[1]);
  close(log_fd);
  if (null_fd >= 0) close(null_fd);
  if (netns_fd >= 0) close(netns_fd);
  if (pid < 0) {
    close(exec_errno_pipe[0]);
    *error = ErrnoText("fork", fork_errno);
    return false;
  }
  int exec_errno = 0;
  ssize_t got = 0;
  do {
    got = read(exec_errno_pipe[0], &exec_errno, sizeof exec_errno);
  } while (got < 0 && errno == EINTR);
  close(exec_errno_pipe[0]);
  if (got == static_cast<ssize_t>(sizeof exec_errno)) {
    waitpid(pid, nullptr, 0);
    *error = ErrnoText(child.spec.argv.front(), exec_errno);
    return false;
  }
  child.pid = pid;
  child.running = true;
  child.paused = false;
  return true;
}

std::vector<ProcessGroup::Exit> ProcessGroup::Reap() {
  std::vector<Exit> exits;
  for (Id id = 0; id < children_.size(); ++id) {
    Child& child = children_[id];
    if (!child.running) continue;
    int status = 0;
    if (waitpid(child.pid, &status, WNOHANG) != child.pid) continue;
    child.running = false;
    exits.push_back({id, status});
  }
  return exits;
}

void ProcessGroup::Kill(Id id) {
  if (children_[id].running) kill(children_[id].pid, SIGKILL);
}

void ProcessGroup::Pause(Id id) {
  Child& child = children_[id];
  if (!child.running) return;
  kill(child.pid, SIGSTOP);
  child.paused = true;
}

void ProcessGroup::Resume(Id id) {
  Child& child = children_[id];
  if (child.running) kill(child.pid, SIGCONT);
  child.paused = false;
}

std::vector<ProcessGroup::Stopped> ProcessGroup::Stop(const std::vector<Id>& ids,
                                                      std::chrono::milliseconds grace) {
  std::vector<Id> stopping;
  for (Id id : ids) {
    Child& child = children_[id];
    if (!child.running) continue;
    if (child.paused) kill(child.pid, SIGCONT);  // a stopped process cannot handle SIGTERM
    kill(child.pid, SIGTERM);
    stopping.push_back(id);
  }
  std::vector<Stopped> stopped;
  const auto deadline = Clock::now() + grace;
  for (Id id : stopping) {
    Child& child = children_[id];
    while (child.running) {
      int status = 0;
      const pid_t done = waitpid(child.pid, &status, WNOHANG);
      if (done == child.pid || (done < 0 && errno == ECHILD)) {
        child.running = false;
        stopped.push_back({id, done == child.pid ? std::optional<int>(status) : std::nullopt});
        break;
      }
      if (Clock::now() > deadline) {
        kill(child.pid, SIGKILL);
        waitpid(child.pid, &status, 0);
        child.running = false;
        stopped.push_back({id, status, true});
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }
  return stopped;
}

bool CleanDdsSharedMemory() {
  RemoveOrphanedSegments("/dev/shm", kOrphanedSegmentMinAge);
  return std::system("fastdds shm clean >/dev/null 2>&1") == 0;
}

}  // namespace convoy::launcher
