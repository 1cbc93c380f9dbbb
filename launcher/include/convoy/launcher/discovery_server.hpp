#pragma once
// The command line of Fast DDS's discovery server (fast-discovery-server, from the Debian
// package fastdds-tools), which `convoy launch` starts above 16 robots: SIMPLE discovery of
// ~100 participants on one host does not converge.
#include <string>
#include <vector>

namespace convoy::launcher {

inline constexpr char kDiscoveryServerExecutable[] = "/usr/bin/fast-discovery-server";

struct DiscoveryServerCommandLine {
  // -i: the server's id, which fixes its GUID prefix (44.53.<id>.5f.45.50.52.4f.53.49.4d.41). A
  // client given "host:port" (--discovery-server, $ROS_DISCOVERY_SERVER) expects id 0.
  int server_id = 0;
  std::string listen_address = "127.0.0.1";  // -l: the address it listens on
  int port = 11811;                          // -p: its UDP port (11811: Fast DDS's default)

  std::vector<std::string> ToArgs() const;
  bool operator==(const DiscoveryServerCommandLine&) const = default;
};

}  // namespace convoy::launcher
