#pragma once
// The service manager's notify protocol (sd_notify(3)) without libsystemd: each message is one
// datagram of "KEY=VALUE" lines sent to the AF_UNIX socket named by $NOTIFY_SOCKET (an abstract
// socket when the name starts with '@'). A unit with Type=notify waits for READY=1, and one with
// WatchdogSec= restarts the process when WATCHDOG=1 stops arriving within $WATCHDOG_USEC.
//
// Without $NOTIFY_SOCKET (a process not started by systemd, or by a unit that is not
// Type=notify) every call is a no-op. A failing send is reported once on stderr, never fatal:
// the process keeps controlling its robot even if the service manager cannot hear it.
#include <chrono>
#include <string>
#include <string_view>

namespace convoy::dds {

class ServiceNotifier {
 public:
  // Reads $NOTIFY_SOCKET and $WATCHDOG_USEC (honouring $WATCHDOG_PID: the watchdog is ours only
  // when it is unset or names this process) and opens the socket. Does not unset them.
  ServiceNotifier();
  ~ServiceNotifier();
  ServiceNotifier(const ServiceNotifier&) = delete;
  ServiceNotifier& operator=(const ServiceNotifier&) = delete;

  // Whether $NOTIFY_SOCKET was set and usable (false: every call below does nothing).
  bool Enabled() const { return fd_ >= 0; }

  // READY=1 (with MAINPID), once; later calls send nothing.
  void Ready();
  // Whether READY=1 went out; also true when not Enabled() (nothing to wait for).
  bool ready() const { return fd_ < 0 || ready_sent_; }
  // WATCHDOG=1. Call it from the loop whose progress it certifies; Watchdog() is rate-limited
  // to one datagram per WatchdogInterval() / 4, so calling it every tick is cheap (one clock read).
  void Watchdog();
  // STATUS=text (a line of `systemctl status`); newlines in text are replaced by spaces.
  void Status(std::string_view text);
  // STOPPING=1, once.
  void Stopping();

  // The watchdog timeout the service manager asked for; zero when there is none.
  std::chrono::microseconds WatchdogInterval() const { return watchdog_interval_; }

  // Sends one datagram as is; returns whether it was sent. Reports the first failure on stderr.
  bool Send(std::string_view message);

 private:
  int fd_ = -1;
  std::string socket_path_;  // as in $NOTIFY_SOCKET ('@' for an abstract name)
  std::chrono::microseconds watchdog_interval_{0};
  std::chrono::steady_clock::time_point last_watchdog_{};
  bool ready_sent_ = false;
  bool stopping_sent_ = false;
  bool error_reported_ = false;

  void ReportOnce(const std::string& what);
};

// Parses a $WATCHDOG_USEC value: a positive decimal integer of microseconds; zero for anything
// else (unset, empty, garbage, zero). Pure, for tests.
std::chrono::microseconds ParseWatchdogUsec(const char* value);

}  // namespace convoy::dds
