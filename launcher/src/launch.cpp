#include "convoy/launcher/launch.hpp"

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <iostream>
#include <memory>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "convoy/dds/edge.hpp"
#include "convoy/dds/stop_signals.hpp"
#include "convoy/domain/dds_address.hpp"
#include "convoy/domain/exit_code.hpp"
#include "convoy/launcher/fault_schedule.hpp"
#include "convoy/launcher/launch_plan.hpp"
#include "convoy/scenario/scenario.hpp"
#include "process_group.hpp"

namespace convoy::launcher {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using domain::ExitCode;

// How long a process may take to exit after SIGTERM before it is SIGKILLed.
constexpr std::chrono::seconds kStopGrace{5};
// A discovery server started by the launch binds its port within this (measured: ~100 ms).
constexpr std::chrono::milliseconds kDiscoveryServerBind{300};
constexpr std::chrono::milliseconds kPollPeriod{20};

fs::path BinaryDir() {
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::current_path() : self.parent_path();
}

class Launch {
 public:
  Launch(const LaunchOptions& options, scenario::Scenario scenario)
      : options_(options), scenario_(std::move(scenario)), faults_(scenario_.faults) {}

  int Run();

 private:
  // One planned process and its place in the process group.
  struct Child {
    const PlannedProcess* planned;
    ProcessGroup::Id id;
    bool killed_by_fault = false;  // a scripted kill: its death is expected
  };

  bool Prepare(std::string* error);
  void Start(Child& child);
  void StartParticipant();
  void Publish(const std::string& kind, int robot_id, const std::string& detail);
  void Report(const std::string& line);
  void ReapChildren();
  void OnExit(Child& child, int wait_status);
  void InjectFaults(double sim_time_s);
  void Inject(const FaultAction& action, Child& agent);
  void ShowProgress(const msg::PlantStatus& status, bool force);
  void WaitForRecorder();
  void StopAll();
  Child* AgentChild(int robot_id);

  LaunchOptions options_;
  scenario::Scenario scenario_;
  LaunchPlan plan_;
  std::optional<dds::DomainClaim> domain_claim_;  // held for the launch's lifetime
  ProcessGroup group_;
  std::vector<Child> children_;  // in plan_.processes order
  FaultSchedule faults_;
  std::set<std::size_t> stops_done_;  // faults whose stop was injected: their continue is due
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Writer<msg::RunEvent>> events_;
  std::unique_ptr<dds::Reader<msg::PlantStatus>> plant_status_;
  std::int64_t last_stamp_ns_ = -1;
  bool tty_ = false;
  const std::atomic<bool>& interrupted_ = dds::StopOnSignals();  // SIGINT or SIGTERM came
  bool plant_finished_ = false;
  bool run_failed_ = false;
  bool recorder_lost_ = false;
  std::set<int> unexpected_losses_;
  Clock::time_point last_progress_{};
};

Launch::Child* Launch::AgentChild(int robot_id) {
  for (Child& c : children_) {
    if (c.planned->kind == ProcessKind::kAgent && c.planned->robot_id == robot_id) return &c;
  }
  return nullptr;
}

bool Launch::Prepare(std::string* error) {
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
  // Domain: as asked, else the scenario's if free, else the first free one.
  if (options_.domain_id) {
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
  try {
    paths.profiles_file = dds::ResolveProfilesFile(options_.profiles_file);
    plan_ = MakeLaunchPlan(scenario_, options_, paths, domain_claim_->domain_id());
  } catch (const std::exception& e) {
    *error = e.what();
    return false;
  }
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
    children_.push_back({&process, group_.Add({process.name, process.Argv(), process.log_file})});
  }
  return true;
}

void Launch::Start(Child& child) {
  std::string error;
  if (!group_.Start(child.id, &error)) {
    throw std::runtime_error("cannot start " + child.planned->name + ": " + error);
  }
}

void Launch::StartParticipant() {
  dds::ParticipantConfig config;
  config.domain_id = plan_.domain_id;
  config.profiles_file = plan_.dds.profiles_file;
  config.participant_profile = plan_.dds.participant_profile;
  config.discovery_server = plan_.dds.discovery_server;
  config.name = "convoy-launch";
  participant_ = std::make_unique<dds::Participant>(config);
  events_ = std::make_unique<dds::Writer<msg::RunEvent>>(*participant_);
  plant_status_ = std::make_unique<dds::Reader<msg::PlantStatus>>(*participant_);
}

void Launch::Publish(const std::string& kind, int robot_id, const std::string& detail) {
  msg::RunEvent event;
  event.stamp_ns(last_stamp_ns_);
  event.kind(kind);
  event.robot_id(static_cast<std::uint32_t>(robot_id));
  event.detail(detail);
  if (events_ && !events_->Write(event)) Report("could not publish event " + kind);
}

void Launch::Report(const std::string& line) {
  if (tty_) std::fprintf(stderr, "\r%78s\r", "");
  std::fprintf(stderr, "convoy launch: %s\n", line.c_str());
}

void Launch::ReapChildren() {
  for (const ProcessGroup::Exit& exit : group_.Reap()) OnExit(children_[exit.id], exit.wait_status);
}

void Launch::OnExit(Child& child, int wait_status) {
  const std::string how = DescribeExit(wait_status);
  const std::string log = child.planned->log_file.string();
  switch (child.planned->kind) {
    case ProcessKind::kPlant:
      if (ExitedCleanly(wait_status)) {
        plant_finished_ = true;
      } else {
        Report("the plant died (" + how + "): the run ends; see " + log);
        run_failed_ = true;
      }
      break;
    case ProcessKind::kSupervisor:
    case ProcessKind::kDiscoveryServer:
      if (!plant_finished_) {
        Report("the " + child.planned->name + " died (" + how + "): the run ends; see " + log);
        run_failed_ = true;
      }
      break;
    case ProcessKind::kRecorder:
      // A lost recorder costs the record, not the run: reported, and the run goes on (the
      // launch's exit code does not change; run.record ends at its last whole entry). Exit 0:
      // it saw the plant finish and wrote its footer.
      if (!ExitedCleanly(wait_status)) {
        Report("the recorder died (" + how + "): the run goes on without a complete " +
               (fs::path(options_.out_dir) / "run.record").string() + "; see " + log);
        Publish(dds::kEventRecorderDied, 0, "recorder " + how);
        recorder_lost_ = true;
      }
      break;
    case ProcessKind::kAgent:
      if (child.killed_by_fault) break;  // scripted: reported when injected
      Report(child.planned->name + " died (" + how + "): robot " +
             std::to_string(child.planned->robot_id) + " is lost from the convoy; see " + log);
      Publish("process_died", child.planned->robot_id, child.planned->name + " " + how);
      unexpected_losses_.insert(child.planned->robot_id);
      break;
  }
}

void Launch::InjectFaults(double sim_time_s) {
  for (const FaultAction& action : faults_.Due(sim_time_s)) {
    if (Child* agent = AgentChild(action.robot_id)) Inject(action, *agent);
  }
}

void Launch::Inject(const FaultAction& action, Child& agent) {
  const ProcessGroup::Id id = agent.id;
  const std::string& name = agent.planned->name;
  std::ostringstream at;
  at << "at t = " << action.fault_at_s << " s";
  switch (action.kind) {
    case FaultAction::Kind::kKill:
      if (!group_.running(id)) return;
      agent.killed_by_fault = true;
      group_.Kill(id);
      Report("fault: killed " + name + " " + at.str());
      Publish("fault_kill", action.robot_id, "scripted kill " + at.str());
      return;
    case FaultAction::Kind::kStop:
      if (!group_.running(id) || group_.paused(id)) return;
      group_.Pause(id);
      stops_done_.insert(action.fault_index);
      Report("fault: stopped " + name + " " + at.str() + " for " +
             std::to_string(action.duration_s) + " s");
      Publish("fault_stop", action.robot_id, "scripted stop " + at.str());
      return;
    case FaultAction::Kind::kContinue:
      if (stops_done_.erase(action.fault_index) == 0) return;  // its stop was not injected
      group_.Resume(id);
      Report("fault: continued " + name);
      Publish("fault_continue", action.robot_id, "scripted continue");
      return;
    case FaultAction::Kind::kRestart: {
      if (group_.running(id)) return;
      agent.killed_by_fault = false;
      std::string error;
      if (group_.Start(id, &error)) {
        Report("fault: restarted " + name + " " + at.str());
        Publish("fault_restart", action.robot_id, "scripted restart " + at.str());
        unexpected_losses_.erase(action.robot_id);
      } else {
        Report("could not restart " + name + ": " + error);
        run_failed_ = true;
      }
      return;
    }
  }
}

void Launch::ShowProgress(const msg::PlantStatus& status, bool force) {
  if (options_.quiet) return;
  const auto now = Clock::now();
  const auto period = tty_ ? std::chrono::milliseconds(200) : std::chrono::milliseconds(5000);
  if (!force && now - last_progress_ < period) return;
  last_progress_ = now;
  std::fprintf(stderr, "%slaunch t = %6.1f / %.1f s  (%.1fx real time, %llu deadline misses)%s",
               tty_ ? "\r" : "", static_cast<double>(status.stamp_ns()) * 1e-9, status.duration_s(),
               status.real_time_factor(), static_cast<unsigned long long>(status.deadline_misses()),
               tty_ ? "" : "\n");
}

// The plant starts once the recorder has matched every agent's torque writer (best-effort
// samples sent before a match never reach it). A missed SPDP/EDP exchange at startup took the
// recorder ~6 s to match an agent (5001 gaps in 6000 ticks) without this wait. Bounded: a
// recorder that is not ready in time (or died) is reported and the run goes on.
void Launch::WaitForRecorder() {
  if (!plan_.record) return;
  std::error_code ec;
  const auto deadline =
      Clock::now() + std::chrono::duration<double>(plan_.recorder_ready_timeout_s);
  while (!fs::exists(plan_.recorder_ready_file, ec)) {
    ReapChildren();
    if (recorder_lost_ || interrupted_.load()) return;
    if (Clock::now() > deadline) {
      Report("the recorder did not match every agent in time: starting the plant anyway (" +
             (fs::path(options_.out_dir) / "run.record").string() + " may have gaps at the start)");
      return;
    }
    std::this_thread::sleep_for(kPollPeriod);
  }
}

void Launch::StopAll() {
  // Plant, agents and supervisor first; then the recorder (SIGTERM: it writes its footer once
  // everything it records has stopped); the discovery server last.
  const std::initializer_list<std::initializer_list<ProcessKind>> stages{
      {ProcessKind::kPlant, ProcessKind::kAgent, ProcessKind::kSupervisor},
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
               child.planned->log_file.string());
      }
    }
  }
}

int Launch::Run() {
  tty_ = isatty(STDERR_FILENO) != 0;
  std::string error;
  if (!Prepare(&error)) {
    std::cerr << "convoy launch: " << error << "\n";
    return ExitCode::kBadInput;
  }
  if (!options_.quiet) {
    std::cerr << "convoy launch: " << scenario_.name << ", " << scenario_.robots.size()
              << " robots, DDS domain " << plan_.domain_id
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
    for (Child& child : children_) {
      if (child.planned->kind == ProcessKind::kAgent ||
          child.planned->kind == ProcessKind::kPlant) {
        if (!participant_) {
          if (plan_.start_discovery_server) std::this_thread::sleep_for(kDiscoveryServerBind);
          StartParticipant();
        }
      }
      if (child.planned->kind == ProcessKind::kPlant) WaitForRecorder();
      Start(child);
    }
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
      if (plant_status_->TryGetLatest(0, status)) {
        last_stamp_ns_ = status.stamp_ns();
        InjectFaults(static_cast<double>(status.stamp_ns()) * 1e-9);
        ShowProgress(status, false);
      }
      std::this_thread::sleep_for(kPollPeriod);
    }
    if (plant_finished_ && plant_status_->TryGetLatest(0, status)) ShowProgress(status, true);
    if (tty_ && !options_.quiet) std::fprintf(stderr, "\n");
  } catch (const std::exception& e) {
    Report(e.what());
    run_failed_ = true;
  }
  plant_status_.reset();
  events_.reset();
  participant_.reset();
  StopAll();
  // Processes killed by faults (and on failures) leave shared-memory segments behind.
  if (!CleanDdsSharedMemory()) {
    Report("warning: 'fastdds shm clean' failed; stale segments may remain in /dev/shm");
  }
  if (exit_code == ExitCode::kInterrupted) return exit_code;
  if (run_failed_ || !plant_finished_) return ExitCode::kRunFailed;
  const fs::path out_dir(options_.out_dir);
  std::ifstream table(out_dir / "summary.txt");
  if (!options_.quiet && table) std::cout << table.rdbuf();
  if (!options_.quiet) {
    std::cout << "wrote " << (out_dir / "summary.json").string() << " and "
              << (out_dir / "ticks.csv").string() << "\n";
  }
  if (!unexpected_losses_.empty()) {
    std::ostringstream lost;
    for (int id : unexpected_losses_) lost << " " << id;
    Report("robots lost that the scenario did not script:" + lost.str());
    return ExitCode::kRunFailed;
  }
  return ExitCode::kOk;
}

}  // namespace

void LaunchOptions::Validate() const {
  if (mode && *mode != "lockstep" && *mode != "realtime") {
    throw std::invalid_argument("--mode: expected lockstep or realtime, got " + *mode);
  }
  if (discovery != "auto" && discovery != "simple" && discovery != "server") {
    throw std::invalid_argument("--discovery: expected auto, simple or server, got " + discovery);
  }
  if (domain_id && (*domain_id < 0 || *domain_id > domain::kMaxDdsDomainId)) {
    throw std::invalid_argument("--domain: expected 0.." + std::to_string(domain::kMaxDdsDomainId) +
                                ", got " + std::to_string(*domain_id));
  }
}

int RunLaunch(const LaunchOptions& options) {
  scenario::Scenario scenario;
  try {
    scenario = scenario::LoadScenario(options.scenario_path);
    options.Validate();
  } catch (const std::exception& error) {
    std::cerr << "convoy launch: " << error.what() << "\n";
    return ExitCode::kBadInput;
  }
  Launch launch(options, std::move(scenario));
  return launch.Run();
}

}  // namespace convoy::launcher
