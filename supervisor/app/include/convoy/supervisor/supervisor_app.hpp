#pragma once
// The supervisor process (convoy-supervisor) as an application object: it turns a scenario into
// formation assignments, watches the agents' status liveliness and deadlines, re-chains the
// convoy when a robot drops out or comes back, and executes runtime commands (convoy ctl).
//
// DDS edge: Writer<msg::Assignment> (reliable, transient-local, keep-last 1 per robot),
// Writer<msg::RunEvent> (convoy/event), Reader<msg::AgentStatus> (MANUAL_BY_TOPIC liveliness,
// deadline per robot), Reader<msg::Command>, Reader<msg::PlantStatus> (sim time for the event
// stamps), Reader<msg::Assignment> (other supervisors' assignments), Reader<msg::RunEvent>
// (other supervisors' takeovers). The DDS callbacks only queue inputs; Run()'s loop hands them
// to a HealthMonitor and publishes what it says, so all bookkeeping happens on one thread.
//
// Roles (the assignment topic has EXCLUSIVE ownership: readers take each robot's assignment
// from the strongest alive writer; the writer's MANUAL_BY_TOPIC liveliness is asserted every
// loop, so a dead supervisor's writer loses it within kAssignmentLivelinessLeaseMs):
//   - recovering (a primary, at start, up to recovery_window_s): collects the assignments on
//     the bus and the agents' statuses (role, leader, epoch in force). Nothing known: the
//     scenario's formation at epoch 1. Another supervisor's assignment writer alive: standby.
//     Else it continues from the formation found, at the highest epoch seen + 1.
//   - standby (--standby, strength kStandbyAssignmentStrength): follows the active one's
//     assignments and publishes nothing; when that writer loses liveliness (or none appeared
//     within the startup grace) it takes over: a supervisor_takeover event and every robot's
//     assignment at an epoch above any it saw, re-published once more a lease later.
//   - active: health, re-chaining, commands. Seeing another supervisor's takeover (or
//     assignment) with a newer epoch than its own, it steps down to standby. A robot whose
//     statuses keep saying it waits for an assignment, or holds an older epoch than the one
//     last written for it (an undelivered write), gets that same sample written again
//     (AssignmentResender: after resend_grace_s, at most once per resend_interval_s, with an
//     assignment_resent event).
//
// Secured, a supervisor that has not heard the plant while its DDS Security handshake with
// convoy-plant has been pending for kStuckHandshakeS (a Fast DDS 2.9.1 fault,
// dds::HandshakeStuck) rejoins the domain with a fresh participant, make before break: the
// fresh writers get every assignment last written and every event written so far (their
// transient-local history is the replaced writers'), assignments go out through both until the
// fresh readers and writers have matched as many peers as the replaced ones, then the replaced
// participant goes. Neither participant's samples count as another supervisor's. At most
// kMaxRejoins times a run.
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <ostream>
#include <string>
#include <variant>
#include <vector>

#include "convoy/dds/edge.hpp"
#include "convoy/msg/convoy.h"
#include "convoy/scenario/scenario.hpp"
#include "convoy/supervisor/assignment_resender.hpp"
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
  std::string keystore;          // DDS Security keystore (`convoy security init`); empty: plain DDS
  bool host_local_user_data = false;  // --host-local (dds::ParticipantConfig)
  double startup_grace_s = 10.0;
  // Start as the standby supervisor (see Roles above); else a primary.
  bool standby = false;
  // A primary first listens this long (less once every robot's status arrived) for the
  // formation on the bus; 0: publish the scenario's formation at once.
  double recovery_window_s = 1.0;
  // After a recovery or a takeover, a robot of the formation silent this long is lost.
  double recovered_grace_s = 1.0;
  // A loop wake this much later than the previous one is a stall of the supervisor.
  double stall_threshold_s = 1.0;
  // A lost robot rejoins the formation once alive this long without being lost again; 0: at its
  // first sign of life. `convoy launch` sets one status liveliness lease above 16 robots, where
  // a host is loaded enough for liveliness to flap (a 100-robot launch on 2 cores re-chained
  // 32651 times in 240 s without it, 394 times with it).
  double rejoin_hold_s = 0.0;
  // Startup admission (HealthMonitor): the convoy is admitted (robots judged by liveliness) once
  // every robot is alive and, with this, the plant's status says its tick 0 was stepped (every
  // agent answered it). `convoy launch` sets it: it always runs a plant.
  bool admit_after_run_start = false;
  // Period of the loop when no input arrives (startup grace, stop requests).
  double idle_period_s = 0.05;
  // A robot whose statuses lag the assignment last written for it this long gets it again, at
  // most once per resend_interval_s (see AssignmentResender). Agents send a status at least
  // every 100 ms, so 0.5 s is several statuses that all missed the write.
  double resend_grace_s = 0.5;
  double resend_interval_s = 0.5;
  // Tests (in process): rejoin the domain once, this long after start, as after a stuck secured
  // handshake; 0: never.
  double test_rejoin_after_s = 0.0;
};

// The supervisor's DDS entities, one participant's worth (src/supervisor_edge.hpp).
struct SupervisorEdge;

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
  enum class Mode { kRecovering, kStandby, kActive };
  Mode mode() const { return mode_.load(); }
  // Fresh participants joined after a stuck secured handshake (or the test hook); any thread.
  int rejoins() const { return rejoins_.load(); }

 private:
  using Handle_t = eprosima::fastdds::dds::InstanceHandle_t;
  struct StatusSeen {
    dds::RobotId robot_id;
    domain::Role role;
    int leader_id;
    std::uint32_t epoch;
    std::optional<domain::AgentMode> mode;  // empty: a mode (or role) this build does not know
  };
  struct AssignmentSeen {
    dds::RobotId robot_id;
    domain::Assignment assignment;
    Handle_t writer;
  };
  struct AssignmentWriterLiveliness {
    Handle_t writer;
    bool alive;
  };
  struct TakeoverSeen {
    std::uint32_t epoch;
    std::string detail;
  };
  struct LivelinessInput {
    bool alive;
    std::vector<dds::RobotId> robot_ids;
  };
  struct DeadlineInput {
    dds::RobotId robot_id;
  };
  using Input = std::variant<StatusSeen, LivelinessInput, DeadlineInput, msg::Command,
                             AssignmentSeen, AssignmentWriterLiveliness, TakeoverSeen>;

  void Push(Input input) noexcept;
  void Handle(const Input& input, double now_s);
  void HandleCommand(const msg::Command& command);
  void Know(const KnownAssignment& known);
  // The loop's role-specific step after the inputs (supervisor_roles.cpp).
  void Step(double now_s);
  // Tells the monitor (and the log) when the plant's latest status starts or stops saying
  // finished (HealthMonitor::OnRunFinished / OnRunResumed).
  void FollowRunEnd(double now_s);
  void FinishRecovery(double now_s);
  // Continues from `known_` at an epoch above all seen, publishes every robot's assignment.
  void TakeOver(double now_s, const std::string& why, bool takeover_event);
  void StepDown(double now_s, const std::string& why);
  void Apply(const HealthOutcome& outcome);
  void PublishAssignment(int robot_id);
  // Writes through the current participant's assignment writer (and a retiring one's); false
  // if the current one refused.
  bool WriteAssignment(const msg::Assignment& sample);
  // Writes the robots' last written samples again (AssignmentResender::Due).
  void ResendLagging(double now_s);
  void PublishEvent(const SupervisorEvent& event);
  void LogLine(const std::string& line);
  double NowS() const;
  // A participant with every writer and reader of the supervisor (the constructor's, and a
  // rejoin's); its writers' handles are added to own_writers_ before any reader exists.
  std::unique_ptr<SupervisorEdge> JoinDomain();
  bool IsOwnWriter(const Handle_t& writer) const;
  // Why the supervisor should rejoin now (empty: it should not).
  std::string RejoinCause(double now_s);
  void Rejoin(double now_s, const std::string& why);
  // Lets the replaced participant go once the fresh one has taken over.
  void RetireWhenTakenOver(double now_s);

  SupervisorOptions options_;
  std::ostream& log_;
  HealthMonitor monitor_;
  AssignmentResender resender_;
  std::map<int, msg::Assignment> last_written_;  // per robot: the sample last written
  std::atomic<std::uint32_t> epoch_ = 0;
  std::atomic<std::int64_t> sim_time_ns_ = -1;
  std::atomic<bool> plant_started_ = false;  // a plant status of tick >= 1 arrived
  // The plant's latest status says finished; FollowRunEnd hands its changes to the monitor.
  std::atomic<bool> plant_finished_ = false;
  bool run_start_told_ = false;  // monitor_.OnRunStarted called
  bool admission_logged_ = false;
  std::atomic<bool> stop_ = false;
  std::deque<std::uint64_t> recent_requests_;  // command request ids already executed
  std::atomic<Mode> mode_ = Mode::kRecovering;
  double mode_since_s_ = 0.0;
  std::map<int, KnownAssignment> known_;     // the formation on the bus, per robot
  std::map<int, double> last_status_s_;      // per robot: when its last status arrived
  std::optional<Handle_t> followed_writer_;  // the active supervisor's assignment writer
  bool followed_writer_lost_ = false;
  // After a takeover the same assignments again every kTakeoverRepublishPeriodS until a lease
  // (and one period) has passed: a reader whose own lease of the old owner runs out after our
  // samples arrived dropped them (exclusive ownership) and takes the next repeat.
  std::optional<double> republish_at_s_;
  double republish_until_s_ = 0.0;
  // When the assignment writer's liveliness was last asserted (kAssignmentAssertPeriodS).
  double last_assert_s_ = -1e9;

  std::mutex queue_mutex_;
  std::condition_variable queue_cv_;
  std::deque<Input> queue_;  // bounded (kMaxQueuedInputs, supervisor_app.cpp)
  std::atomic<std::uint64_t> dropped_inputs_ = 0;
  // The command_rejected events' rate limit (PublishEvent).
  double rejection_window_start_s_ = -1e9;
  int rejections_in_window_ = 0;
  std::uint64_t rejections_without_event_ = 0;

  // The robots of the scenario: the readers accept their samples only.
  std::vector<dds::RobotId> robot_ids_;
  // Every event written (up to the event writer's history depth): a fresh participant's event
  // writer writes them again, so that late joiners find them there.
  std::deque<msg::RunEvent> events_written_;
  // Handles of every writer of ours, current and replaced (DDS threads read it).
  mutable std::mutex own_writers_mutex_;
  std::vector<Handle_t> own_writers_;
  std::atomic<int> rejoins_ = 0;
  double rejoined_at_s_ = 0.0;
  std::optional<double> taken_over_at_s_;
  double next_peer_check_s_ = 0.0;
  bool test_rejoin_done_ = false;

  // DDS last: the readers (whose callbacks use the queue) go first on destruction. retiring_:
  // the participant a rejoin replaced, until the fresh one (edge_) has taken over.
  std::unique_ptr<SupervisorEdge> edge_;
  std::unique_ptr<SupervisorEdge> retiring_;
};

}  // namespace convoy::supervisor
