#include "convoy/dds/discovery_service.hpp"

#include <arpa/inet.h>
#include <CLI/CLI.hpp>

#include <fastdds/rtps/attributes/ServerAttributes.h>
#include <fastrtps/utils/IPLocator.h>
#include <chrono>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/log/Log.hpp>
#include <iostream>
#include <memory>
#include <ostream>
#include <stdexcept>
#include <thread>

#include "convoy/dds/return_code.hpp"
#include "convoy/dds/service_notify.hpp"
#include "convoy/dds/stop_signals.hpp"
#include "convoy/domain/exit_code.hpp"

namespace convoy::dds {
namespace {

namespace fdds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastrtps::rtps;

// Counts the participants the server knows (discovered, not yet removed or dropped).
class CountingListener : public fdds::DomainParticipantListener {
 public:
  void on_participant_discovery(fdds::DomainParticipant* /*participant*/,
                                rtps::ParticipantDiscoveryInfo&& info) override {
    using Status = rtps::ParticipantDiscoveryInfo::DISCOVERY_STATUS;
    if (info.status == Status::DISCOVERED_PARTICIPANT) {
      known_.fetch_add(1);
    } else if (info.status == Status::REMOVED_PARTICIPANT ||
               info.status == Status::DROPPED_PARTICIPANT) {
      known_.fetch_sub(1);
    }
  }
  int known() const { return known_.load(); }

 private:
  std::atomic<int> known_{0};
};

}  // namespace

void DiscoveryServiceConfig::Validate() const {
  if (server_id < 0 || server_id > 255) {
    throw std::invalid_argument("--server-id: expected 0..255, got " + std::to_string(server_id));
  }
  if (port < 1 || port > 65535) {
    throw std::invalid_argument("--port: expected 1..65535, got " + std::to_string(port));
  }
  in_addr address{};
  if (inet_pton(AF_INET, listen_address.c_str(), &address) != 1) {
    throw std::invalid_argument("--listen-address: expected an IPv4 address, got '" +
                                listen_address + "'");
  }
}

int RunDiscoveryService(const DiscoveryServiceConfig& config, const std::atomic<bool>& stop,
                        std::ostream& log) {
  fdds::DomainParticipantFactory* factory = fdds::DomainParticipantFactory::get_instance();
  fdds::DomainParticipantQos qos = factory->get_default_participant_qos();
  qos.name("convoy-discovery-" + std::to_string(config.server_id));
  auto& builtin = qos.wire_protocol().builtin;
  builtin.discovery_config.discoveryProtocol = rtps::DiscoveryProtocol_t::SERVER;
  if (!eprosima::fastdds::rtps::get_server_client_default_guidPrefix(config.server_id,
                                                                     qos.wire_protocol().prefix)) {
    log << "convoy discovery: no GUID prefix for server id " << config.server_id << "\n";
    return 1;
  }
  rtps::Locator_t locator;
  rtps::IPLocator::setIPv4(locator, config.listen_address);
  locator.port = static_cast<std::uint32_t>(config.port);
  builtin.metatrafficUnicastLocatorList.push_back(locator);

  CountingListener listener;
  fdds::DomainParticipant* participant = factory->create_participant(
      static_cast<fdds::DomainId_t>(config.domain_id), qos, &listener, fdds::StatusMask::none());
  if (participant == nullptr) {
    fdds::Log::Flush();
    log << "convoy discovery: Fast DDS refused the server participant on " << config.listen_address
        << ":" << config.port << " (port in use? address not local?)\n";
    return 1;
  }
  log << "convoy discovery: server " << config.server_id << " listening on "
      << config.listen_address << ":" << config.port << " (UDP)" << std::endl;

  ServiceNotifier service;
  service.Ready();
  int reported = -1;
  while (!stop.load()) {
    service.Watchdog();
    const int known = listener.known();
    if (known != reported) {
      reported = known;
      service.Status(std::to_string(known) + " participants known");
      log << "convoy discovery: " << known << " participants known" << std::endl;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  service.Stopping();
  log << "convoy discovery: stopping" << std::endl;
  const bool deleted = factory->delete_participant(participant) == ReturnCode::RETCODE_OK;
  if (!deleted) log << "convoy discovery: deleting the server participant failed\n";
  return deleted ? 0 : 1;
}

CLI::App* AddDiscoveryCommand(CLI::App& parent, int& exit_code) {
  auto config = std::make_shared<DiscoveryServiceConfig>();
  CLI::App* cmd = parent.add_subcommand(
      "discovery",
      "Run a Fast DDS discovery server (as fast-discovery-server -i ID -l ADDRESS -p PORT) until\n"
      "SIGINT/SIGTERM, for convoys whose robots use dds.discovery SERVER; under systemd\n"
      "(convoy-discovery.service, Type=notify) it reports READY=1, feeds the watchdog from its\n"
      "loop and shows the number of participants it knows as its status.");
  cmd->add_option("--server-id", config->server_id,
                  "server id (GUID prefix 44.53.<id>.5f.45.50.52.4f.53.49.4d.41; clients given "
                  "host:port expect 0)")
      ->capture_default_str();
  cmd->add_option("--listen-address", config->listen_address,
                  "IPv4 address to listen on (0.0.0.0: every interface)")
      ->capture_default_str();
  cmd->add_option("--port", config->port, "UDP port")->capture_default_str();
  cmd->callback([config, &exit_code] {
    try {
      config->Validate();
    } catch (const std::invalid_argument& error) {
      std::cerr << "convoy discovery: " << error.what() << "\n";
      exit_code = domain::ExitCode::kBadInput;
      return;
    }
    exit_code = RunDiscoveryService(*config, StopOnSignals(), std::cout);
  });
  return cmd;
}

}  // namespace convoy::dds
