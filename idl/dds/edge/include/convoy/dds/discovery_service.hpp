#pragma once
// `convoy discovery`: a Fast DDS discovery server as a service. The same server as
// `fast-discovery-server -i ID -l ADDRESS -p PORT` (a SERVER participant with the GUID prefix of
// server ID, listening on ADDRESS:PORT), which clients reach with `--discovery-server
// ADDRESS:PORT` or a robot file's dds.discovery_server; unlike that tool it speaks the service
// manager's notify protocol (convoy-discovery.service, Type=notify): READY=1 once the server
// participant exists, WATCHDOG=1 from its loop, STATUS with the participants it knows.
#include <atomic>
#include <iosfwd>
#include <string>

namespace CLI {
class App;
}  // namespace CLI

namespace convoy::dds {

struct DiscoveryServiceConfig {
  int server_id = 0;                       // 0..255; clients given "host:port" expect 0
  std::string listen_address = "0.0.0.0";  // an IPv4 address (0.0.0.0: every interface)
  int port = 11811;                        // UDP, 1..65535 (11811: Fast DDS's default)
  int domain_id = 0;                       // a server serves every domain; kept for the logs

  // Throws std::invalid_argument "expected X, got Y".
  void Validate() const;
};

// Runs the server until *stop (SIGINT/SIGTERM); logs to `log`. Returns 0, or 1 if the server
// participant could not be created (the cause on `log`).
int RunDiscoveryService(const DiscoveryServiceConfig& config, const std::atomic<bool>& stop,
                        std::ostream& log);

// Adds `discovery` to a command line; after parsing, its callback runs the server and sets
// exit_code (2 for a bad option).
CLI::App* AddDiscoveryCommand(CLI::App& parent, int& exit_code);

}  // namespace convoy::dds
