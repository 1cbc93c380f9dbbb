#include "udp_socket.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace convoy::mocap_app {

UdpSocket::UdpSocket(const std::string& address, int port)
    : name_("udp " + address + ":" + std::to_string(port)) {
  const auto fail = [this](const char* step) {
    const std::string why = name_ + ": " + step + ": " + std::strerror(errno);
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
    throw std::runtime_error(why);
  };
  sockaddr_in where{};
  where.sin_family = AF_INET;
  where.sin_port = htons(static_cast<std::uint16_t>(port));
  if (inet_pton(AF_INET, address.c_str(), &where.sin_addr) != 1) {
    errno = EINVAL;
    fail("address");
  }
  fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd_ < 0) fail("socket");
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&where), sizeof where) != 0) fail("bind");
}

UdpSocket::~UdpSocket() {
  if (fd_ >= 0) ::close(fd_);
}

bool UdpSocket::Wait(int timeout_ms) const {
  pollfd entry{fd_, POLLIN, 0};
  return ::poll(&entry, 1, timeout_ms) > 0 && (entry.revents & POLLIN) != 0;
}

long UdpSocket::Receive(char* buffer, std::size_t size) const {
  // MSG_TRUNC: the datagram's real length, so that an oversized one is seen as such.
  const ssize_t n = ::recv(fd_, buffer, size, MSG_TRUNC | MSG_DONTWAIT);
  return n < 0 ? -1 : static_cast<long>(n);
}

}  // namespace convoy::mocap_app
