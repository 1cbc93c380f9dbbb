#include "convoy/driver_app/serial_port.hpp"

#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace convoy::driver_app {
namespace {

speed_t Speed(int baud) {
  switch (baud) {
    case 9600:
      return B9600;
    case 19200:
      return B19200;
    case 38400:
      return B38400;
    case 57600:
      return B57600;
    case 115200:
      return B115200;
    case 230400:
      return B230400;
    case 460800:
      return B460800;
    case 921600:
      return B921600;
    default:
      throw std::invalid_argument("baud: expected a standard rate, got " + std::to_string(baud));
  }
}

std::string Errno(const std::string& path, const char* step) {
  return path + ": " + step + ": " + std::strerror(errno);
}

}  // namespace

SerialPort::SerialPort(std::string path, int baud) : path_(std::move(path)) {
  const speed_t speed = Speed(baud);
  fd_ = ::open(path_.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd_ < 0) throw std::runtime_error(Errno(path_, "open"));
  termios tty{};
  if (tcgetattr(fd_, &tty) != 0) {
    const std::string why = Errno(path_, "tcgetattr (not a serial device?)");
    ::close(fd_);
    throw std::runtime_error(why);
  }
  cfmakeraw(&tty);
  tty.c_cflag |= CLOCAL | CREAD;
  tty.c_cflag &= ~static_cast<tcflag_t>(CSTOPB | CRTSCTS);
  cfsetispeed(&tty, speed);
  cfsetospeed(&tty, speed);
  if (tcsetattr(fd_, TCSANOW, &tty) != 0) {
    const std::string why = Errno(path_, "tcsetattr");
    ::close(fd_);
    throw std::runtime_error(why);
  }
  tcflush(fd_, TCIOFLUSH);  // what a previous user left
}

SerialPort::~SerialPort() {
  if (fd_ >= 0) ::close(fd_);
}

SerialPort::Status SerialPort::Fail(const char* step) {
  error_ = Errno(path_, step);
  return Status::kGone;
}

SerialPort::Status SerialPort::Write(std::span<const std::uint8_t> bytes) {
  std::size_t done = 0;
  int waits = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd_, bytes.data() + done, bytes.size() - done);
    if (n > 0) {
      done += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
      // The line is full: a board that does not read. Wait a little, then give it up.
      pollfd out{fd_, POLLOUT, 0};
      if (++waits > 10 || ::poll(&out, 1, 5) < 0) {
        errno = EAGAIN;
        return Fail("write (the device does not take data)");
      }
      continue;
    }
    return Fail("write");
  }
  return Status::kOk;
}

SerialPort::Status SerialPort::Read(std::vector<std::uint8_t>& out, int timeout_ms) {
  pollfd in{fd_, POLLIN, 0};
  const int ready = ::poll(&in, 1, timeout_ms);
  if (ready < 0) {
    if (errno == EINTR) return Status::kOk;
    return Fail("poll");
  }
  if (ready == 0) return Status::kOk;
  std::uint8_t buffer[256];
  while (true) {
    const ssize_t n = ::read(fd_, buffer, sizeof buffer);
    if (n > 0) {
      out.insert(out.end(), buffer, buffer + n);
      if (static_cast<std::size_t>(n) < sizeof buffer) return Status::kOk;
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
      // Readable but nothing to read: a hang-up (the other end closed) is reported so.
      if ((in.revents & (POLLHUP | POLLERR)) != 0) {
        errno = EIO;
        return Fail("read (hang-up)");
      }
      return Status::kOk;
    }
    if (n == 0) {
      errno = EIO;
      return Fail("read (end of file: the device went away)");
    }
    return Fail("read");
  }
}

}  // namespace convoy::driver_app
