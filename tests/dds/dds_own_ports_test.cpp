// A participant with shared memory and UDPv4 (the default profile) listens for discovery and
// user data on shared-memory ports of its own process (kOwnSharedMemoryPortBase + pid + k * 2^22),
// never on the well-known ports of its participant id: a process restarted after a SIGKILL
// inherits those, and Fast DDS 2.9.1's zombie-port recovery could leave it reading a port
// nobody writes to (participant.cpp). So does a host-local one; a UDP-only one has none.
// Participants on such ports discover each other.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <set>
#include <string>
#include <system_error>

#include "dds_test_support.hpp"

namespace convoy::dds {
namespace {

using namespace std::chrono_literals;
using testing::TestDomainId;
using testing::TestParticipantConfig;
using testing::WaitUntil;

// The shared-memory ports this process reads: Fast DDS holds /dev/shm/fastrtps_port<N>_el open
// (its exclusive read lock) while it listens on unicast port N.
std::set<std::uint32_t> PortsThisProcessListensOn() {
  namespace fs = std::filesystem;
  const std::string prefix = "fastrtps_port", suffix = "_el";
  std::set<std::uint32_t> ports;
  std::error_code error;
  for (fs::directory_iterator it("/proc/self/fd", error), end; !error && it != end;
       it.increment(error)) {
    std::error_code unreadable;
    const std::string name = fs::read_symlink(it->path(), unreadable).filename().string();
    if (unreadable || name.rfind(prefix, 0) != 0 || name.size() <= prefix.size() + suffix.size() ||
        name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0) {
      continue;
    }
    const std::string digits =
        name.substr(prefix.size(), name.size() - prefix.size() - suffix.size());
    if (digits.size() > 10 || digits.find_first_not_of("0123456789") != std::string::npos) {
      continue;  // another lock of the transport's, not a port's
    }
    ports.insert(static_cast<std::uint32_t>(std::stoul(digits)));
  }
  return ports;
}

bool OfThisProcess(std::uint32_t port) {
  return port >= kOwnSharedMemoryPortBase &&
         (port - kOwnSharedMemoryPortBase) % (1u << 22) == static_cast<std::uint32_t>(getpid());
}

TEST(DdsOwnPorts, ListensOnSharedMemoryPortsOfThisProcessOnly) {
  const uint32_t domain_id = TestDomainId();
  ASSERT_TRUE(PortsThisProcessListensOn().empty());
  Participant first(TestParticipantConfig(domain_id, "own_ports_first"));
  const std::set<std::uint32_t> after_first = PortsThisProcessListensOn();
  ASSERT_EQ(after_first.size(), 2u) << "shared-memory unicast ports: discovery's, user data's";
  for (std::uint32_t port : after_first) EXPECT_TRUE(OfThisProcess(port)) << "port " << port;

  Participant second(TestParticipantConfig(domain_id, "own_ports_second"));
  const std::set<std::uint32_t> after_second = PortsThisProcessListensOn();
  ASSERT_EQ(after_second.size(), 4u) << "the second participant's ports are two more";
  for (std::uint32_t port : after_second) EXPECT_TRUE(OfThisProcess(port)) << "port " << port;

  // ... and the two find each other through them.
  const auto knows = [](const Participant& participant, const std::string& name) {
    return WaitUntil(
        [&] {
          for (const PeerState& peer : participant.Peers()) {
            if (peer.name == name) return true;
          }
          return false;
        },
        10s);
  };
  EXPECT_TRUE(knows(first, "own_ports_second"));
  EXPECT_TRUE(knows(second, "own_ports_first"));
}

TEST(DdsOwnPorts, AHostLocalParticipantToo) {
  ParticipantConfig config = TestParticipantConfig(TestDomainId(), "own_ports_host_local");
  config.host_local_user_data = true;
  Participant participant(config);
  const std::set<std::uint32_t> ports = PortsThisProcessListensOn();
  EXPECT_EQ(ports.size(), 2u) << "discovery's and user data's";
  for (std::uint32_t port : ports) EXPECT_TRUE(OfThisProcess(port)) << "port " << port;
}

TEST(DdsOwnPorts, AUdpOnlyParticipantListensOnNoSharedMemoryPort) {
  Participant participant(
      TestParticipantConfig(TestDomainId(), "own_ports_udp", kUdpOnlyParticipantProfile));
  EXPECT_TRUE(PortsThisProcessListensOn().empty());
}

}  // namespace
}  // namespace convoy::dds
