#pragma once
// The run of one `convoy launch` (launch.cpp's RunLaunch makes one): its plan started through
// the process group in plan order, then the loop that shows progress, injects the scripted
// faults and reports the children that die, then every child stopped in order. Split over
// launch_run.cpp (start, loop, stop) and launch_events.cpp (what the run does when a child
// ends or a fault is due, and what it tells the user and the DDS event stream).
#include <atomic>
#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "convoy/dds/edge.hpp"
#include "convoy/dds/stop_signals.hpp"
#include "convoy/domain/enums.hpp"
#include "convoy/launcher/fault_schedule.hpp"
#include "convoy/launcher/launch.hpp"
#include "convoy/launcher/launch_plan.hpp"
#include "convoy/launcher/netns.hpp"
#include "convoy/scenario/scenario.hpp"
#include "process_group.hpp"

namespace convoy::launcher {

class LaunchRun {
 public:
  LaunchRun(const LaunchOptions& options, scenario::Scenario scenario)
      : options_(options), scenario_(std::move(scenario)), faults_(scenario_.faults) {}

  int Run();

 private:
  // One planned process and its place in the process group.
  struct Child {
    const PlannedProcess* planned = nullptr;
    ProcessGroup::Id id{};
    bool killed_by_fault = false;  // a scripted kill: its death is expected
    // Drivers only: restarted after kDriverRestartDelay, at most kMaxDriverRestarts times, as
    // their service manager does on a robot (Restart=on-failure).
    int restarts = 0;
    std::optional<std::chrono::steady_clock::time_point> restart_at;
  };
  static constexpr int kMaxDriverRestarts = 3;
  static constexpr std::chrono::milliseconds kDriverRestartDelay{500};
  // A dead discovery server is started again as often (it holds nothing its clients do not
  // announce again: they keep pinging its address). Fast DDS 2.9.1's fast-discovery-server
  // once aborted 2 s into a netns launch on an assertion of its statistics module
  // (OutputTrafficManager.hpp:87, `it != collection_.end()`), which ended the run.
  static constexpr int kMaxDiscoveryServerRestarts = 3;

  bool Prepare(std::string* error);
  bool PrepareHosts(std::uint32_t domain_id, HostNetwork& network, std::string* error);
  bool WriteInitialPeersProfiles(std::string* error);
  void Start(Child& child);
  void StartParticipant();
  void Publish(domain::EventKind kind, int robot_id, const std::string& detail);
  void Report(const std::string& line);
  void ReapChildren();
  void RestartDueChildren();
  void OnExit(Child& child, int wait_status);
  void InjectFaults(double sim_time_s);
  void Inject(const FaultAction& action, Child& agent);
  void InjectSupervisorFault(const FaultAction& action);
  void InjectNetworkFault(const FaultAction& action);
  void SetHostState(const std::vector<std::string>& hosts, const std::string& state);
  std::string HostStates() const;  // the hosts not "up", for the progress line
  void ShowProgress(const msg::PlantStatus& status, bool force);
  void WaitForRecorder();
  // The agents' wave size (LaunchOptions::agent_wave); 0: all at once.
  int AgentWave() const;
  // Waits until every robot of `robot_ids` has its assignment (its agent's status says an
  // epoch), at most kAgentWaveTimeoutS (then says which have not and goes on).
  void WaitForAssigned(const std::vector<int>& robot_ids);
  void StopAll();
  Child* AgentChild(int robot_id);

  LaunchOptions options_;
  scenario::Scenario scenario_;
  LaunchPlan plan_;
  std::optional<dds::DomainClaim> domain_claim_;  // held for the launch's lifetime
  ProcessGroup group_;
  std::vector<Child> children_;  // in plan_.processes order
  FaultSchedule faults_;
  std::set<std::size_t> stops_done_;       // faults whose stop was injected: their continue is due
  std::unique_ptr<NetnsNetwork> network_;  // --hosts netns
  std::map<std::string, std::string> host_state_;  // --hosts netns: "up", "cut off", ...
  // When the first plant status came (tick 0 is out): the network faults' clock.
  std::optional<std::chrono::steady_clock::time_point> tick0_wall_;
  bool has_plant_ = true;  // --host NAME of a robot host: the plant runs elsewhere
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Writer<msg::RunEvent>> events_;
  std::unique_ptr<dds::Reader<msg::PlantStatus>> plant_status_;
  // While the agents start in waves (AgentWave() > 0): their statuses, every robot's.
  std::unique_ptr<dds::Reader<msg::AgentStatus>> agent_status_;
  // Run events from every process: an agent's "diverged" fails the run (its convoy came apart).
  std::unique_ptr<dds::Reader<msg::RunEvent>> run_events_;
  std::mutex diverged_mutex_;
  std::set<int> diverged_;  // robots whose agents reported a divergence
  // The plant ran on without the supervisor's convoy_admitted event (kAdmissionTimeout): the
  // supervisor's losses and re-chainings reached no one, so the run fails.
  std::atomic<bool> admission_timed_out_{false};
  std::int64_t last_stamp_ns_ = -1;
  bool tty_ = false;
  const std::atomic<bool>& interrupted_ = dds::StopOnSignals();  // SIGINT or SIGTERM came
  bool plant_finished_ = false;
  bool run_failed_ = false;
  bool recorder_lost_ = false;
  std::set<int> unexpected_losses_;
  std::chrono::steady_clock::time_point last_progress_{};
};

}  // namespace convoy::launcher
