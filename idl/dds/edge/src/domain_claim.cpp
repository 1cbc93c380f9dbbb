#include "convoy/dds/domain_claim.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <stdexcept>
#include <string>

#include "convoy/domain/dds_address.hpp"

namespace convoy::dds {

std::optional<DomainClaim> DomainClaim::TryClaim(std::uint32_t domain_id) {
  if (domain_id > static_cast<std::uint32_t>(domain::kMaxDdsDomainId)) return std::nullopt;
  const std::string path = "/tmp/convoy-dds-domain-" + std::to_string(domain_id) + ".lock";
  const int fd = open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
  if (fd < 0) return std::nullopt;
  if (flock(fd, LOCK_EX | LOCK_NB) != 0) {
    close(fd);
    return std::nullopt;
  }
  return DomainClaim(fd, domain_id);
}

DomainClaim DomainClaim::ClaimFree(std::uint32_t first, std::uint32_t last,
                                   std::uint32_t start_offset) {
  if (first > last || last > static_cast<std::uint32_t>(domain::kMaxDdsDomainId)) {
    throw std::invalid_argument(
        "DDS domain range: expected first <= last <= " + std::to_string(domain::kMaxDdsDomainId) +
        ", got " + std::to_string(first) + ".." + std::to_string(last));
  }
  const std::uint32_t size = last - first + 1;
  for (std::uint32_t i = 0; i < size; ++i) {
    std::optional<DomainClaim> claim = TryClaim(first + (start_offset + i) % size);
    if (claim) return std::move(*claim);
  }
  throw std::runtime_error("no free DDS domain in " + std::to_string(first) + ".." +
                           std::to_string(last) + ": all are held by other processes on this host");
}

DomainClaim::DomainClaim(DomainClaim&& other) noexcept
    : fd_(other.fd_), domain_id_(other.domain_id_) {
  other.fd_ = -1;
}

DomainClaim& DomainClaim::operator=(DomainClaim&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) close(fd_);
    fd_ = other.fd_;
    domain_id_ = other.domain_id_;
    other.fd_ = -1;
  }
  return *this;
}

DomainClaim::~DomainClaim() {
  if (fd_ >= 0) close(fd_);
}

}  // namespace convoy::dds
