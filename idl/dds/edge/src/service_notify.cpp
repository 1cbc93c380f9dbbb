#include "convoy/dds/service_notify.hpp"

#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <iostream>

namespace convoy::dds {

std::chrono::microseconds ParseWatchdogUsec(const char* value) {
  if (value == nullptr || *value == '\0') return std::chrono::microseconds{0};
  const std::string_view text(value);
  unsigned long long usec = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), usec);
  if (error != std::errc{} || end != text.data() + text.size() || usec == 0) {
    return std::chrono::microseconds{0};
  }
  return std::chrono::microseconds{static_cast<std::chrono::microseconds::rep>(usec)};
}

ServiceNotifier::ServiceNotifier() {
  const char* socket = std::getenv("NOTIFY_SOCKET");
  if (socket == nullptr || *socket == '\0') return;
  socket_path_ = socket;
  if (socket_path_[0] != '/' && socket_path_[0] != '@') {
    ReportOnce("NOTIFY_SOCKET: expected an absolute path or an @abstract name, got '" +
               socket_path_ + "'");
    return;
  }
  if (socket_path_.size() >= sizeof(sockaddr_un::sun_path)) {
    ReportOnce("NOTIFY_SOCKET: name longer than " +
               std::to_string(sizeof(sockaddr_un::sun_path) - 1) + " bytes");
    return;
  }
  fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd_ < 0) {
    ReportOnce(std::string("socket(AF_UNIX, SOCK_DGRAM): ") + std::strerror(errno));
    return;
  }
  const char* watchdog_pid = std::getenv("WATCHDOG_PID");
  const bool watchdog_is_ours = watchdog_pid == nullptr || *watchdog_pid == '\0' ||
                                std::to_string(::getpid()) == watchdog_pid;
  if (watchdog_is_ours) watchdog_interval_ = ParseWatchdogUsec(std::getenv("WATCHDOG_USEC"));
}

ServiceNotifier::~ServiceNotifier() {
  if (fd_ >= 0) ::close(fd_);
}

void ServiceNotifier::ReportOnce(const std::string& what) {
  if (error_reported_) return;
  error_reported_ = true;
  std::cerr << "service notify: " << what << " (further notify errors are not reported)\n";
}

bool ServiceNotifier::Send(std::string_view message) {
  if (fd_ < 0) return false;
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  std::memcpy(address.sun_path, socket_path_.data(), socket_path_.size());
  socklen_t length = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + socket_path_.size());
  if (socket_path_[0] == '@') {
    address.sun_path[0] = '\0';  // abstract: the name is the bytes after the NUL, not terminated
  } else {
    length += 1;  // the path's terminating NUL
  }
  // Never blocks the control loop: a full receive queue is an error, reported once.
  const ssize_t sent = ::sendto(fd_, message.data(), message.size(), MSG_DONTWAIT | MSG_NOSIGNAL,
                                reinterpret_cast<const sockaddr*>(&address), length);
  if (sent < 0) {
    ReportOnce("sendto " + socket_path_ + ": " + std::strerror(errno));
    return false;
  }
  return true;
}

void ServiceNotifier::Ready() {
  if (fd_ < 0 || ready_sent_) return;
  ready_sent_ = Send("READY=1\nMAINPID=" + std::to_string(::getpid()));
}

void ServiceNotifier::Watchdog() {
  if (fd_ < 0 || watchdog_interval_.count() == 0) return;
  const auto now = std::chrono::steady_clock::now();
  if (last_watchdog_ != std::chrono::steady_clock::time_point{} &&
      now - last_watchdog_ < watchdog_interval_ / 4) {
    return;
  }
  last_watchdog_ = now;
  Send("WATCHDOG=1");
}

void ServiceNotifier::Status(std::string_view text) {
  if (fd_ < 0) return;
  std::string message = "STATUS=";
  message.append(text);
  for (char& c : message) {
    if (c == '\n') c = ' ';
  }
  Send(message);
}

void ServiceNotifier::Stopping() {
  if (fd_ < 0 || stopping_sent_) return;
  stopping_sent_ = Send("STOPPING=1");
}

}  // namespace convoy::dds
