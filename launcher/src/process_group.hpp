#pragma once
// The child processes of `convoy launch`: started, watched, signalled and stopped as a group.
//
// A child gets its own process group (a terminal's Ctrl-C reaches the launcher only, which then
// stops the children in order), dies with the launcher (PR_SET_PDEATHSIG), reads /dev/null and
// writes stdout and stderr to its log file (appended: a restarted child continues its log).
#include <sys/types.h>

#include <chrono>
#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace convoy::launcher {

// How a child ended, in words: "exit status 1", "killed by signal 9 (Killed)".
std::string DescribeExit(int wait_status);
// The last `count` non-empty lines of a child's log (its stderr: the cause of its death, e.g.
// "cannot write DIR/ticks.csv: No space left on device") as "; its log ends:" and the lines
// indented; "" for an empty log.
std::string LogTail(const std::filesystem::path& log_file, std::size_t count = 3);
// It exited by itself with status 0.
bool ExitedCleanly(int wait_status);

class ProcessGroup {
 public:
  using Id = std::size_t;

  struct Spec {
    std::string name;                // for messages: "agent 5"
    std::vector<std::string> argv;   // argv[0]: the executable's path
    std::filesystem::path log_file;  // stdout and stderr, appended
    std::string netns_path;          // non-empty: the network namespace it joins (setns)
  };
  struct Exit {
    Id id;
    int wait_status;  // as waitpid gives it (DescribeExit, ExitedCleanly)
  };
  struct Stopped {
    Id id;
    std::optional<int> wait_status;   // empty: someone else reaped it
    bool killed_after_grace = false;  // it outlived the grace after SIGTERM: SIGKILLed
  };

  ProcessGroup() = default;
  // Kills (SIGKILL) and reaps every child still running: the last resort, after Stop().
  ~ProcessGroup();
  ProcessGroup(const ProcessGroup&) = delete;
  ProcessGroup& operator=(const ProcessGroup&) = delete;

  // Registers a child, not started.
  Id Add(Spec spec);
  // Starts (or restarts) child `id`: fork, then (in its network namespace, if it has one) exec
  // once its log is open. False, with *error
  // naming the file and the errno text ("DIR/logs/plant.log: Permission denied",
  // "/usr/bin/x: No such file or directory", "fork: Resource temporarily unavailable"), if the
  // log cannot be opened or the fork or the exec fails; nothing then runs.
  bool Start(Id id, std::string* error);

  bool running(Id id) const { return children_[id].running; }
  bool paused(Id id) const { return children_[id].paused; }
  const std::string& name(Id id) const { return children_[id].spec.name; }
  const std::filesystem::path& log_file(Id id) const { return children_[id].spec.log_file; }

  // Every child that ended since the last call (non-blocking).
  std::vector<Exit> Reap();

  void Kill(Id id);    // SIGKILL, if running
  void Pause(Id id);   // SIGSTOP, if running
  void Resume(Id id);  // SIGCONT, if running; no longer paused either way

  // Sends SIGTERM to every running child of `ids` (SIGCONT first to a paused one), waits up to
  // `grace` for them all, then SIGKILLs and reaps those left. Returns how each ended that was
  // running, in the order of `ids`.
  std::vector<Stopped> Stop(const std::vector<Id>& ids, std::chrono::milliseconds grace);

 private:
  struct Child {
    Spec spec;
    pid_t pid = -1;
    bool running = false;
    bool paused = false;
  };
  std::vector<Child> children_;
};

// Removes the Fast DDS shared-memory segments of dead participants from /dev/shm (`fastdds shm
// clean`, and the data-sharing segments and host-local port files it does not know:
// RemoveOrphanedSegments):
// processes killed by faults or on failures leave theirs behind. False if `fastdds shm clean`
// failed.
bool CleanDdsSharedMemory();

}  // namespace convoy::launcher
