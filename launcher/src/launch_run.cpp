#include "launch_run.hpp"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <iostream>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "convoy/domain/dds_address.hpp"
#include "convoy/domain/exit_code.hpp"

namespace convoy::launcher {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using domain::ExitCode;

// How long a process may take to exit after SIGTERM before it is SIGKILLed.
constexpr std::chrono::seconds kStopGrace{5};
// A discovery server started by the launch gets this long to bind its port before its first
// clients start.
constexpr std::chrono::milliseconds kDiscoveryServerBind{300};
constexpr std::chrono::milliseconds kPollPeriod{20};

fs::path BinaryDir() {
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::current_path() : self.parent_path();
}

}  // namespace

bool LaunchRun::Prepare(std::string* error) {
  LaunchPaths paths;
  paths.out_dir = options_.out_dir;
  paths.absolute_out_dir = fs::absolute(paths.out_dir);
  paths.scenario_file = fs::absolute(options_.scenario_path);
  paths.bin_dir = BinaryDir();
  std::error_code ec;
  fs::create_directories(paths.out_dir / "logs", ec);
  if (ec) {
    *error = "cannot create " + (paths.out_dir / "logs").string() + ": " + ec.message();
    return false;
  }
  // Domain: as asked, else the scenario's if free, else the first free one. A --host share of a
  // multi-machine run uses the scenario's: every machine must agree on it.
  if (!options_.host.empty() && !options_.domain_id) {
    domain_claim_ = dds::DomainClaim::TryClaim(static_cast<std::uint32_t>(scenario_.dds.domain_id));
    if (!domain_claim_) {
      *error = "DDS domain " + std::to_string(scenario_.dds.domain_id) +
               " (the scenario's dds.domain_id) is held by another launch or test on this host";
      return false;
    }
  } else if (options_.domain_id) {
    domain_claim_ = dds::DomainClaim::TryClaim(static_cast<std::uint32_t>(*options_.domain_id));
    if (!domain_claim_) {
      *error = "DDS domain " + std::to_string(*options_.domain_id) +
               " is held by another launch or test on this host";
      return false;
    }
  } else {
    try {
      domain_claim_ = dds::DomainClaim::ClaimFree(
          0, domain::kMaxDdsDomainId, static_cast<std::uint32_t>(scenario_.dds.domain_id));
    } catch (const std::exception& e) {
      *error = e.what();
      return false;
    }
  }
  HostNetwork network;
  if (!PrepareHosts(domain_claim_->domain_id(), network, error)) return false;
  try {
    paths.profiles_file = dds::ResolveProfilesFile(options_.profiles_file);
    plan_ = MakeLaunchPlan(scenario_, options_, paths, domain_claim_->domain_id(), network);
  } catch (const std::exception& e) {
    *error = e.what();
    return false;
  }
  if (!plan_.initial_peers.empty() && !WriteInitialPeersProfiles(error)) return false;
  fs::remove(plan_.recorder_ready_file, ec);  // from an earlier run into the same directory
  for (const PlannedProcess& process : plan_.processes) {
    if (process.executable.parent_path() != paths.bin_dir) continue;
    if (access(process.executable.c_str(), X_OK) != 0) {
      *error = "expected the executable " + process.executable.string() +
               " beside convoy (build all targets: cmake --build --preset default)";
      return false;
    }
  }
  if (!plan_.record && fs::remove(paths.out_dir / "run.record", ec)) {
    // An earlier run's record beside this run's summary would be taken for this run's.
    std::cerr << "convoy launch: --no-record: removed the earlier run's "
              << (paths.out_dir / "run.record").string() << "\n";
  }
  // Every participant gets its discovery server on its command line: one set in the
  // environment would also turn the SIMPLE participants of a SIMPLE launch into clients.
  unsetenv("ROS_DISCOVERY_SERVER");
  for (const PlannedProcess& process : plan_.processes) {
    Child child;
    child.planned = &process;
    child.id = group_.Add({process.name, process.Argv(), process.log_file, process.netns_path});
    children_.push_back(child);
    if (process.kind == ProcessKind::kPlant) has_plant_ = true;
  }
  return true;
}

// A secured launch across hosts: the profiles file with the hosts as initial peers
// (LaunchPlan::initial_peers), written before anything starts.
bool LaunchRun::WriteInitialPeersProfiles(std::string* error) {
  const fs::path& source = plan_.source_profiles_file;
  const fs::path target = plan_.dds.profiles_file;
  std::ifstream in(source, std::ios::binary);
  std::ostringstream xml;
  xml << in.rdbuf();
  if (!in) {
    *error = "cannot read the DDS profiles file " + source.string() + ": " + std::strerror(errno);
    return false;
  }
  try {
    std::ofstream out(target, std::ios::binary | std::ios::trunc);
    out << InitialPeersProfiles(xml.str(), plan_.initial_peers);
    out.close();
    if (!out) {
      *error = "cannot write " + target.string() + ": " + std::strerror(errno);
      return false;
    }
  } catch (const std::invalid_argument& e) {
    *error = source.string() + ": " + e.what();
    return false;
  }
  return true;
}

// --hosts netns: the namespaces, links and addresses (after removing what dead launchers left);
// --host NAME: the base station's address.
bool LaunchRun::PrepareHosts(std::uint32_t domain_id, HostNetwork& network, std::string* error) {
  if (!options_.host.empty()) {
    network.mode = HostNetwork::Mode::kOneOfMany;
    network.only_host = options_.host;
    network.base_address = scenario_.BaseStation()->address;
    for (const scenario::HostConfig& host : scenario_.hosts) {
      if (!host.address.empty()) network.peer_addresses.push_back(host.address);
    }
    has_plant_ = false;  // until the plan says this host runs it
    return true;
  }
  if (options_.hosts != "netns") return true;
  const std::string missing = NetnsPrerequisites();
  if (!missing.empty()) {
    *error = "--hosts netns needs " + missing;
    return false;
  }
  CleanStaleNetworks(std::cerr);
  network_ = std::make_unique<NetnsNetwork>(MakeNetnsLayout(getpid(), domain_id, scenario_.hosts));
  if (!network_->Create(error)) {
    *error = "could not build the hosts' network: " + *error;
    return false;
  }
  network.mode = HostNetwork::Mode::kNetns;
  network.base_address = network_->layout().BaseStation().address;
  network.peer_addresses.push_back(network_->layout().launcher_address);
  for (const NetnsHost& host : network_->layout().hosts) {
    network.peer_addresses.push_back(host.address);
    network.netns_path[host.name] = NetnsNetwork::NetnsPath(host.netns);
    host_state_[host.name] = "up";
  }
  return true;
}

void LaunchRun::Start(Child& child) {
  std::string error;
  if (!group_.Start(child.id, &error)) {
    throw std::runtime_error("cannot start " + child.planned->name + ": " + error);
  }
}

void LaunchRun::StartParticipant() {
  dds::ParticipantConfig config;
  config.domain_id = plan_.domain_id;
  config.profiles_file = plan_.dds.profiles_file;
  config.participant_profile = plan_.dds.participant_profile;
  config.discovery_server = plan_.dds.discovery_server;
  config.keystore = plan_.dds.keystore;
  config.host_local_user_data = plan_.dds.host_local;
  config.name = "convoy-launch";
  participant_ = std::make_unique<dds::Participant>(config);
  events_ = std::make_unique<dds::Writer<msg::RunEvent>>(*participant_);
  plant_status_ = std::make_unique<dds::Reader<msg::PlantStatus>>(*participant_);
  dds::Reader<msg::RunEvent>::Options events;
  events.on_sample = [this](const msg::RunEvent& event, const dds::SampleMeta&) {
    const std::string kind = event.kind().to_string();
    if (kind == domain::ToString(domain::EventKind::kAdmissionTimeout)) {
      admission_timed_out_.store(true);
      return;
    }
    if (kind != domain::ToString(domain::EventKind::kDiverged)) return;
    std::lock_guard lock(diverged_mutex_);
    diverged_.insert(static_cast<int>(event.robot_id()));
  };
  run_events_ = std::make_unique<dds::Reader<msg::RunEvent>>(*participant_, std::move(events));
}

// The plant starts once the recorder reads (its ready file: its readers exist); the plant then
// waits for its answer writer to match the recorder before its first tick (the record comes
// from the plant's forwarded answers). Bounded: a recorder that is not ready in time (or died)
// is reported and the run goes on.
void LaunchRun::WaitForRecorder() {
  if (!plan_.record) return;
  std::error_code ec;
  const auto deadline =
      Clock::now() + std::chrono::duration<double>(plan_.recorder_ready_timeout_s);
  while (!fs::exists(plan_.recorder_ready_file, ec)) {
    ReapChildren();
    if (recorder_lost_ || interrupted_.load()) return;
    if (Clock::now() > deadline) {
      Report("the recorder was not ready in time: starting the plant anyway (" +
             (fs::path(options_.out_dir) / "run.record").string() + " may have gaps at the start)");
      return;
    }
    std::this_thread::sleep_for(kPollPeriod);
  }
}

int LaunchRun::AgentWave() const {
  if (options_.agent_wave) return *options_.agent_wave;
  const bool one_host = !network_ && options_.host.empty();
  return one_host && static_cast<int>(scenario_.robots.size()) > kPacedStartRobots
             ? kDefaultAgentWave
             : 0;
}

void LaunchRun::WaitForAssigned(const std::vector<int>& robot_ids) {
  const auto started = Clock::now();
  const auto deadline = started + std::chrono::duration<double>(kAgentWaveTimeoutS);
  std::vector<int> waiting = robot_ids;
  msg::AgentStatus status;
  while (!waiting.empty()) {
    ReapChildren();
    if (interrupted_.load() || run_failed_) return;
    std::erase_if(waiting, [&](int id) {
      return agent_status_->TryGetLatest(static_cast<dds::RobotId>(id), status) &&
             status.assignment_epoch() > 0;
    });
    if (waiting.empty()) break;
    if (Clock::now() > deadline) {
      std::string ids;
      for (int id : waiting) ids += (ids.empty() ? "" : " ") + std::to_string(id);
      Report("warning: the agents of robots " + ids + " have no assignment " +
             std::to_string(static_cast<int>(kAgentWaveTimeoutS)) +
             " s after their start: starting the next agents anyway");
      return;
    }
    std::this_thread::sleep_for(kPollPeriod);
  }
  if (!options_.quiet) {
    std::fprintf(stderr, "convoy launch: agents %d..%d assigned in %.2f s\n", robot_ids.front(),
                 robot_ids.back(), std::chrono::duration<double>(Clock::now() - started).count());
  }
}

void LaunchRun::StopAll() {
  // Plant, agents and supervisor first; then the recorder (SIGTERM: it writes its footer once
  // everything it records has stopped); the discovery server last.
  const std::initializer_list<std::initializer_list<ProcessKind>> stages{
      {ProcessKind::kPlant, ProcessKind::kAgent, ProcessKind::kDriver, ProcessKind::kSupervisor},
      {ProcessKind::kRecorder},
      {ProcessKind::kDiscoveryServer}};
  for (const std::initializer_list<ProcessKind>& stage : stages) {
    std::vector<ProcessGroup::Id> ids;
    for (ProcessKind kind : stage) {
      for (const Child& child : children_) {
        if (child.planned->kind == kind) ids.push_back(child.id);
      }
    }
    for (const ProcessGroup::Stopped& stopped : group_.Stop(ids, kStopGrace)) {
      const Child& child = children_[stopped.id];
      if (stopped.killed_after_grace) {
        Report(child.planned->name + " did not stop within " + std::to_string(kStopGrace.count()) +
               " s of SIGTERM: killed");
      } else if (child.planned->kind == ProcessKind::kRecorder && !recorder_lost_ &&
                 stopped.wait_status && !ExitedCleanly(*stopped.wait_status)) {
        Report("the recorder ended with " + DescribeExit(*stopped.wait_status) + ": " +
               (fs::path(options_.out_dir) / "run.record").string() + " may be incomplete; see " +
               child.planned->log_file.string() + LogTail(child.planned->log_file));
      }
    }
  }
}

int LaunchRun::Run() {
  tty_ = isatty(STDERR_FILENO) != 0;
  std::string error;
  if (!Prepare(&error)) {
    std::cerr << "convoy launch: " << error << "\n";
    return ExitCode::kBadInput;
  }
  if (!options_.quiet) {
    std::cerr << "convoy launch: " << scenario_.name << ", " << scenario_.robots.size()
              << " robots";
    if (network_) {
      std::cerr << " on " << scenario_.hosts.size() << " hosts (network namespaces "
                << network_->layout().switch_netns.substr(
                       0, network_->layout().switch_netns.rfind('-'))
                << "-*, subnet " << network_->layout().subnet << ")";
    } else if (!options_.host.empty()) {
      std::cerr << ", host " << options_.host << "'s share";
    }
    std::cerr << ", DDS domain " << plan_.domain_id
              << (plan_.discovery_server ? ", discovery server " + plan_.dds.discovery_server
                                         : std::string(", SIMPLE discovery"))
              << "; logs in " << plan_.logs_dir.string() << "\n";
  }
  const auto started = Clock::now();
  int exit_code = ExitCode::kOk;
  try {
    // In plan order. The launcher's own participant (run events, plant status) joins before the
    // agents, once a discovery server it starts has bound its port; the plant waits for the
    // recorder to be ready.
    const int wave_size = AgentWave();
    std::vector<int> wave;  // the robots of the agents started last
    for (Child& child : children_) {
      if (child.planned->kind == ProcessKind::kAgent ||
          child.planned->kind == ProcessKind::kPlant) {
        if (!participant_) {
          if (plan_.start_discovery_server) std::this_thread::sleep_for(kDiscoveryServerBind);
          StartParticipant();
        }
      }
      const bool agent = child.planned->kind == ProcessKind::kAgent;
      if (wave_size > 0 && agent && !agent_status_) {
        agent_status_ = std::make_unique<dds::Reader<msg::AgentStatus>>(*participant_);
      }
      if (wave_size > 0 && (!agent || static_cast<int>(wave.size()) == wave_size)) {
        if (!wave.empty()) WaitForAssigned(wave);
        wave.clear();
      }
      if (!agent) agent_status_.reset();  // every agent is out: the launcher reads no status
      if (child.planned->kind == ProcessKind::kPlant) WaitForRecorder();
      if (interrupted_.load()) break;
      Start(child);
      if (agent && wave_size > 0) wave.push_back(child.planned->robot_id);
    }
    if (!wave.empty()) WaitForAssigned(wave);
    agent_status_.reset();
    msg::PlantStatus status;
    while (!plant_finished_ && !run_failed_) {
      if (interrupted_.load()) {
        Report("interrupted: stopping every process");
        exit_code = ExitCode::kInterrupted;
        break;
      }
      if (std::chrono::duration<double>(Clock::now() - started).count() > plan_.run_timeout_s) {
        Report("timed out after " + std::to_string(static_cast<int>(plan_.run_timeout_s)) +
               " s of wall time: stopping every process");
        run_failed_ = true;
        break;
      }
      ReapChildren();
      RestartDueChildren();
      if (plant_status_->TryGetLatest(0, status)) {
        if (!tick0_wall_) tick0_wall_ = Clock::now();
        last_stamp_ns_ = status.stamp_ns();
        // A robot host's share ends when the plant (on the base station) says the run did.
        if (!has_plant_ && status.finished()) plant_finished_ = true;
        ShowProgress(status, false);
      }
      InjectFaults(static_cast<double>(last_stamp_ns_) * 1e-9);
      std::this_thread::sleep_for(kPollPeriod);
    }
    if (plant_finished_ && plant_status_->TryGetLatest(0, status)) ShowProgress(status, true);
    if (tty_ && !options_.quiet) std::fprintf(stderr, "\n");
  } catch (const std::exception& e) {
    Report(e.what());
    run_failed_ = true;
  }
  run_events_.reset();  // no more callbacks into diverged_
  plant_status_.reset();
  events_.reset();
  participant_.reset();
  StopAll();
  if (network_) network_->Destroy();
  // Processes killed by faults (and on failures) leave shared-memory segments behind.
  if (!CleanDdsSharedMemory()) {
    Report("warning: 'fastdds shm clean' failed; stale segments may remain in /dev/shm");
  }
  if (exit_code == ExitCode::kInterrupted) return exit_code;
  if (run_failed_ || !plant_finished_) return ExitCode::kRunFailed;
  if (!has_plant_) {
    // A robot host's share: the figures are on the base station.
    if (!options_.quiet) {
      Report(
          "the run is over (the plant on the base station finished); its summary is in the "
          "base station's output directory");
    }
    return unexpected_losses_.empty() ? ExitCode::kOk : ExitCode::kRunFailed;
  }
  const fs::path out_dir(options_.out_dir);
  std::ifstream table(out_dir / "summary.txt");
  if (!options_.quiet && table) std::cout << table.rdbuf();
  if (!options_.quiet) {
    std::cout << "wrote " << (out_dir / "summary.json").string() << " and "
              << (out_dir / "ticks.csv").string() << "\n";
  }
  if (!diverged_.empty()) {
    std::ostringstream robots;
    for (int id : diverged_) robots << " " << id;
    Report("the convoy came apart: the divergence watchdog braked robots" + robots.str() +
           " (their loops could not hold; see the diverged events in summary.json)");
    return ExitCode::kRunFailed;
  }
  if (admission_timed_out_.load()) {
    Report(
        "the supervisor never admitted the convoy (no convoy_admitted event reached the plant "
        "within its wait): the run went unsupervised; see the supervisor's log in " +
        plan_.logs_dir.string());
    return ExitCode::kRunFailed;
  }
  if (!unexpected_losses_.empty()) {
    std::ostringstream lost;
    for (int id : unexpected_losses_) lost << " " << id;
    Report("robots lost that the scenario did not script:" + lost.str());
    return ExitCode::kRunFailed;
  }
  return ExitCode::kOk;
}

}  // namespace convoy::launcher
