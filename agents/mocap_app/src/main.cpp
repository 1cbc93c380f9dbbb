// convoy-mocap: the motion-capture bridge (see convoy/mocap_app/mocap_app.hpp, docs/mocap.md).
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <optional>
#include <string>

#include "convoy/dds/dds_options.hpp"
#include "convoy/dds/stop_signals.hpp"
#include "convoy/domain/exit_code.hpp"
#include "convoy/mocap_app/mocap_app.hpp"
#include "convoy/scenario/mocap_file.hpp"

int main(int argc, char** argv) {
  // First, before any DDS thread starts (they inherit its signal mask).
  const std::atomic<bool>& stop_requested = convoy::dds::StopOnSignals();
  using convoy::domain::ExitCode;
  CLI::App app{
      "convoy-mocap: motion-capture poses to the convoy (docs/mocap.md).\n"
      "Reads rigid-body poses from a ROS 2 motion-capture driver (geometry_msgs/PoseStamped on\n"
      "the DDS topics rt/<topic>, no ROS installation needed) and/or from convoy-mocap/1 UDP\n"
      "datagrams, maps each body to its robot, turns the quaternion into a planar heading and\n"
      "publishes convoy/pose as participant \"convoy-mocap\" (a robot file's pose_source).\n"
      "A body tilted beyond max_tilt_rad, a late measurement or a lost body: valid false.\n"
      "Exit codes: 0 after SIGINT/SIGTERM, 1 DDS or socket setup failed, 2 bad command line or\n"
      "config file.",
      "convoy-mocap"};
  std::string mocap_file;
  convoy::dds::DdsOptions dds;
  convoy::mocap_app::MocapAppConfig config;
  std::optional<int> udp_port;
  mocap_file = "/etc/convoy/mocap.pbtxt";  // where the package installs it
  app.add_option("--config", mocap_file, "mocap config file")->capture_default_str();
  app.add_option("--udp-port", udp_port, "UDP port instead of the config file's udp.port");
  app.add_option("--stats-period-ms", config.stats_period_ms,
                 "how often the latency figures are logged")
      ->capture_default_str();
  convoy::dds::AddDdsOptions(app, dds,
                             {"the config file's dds.domain_id",
                              "the config file's dds.profile if set, else convoy_default"});
  if (const std::optional<int> code = convoy::dds::ParseCommandLine(app, argc, argv)) return *code;
  try {
    config.mocap = convoy::scenario::LoadMocapFile(mocap_file);
    config.udp_port = udp_port;
    dds.Configure(config, config.mocap.dds.domain_id, config.mocap.dds.profile,
                  config.mocap.security.keystore);
    if (config.discovery_server.empty() &&
        config.mocap.dds.discovery == convoy::scenario::DdsConfig::Discovery::kServer) {
      config.discovery_server = config.mocap.dds.discovery_server;
    }
    convoy::mocap_app::MocapApp mocap(config);
    return mocap.Run(stop_requested);
  } catch (const convoy::scenario::ScenarioError& error) {
    std::fprintf(stderr, "convoy-mocap: bad config file: %s\n", error.what());
    return ExitCode::kBadInput;
  } catch (const std::invalid_argument& error) {
    std::fprintf(stderr, "convoy-mocap: %s\n", error.what());
    return ExitCode::kBadInput;
  } catch (const std::exception& error) {
    std::fprintf(stderr, "convoy-mocap: %s\n", error.what());
    return ExitCode::kRunFailed;
  }
}
