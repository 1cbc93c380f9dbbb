#include "convoy/launcher/launch.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include <exception>
#include <iostream>
#include <stdexcept>
#include <string>

#include "convoy/dds/participant.hpp"
#include "convoy/domain/dds_address.hpp"
#include "convoy/domain/exit_code.hpp"
#include "convoy/scenario/scenario.hpp"
#include "launch_run.hpp"

namespace convoy::launcher {

void LaunchOptions::Validate() const {
  if (mode && *mode != "lockstep" && *mode != "realtime") {
    throw std::invalid_argument("--mode: expected lockstep or realtime, got " + *mode);
  }
  if (discovery != "auto" && discovery != "simple" && discovery != "server") {
    throw std::invalid_argument("--discovery: expected auto, simple or server, got " + discovery);
  }
  if (!hosts.empty() && hosts != "netns") {
    throw std::invalid_argument("--hosts: expected netns, got " + hosts);
  }
  if (!hosts.empty() && !host.empty()) {
    throw std::invalid_argument(
        "--hosts netns runs every host here; --host NAME runs one: "
        "expected one of them, got both");
  }
  if (agent_wave && *agent_wave < 1) {
    throw std::invalid_argument("--agent-wave: expected >= 1, got " + std::to_string(*agent_wave));
  }
  if (view_port < 1 || view_port > 65535) {
    throw std::invalid_argument("--view-port: expected 1..65535, got " + std::to_string(view_port));
  }
  if (view && !hosts.empty()) {
    throw std::invalid_argument(
        "--view with --hosts netns: the plant serves the view inside the base station's network "
        "namespace, out of this host's reach; not supported yet (run the view without --hosts)");
  }
  if (domain_id && (*domain_id < 0 || *domain_id > domain::kMaxDdsDomainId)) {
    throw std::invalid_argument("--domain: expected 0.." + std::to_string(domain::kMaxDdsDomainId) +
                                ", got " + std::to_string(*domain_id));
  }
}

namespace {

// --view: the port must be free before anything starts (the plant binds it once every other
// process is up; a taken port found then would tear a started convoy down).
void CheckViewPortFree(const LaunchOptions& options) {
  const std::string where = options.view_address + ":" + std::to_string(options.view_port);
  const int fd = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) throw std::runtime_error(std::string("socket: ") + std::strerror(errno));
  const int yes = 1;
  setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(static_cast<std::uint16_t>(options.view_port));
  const bool parsed = inet_pton(AF_INET, options.view_address.c_str(), &address.sin_addr) == 1;
  const bool bound =
      parsed && bind(fd, reinterpret_cast<const sockaddr*>(&address), sizeof address) == 0;
  const int bind_errno = errno;
  close(fd);
  if (!parsed) throw std::invalid_argument("--view-address: not an IPv4 address: " + where);
  if (!bound) {
    throw std::invalid_argument("--view-port: cannot listen on " + where + ": " +
                                std::strerror(bind_errno) + " (another view or program holds it? " +
                                "choose one with --view-port)");
  }
}

// The options that depend on the scenario: hosts, --host, network faults.
void ValidateAgainstScenario(const LaunchOptions& options, const scenario::Scenario& scenario) {
  const std::string file = options.scenario_path;
  if ((!options.hosts.empty() || !options.host.empty()) && scenario.hosts.empty()) {
    throw std::invalid_argument((options.host.empty() ? "--hosts netns" : "--host") +
                                std::string(": expected a scenario with host blocks, got ") + file +
                                " with none");
  }
  if (!options.host.empty()) {
    bool known = false;
    for (const scenario::HostConfig& host : scenario.hosts)
      known = known || host.name == options.host;
    if (!known) {
      throw std::invalid_argument("--host: expected the name of a host in " + file + ", got \"" +
                                  options.host + "\"");
    }
  }
  for (const scenario::RobotConfig& robot : scenario.robots) {
    if (robot.driver && options.mode && *options.mode == "lockstep") {
      throw std::invalid_argument("--mode lockstep: robot " + std::to_string(robot.id) + " in " +
                                  file +
                                  " has a motor driver (hardware in the loop), which runs on the "
                                  "wall clock: expected --mode realtime or none");
    }
    if (robot.driver && !options.host.empty()) {
      throw std::invalid_argument("--host: robot " + std::to_string(robot.id) + " in " + file +
                                  " has a motor driver, whose simulated board is the plant's: "
                                  "hardware in the loop runs on one machine (or --hosts netns)");
    }
  }
  // Where the keystore came from, for the errors: --secure, or the scenario's security block.
  const std::string secure =
      !scenario.security.keystore.empty() && options.keystore == scenario.security.keystore
          ? file + ": security.keystore"
          : "--secure";
  if (!options.keystore.empty() &&
      (options.discovery == "server" ||
       (options.discovery == "auto" &&
        scenario.dds.discovery == scenario::DdsConfig::Discovery::kServer))) {
    throw std::invalid_argument(
        secure +
        ": a secured convoy cannot use a discovery server (--discovery server or the "
        "scenario's dds.discovery SERVER): with DDS Security Fast DDS 2.9.1 gives the server a "
        "GUID prefix of its certificate's, not the one its clients expect, and clients told the "
        "real one still fail to pair with its secure endpoints (tested; docs/architecture.md, "
        "\"Security\"). Secured convoys use SIMPLE discovery: on one host by multicast, across "
        "hosts (--hosts netns, --host) announced to every host's address");
  }
  if (!options.keystore.empty() && !options.host.empty()) {
    for (const scenario::HostConfig& host : scenario.hosts) {
      if (host.address.empty()) {
        throw std::invalid_argument(
            secure +
            ": a secured convoy across machines finds its participants at every "
            "host's address (initial peers, no discovery server): expected an address for host "
            "\"" +
            host.name + "\" in " + file);
      }
    }
  }
  if (!options.keystore.empty()) {
    // Every identity the launch needs, checked before anything starts (no half-started
    // convoy); each process checks its files again when it creates its participant.
    std::vector<std::string> names = {"convoy-launch", "convoy-plant", "convoy-supervisor"};
    if (scenario.supervisor.standby) names.emplace_back("convoy-supervisor-standby");
    if (options.record) names.emplace_back("convoy-record");
    for (const scenario::RobotConfig& robot : scenario.robots) {
      names.push_back("convoy-agent-" + std::to_string(robot.id));
      if (robot.driver) names.push_back("convoy-driver-" + std::to_string(robot.id));
    }
    for (const std::string& name : names) {
      try {
        dds::SecurityProperties(options.keystore, name);
      } catch (const std::runtime_error& error) {
        throw std::invalid_argument(secure + ": " + error.what());
      }
    }
  }
  for (std::size_t i = 0; i < scenario.faults.size(); ++i) {
    if (scenario.faults[i].IsNetwork() && options.hosts != "netns") {
      throw std::invalid_argument(
          file + ": fault[" + std::to_string(i) +
          "] is a network fault (partition, packet_loss or host_down): it needs --hosts netns "
          "(on real machines, inject it with your own network tools)");
    }
  }
}

}  // namespace

int RunLaunch(const LaunchOptions& command_line) {
  scenario::Scenario scenario;
  LaunchOptions options = command_line;
  try {
    scenario = scenario::LoadScenario(options.scenario_path);
    // --secure, else the scenario's security block.
    if (options.keystore.empty()) options.keystore = scenario.security.keystore;
    options.Validate();
    ValidateAgainstScenario(options, scenario);
    if (options.view) CheckViewPortFree(options);
  } catch (const std::exception& error) {
    std::cerr << "convoy launch: " << error.what() << "\n";
    return domain::ExitCode::kBadInput;
  }
  LaunchRun launch(options, std::move(scenario));
  return launch.Run();
}

}  // namespace convoy::launcher
