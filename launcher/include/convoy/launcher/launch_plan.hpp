#pragma once
// What `convoy launch` starts, decided before anything starts: the processes in start order,
// each with its typed command line, host and log file, and the run's DDS and discovery
// decisions, the recorder, the timeouts. A pure function of the scenario, the options, the paths
// and the claimed DDS domain: no fork, no DDS, no clock, so it is unit-tested.
//
// DDS: every participant of a launch (the children and the launcher's own) gets the same
// domain, profiles file, participant profile and discovery server:
//   discovery   --discovery decides: simple, server, or auto, which follows the scenario's
//               dds.discovery (SIMPLE, SERVER, or AUTO: a server above 16 robots).
//   server      the scenario's dds.discovery_server if the file sets it: started by the launch
//               if its host is 127.0.0.1 or localhost, else only connected to. Otherwise a server
//               of the launch's own on 127.0.0.1, port 11811 + domain (one per launch).
//   profile     the scenario's dds.profile if set, else convoy_discovery_client with a server
//               and convoy_default without. With a server every participant is its client
//               whatever the profile says (--discovery-server overrides the profile's list).
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <variant>
#include <vector>

#include "convoy/agents/app/agent_command_line.hpp"
#include "convoy/dds/dds_options.hpp"
#include "convoy/driver_app/driver_command_line.hpp"
#include "convoy/launcher/discovery_server.hpp"
#include "convoy/launcher/launch.hpp"
#include "convoy/plant_app/plant_command_line.hpp"
#include "convoy/recorder/recorder_command_line.hpp"
#include "convoy/scenario/scenario.hpp"
#include "convoy/supervisor/supervisor_command_line.hpp"

namespace convoy::launcher {

// Above this many robots, "auto" discovery uses a discovery server: SIMPLE discovery matched
// only 2 of 100 readers within 20 s on a 2-core host (docs/architecture.md, "Measured facts").
// Convoys this large also load the host enough for liveliness to flap (see rejoin_hold_s).
inline constexpr int kDiscoveryServerAboveRobots = 16;
// A launch's own discovery server listens on this port + the domain id, so that concurrent
// launches on one host (each on its own domain) never share a server.
inline constexpr int kDiscoveryServerBasePort = 11811;
// After the last tick the plant waits this long for the recorder's account of run.record
// (ticks, gaps per robot) for summary.json. The recorder gives it about 0.5 s after the end.
inline constexpr double kRecorderSummaryWaitS = 10.0;
// The plant waits for the supervisor's convoy_admitted event after tick 0 this much longer than
// the supervisor's startup grace (which starts before the plant does).
inline constexpr double kAdmissionEventMarginS = 5.0;

// kDriver: a robot's convoy-driver (hardware in the loop: robots with a driver block), on its
// agent's host, connected to the plant's simulated board(s) (plant_app::BoardDevicePath).
enum class ProcessKind { kDiscoveryServer, kSupervisor, kRecorder, kAgent, kDriver, kPlant };

using ProcessCommandLine =
    std::variant<DiscoveryServerCommandLine, supervisor::SupervisorCommandLine,
                 recorder::RecorderCommandLine, agents::AgentCommandLine,
                 driver_app::DriverCommandLine, plant_app::PlantCommandLine>;

// Where the scenario's hosts are (LaunchOptions hosts and host).
struct HostNetwork {
  enum class Mode {
    kOneHost,    // every process here, as one host (host blocks are only names)
    kNetns,      // every host here, each in its network namespace (convoy/launcher/netns.hpp)
    kOneOfMany,  // only one host's processes here (--host NAME), the others on other machines
  };
  Mode mode = Mode::kOneHost;
  // kNetns, kOneOfMany: the base station's address, where the discovery server listens.
  std::string base_address;
  std::map<std::string, std::string> netns_path;  // kNetns: host name -> /run/netns/...
  // kNetns, kOneOfMany: every host's address (kNetns: and the launcher's), the initial peers of
  // a secured launch.
  std::vector<std::string> peer_addresses;
  std::string only_host;  // kOneOfMany
};

struct PlannedProcess {
  ProcessKind kind = ProcessKind::kAgent;
  // "plant", "supervisor", "agent 5", "driver 5", "discovery server", "recorder"
  std::string name;
  int robot_id = 0;            // agents and drivers only
  std::string host = "local";  // the scenario's host it runs on; "local" without hosts
  std::string netns_path;      // --hosts netns: the namespace it joins before its exec
  std::filesystem::path executable;
  ProcessCommandLine command_line;
  std::filesystem::path log_file;  // its stdout and stderr

  std::vector<std::string> Argv() const;  // the executable, then command_line's ToArgs()
};

struct LaunchPaths {
  std::filesystem::path bin_dir;  // where convoy-plant, convoy-agent, ... are
  // The run's directory as given (logs and messages use it) and absolute (the children's
  // outputs: they may resolve a relative path differently).
  std::filesystem::path out_dir, absolute_out_dir;
  std::filesystem::path scenario_file;  // absolute
  std::string profiles_file;            // resolved (dds::ResolveProfilesFile)
};

struct LaunchPlan {
  std::uint32_t domain_id = 0;
  // Every participant's DDS options; dds.discovery_server is empty under SIMPLE discovery.
  dds::DdsOptions dds;
  bool discovery_server = false;        // every participant is a client of dds.discovery_server
  bool start_discovery_server = false;  // ... which this launch starts (its host is local)
  bool record = true;                   // convoy-record writes record_file
  std::filesystem::path record_file;
  std::filesystem::path recorder_ready_file;  // the recorder creates it once it is ready
  // The plant starts once recorder_ready_file exists, or after this long (reported).
  double recorder_ready_timeout_s = 0.0;
  double run_timeout_s = 0.0;  // wall clock, from the first start to the plant's end
  std::filesystem::path logs_dir;
  std::vector<PlannedProcess> processes;  // in start order
  // Secured across hosts: SIMPLE discovery announced by unicast to these addresses, through the
  // profile kInitialPeersParticipantProfile of dds.profiles_file, a copy of the shipped profiles
  // that the launch writes (InitialPeersProfiles) before it starts anything. Empty otherwise.
  std::vector<std::string> initial_peers;
  std::filesystem::path source_profiles_file;  // what that copy is made from
};

// The profiles XML `source_xml` with the participant profile kInitialPeersParticipantProfile
// added: SIMPLE discovery, announced to `peers` (IPv4 addresses; every participant id's
// well-known port up to the UDP transport's maxInitialPeersRange), UDPv4 only. Throws
// std::invalid_argument if the source has no </profiles> to add it before.
std::string InitialPeersProfiles(const std::string& source_xml,
                                 const std::vector<std::string>& peers);

// The plan of `convoy launch` for a loaded scenario and validated options, on `domain_id` (the
// launcher claims it host-wide first). Throws std::invalid_argument for a scenario given as a
// struct whose dds.discovery_server is not "host:port" (LoadScenario never makes one).
//
// Hosts (`network`): secured (options.keystore), kNetns and kOneOfMany use no discovery
// server but initial peers (LaunchPlan::initial_peers). Plain, kNetns uses a discovery server of
// the launch's own on the base station's address, port 11811, and the UDP-only client profile
// (shared memory would cross the namespaces); kOneOfMany uses the scenario's dds.discovery_server,
// else one at the base station's address (port 11811) that the base station's launch starts, and
// starts only network.only_host's processes. Throws std::invalid_argument if kOneOfMany has no
// address to find the server at.
LaunchPlan MakeLaunchPlan(const scenario::Scenario& scenario, const LaunchOptions& options,
                          const LaunchPaths& paths, std::uint32_t domain_id,
                          const HostNetwork& network = {});

}  // namespace convoy::launcher
