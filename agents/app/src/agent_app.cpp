#include "convoy/agents/app/agent_app.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <exception>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "convoy/convert/wire.hpp"
#include "convoy/dds/edge.hpp"
#include "convoy/dds/realtime_scheduling.hpp"
#include "convoy/dds/service_notify.hpp"
#include "convoy/domain/dds_address.hpp"
#include "convoy/msg/convoy.h"

namespace convoy::agents {
namespace {

using Clock = std::chrono::steady_clock;

constexpr std::int64_t kMsNs = 1'000'000;
constexpr std::int64_t kStatusPeriodNs = 100 * kMsNs;  // status while no step runs
// Status after answers, at most this often: a reliable sample (and its acknowledgements) per
// tick would cost as much as the control loop itself in a fast lockstep run; liveliness is
// asserted separately and the plant gets each step's telemetry with the torques. (At 20 ms,
// 32 agents woke the supervisor 1600 times a second.)
constexpr std::int64_t kAnswerStatusPeriodNs = 50 * kMsNs;
constexpr std::int64_t kLivelinessPeriodNs = 80 * kMsNs;  // < 100 ms, lease 500 ms
constexpr std::int64_t kMaxWaitNs = 50 * kMsNs;           // stop flag poll
// A robot with a motor driver: no driver status this long (it sends one every 100 ms) and the
// board counts as gone.
constexpr std::int64_t kDriverSilenceNs = 500 * kMsNs;
// Starting: the board's first answer, due this long after the driver opened its device.
constexpr std::int64_t kBoardFirstAnswerNs = 1000 * kMsNs;
// Assigned this long without one pose: the log says what discovery found (once).
constexpr std::int64_t kPoseSilenceReportNs = 5000 * kMsNs;
// Rejoining (secured, see AgentAppConfig::pose_source): a handshake with the pose source
// pending this long is stuck; checked this often; at most this many rejoins per run. The new
// participant takes over once its status writer reaches as many readers as the old one's (or
// after kRejoinMatchTimeoutNs), and the old one stays kRejoinOverlapNs longer so that the
// supervisor's latest status of this robot comes from the new writer before the old one goes
// (no robot_lost).
constexpr double kStuckHandshakeS = 3.0;
constexpr std::int64_t kRejoinCheckPeriodNs = 500 * kMsNs;
constexpr int kMaxRejoins = 3;
constexpr std::int64_t kRejoinMatchTimeoutNs = 10'000 * kMsNs;
constexpr std::int64_t kRejoinOverlapNs = 300 * kMsNs;
// The supervisor's transient-local assignment comes within milliseconds of discovering it, and
// the pose source's poses within a tick of the assignment. An agent restarted mid-run after a
// SIGKILL (convoy-10-loss, robot 5, one run in three to five on a loaded host) has been seen to
// get neither the assignment nor any of the supervisor's re-sends (AssignmentResender) for the
// rest of the run, its reader matched and the supervisor hearing its status, while the lockstep
// plant waited its 100 ms deadline on every tick: Fast DDS's shared-memory transport
// (eProsima/Fast-DDS#5053, #2811) can leave a restarted process's port, reused from the killed
// one, unread by the writers that had it open. A fresh participant takes other ports. So no
// assignment this long after this agent's reader matched the supervisor's writer (secured:
// longer, as a handshake takes about a second), or no pose this long after the assignment with
// the pose source's writer matched, starts a rejoin. Short: in lockstep the convoy runs on at
// several times real time meanwhile (a 3 s wait cost robot 5 34 s of sim time out of its place,
// and the chain behind it came apart when it was re-inserted). Counted from the match, not
// from the participant's discovery: with 100 agents starting on 2 cores, endpoint discovery
// lags participant discovery by tens of seconds, and counting from the discovery rejoined
// nearly every agent three times (288 fresh participants, each one more for the discovery
// server to relay), so the convoy never started. A writer discovered this long but never
// matched is rejoined too (the fault might keep the match from being made).
constexpr double kNoAssignmentRejoinS = 1.0;
constexpr double kNoAssignmentSecuredRejoinS = 3.0;
constexpr double kNoPoseRejoinS = 3.0;
constexpr double kNeverMatchedRejoinS = 20.0;
// The four waits above hold for a convoy of up to kRejoinWaitRobots robots; in a larger one
// each is longer in proportion to its size (RejoinWaitScale). Before, with 100 agents starting
// on 2 cores, the discovery server took longer than 3 s to relay an assigned agent's pose
// reader to the plant: nearly every agent rejoined, three times (300 fresh participants in one
// launch), each fresh participant more for the server to relay, and neither of two such
// launches started (all 100 robots lost at the end of the supervisor's startup grace). Without
// rejoins both started. In lockstep a run also slows in proportion to its size, so the longer
// wait costs a restarted agent about the same sim time as 3 s in a convoy of 10.
constexpr int kRejoinWaitRobots = 10;
double RejoinWaitScale(int convoy_robots) {
  return std::max(1.0, static_cast<double>(convoy_robots) / kRejoinWaitRobots);
}
// A robot with a motor board: its convoy-driver restarted (the launch, or systemd, restarts a
// killed one within a second) and discovered, but silent this long. Measured: a restarted
// driver is heard again 2.9 s after its predecessor's death; once, in a CI run, never again in
// the 16 s the run had left (the same shared-memory fault as above, on its status).
constexpr double kDriverSilentRejoinS = 6.0;
// Real time: the agents' steps SCHED_FIFO below the plant's tick (plant_app.cpp: 30), where
// permitted (dds::EnterRealtimeScheduling).
constexpr int kRealtimePriority = 20;
// The primary supervisor's participant name (an agent's assignments come from it).
constexpr char kSupervisorParticipant[] = "convoy-supervisor";

std::int64_t NowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch())
      .count();
}

template <typename Array>
void CopyVec3(const control::Vec3& v, Array& out) {
  out[0] = v.x();
  out[1] = v.y();
  out[2] = v.z();
}

// Logs the 1st, 10th, 100th, ... occurrence.
bool LogWorthy(std::uint64_t count) {
  while (count >= 10 && count % 10 == 0) count /= 10;
  return count == 1;
}

std::string Join(const std::vector<int>& ids) {
  std::string text;
  for (int id : ids) text += (text.empty() ? "" : ", ") + std::to_string(id);
  return text;
}

}  // namespace

void AgentAppConfig::Validate() const {
  if (robot_file.empty() == scenario_file.empty()) {
    throw std::invalid_argument(
        "--robot: expected either a robot config file (--robot FILE) or a scenario and a robot "
        "of it (--scenario FILE --robot-id N), got " +
        std::string(robot_file.empty() ? "neither" : "both"));
  }
  if (!scenario_file.empty() && robot_id <= 0) {
    throw std::invalid_argument("--robot-id: expected a robot id > 0, got " +
                                std::to_string(robot_id));
  }
  if (!robot_file.empty() && robot_id < 0) {
    throw std::invalid_argument("--robot-id: expected the robot file's id or none, got " +
                                std::to_string(robot_id));
  }
  if (domain_id && (*domain_id < 0 || *domain_id > domain::kMaxDdsDomainId)) {
    throw std::invalid_argument("--domain: expected 0.." + std::to_string(domain::kMaxDdsDomainId) +
                                ", got " + std::to_string(*domain_id));
  }
  if (stale_ms <= 0) {
    throw std::invalid_argument("--stale-ms: expected > 0, got " + std::to_string(stale_ms));
  }
  if (leader_wait_ms < 0 || leader_wait_ms >= stale_ms) {
    throw std::invalid_argument("--leader-wait-ms: expected 0 <= value < --stale-ms (" +
                                std::to_string(stale_ms) + "), got " +
                                std::to_string(leader_wait_ms));
  }
}

// ---- The DDS edge: entities, callbacks into the inbox, message conversions. ----
class AgentApp::Edge {
 public:
  Edge(AgentApp& app, const dds::ParticipantConfig& participant_config)
      : app_(app),
        participant_(participant_config),
        torques_(participant_, OwnRobotOnly(app)),
        status_(participant_, OwnRobotOnly(app)),
        events_(participant_),
        assignments_(participant_, AssignmentOptions()),
        poses_(participant_, PoseOptions(app)),
        frames_(participant_, FrameOptions(app)) {
    // A robot with a motor board: its driver's status says whether the board is there.
    if (app.robot_.driver) {
      dds::Reader<msg::DriverStatus>::Options options;
      options.robot_ids = {static_cast<dds::RobotId>(app.config_.robot_id)};
      options.on_sample = [&app](const msg::DriverStatus& sample, const dds::SampleMeta&) {
        std::lock_guard lock(app.mutex_);
        app.drive_ok_ = sample.device_open() && sample.board_answering();
        app.drive_heard_ns_ = NowNs();
        if (sample.device_open() && !app.drive_opened_once_) {
          app.drive_opened_ns_ = app.drive_heard_ns_;
          app.drive_opened_once_ = true;
        }
        if (app.drive_ok_) app.drive_answered_once_ = true;
        app.drive_problem_ = sample.problem();
      };
      driver_status_ =
          std::make_unique<dds::Reader<msg::DriverStatus>>(participant_, std::move(options));
    }
  }
  ~Edge() { driver_status_.reset(); }

  // The latest assignment the callback left, if any.
  std::optional<msg::Assignment> TakeAssignment() {
    std::lock_guard lock(app_.mutex_);
    std::optional<msg::Assignment> taken = std::move(pending_assignment_);
    pending_assignment_.reset();
    app_.assignment_arrived_ = false;
    return taken;
  }

  // Why no pose arrives: what discovery found and how many pose writers the readers matched
  // (the plant's frames, a pose source's poses).
  std::string PoseSilenceReport() const {
    return participant_.DiscoveryReport(dds::TopicTraits<msg::PoseFrame>::kTopic) +
           "; pose frame writers matched: " + std::to_string(frames_.MatchedCount()) +
           ", pose writers matched: " + std::to_string(poses_.MatchedCount());
  }

  std::string AssignmentSilenceReport() const {
    return participant_.DiscoveryReport(dds::TopicTraits<msg::Assignment>::kTopic) +
           "; assignment writers matched: " + std::to_string(assignments_.MatchedCount());
  }

  // Why the driver is not heard: its status writer discovered and matched or not, and whether
  // this robot's torque writer reaches a reader (the driver's).
  std::string DriverSilenceReport() const {
    return participant_.DiscoveryReport(dds::TopicTraits<msg::DriverStatus>::kTopic) +
           "; driver status writers matched: " +
           std::to_string(driver_status_ ? driver_status_->MatchedCount() : 0) +
           ", torque readers matched: " + std::to_string(torques_.MatchedCount());
  }

  std::vector<dds::PeerState> Peers() const { return participant_.Peers(); }
  int StatusReadersMatched() const { return status_.MatchedCount(); }
  int AssignmentWritersMatched() const { return assignments_.MatchedCount(); }
  // Not under step_mutex_ (the pose reader's callback may hold the reader's lock and wait for it).
  int PoseWritersMatched() const {
    const int frames = frames_.MatchedCount(), poses = poses_.MatchedCount();
    return frames < 0 || poses < 0 ? -1 : frames + poses;
  }

  bool SetPoseRobots(const std::vector<int>& ids) {
    if (!FilterPosesAtTheWriter(app_)) return true;  // every pose comes; the loop picks
    std::vector<dds::RobotId> robot_ids;
    robot_ids.reserve(ids.size());
    for (int id : ids) robot_ids.push_back(static_cast<dds::RobotId>(id));
    return poses_.SetOnlyRobotIds(robot_ids);
  }

  bool WriteTorques(const domain::TorqueAnswer& answer) {
    torques_msg_ = convert::ToMsg(answer);
    return torques_.Write(torques_msg_);
  }

  bool WriteStatus(const LoopStatus& s, std::int64_t loop_time_ns) {
    msg::AgentStatus& m = status_msg_;
    m.robot_id(static_cast<std::uint32_t>(app_.config_.robot_id));
    m.tick(s.tick);
    m.stamp_ns(s.stamp_ns);
    m.mode(convert::ToMsg(s.mode));
    m.step_status(convert::ToMsg(s.step_status));
    m.role(convert::ToMsg(s.role));
    m.leader_id(static_cast<std::uint32_t>(s.leader_id));
    m.assignment_epoch(s.epoch);
    CopyVec3(s.e, m.e());
    CopyVec3(s.e_hat2, m.e_hat2());
    CopyVec3(s.z_hat, m.z_hat());
    CopyVec3(s.tau_nm, m.tau_nm());
    m.saturated(s.saturated);
    m.loop_time_ns(loop_time_ns);
    m.rejected_nan_count(s.rejected.nan);
    m.rejected_inf_count(s.rejected.inf);
    m.rejected_out_of_range_count(s.rejected.out_of_range);
    m.rejected_stale_count(s.rejected.stale);
    m.diverged(s.diverged);
    m.divergence_cause(ToString(s.divergence.cause));
    m.predicted_tick_count(s.predicted_ticks);
    m.late_leader_pose_count(s.leader_late);
    return status_.Write(m);
  }

  bool AssertLiveliness() { return status_.AssertLiveliness(); }

  // A run event of this robot (rare: mode changes), for the plant's summary and the record.
  bool WriteEvent(std::int64_t stamp_ns, domain::EventKind kind, const std::string& detail) {
    domain::RunEvent event{static_cast<double>(stamp_ns) * 1e-9, kind, app_.config_.robot_id,
                           detail};
    return events_.Write(convert::ToMsg(event));
  }

 private:
  // The transient-local assignment may arrive while the reader is still being created, so
  // the callback uses only members constructed before it (pending_assignment_, app_).
  // Other robots' assignments are dropped here, not by a content filter: with the writer-side
  // robot-id filter, an agent restarted mid-run (convoy-10-loss, robot 5) once never received
  // its transient-local assignment, nor the supervisor's next one, and waited for good. The
  // topic carries a few samples per re-chaining, so filtering them here costs nothing.
  dds::Reader<msg::Assignment>::Options AssignmentOptions() {
    dds::Reader<msg::Assignment>::Options options;
    // Others' assignments stay out of the mailbox (a flood of made-up robots' cannot grow it).
    options.accept_robot_ids = {static_cast<dds::RobotId>(app_.config_.robot_id)};
    options.on_sample = [this](const msg::Assignment& sample, const dds::SampleMeta&) {
      if (sample.robot_id() != static_cast<std::uint32_t>(app_.config_.robot_id)) return;
      {
        std::lock_guard lock(app_.mutex_);
        pending_assignment_ = sample;
        app_.assignment_arrived_ = true;
      }
      app_.wake_.notify_one();
    };
    return options;
  }

  // Torques and status go out in this robot's partition only (topics.hpp).
  static dds::WriterOptions OwnRobotOnly(const AgentApp& app) {
    return dds::ForRobots({static_cast<dds::RobotId>(app.config_.robot_id)});
  }

  // Plain DDS: the plant's writer sends this agent only its own and its leader's poses (a
  // content filter whose robots follow re-chains). Secured, Fast DDS 2.9.1 did not apply a
  // changed filter parameter in a writer that had matched the reader before the change: in 4 of
  // 6 secured paper launches the follower never got its leader's pose and braked for the whole
  // run. Secured agents take every pose and the loop keeps what it needs.
  static bool FilterPosesAtTheWriter(const AgentApp& app) { return app.config_.keystore.empty(); }

  static dds::Reader<msg::Pose>::Options PoseOptions(AgentApp& app) {
    dds::Reader<msg::Pose>::Options options;
    if (FilterPosesAtTheWriter(app)) {
      options.only_robot_ids = {static_cast<dds::RobotId>(app.config_.robot_id)};
    }
    options.on_sample = [&app](const msg::Pose& sample, const dds::SampleMeta&) {
      app.OnPoses(
          1, [&](std::size_t) { return static_cast<int>(sample.robot_id()); },
          [&](std::size_t) { return FromMsg(sample); });
    };
    return options;
  }

  // The plant's frames of every robot's pose: this agent steps once per frame.
  static dds::Reader<msg::PoseFrame>::Options FrameOptions(AgentApp& app) {
    dds::Reader<msg::PoseFrame>::Options options;
    options.on_sample = [&app](const msg::PoseFrame& frame, const dds::SampleMeta&) {
      const std::vector<msg::Pose>& poses = frame.poses();
      // Beyond the IDL bound (which the type support does not enforce): not the plant's.
      if (poses.size() > msg::MAX_FRAME_POSES) {
        const std::uint64_t refused = ++app.oversized_frames_;
        if (LogWorthy(refused)) {
          spdlog::warn(
              "agent {}: pose frame of tick {} refused: {} poses, more than the {} of "
              "msg::PoseFrame (refused so far: {})",
              app.config_.robot_id, frame.tick(), poses.size(), msg::MAX_FRAME_POSES, refused);
        }
        return;
      }
      app.OnPoses(
          poses.size(), [&](std::size_t i) { return static_cast<int>(poses[i].robot_id()); },
          [&](std::size_t i) { return FromMsg(poses[i]); });
    };
    return options;
  }

  static PoseSample FromMsg(const msg::Pose& sample) {
    PoseSample pose;
    pose.robot_id = static_cast<int>(sample.robot_id());
    pose.tick = sample.tick();
    pose.stamp_ns = sample.stamp_ns();
    pose.q = control::Vec3(sample.x_m(), sample.y_m(), sample.theta_rad());
    if (sample.applied_tau_known()) {
      const auto& tau = sample.applied_tau_nm();
      pose.applied_tau_nm = control::Vec3(tau[0], tau[1], tau[2]);
    }
    pose.valid = sample.valid();
    return pose;
  }

  AgentApp& app_;
  std::optional<msg::Assignment> pending_assignment_;              // guarded by app_.mutex_
  std::unique_ptr<dds::Reader<msg::DriverStatus>> driver_status_;  // robots with a driver
  msg::WheelTorques torques_msg_;
  msg::AgentStatus status_msg_;
  // Declaration order = construction order: writers before readers, so no callback sees a
  // half-built edge; readers are destroyed first, which stops the callbacks.
  dds::Participant participant_;
  dds::Writer<msg::WheelTorques> torques_;
  dds::Writer<msg::AgentStatus> status_;
  dds::Writer<msg::RunEvent> events_;
  dds::Reader<msg::Assignment> assignments_;
  dds::Reader<msg::Pose> poses_;        // one robot's, from a pose source (motion capture)
  dds::Reader<msg::PoseFrame> frames_;  // every robot's, from the plant
};

// ---- AgentApp ----

AgentApp::AgentApp(AgentAppConfig config) : config_(std::move(config)) {
  config_.Validate();
  if (!config_.robot_file.empty()) {
    robot_ = scenario::LoadRobotFile(config_.robot_file);
    if (config_.robot_id != 0 && config_.robot_id != robot_.id) {
      throw std::invalid_argument("--robot-id: expected " + std::to_string(robot_.id) + " (" +
                                  config_.robot_file + ") or none, got " +
                                  std::to_string(config_.robot_id));
    }
    config_.robot_id = robot_.id;
  } else {
    const scenario::Scenario scenario = scenario::LoadScenario(config_.scenario_file);
    std::vector<int> ids;
    for (const scenario::RobotConfig& r : scenario.robots) ids.push_back(r.id);
    if (std::find(ids.begin(), ids.end(), config_.robot_id) == ids.end()) {
      throw std::invalid_argument("--robot-id: expected a robot of scenario '" + scenario.name +
                                  "' (" + config_.scenario_file + ": " + Join(ids) + "), got " +
                                  std::to_string(config_.robot_id));
    }
    robot_ = scenario::RobotFileFor(scenario, config_.robot_id);
    convoy_robots_ = static_cast<int>(scenario.robots.size());
  }
  // The command line's settings first, then the robot's (file or scenario).
  if (config_.keystore.empty()) config_.keystore = robot_.security.keystore;
  if (config_.pose_source.empty()) config_.pose_source = robot_.pose_source;
  if (config_.discovery_server.empty() &&
      robot_.dds.discovery == scenario::DdsConfig::Discovery::kServer) {
    config_.discovery_server = robot_.dds.discovery_server;
  }
  domain_id_ = config_.domain_id.value_or(robot_.dds.domain_id);
  participant_profile_ = !config_.participant_profile.empty() ? config_.participant_profile
                         : !robot_.dds.profile.empty()        ? robot_.dds.profile
                                                              : dds::kDefaultParticipantProfile;
  AgentParams params{robot_.id, scenario::LeaderParams(robot_), scenario::FollowerParams(robot_)};
  AgentLoopConfig loop_config;
  loop_config.robot_id = robot_.id;
  loop_config.step_s = robot_.step_s;
  loop_config.max_tick = robot_.MaxTick();
  loop_config.stale_ns = static_cast<std::int64_t>(config_.stale_ms) * kMsNs;
  loop_config.leader_wait_ns = static_cast<std::int64_t>(config_.leader_wait_ms) * kMsNs;
  // In real time the plant does not wait for answers: a follower must not wait long for a
  // leader pose that may be lost (AgentLoopConfig::EffectiveLeaderWaitNs).
  loop_config.real_time = robot_.real_time;
  loop_ = std::make_unique<AgentLoop>(std::move(params), loop_config);
}

AgentApp::~AgentApp() = default;

void AgentApp::Stop() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
}

bool AgentApp::StopRequested() const {
  if (external_stop_ != nullptr && external_stop_->load()) return true;
  std::lock_guard lock(mutex_);
  return stop_;
}

template <class RobotIdOf, class SampleOf>
void AgentApp::OnPoses(std::size_t count, const RobotIdOf& robot_id_of, const SampleOf& sample_of) {
  const std::int64_t arrived_ns = NowNs();
  bool news = false;
  {
    std::lock_guard step(step_mutex_);
    if (!edge_) return;  // before Run() set up its edge, or while it shuts down
    pose_seen_ = true;
    AgentLoop& loop = *loop_;
    UpdateDriveFault(arrived_ns);  // as fresh as the driver's last status, for this step
    for (std::size_t i = 0; i < count; ++i) {
      if (!loop.WantsPoseOf(robot_id_of(i))) continue;  // kIgnored, without building it
      const PoseSample sample = sample_of(i);
      const PoseVerdict verdict = loop.OnPose(sample, arrived_ns);
      if (verdict != PoseVerdict::kAccepted && verdict != PoseVerdict::kIgnored) {
        const RejectCounts& r = loop.status().rejected;
        if (LogWorthy(r.nan + r.inf + r.out_of_range + r.stale)) {
          spdlog::warn(
              "agent {}: pose of robot {} tick {} rejected ({}); rejected so far: nan {}, inf "
              "{}, out_of_range {}, stale {}",
              config_.robot_id, sample.robot_id, sample.tick, ToString(verdict), r.nan, r.inf,
              r.out_of_range, r.stale);
        }
      }
    }
    const std::int64_t now_ns = NowNs();
    PublishAnswer(loop.Poll(now_ns));
    // Run()'s thread logs mode changes and divergences, and serves the loop's timers (a
    // follower's wait for its leader's pose of this tick).
    const LoopStatus& status = loop.status();
    const std::optional<std::int64_t> next_ns = loop.NextWakeNs(now_ns);
    news = status.mode != logged_mode_ || status.diverged != diverged_reported_ ||
           (next_ns && *next_ns < loop_wake_ns_);
  }
  if (news) {
    {
      std::lock_guard lock(mutex_);
      loop_news_ = true;
    }
    wake_.notify_one();
  }
}

void AgentApp::UpdateDriveFault(std::int64_t now_ns) {
  if (!robot_.driver || !drive_opened_once_) return;  // starting, not faulted (PublishAnswer)
  // The board is there while the driver says so, at least every kDriverSilenceNs. Called for
  // every step: nothing is built unless the state changes.
  bool ok = false;
  std::string problem;
  {
    std::lock_guard lock(mutex_);
    ok = drive_ok_ && now_ns - drive_heard_ns_ <= kDriverSilenceNs;
    // The board answers the plant's first steps, which wait for this robot's first answers.
    if (!ok && !drive_answered_once_ && now_ns - drive_opened_ns_ < kBoardFirstAnswerNs) return;
    if (ok != loop_->status().drive_fault) return;  // no change
    if (!ok) {
      problem = now_ns - drive_heard_ns_ > kDriverSilenceNs
                    ? "convoy-driver silent"
                    : (drive_problem_.empty() ? "the board does not answer" : drive_problem_);
    }
  }
  loop_->SetDriveFault(!ok);
  if (ok) {
    spdlog::info("agent {}: the motor board is back", config_.robot_id);
  } else {
    spdlog::warn("agent {}: motor board unavailable: {}", config_.robot_id, problem);
  }
}

void AgentApp::PublishStatus(std::int64_t now_ns) {
  if (!edge_->WriteStatus(loop_->status(), last_loop_time_ns_) &&
      LogWorthy(++status_write_failures_)) {
    spdlog::warn("agent {}: status write refused ({} times)", config_.robot_id,
                 status_write_failures_);
  }
  last_status_ns_ = now_ns;
}

void AgentApp::PublishAnswer(const LoopOutput& out) {
  if (!out.publish) return;
  if (robot_.driver && !drive_opened_once_) {
    // Starting: no answer until the driver has the board (the plant's tick 0 waits for this
    // robot and re-sends its pose, which is then answered from the loop's cache), rather than
    // a brake for a board that is not lost but not there yet.
    if (!drive_wait_logged_) {
      drive_wait_logged_ = true;
      spdlog::info("agent {}: holding its answers until convoy-driver has the motor board open",
                   config_.robot_id);
    }
    return;
  }
  if (!edge_->WriteTorques(out.torques) && LogWorthy(++torque_write_failures_)) {
    spdlog::warn("agent {}: torque write refused ({} times)", config_.robot_id,
                 torque_write_failures_);
  }
  const std::int64_t sent_ns = NowNs();
  last_loop_time_ns_ = sent_ns - out.pose_wall_ns;
  if (sent_ns - last_status_ns_ >= kAnswerStatusPeriodNs) PublishStatus(sent_ns);
}

int AgentApp::Run() {
  const int robot_id = config_.robot_id;
  dds::ParticipantConfig participant_config;
  participant_config.domain_id = static_cast<std::uint32_t>(domain_id_);
  participant_config.participant_profile = participant_profile_;
  participant_config.name = "convoy-agent-" + std::to_string(robot_id);
  participant_config.discovery_server = config_.discovery_server;
  participant_config.keystore = config_.keystore;
  participant_config.host_local_user_data = config_.host_local_user_data;
  if (robot_.real_time) {
    // Before the participant: its receive threads, where the control step runs, inherit it.
    const dds::RealtimeScheduling scheduling = dds::EnterRealtimeScheduling(kRealtimePriority);
    spdlog::log(scheduling.problem.empty() ? spdlog::level::info : spdlog::level::warn,
                "agent {}: real time: {}", robot_id, scheduling.Describe(kRealtimePriority));
  }
  try {
    participant_config.profiles_file = dds::ResolveProfilesFile(config_.profiles_file);
    // Built without step_mutex_ (its readers' first callbacks may come at once); poses are
    // dropped until it is in place.
    auto edge = std::make_unique<Edge>(*this, participant_config);
    std::lock_guard step(step_mutex_);
    edge_ = std::move(edge);
  } catch (const std::exception& e) {
    spdlog::error("agent {}: DDS setup failed: {}", robot_id, e.what());
    return 1;
  }
  spdlog::info(
      "agent {}: running on domain {} (profile {}, profiles file {}), config {}, {}, poses from "
      "{}, stale {} ms, leader wait {} ms; waiting for an assignment",
      robot_id, domain_id_, participant_profile_, participant_config.profiles_file,
      config_.robot_file.empty() ? config_.scenario_file : config_.robot_file,
      robot_.real_time ? "real time" : "lockstep", config_.pose_source, config_.stale_ms,
      config_.leader_wait_ms);
  // Under systemd (Type=notify): ready once DDS is matched, i.e. its first assignment came from
  // the supervisor (until then the unit is "activating", STATUS says why); WATCHDOG=1 from the
  // loop itself, so a hung loop gets the service restarted.
  dds::ServiceNotifier service;
  service.Status("waiting for an assignment from convoy-supervisor");

  AgentLoop& loop = *loop_;
  std::vector<int> pose_ids = loop.PoseRobotIds();
  bool filter_stale = false;  // pose_ids differ from what the loop needs
  std::int64_t retry_filter_at_ns = 0;
  std::int64_t last_assert_ns = 0;
  bool safe_stop_reported = false;   // the current safe stop's event was published
  std::int64_t assigned_at_ns = -1;  // the first assignment's arrival
  bool pose_silence_reported = false;
  // Rejoining: the fresh participant while it matches (make before break), then the old one
  // while the supervisor hears the new one.
  std::unique_ptr<Edge> joining, leaving;
  std::int64_t joining_since_ns = 0, leaving_at_ns = 0, last_rejoin_check_ns = 0;
  int rejoins = 0;
  bool test_rejoin_done = false;
  // Since when the current participant's assignment and pose readers have had a matched writer
  // (-1: none now); the no-assignment and no-pose rejoins count from there.
  std::int64_t assignment_matched_ns = -1, pose_matched_ns = -1;
  int pose_writers_matched = 0;  // read before step_mutex_ is taken (see the pose reader rule)
  const auto matched_for_s = [](std::int64_t& since_ns, bool matched, std::int64_t now_ns) {
    if (!matched) since_ns = -1;
    if (matched && since_ns < 0) since_ns = now_ns;
    return matched ? static_cast<double>(now_ns - since_ns) * 1e-9 : -1.0;
  };

  // With step_mutex_ held. Secured: a stuck handshake with the pose source (or the test hook)
  // starts a rejoin (returns why: the caller builds the fresh participant without the lock); the
  // fresh participant replaces the old one once matched (see kRejoinOverlapNs), and the old one
  // is handed to `retired` when its time is up (destroyed without the lock).
  const auto rejoin = [&](std::int64_t now_ns, std::unique_ptr<Edge>& retired) -> std::string {
    if (joining) {
      if (joining->StatusReadersMatched() < edge_->StatusReadersMatched() &&
          now_ns - joining_since_ns < kRejoinMatchTimeoutNs) {
        return "";
      }
      leaving = std::move(edge_);
      edge_ = std::move(joining);
      leaving_at_ns = now_ns + kRejoinOverlapNs;
      assignment_matched_ns = pose_matched_ns = -1;  // the fresh participant's own matches
      filter_stale = true;                           // the new pose reader gets this robot's filter
      retry_filter_at_ns = now_ns;
      PublishStatus(now_ns);
      spdlog::info("agent {}: the fresh participant took over (its status reaches {} readers)",
                   robot_id, edge_->StatusReadersMatched());
      return "";
    }
    if (leaving) {
      if (now_ns >= leaving_at_ns) retired = std::move(leaving);
      return "";
    }
    if (now_ns - last_rejoin_check_ns < kRejoinCheckPeriodNs) return "";
    last_rejoin_check_ns = now_ns;
    const bool assigned = assigned_at_ns >= 0;
    const bool may_repair = !config_.keystore.empty() && rejoins < kMaxRejoins;
    if (assigned && config_.test_rejoin_after_s > 0.0 && !test_rejoin_done &&
        static_cast<double>(now_ns - assigned_at_ns) * 1e-9 >= config_.test_rejoin_after_s) {
      test_rejoin_done = true;
      return "--test-rejoin-after-s";
    }
    if (may_repair && assigned && !pose_seen_ &&
        dds::HandshakeStuck(edge_->Peers(), config_.pose_source, kStuckHandshakeS)) {
      return "no pose, and the DDS Security handshake with '" + config_.pose_source + "' is stuck";
    }
    if (may_repair && !assigned &&
        dds::HandshakeStuck(edge_->Peers(), kSupervisorParticipant, kStuckHandshakeS)) {
      return std::string("no assignment, and the DDS Security handshake with '") +
             kSupervisorParticipant + "' is stuck";
    }
    // Secured, the peer must have authenticated (a stuck handshake is the case above).
    const bool secured = !config_.keystore.empty();
    const double scale = RejoinWaitScale(convoy_robots_);
    const double no_assignment_s =
        scale * (secured ? kNoAssignmentSecuredRejoinS : kNoAssignmentRejoinS);
    const double no_pose_s = scale * kNoPoseRejoinS, never_matched_s = scale * kNeverMatchedRejoinS;
    const double assignment_matched_s =
        matched_for_s(assignment_matched_ns, edge_->AssignmentWritersMatched() > 0, now_ns);
    const double pose_matched_s = matched_for_s(pose_matched_ns, pose_writers_matched > 0, now_ns);
    if (!assigned && rejoins < kMaxRejoins &&
        (assignment_matched_s >= no_assignment_s ||
         (assignment_matched_s < 0.0 &&
          dds::DiscoveredFor(edge_->Peers(), kSupervisorParticipant, never_matched_s, secured)))) {
      return fmt::format("no assignment {:g} s after {} '{}' ({})",
                         assignment_matched_s < 0.0 ? never_matched_s : no_assignment_s,
                         assignment_matched_s < 0.0 ? "discovering, and never matching,"
                                                    : "matching the assignment writer of",
                         kSupervisorParticipant, edge_->AssignmentSilenceReport());
    }
    if (assigned && !pose_seen_ && rejoins < kMaxRejoins &&
        static_cast<double>(now_ns - assigned_at_ns) * 1e-9 >= no_pose_s &&
        (pose_matched_s >= no_pose_s ||
         (pose_matched_s < 0.0 &&
          dds::DiscoveredFor(edge_->Peers(), config_.pose_source, never_matched_s, secured)))) {
      return fmt::format(
          "no pose {:g} s after the assignment, '{}' {}", no_pose_s, config_.pose_source,
          pose_matched_s < 0.0 ? "discovered but its pose writer never matched" : "matched");
    }
    if (robot_.driver && rejoins < kMaxRejoins) {
      std::int64_t heard_ns = 0;
      bool opened = false;
      {
        std::lock_guard lock(mutex_);
        heard_ns = drive_heard_ns_;
        opened = drive_opened_once_;
      }
      const std::string driver = "convoy-driver-" + std::to_string(robot_id);
      // Silent since it was last heard, or since the last rejoin (a dead driver, not restarted,
      // is not rejoined for three times in a row).
      const std::int64_t silent_since_ns = std::max(heard_ns, joining_since_ns);
      if (opened && static_cast<double>(now_ns - silent_since_ns) * 1e-9 >= kDriverSilentRejoinS &&
          dds::DiscoveredFor(edge_->Peers(), driver, 1.0, secured)) {
        return fmt::format("'{}' discovered, but silent for {:.0f} s ({})", driver,
                           kDriverSilentRejoinS, edge_->DriverSilenceReport());
      }
    }
    return "";
  };

  while (!StopRequested()) {
    std::int64_t now_ns = NowNs();
    {
      std::lock_guard step(step_mutex_);
      std::int64_t wake_ns = std::min({now_ns + kMaxWaitNs, last_status_ns_ + kStatusPeriodNs,
                                       last_assert_ns + kLivelinessPeriodNs});
      if (const std::optional<std::int64_t> next = loop.NextWakeNs(now_ns)) {
        wake_ns = std::min(wake_ns, *next);
      }
      loop_wake_ns_ = wake_ns;
    }
    {
      std::unique_lock lock(mutex_);
      const auto deadline = Clock::time_point(std::chrono::nanoseconds(loop_wake_ns_));
      wake_.wait_until(lock, deadline,
                       [this] { return loop_news_ || assignment_arrived_ || stop_; });
      loop_news_ = false;
    }
    std::string rejoin_why;
    std::unique_ptr<Edge> retired;  // destroyed below, without step_mutex_
    bool report_pose_silence = false;
    std::optional<std::vector<int>> filter_ids;  // the pose filter to set
    // Without step_mutex_ (the pose reader rule); only this thread replaces edge_.
    pose_writers_matched = edge_ ? edge_->PoseWritersMatched() : 0;
    {
      std::lock_guard step(step_mutex_);
      now_ns = NowNs();
      if (assigned_at_ns >= 0 && !pose_seen_ && !pose_silence_reported &&
          now_ns - assigned_at_ns >= kPoseSilenceReportNs) {
        pose_silence_reported = true;
        report_pose_silence = true;
      }

      rejoin_why = rejoin(now_ns, retired);

      UpdateDriveFault(now_ns);

      if (assignment_arrived_) {
        std::optional<msg::Assignment> in = edge_->TakeAssignment();
        // While two participants live, either may hold the latest one (same epoch: harmless).
        for (Edge* other : {joining.get(), leaving.get()}) {
          if (other == nullptr) continue;
          if (std::optional<msg::Assignment> also = other->TakeAssignment(); also && !in) {
            in = std::move(also);
          }
        }
        if (in) {
          std::string why;
          if (std::optional<domain::Assignment> assignment = convert::FromMsg(*in, &why)) {
            const domain::Role before_role =
                loop.has_assignment() ? loop.assignment().role : domain::Role::kOut;
            const int before_leader = loop.assignment().leader_id;
            const bool first = !loop.has_assignment();
            if (first) assigned_at_ns = now_ns;
            if (loop.Assign(*assignment, in->time_origin_ns(), now_ns) ==
                AgentLoop::AssignResult::kOlderEpoch) {
              spdlog::warn("agent {}: assignment epoch {} ignored (epoch {} in force)", robot_id,
                           in->epoch(), loop.assignment().epoch);
            } else if (first || before_role != assignment->role ||
                       before_leader != assignment->leader_id) {
              spdlog::info("agent {}: epoch {}: {}{}", robot_id, assignment->epoch,
                           ToString(assignment->role),
                           assignment->role == domain::Role::kFollower
                               ? " of robot " + std::to_string(assignment->leader_id)
                               : std::string());
            }
          } else {
            loop.RejectAssignment();
            spdlog::error("agent {}: invalid assignment (epoch {}) rejected ({} so far): {}",
                          robot_id, in->epoch(), loop.status().assignments_rejected, why);
          }
          filter_stale = loop.PoseRobotIds() != pose_ids;
          retry_filter_at_ns = now_ns;
        }
      }
      if (filter_stale && now_ns >= retry_filter_at_ns) filter_ids = loop.PoseRobotIds();

      // The loop's timers: a follower whose leader's pose of the tick did not come in time, a
      // stale pose (safe stop).
      now_ns = NowNs();
      PublishAnswer(loop.Poll(now_ns));

      const LoopStatus& status = loop.status();
      if (status.diverged != diverged_reported_) {
        diverged_reported_ = status.diverged;
        if (status.diverged) {
          // A loop that cannot hold is an event of the run (summary.json, the record), as safe
          // stop is; the launch must not pass a run whose convoy came apart.
          const std::string why = Describe(status.divergence);
          spdlog::error("agent {}: diverged at tick {}: {}; braking to standstill", robot_id,
                        status.tick, why);
          if (!edge_->WriteEvent(status.stamp_ns, domain::EventKind::kDiverged, why)) {
            spdlog::warn("agent {}: the diverged event was refused", robot_id);
          }
        } else {
          spdlog::info("agent {}: divergence cleared by the assignment of epoch {}", robot_id,
                       status.epoch);
        }
      }
      if (status.mode != logged_mode_) {
        spdlog::log(
            status.mode == domain::AgentMode::kSafeStop ? spdlog::level::warn : spdlog::level::info,
            "agent {}: mode {} -> {}{}{}{}{}", robot_id, ToString(logged_mode_),
            ToString(status.mode), status.own_pose_stale ? " (own pose stale)" : "",
            status.leader_pose_stale ? " (leader pose stale)" : "",
            status.diverged ? " (diverged)" : "",
            status.drive_fault ? " (motor board unavailable)" : "");
        // Safe stop is an event of the run (summary.json and the record): entered, with why,
        // and left. Stamped with the sim time of the last pose tick the loop saw. Not before the
        // first controller step: an agent assigned before the plant's first tick brakes while
        // it waits (no pose yet), which is the run not having started rather than a fault.
        const bool entered = status.mode == domain::AgentMode::kSafeStop;
        const bool left = logged_mode_ == domain::AgentMode::kSafeStop;
        if ((entered && status.steps > 0) || (left && safe_stop_reported)) {
          safe_stop_reported = entered;
          std::string why = entered ? "braking to standstill:" : "running again";
          if (entered && status.own_pose_stale) why += " own pose stale";
          if (entered && status.leader_pose_stale) why += " leader pose stale";
          if (entered && status.diverged) why += " diverged";
          if (entered && status.drive_fault) why += " motor board unavailable";
          if (!edge_->WriteEvent(
                  status.stamp_ns,
                  entered ? domain::EventKind::kSafeStop : domain::EventKind::kSafeStopLeft, why)) {
            spdlog::warn("agent {}: the safe-stop event was refused", robot_id);
          }
        }
        logged_mode_ = status.mode;
        PublishStatus(NowNs());  // a mode change is news: say it at once
      }

      now_ns = NowNs();
      if (now_ns - last_status_ns_ >= kStatusPeriodNs) PublishStatus(now_ns);
      if (now_ns - last_assert_ns >= kLivelinessPeriodNs) {
        edge_->AssertLiveliness();
        last_assert_ns = now_ns;
      }
    }
    retired.reset();
    // The pose reader is touched only without step_mutex_: its callback may be holding the
    // reader's own lock while it waits for step_mutex_. (Only this thread replaces edge_.)
    if (report_pose_silence) {
      spdlog::warn("agent {}: assigned {:.1f} s ago and no pose yet: {}", robot_id,
                   static_cast<double>(now_ns - assigned_at_ns) * 1e-9, edge_->PoseSilenceReport());
    }
    if (filter_ids) {
      // After a re-chain: the pose filter follows the leader (a setup call, rare).
      if (edge_->SetPoseRobots(*filter_ids)) {
        pose_ids = *filter_ids;
        filter_stale = false;
      } else {
        spdlog::error("agent {}: pose filter {{{}}} refused; retrying in 100 ms", robot_id,
                      Join(*filter_ids));
        retry_filter_at_ns = now_ns + kStatusPeriodNs;
      }
    }
    if (!rejoin_why.empty()) {
      ++rejoins;
      spdlog::warn(
          "agent {}: rejoining the domain with a fresh participant ({} of at most {}): {}{}",
          robot_id, rejoins, kMaxRejoins, rejoin_why,
          pose_seen_ ? "" : " (" + edge_->PoseSilenceReport() + ")");
      try {
        auto fresh = std::make_unique<Edge>(*this, participant_config);
        std::lock_guard step(step_mutex_);
        joining = std::move(fresh);
        joining_since_ns = NowNs();
      } catch (const std::exception& e) {
        spdlog::error("agent {}: the fresh participant failed: {}; keeping the old one", robot_id,
                      e.what());
      }
    }
    if (!service.ready() && assigned_at_ns >= 0) {
      service.Ready();
      service.Status("assigned by convoy-supervisor");
    }
    service.Watchdog();
  }
  service.Stopping();
  std::unique_ptr<Edge> current;
  {
    std::lock_guard step(step_mutex_);
    current = std::move(edge_);  // from now on the pose callbacks drop their samples
  }
  joining.reset();
  leaving.reset();
  current.reset();  // no callback runs after this
  const LoopStatus& end = loop.status();
  spdlog::info(
      "agent {}: stopping ({} steps, {} duplicates answered, {} while pending; rejected poses: "
      "nan {}, inf {}, out_of_range {}, stale {}; gaps {} ({} ticks predicted, {} restarts); "
      "late leader poses {} ({} extrapolated, mean age {:.2f} ticks); oversized pose frames "
      "refused {}{})",
      robot_id, end.steps, end.duplicates_answered, end.duplicates_pending, end.rejected.nan,
      end.rejected.inf, end.rejected.out_of_range, end.rejected.stale, end.gaps,
      end.predicted_ticks, end.observer_restarts, end.leader_late, end.leader_extrapolated,
      end.leader_late > 0
          ? static_cast<double>(end.leader_age_ticks) / static_cast<double>(end.leader_late)
          : 0.0,
      oversized_frames_.load(), end.diverged ? "; diverged" : "");
  return 0;
}

}  // namespace convoy::agents
