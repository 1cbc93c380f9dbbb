#pragma once
// A bound, non-blocking IPv4 UDP socket for convoy-mocap's datagram input.
#include <cstddef>
#include <cstdint>
#include <string>

namespace convoy::mocap_app {

class UdpSocket {
 public:
  // Throws std::runtime_error naming the address and the errno text
  // ("udp 0.0.0.0:5005: bind: Address already in use").
  UdpSocket(const std::string& address, int port);
  ~UdpSocket();
  UdpSocket(const UdpSocket&) = delete;
  UdpSocket& operator=(const UdpSocket&) = delete;

  // Waits up to timeout_ms for a datagram to be readable. False on timeout (or EINTR).
  bool Wait(int timeout_ms) const;
  // Takes one datagram into buffer (at most `size` bytes kept). Its full length (larger than
  // `size` when it was truncated), 0 for an empty one, -1 when none is waiting.
  long Receive(char* buffer, std::size_t size) const;

  const std::string& name() const { return name_; }

 private:
  int fd_ = -1;
  std::string name_;
};

}  // namespace convoy::mocap_app
