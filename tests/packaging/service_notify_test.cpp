// ServiceNotifier against a real AF_UNIX datagram socket (a path and an abstract name), as the
// service manager listens: what each call sends, once-only READY/STOPPING, the watchdog's rate
// limit and $WATCHDOG_PID, the no-op without $NOTIFY_SOCKET, and a failure reported once.
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>

#include "convoy/dds/service_notify.hpp"

namespace convoy::dds {
namespace {

using std::chrono::microseconds;

// The service manager's end: a bound datagram socket; Receive() waits up to timeout.
class Listener {
 public:
  explicit Listener(const std::string& name) : name_(name) {
    fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    if (fd_ < 0) throw std::runtime_error(std::string("socket: ") + std::strerror(errno));
    sockaddr_un address{};
    address.sun_family = AF_UNIX;
    std::memcpy(address.sun_path, name.data(), name.size());
    socklen_t length = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + name.size());
    if (name[0] == '@') {
      address.sun_path[0] = '\0';
    } else {
      ::unlink(name.c_str());
      length += 1;
    }
    if (::bind(fd_, reinterpret_cast<const sockaddr*>(&address), length) != 0) {
      throw std::runtime_error("bind " + name + ": " + std::strerror(errno));
    }
    timeval timeout{1, 0};
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
  }
  ~Listener() {
    ::close(fd_);
    if (name_[0] == '/') ::unlink(name_.c_str());
  }
  // The next datagram, or nullopt after the 1 s timeout.
  std::optional<std::string> Receive() {
    char buffer[4096];
    const ssize_t n = ::recv(fd_, buffer, sizeof buffer, 0);
    if (n < 0) return std::nullopt;
    return std::string(buffer, static_cast<std::size_t>(n));
  }
  // Whether a datagram is already queued (does not wait).
  bool Pending() {
    char byte;
    return ::recv(fd_, &byte, 1, MSG_DONTWAIT | MSG_PEEK) >= 0;
  }

 private:
  std::string name_;
  int fd_ = -1;
};

class ServiceNotify : public ::testing::Test {
 protected:
  void SetUp() override {
    ::unsetenv("NOTIFY_SOCKET");
    ::unsetenv("WATCHDOG_USEC");
    ::unsetenv("WATCHDOG_PID");
  }
  void TearDown() override { SetUp(); }
  static std::string TempPath() {
    const char* dir = std::getenv("TMPDIR");
    return std::string(dir != nullptr && *dir != '\0' ? dir : "/tmp") + "/convoy-notify-" +
           std::to_string(::getpid()) + ".sock";
  }
};

TEST_F(ServiceNotify, WithoutNotifySocketEveryCallIsANoOp) {
  ::setenv("WATCHDOG_USEC", "1000000", 1);
  ServiceNotifier notifier;
  EXPECT_FALSE(notifier.Enabled());
  EXPECT_EQ(notifier.WatchdogInterval(), microseconds{0});
  notifier.Ready();
  notifier.Watchdog();
  notifier.Status("running");
  notifier.Stopping();
  EXPECT_FALSE(notifier.Send("READY=1"));
}

TEST_F(ServiceNotify, PathSocketGetsReadyStatusAndStoppingOnce) {
  const std::string path = TempPath();
  Listener listener(path);
  ::setenv("NOTIFY_SOCKET", path.c_str(), 1);
  ServiceNotifier notifier;
  ASSERT_TRUE(notifier.Enabled());
  notifier.Ready();
  EXPECT_EQ(listener.Receive(), "READY=1\nMAINPID=" + std::to_string(::getpid()));
  notifier.Ready();  // once only
  notifier.Status("matched 3 readers\nwaiting");
  EXPECT_EQ(listener.Receive(), "STATUS=matched 3 readers waiting");
  notifier.Stopping();
  notifier.Stopping();
  EXPECT_EQ(listener.Receive(), "STOPPING=1");
  EXPECT_FALSE(listener.Pending());
}

TEST_F(ServiceNotify, AbstractSocketNameStartingWithAt) {
  const std::string name = "@convoy-notify-test-" + std::to_string(::getpid());
  Listener listener(name);
  ::setenv("NOTIFY_SOCKET", name.c_str(), 1);
  ServiceNotifier notifier;
  notifier.Ready();
  EXPECT_EQ(listener.Receive(), "READY=1\nMAINPID=" + std::to_string(::getpid()));
}

TEST_F(ServiceNotify, WatchdogIsRateLimitedToAQuarterOfTheInterval) {
  const std::string path = TempPath();
  Listener listener(path);
  ::setenv("NOTIFY_SOCKET", path.c_str(), 1);
  ::setenv("WATCHDOG_USEC", "400000", 1);
  ServiceNotifier notifier;
  EXPECT_EQ(notifier.WatchdogInterval(), microseconds{400000});
  notifier.Watchdog();
  EXPECT_EQ(listener.Receive(), "WATCHDOG=1");
  for (int i = 0; i < 1000; ++i) notifier.Watchdog();  // a fast loop: no flood
  EXPECT_FALSE(listener.Pending());
  std::this_thread::sleep_for(std::chrono::milliseconds(110));  // > 400 ms / 4
  notifier.Watchdog();
  EXPECT_EQ(listener.Receive(), "WATCHDOG=1");
}

TEST_F(ServiceNotify, WatchdogOfAnotherPidIsNotOurs) {
  const std::string path = TempPath();
  Listener listener(path);
  ::setenv("NOTIFY_SOCKET", path.c_str(), 1);
  ::setenv("WATCHDOG_USEC", "400000", 1);
  ::setenv("WATCHDOG_PID", std::to_string(::getpid() + 1).c_str(), 1);
  ServiceNotifier other;
  EXPECT_EQ(other.WatchdogInterval(), microseconds{0});
  other.Watchdog();
  EXPECT_FALSE(listener.Pending());
  ::setenv("WATCHDOG_PID", std::to_string(::getpid()).c_str(), 1);
  ServiceNotifier ours;
  EXPECT_EQ(ours.WatchdogInterval(), microseconds{400000});
}

TEST_F(ServiceNotify, ParsesWatchdogUsec) {
  EXPECT_EQ(ParseWatchdogUsec(nullptr), microseconds{0});
  EXPECT_EQ(ParseWatchdogUsec(""), microseconds{0});
  EXPECT_EQ(ParseWatchdogUsec("0"), microseconds{0});
  EXPECT_EQ(ParseWatchdogUsec("-5"), microseconds{0});
  EXPECT_EQ(ParseWatchdogUsec("12ms"), microseconds{0});
  EXPECT_EQ(ParseWatchdogUsec("3000000"), microseconds{3000000});
}

TEST_F(ServiceNotify, FailureIsReportedOnceAndIsNotFatal) {
  const std::string path = TempPath() + ".absent";
  ::unlink(path.c_str());
  ::setenv("NOTIFY_SOCKET", path.c_str(), 1);
  ServiceNotifier notifier;
  ASSERT_TRUE(notifier.Enabled());
  ::testing::internal::CaptureStderr();
  EXPECT_FALSE(notifier.Send("READY=1"));
  EXPECT_FALSE(notifier.Send("WATCHDOG=1"));
  const std::string err = ::testing::internal::GetCapturedStderr();
  EXPECT_NE(err.find("service notify: sendto " + path), std::string::npos) << err;
  EXPECT_EQ(err.find("service notify", 1), std::string::npos) << "reported twice: " << err;
}

TEST_F(ServiceNotify, RelativeSocketNameIsRejectedWithAMessage) {
  ::setenv("NOTIFY_SOCKET", "relative.sock", 1);
  ::testing::internal::CaptureStderr();
  ServiceNotifier notifier;
  const std::string err = ::testing::internal::GetCapturedStderr();
  EXPECT_FALSE(notifier.Enabled());
  EXPECT_NE(err.find("expected an absolute path or an @abstract name"), std::string::npos) << err;
}

}  // namespace
}  // namespace convoy::dds
