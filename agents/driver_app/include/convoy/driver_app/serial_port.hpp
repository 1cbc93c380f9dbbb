#pragma once
// A serial device (USB or Bluetooth serial, or a pseudo-terminal) opened raw, 8N1, without flow
// control, non-blocking: the I/O edge of convoy-driver and of the simulated boards' tests.
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace convoy::driver_app {

class SerialPort {
 public:
  // Opens and configures `path` at `baud` (a standard rate). Throws std::runtime_error naming the
  // path, the step and the errno text ("/dev/ttyUSB0: open: No such file or directory").
  SerialPort(std::string path, int baud);
  ~SerialPort();
  SerialPort(const SerialPort&) = delete;
  SerialPort& operator=(const SerialPort&) = delete;

  enum class Status {
    kOk,    // bytes were read (or there were none to read, for a read with no timeout left)
    kGone,  // the device went away (hang-up, EIO, unplugged): close it and open it again
  };
  // Writes all of `bytes` (a frame: a few bytes, at most a short wait); kGone with error() set
  // when the device is gone.
  Status Write(std::span<const std::uint8_t> bytes);
  // Waits up to timeout_ms for bytes and appends what arrived to `out`.
  Status Read(std::vector<std::uint8_t>& out, int timeout_ms);

  const std::string& path() const { return path_; }
  // Why the last call returned kGone ("/dev/ttyUSB0: read: Input/output error").
  const std::string& error() const { return error_; }

 private:
  Status Fail(const char* step);

  std::string path_;
  int fd_ = -1;
  std::string error_;
};

}  // namespace convoy::driver_app
