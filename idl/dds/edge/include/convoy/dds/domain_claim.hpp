#pragma once
// Host-wide claims on DDS domain ids, so that concurrent launches and tests on one host never
// share a domain (and so never see each other's samples). A claim is an exclusive flock on
// /tmp/convoy-dds-domain-<id>.lock, held until the DomainClaim is destroyed or the process
// exits (the kernel drops the lock of a killed process too).
#include <cstdint>
#include <optional>

namespace convoy::dds {

class DomainClaim {
 public:
  // Claims `domain_id` (0..domain::kMaxDdsDomainId) if no other process holds it.
  static std::optional<DomainClaim> TryClaim(std::uint32_t domain_id);
  // Claims the first free id of [first, last], starting the search at first + (start_offset
  // mod the range size) and wrapping around. Throws std::runtime_error when all are held.
  static DomainClaim ClaimFree(std::uint32_t first, std::uint32_t last,
                               std::uint32_t start_offset = 0);

  DomainClaim(DomainClaim&& other) noexcept;
  DomainClaim& operator=(DomainClaim&& other) noexcept;
  DomainClaim(const DomainClaim&) = delete;
  DomainClaim& operator=(const DomainClaim&) = delete;
  ~DomainClaim();

  std::uint32_t domain_id() const { return domain_id_; }

 private:
  DomainClaim(int fd, std::uint32_t domain_id) : fd_(fd), domain_id_(domain_id) {}
  int fd_ = -1;
  std::uint32_t domain_id_ = 0;
};

}  // namespace convoy::dds
