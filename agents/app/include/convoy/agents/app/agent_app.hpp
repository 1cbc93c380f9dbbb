#pragma once
// The agent process `convoy-agent` as an application object: one robot's AgentLoop behind a
// thin DDS edge (docs/architecture.md, "Processes and topics").
//
//   Assignment (reliable, transient-local, filtered to this robot) -> AgentLoop::Assign
//   Pose (own + leader, robot-id content filter, re-set after every re-chain) -> AgentLoop
//   AgentLoop -> WheelTorques (one answer per tick, with the step's telemetry)
//   AgentStatus (MANUAL_BY_TOPIC liveliness): at most every 50 ms while stepping, every 100 ms
//   otherwise; liveliness asserted from Run()'s thread at least every 100 ms.
//
// Threads: the control step runs in the pose reader's callback, where the sample arrives, and
// writes its answer from there (one thread woken per pose: in a lockstep convoy, a hand-over to
// another thread was a second wake-up and context switch per robot-tick). Run()'s thread does
// everything else: assignments, timers (a follower's wait for its leader's pose, stale poses),
// status, liveliness, logs and run events. Both take step_mutex_; the other callbacks only copy
// their sample under mutex_ and signal a condition variable.
#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include "convoy/agents/app/agent_loop.hpp"
#include "convoy/scenario/robot_file.hpp"

namespace convoy::agents {

struct AgentAppConfig {
  // This robot's parameters, gains, step and DDS settings: either its robot config file, or a
  // scenario and a robot of it (scenario::RobotFileFor, as in a launch).
  std::string robot_file;        // --robot
  int robot_id = 0;              // --robot-id: a robot of the scenario (with --robot: 0 or its id)
  std::string scenario_file;     // --scenario
  std::optional<int> domain_id;  // empty: the scenario's dds.domain_id
  std::string profiles_file;     // empty: convoy::dds::ResolveProfilesFile()
  // Empty: the scenario's dds.profile if it sets one, else "convoy_default".
  std::string participant_profile;
  std::string discovery_server;  // "host:port": a discovery-server client; empty: the profile's
  std::string keystore;          // DDS Security keystore (`convoy security init`); empty: plain DDS
  bool host_local_user_data = false;  // --host-local (dds::ParticipantConfig)
  int stale_ms = 500;                 // watchdog: own/leader pose older than this -> safe stop
  int leader_wait_ms = 50;            // a follower waits this long for its leader's pose of a tick
  // The participant whose poses this agent takes. Secured, an agent assigned but without a pose
  // whose handshake with it is stuck (dds::HandshakeStuck) rejoins with a fresh participant;
  // so does one without an assignment whose handshake with convoy-supervisor is stuck.
  // Empty: the robot file's pose_source (scenario::kPlantPoseSource in a launch).
  std::string pose_source;
  // Tests only (--test-rejoin-after-s, hidden): rejoin once this long after the first
  // assignment whatever the handshakes; 0: never.
  double test_rejoin_after_s = 0.0;

  // Throws std::invalid_argument ("--stale-ms: expected > 0, got -3").
  void Validate() const;
};

class AgentApp {
 public:
  // Validates the config, loads the robot file (or the scenario) and builds this robot's
  // controllers. Throws scenario::ScenarioError ("file:line:col: field: expected X, got Y") for a
  // bad file and std::invalid_argument for a bad config or a robot id that is not in the
  // scenario.
  explicit AgentApp(AgentAppConfig config);
  ~AgentApp();

  AgentApp(const AgentApp&) = delete;
  AgentApp& operator=(const AgentApp&) = delete;

  // Creates the DDS entities and runs the control loop until Stop() or the watched stop flag.
  // Returns the process exit code: 0 after a stop, 1 if DDS setup failed (logged).
  int Run();
  // Any thread (not from a signal handler: use WatchStopFlag).
  void Stop();
  // Run() polls *flag at least every 50 ms; a signal handler may set it (lock-free atomic).
  void WatchStopFlag(const std::atomic<bool>* flag) { external_stop_ = flag; }

  const AgentAppConfig& config() const { return config_; }
  int domain_id() const { return domain_id_; }
  const std::string& participant_profile() const { return participant_profile_; }

 private:
  class Edge;  // the DDS entities (agent_app.cpp)

  bool StopRequested() const;
  // Poses from DDS (a reader's callback, on a Fast DDS thread: one Pose, or a plant's
  // PoseFrame of every robot's): the control step runs here, where the sample arrives, and its
  // answer goes out at once (one thread woken per frame, not two). `count` poses:
  // robot_id_of(i) says whose the i-th is, sample_of(i) builds its PoseSample. Only the poses of
  // this robot and its leader are built and handed to the loop, the others are skipped (which
  // robot leads is the loop's to say, under step_mutex_, so the choice is made under it too).
  // Takes step_mutex_; wakes Run()'s thread only when it has news for it. agent_app.cpp.
  template <class RobotIdOf, class SampleOf>
  void OnPoses(std::size_t count, const RobotIdOf& robot_id_of, const SampleOf& sample_of);
  // With step_mutex_ held: writes the loop's answer (if any) and, at most every 50 ms, a status.
  void PublishAnswer(const LoopOutput& out);
  void PublishStatus(std::int64_t now_ns);
  // With step_mutex_ held: the loop's drive fault from the driver's latest status (robots with
  // a driver block).
  void UpdateDriveFault(std::int64_t now_ns);

  AgentAppConfig config_;
  scenario::RobotFile robot_;
  // The robots of the scenario this agent is one of (a robot file: 1, it names no others):
  // its rejoin waits grow with it (agent_app.cpp, kRejoinWaitRobots).
  int convoy_robots_ = 1;
  int domain_id_ = 0;
  std::string participant_profile_;

  // The control loop and what its answers go out through, shared by the pose callbacks and
  // Run()'s thread. Lock order: step_mutex_ before mutex_. Never destroy an Edge while holding
  // step_mutex_ (its readers' destructor waits for callbacks that may be waiting for it).
  std::mutex step_mutex_;
  std::unique_ptr<AgentLoop> loop_;
  std::unique_ptr<Edge> edge_;           // while Run() runs; null: poses are dropped
  std::atomic<bool> pose_seen_ = false;  // written by the pose callbacks, read by Run()
  // Pose frames refused whole: more poses than the IDL's MAX_FRAME_POSES (not the plant's).
  std::atomic<std::uint64_t> oversized_frames_ = 0;
  std::int64_t last_status_ns_ = 0;
  std::int64_t last_loop_time_ns_ = 0;  // of the last answer; repeated by the periodic status
  std::uint64_t torque_write_failures_ = 0, status_write_failures_ = 0;
  domain::AgentMode logged_mode_ = domain::AgentMode::kWaitingAssignment;  // as Run() logged it
  bool diverged_reported_ = false;  // the current divergence's event was published
  std::int64_t loop_wake_ns_ = 0;   // when Run()'s thread wakes next at the latest

  // What the DDS callbacks tell Run()'s thread.
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  bool loop_news_ = false;  // a pose step changed the mode, or needs an earlier timer
  bool stop_ = false;
  std::atomic<bool> assignment_arrived_ = false;
  // The robot's convoy-driver (robots with a driver block): its latest status.
  bool drive_ok_ = false;            // device open and board answering
  std::int64_t drive_heard_ns_ = 0;  // when (0: never)
  std::string drive_problem_;
  // Starting (UpdateDriveFault, PublishAnswer): until the driver reports the board's device
  // open the loop steps but its answers are held; then, until the board first answers (it
  // answers the commands the plant's steps carry), or kBoardFirstAnswerNs has passed, a board
  // that does not answer yet is no fault.
  std::atomic<bool> drive_opened_once_ = false;
  std::int64_t drive_opened_ns_ = 0;  // the first status with the device open
  bool drive_answered_once_ = false;
  bool drive_wait_logged_ = false;  // under step_mutex_
  const std::atomic<bool>* external_stop_ = nullptr;
};

}  // namespace convoy::agents
