#pragma once
// The supervisor process (convoy-supervisor) as an application object: it turns a scenario into
// formation assignments, watches the agents' status liveliness and deadlines, re-chains the
// convoy when a robot drops out or comes back, and executes runtime commands (convoy ctl).
//
// DDS edge: Writer<msg::Assignment> (reliable, transient-local, keep-last 1 per robot),
// Writer<msg::RunEvent> (convoy/event), Reader<msg::AgentStatus> (MANUAL_BY_TOPIC liveliness,
// deadline per robot), Reader<msg::Command>, Reader<msg::PlantStatus> (sim time for the event
// stamps). The DDS callbacks only queue inputs; Run()'s loop hands them to a HealthMonitor and
// publishes what it says, so all bookkeeping happens on one thread.
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <ostream>
#include <string>
#include <variant>
#include <vector>

#include "convoy/dds/edge.hpp"
#include "convoy/msg/convoy.h"
#include "convoy/scenario/scenario.hpp"
#include "convoy/supervisor/formation_plan.hpp"
#include "convoy/supervisor/health_monitor.hpp"

namespace convoy::supervisor {

// The configured formation of a scenario: robots in TopologicalOrder with their leaders and
// follower references, and the leader's trajectory.
FormationPlan PlanFromScenario(const scenario::Scenario& scenario);

struct SupervisorOptions {
  std::uint32_t domain_id = 0;
  std::string profiles_file;  // empty: dds::ResolveProfilesFile()
  std::string participant_profile = dds::kDefaultParticipantProfile;
  std::string participant_name = "convoy-supervisor";
  std::string discovery_server;  // "host:port": a discovery-server client; empty: the profile's
  double startup_grace_s = 10.0;
  // A lost robot rejoins the formation once alive this long without being lost again; 0: at its
  // first sign of life. `convoy launch` sets one status liveliness lease above 16 robots, where
  // a host is loaded enough for liveliness to flap (a 100-robot launch on 2 cores re-chained
  // 32651 times in 240 s without it, 394 times with it).
  double rejoin_hold_s = 0.0;
  // Period of the loop when no input arrives (startup grace, stop requests).
  double idle_period_s = 0.05;
};

class SupervisorApp {
 public:
  // Creates the DDS entities; throws std::runtime_error (with context) if that fails.
  // `log` receives one line per change, stamped with the sim time.
  SupervisorApp(const scenario::Scenario& scenario, SupervisorOptions options, std::ostream& log);
  ~SupervisorApp();

  SupervisorApp(const SupervisorApp&) = delete;
  SupervisorApp& operator=(const SupervisorApp&) = delete;

  // Publishes every robot's assignment, then serves until Stop() is called or `*external_stop`
  // becomes true (e.g. set by a signal handler). Returns the process exit code (0).
  int Run(const std::atomic<bool>* external_stop = nullptr);
  // Thread-safe; not async-signal-safe (use Run's external_stop from a signal handler).
  void Stop();

  // The plan's epoch as last published (any thread).
  std::uint32_t epoch() const { return epoch_.load(); }

 private:
  struct StatusSeen {
    dds::RobotId robot_id;
  };
  struct LivelinessInput {
    bool alive;
    std::vector<dds::RobotId> robot_ids;
  };
  struct DeadlineInput {
    dds::RobotId robot_id;
  };
  using Input = std::variant<StatusSeen, LivelinessInput, DeadlineInput, msg::Command>;

  void Push(Input input) noexcept;
  void Handle(const Input& input, double now_s);
  void Apply(const HealthOutcome& outcome);
  void PublishAssignment(int robot_id);
  void PublishEvent(const SupervisorEvent& event);
  void LogLine(const std::string& line);
  double NowS() const;

  SupervisorOptions options_;
  std::ostream& log_;
  HealthMonitor monitor_;
  std::atomic<std::uint32_t> epoch_ = 0;
  std::atomic<std::int64_t> sim_time_ns_ = -1;
  std::atomic<bool> stop_ = false;
  std::deque<std::uint64_t> recent_requests_;  // command request ids already executed

  std::mutex queue_mutex_;
  std::condition_variable queue_cv_;
  std::deque<Input> queue_;

  // DDS last: the readers (whose callbacks use the queue) go first on destruction.
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Writer<msg::Assignment>> assignment_writer_;
  std::unique_ptr<dds::Writer<msg::RunEvent>> event_writer_;
  std::unique_ptr<dds::Reader<msg::PlantStatus>> plant_status_reader_;
  std::unique_ptr<dds::Reader<msg::Command>> command_reader_;
  std::unique_ptr<dds::Reader<msg::AgentStatus>> status_reader_;
};

}  // namespace convoy::supervisor
