// Fuzzes what a convoy process does with a DDS sample off the network. The first byte selects a
// type of idl/dds/convoy.idl (dds_wire_types.hpp); the rest is the serialized payload as Fast
// DDS receives it (the 4-byte encapsulation header, then CDR). It is deserialized with the type
// support convoy::dds::Reader registers (TopicTraits<T>::PubSubType: the fastddsgen-generated
// PubSubType or a wrapper of it), its key computed for keyed types, then goes through
// every validator the receiving processes apply, and into the first consumer that is a library:
//   Pose, PoseFrame (each of its poses)
//                 the agent's conversion to a PoseSample, then AgentLoop::OnPose (the NaN, inf,
//                 out-of-range, valid = false and stale checks, counted by cause) and a Poll;
//   Assignment    convert::FromMsg, then (accepted) AgentLoop::Assign and one control step;
//   WheelTorques, AnswerBatch (each of its answers), RunEvent, RecordSummary, FormationReference,
//                 LeaderTrajectory: convert::FromMsg,
//                 and the accepted references are evaluated as the controllers do;
//   AgentStatus   the enum conversions the supervisor and `convoy ctl` apply;
//   Command       the supervisor's handling: FromMsg of the formation, then the HealthMonitor;
//   RunEvent      also DetailValue, the supervisor's and `convoy ctl`'s parser of its detail;
//   PlantStatus   deserialized only: no process validates it.
// Fast DDS 2.9.1 hands a sample to take() whatever deserialize() returned (ReadTakeCommand::
// deserialize_sample ignores the result), so a short payload's partly filled sample is
// validated too (here the rest of it is a default sample; in convoy::dds::Reader, whose sample
// object is reused, it is the previous sample's).
//
// A failure is: a crash, a sanitizer report (ASan, UBSan), a leak, a timeout, an exception out
// of the type support or a validator (it would leave take_next_sample() or the reader's callback
// and end the receiving process), or a broken promise: a refused sample says why (wire.hpp),
// accepted torques are finite, an accepted event kind is known, an accepted summary lists exactly
// the scenario's robots, an accepted assignment's epoch is at most kMaxAssignmentEpoch, and a pose
// is accepted or rejected for the cause agent_loop.hpp documents, and counted under it.
#include <fastcdr/exceptions/Exception.h>
#include <fastdds/rtps/common/InstanceHandle.h>
#include <fastdds/rtps/common/SerializedPayload.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <optional>
#include <set>
#include <string>

#include "convoy/agents/agent_core.hpp"
#include "convoy/agents/app/agent_loop.hpp"
#include "convoy/control/trajectory.hpp"
#include "convoy/convert/wire.hpp"
#include "convoy/dds/traits.hpp"
#include "convoy/domain/assignment.hpp"
#include "convoy/domain/enums.hpp"
#include "convoy/msg/convoyPubSubTypes.h"
#include "convoy/scenario/scenario.hpp"
#include "convoy/supervisor/health_monitor.hpp"
#include "convoy/supervisor/supervisor_app.hpp"
#include "dds_wire_types.hpp"
#include "fuzz_check.hpp"

namespace {

namespace msg = convoy::msg;
namespace convert = convoy::convert;
namespace domain = convoy::domain;
using convoy::agents::AgentLoop;
using convoy::agents::AgentLoopConfig;
using convoy::agents::AgentParams;
using convoy::agents::PoseSample;
using convoy::agents::PoseVerdict;
using convoy::control::Vec3;
using convoy::fuzz::WireType;

constexpr std::int64_t kMsNs = 1'000'000;
constexpr std::int64_t kNowNs = 1'000 * kMsNs;  // the agent's wall clock at the sample

// The receiving side: paper-sim's convoy (robot 1 leads, robot 2 follows it).
struct Receivers {
  convoy::scenario::Scenario scenario =
      convoy::scenario::LoadScenario(CONVOY_SCENARIO_DIR "/paper-sim.pbtxt");
  std::set<int> robot_ids;
  int leader_id = scenario.RootId();
  int follower_id = scenario.FollowersOf(leader_id).at(0);

  Receivers() {
    for (const convoy::scenario::RobotConfig& robot : scenario.robots) robot_ids.insert(robot.id);
  }

  // What convoy-agent builds for `robot_id` (agent_app.cpp, AgentApp::AgentApp).
  AgentLoop AgentOf(int robot_id) const {
    const convoy::scenario::RobotConfig& robot = scenario.Robot(robot_id);
    AgentParams params{robot.id, convoy::scenario::LeaderParams(scenario, robot),
                       convoy::scenario::FollowerParams(scenario, robot)};
    AgentLoopConfig config;
    config.robot_id = robot.id;
    config.step_s = scenario.step_s;
    return AgentLoop(std::move(params), config);
  }

  // The follower's agent with its scenario assignment in force (time origin 0, as the
  // supervisor sends it).
  AgentLoop FollowingAgent() const {
    AgentLoop loop = AgentOf(follower_id);
    domain::Assignment assignment;
    assignment.role = domain::Role::kFollower;
    assignment.leader_id = leader_id;
    assignment.formation = scenario.Robot(follower_id).formation;
    assignment.epoch = 1;
    loop.Assign(assignment, /*time_origin_ns=*/0, kNowNs);
    return loop;
  }

  // The supervisor's health monitor at start (supervisor_app.cpp).
  convoy::supervisor::HealthMonitor Supervisor() const {
    return convoy::supervisor::HealthMonitor(convoy::supervisor::PlanFromScenario(scenario),
                                             convoy::supervisor::HealthConfig{}, 0.0);
  }
};

const Receivers& TheReceivers() {
  static const Receivers receivers;
  return receivers;
}

// `payload` deserialized by `type` into a default sample, its key computed as the history does
// for a keyed type. The result of deserialize() is ignored, as Fast DDS does.
template <class PubSubType>
typename PubSubType::type Deserialize(PubSubType& type, const std::uint8_t* payload,
                                      std::size_t size) {
  eprosima::fastrtps::rtps::SerializedPayload_t serialized(static_cast<std::uint32_t>(size));
  if (size > 0) std::memcpy(serialized.data, payload, size);
  serialized.length = static_cast<std::uint32_t>(size);
  typename PubSubType::type sample;
  type.deserialize(&serialized, &sample);
  if (type.m_isGetKeyDefined) {
    eprosima::fastrtps::rtps::InstanceHandle_t handle;
    type.getKey(&sample, &handle, false);
  }
  return sample;
}

// A topic's sample as a reader's take() gives it: deserialized by the type support that
// convoy::dds::Reader registers for it (TopicTraits<Message>::PubSubType). What escapes from it
// would escape from take_next_sample() in the receiving process.
template <class Message>
Message Receive(const std::uint8_t* payload, std::size_t size) {
  static typename convoy::dds::TopicTraits<Message>::PubSubType type;
  return Deserialize(type, payload, size);
}

// A member type that is no topic (FormationReference, LeaderTrajectory), selectable alone to
// reach its validator directly. No reader takes it alone: its bytes reach a process only inside
// an Assignment or a Command, whose type support decides about a fastcdr exception, so one
// here is not a failure (the Assignment and Command inputs cover that path).
template <class PubSubType>
typename PubSubType::type ReceiveMember(const std::uint8_t* payload, std::size_t size) {
  static PubSubType type;
  try {
    return Deserialize(type, payload, size);
  } catch (const eprosima::fastcdr::exception::Exception&) {
    return typename PubSubType::type{};
  }
}

void CheckRefusalSaysWhy(const std::string& why) {
  CONVOY_FUZZ_CHECK(!why.empty(), "FromMsg says why it refuses a sample");
}

// --- Pose: the agent -------------------------------------------------------------------------

// convoy-agent's conversion of a received msg::Pose (agent_app.cpp, the pose reader's
// on_sample), which lives inside the app's DDS edge; mirrored here.
PoseSample PoseSampleOf(const msg::Pose& sample) {
  PoseSample pose;
  pose.robot_id = static_cast<int>(sample.robot_id());
  pose.tick = sample.tick();
  pose.stamp_ns = sample.stamp_ns();
  pose.q = Vec3(sample.x_m(), sample.y_m(), sample.theta_rad());
  if (sample.applied_tau_known()) {
    const auto& tau = sample.applied_tau_nm();
    pose.applied_tau_nm = Vec3(tau[0], tau[1], tau[2]);
  }
  pose.valid = sample.valid();
  return pose;
}

// agent_loop.hpp: NaN, inf, beyond the limits or valid = false are rejected and counted by
// cause; a fresh loop has seen no tick, so nothing is stale yet.
void CheckPoseVerdict(const PoseSample& pose, PoseVerdict verdict, const AgentLoop& loop) {
  const AgentLoopConfig& config = loop.config();
  const convoy::agents::RejectCounts& rejected = loop.status().rejected;
  const Vec3& q = pose.q;
  PoseVerdict expected = PoseVerdict::kAccepted;
  if (q.hasNaN()) {
    expected = PoseVerdict::kNan;
  } else if (!q.allFinite()) {
    expected = PoseVerdict::kInf;
  } else if (!pose.valid || std::abs(q.x()) > config.max_abs_position_m ||
             std::abs(q.y()) > config.max_abs_position_m ||
             std::abs(q.z()) > config.max_abs_angle_rad) {
    expected = PoseVerdict::kOutOfRange;
  }
  CONVOY_FUZZ_CHECK(verdict == expected, "a pose is accepted or rejected for its documented cause");
  CONVOY_FUZZ_CHECK(rejected.nan == (verdict == PoseVerdict::kNan ? 1u : 0u) &&
                        rejected.inf == (verdict == PoseVerdict::kInf ? 1u : 0u) &&
                        rejected.out_of_range == (verdict == PoseVerdict::kOutOfRange ? 1u : 0u) &&
                        rejected.stale == 0u,
                    "a rejected pose is counted under its cause, and only there");
}

PoseSample ValidPose(int robot_id, std::uint64_t tick, std::int64_t stamp_ns, const Vec3& q) {
  PoseSample pose;
  pose.robot_id = robot_id;
  pose.tick = tick;
  pose.stamp_ns = stamp_ns;
  pose.q = q;
  return pose;
}

void ReceivePose(const msg::Pose& sample) {
  const Receivers& receivers = TheReceivers();
  const PoseSample pose = PoseSampleOf(sample);
  const std::int64_t answer_ns = kNowNs + AgentLoopConfig{}.leader_wait_ns + 1;

  // As it came: the follower's agent listens to its own robot and its leader only.
  {
    AgentLoop loop = receivers.FollowingAgent();
    const PoseVerdict verdict = loop.OnPose(pose, kNowNs);
    if (pose.robot_id == receivers.follower_id || pose.robot_id == receivers.leader_id) {
      CheckPoseVerdict(pose, verdict, loop);
    } else {
      CONVOY_FUZZ_CHECK(verdict == PoseVerdict::kIgnored, "a pose of another robot is ignored");
    }
    loop.Poll(answer_ns);
  }
  // As the follower's own pose (its leader's of the same tick is there), then its answer.
  {
    AgentLoop loop = receivers.FollowingAgent();
    const PoseSample leader_pose =
        ValidPose(receivers.leader_id, pose.tick, pose.stamp_ns, Vec3(1.0, 0.5, 0.1));
    CONVOY_FUZZ_CHECK(loop.OnPose(leader_pose, kNowNs) == PoseVerdict::kAccepted, "harness");
    PoseSample own = pose;
    own.robot_id = receivers.follower_id;
    CheckPoseVerdict(own, loop.OnPose(own, kNowNs), loop);
    loop.Poll(kNowNs);
    loop.Poll(answer_ns);
  }
  // As its leader's pose, then the follower's own pose of the same tick and its answer.
  {
    AgentLoop loop = receivers.FollowingAgent();
    PoseSample leader = pose;
    leader.robot_id = receivers.leader_id;
    CheckPoseVerdict(leader, loop.OnPose(leader, kNowNs), loop);
    const PoseSample own_pose =
        ValidPose(receivers.follower_id, pose.tick, 10 * kMsNs, Vec3(0.85, 0.032, 0.0));
    loop.OnPose(own_pose, kNowNs);
    loop.Poll(kNowNs);
    loop.Poll(answer_ns);
  }
}

// --- Assignment: the agent, the plant, the recorder, the supervisors --------------------------

void EvaluateLikeTheController(const convoy::control::Trajectory& trajectory) {
  for (const double t_s : {0.0, 0.01, 30.0, 1e6}) convoy::control::Evaluate(trajectory, t_s);
  if (const auto* waypoints = std::get_if<convoy::control::Waypoints>(&trajectory)) {
    for (const convoy::control::Waypoints::Point& point : waypoints->points) {
      convoy::control::Evaluate(trajectory, point.t_s);
    }
  }
}

void EvaluateLikeTheController(const convoy::control::FormationReference& reference) {
  for (const double t_s : {0.0, 0.01, 30.0, 1e6}) convoy::control::Evaluate(reference, t_s);
}

void ReceiveAssignment(const msg::Assignment& sample) {
  std::string why;
  const std::optional<domain::Assignment> assignment = convert::FromMsg(sample, &why);
  if (!assignment) {
    CheckRefusalSaysWhy(why);
    return;
  }
  CONVOY_FUZZ_CHECK(assignment->epoch <= domain::kMaxAssignmentEpoch,
                    "an assignment above kMaxAssignmentEpoch is refused on the way in");
  if (assignment->role == domain::Role::kFollower) {
    CONVOY_FUZZ_CHECK(
        assignment->leader_id != 0 && assignment->leader_id != static_cast<int>(sample.robot_id()),
        "an accepted follower follows another robot");
    EvaluateLikeTheController(assignment->formation);
  } else if (assignment->role == domain::Role::kLeader) {
    EvaluateLikeTheController(assignment->trajectory);
  }

  // The agent it is addressed to (each agent reads its own robot's partition only) takes it,
  // then answers one tick: the control step evaluates the reference at the pose's sim time
  // since time_origin_ns.
  const Receivers& receivers = TheReceivers();
  const int robot_id = static_cast<int>(sample.robot_id());
  if (receivers.robot_ids.count(robot_id) == 0 || sample.robot_id() > INT32_MAX) return;
  AgentLoop loop = receivers.AgentOf(robot_id);
  loop.Assign(*assignment, sample.time_origin_ns(), kNowNs);
  for (std::uint64_t tick = 1; tick <= 2; ++tick) {
    const auto stamp_ns = static_cast<std::int64_t>(tick) * 10 * kMsNs;
    if (assignment->role == domain::Role::kFollower) {
      loop.OnPose(ValidPose(assignment->leader_id, tick, stamp_ns, Vec3(1.0, 0.5, 0.1)), kNowNs);
    }
    loop.OnPose(ValidPose(robot_id, tick, stamp_ns, Vec3(0.85, 0.032, 0.0)), kNowNs);
    loop.Poll(kNowNs);
  }
}

// --- The other types -------------------------------------------------------------------------

void ReceiveWheelTorques(const msg::WheelTorques& sample) {
  std::string why;
  const std::optional<domain::TorqueAnswer> answer = convert::FromMsg(sample, &why);
  if (!answer) {
    CheckRefusalSaysWhy(why);
    return;
  }
  CONVOY_FUZZ_CHECK(answer->tau_nm.allFinite() && answer->reference.allFinite() &&
                        answer->z_hat.allFinite() && answer->e_hat2.allFinite() &&
                        answer->pose.allFinite() && answer->leader_pose.allFinite(),
                    "what the plant applies and the recorder records is finite");
  CONVOY_FUZZ_CHECK(answer->robot_id >= 0 && answer->leader_id >= 0,
                    "accepted robot ids fit an int");
}

void ReceiveAnswerBatch(const msg::AnswerBatch& sample) {
  // The recorder (recorder_app.cpp, Enqueue) refuses a batch beyond the IDL bound whole (the
  // type support does not enforce it: regressions/answer-batch-beyond-bound.cdr), and takes
  // each answer of the others as the agent wrote it (Handle).
  if (sample.answers().size() > msg::MAX_BATCH_ANSWERS) return;
  for (const msg::WheelTorques& answer : sample.answers()) ReceiveWheelTorques(answer);
}

void ReceivePoseFrame(const msg::PoseFrame& sample) {
  // The agent (agent_app.cpp, FrameOptions) refuses a frame beyond the IDL bound whole, and
  // takes each pose of the others as it takes a Pose.
  if (sample.poses().size() > msg::MAX_FRAME_POSES) return;
  for (const msg::Pose& pose : sample.poses()) ReceivePose(pose);
}

void ReceiveAgentStatus(const msg::AgentStatus& sample) {
  // The supervisor (supervisor_app.cpp, its status reader) and `convoy ctl` (ctl.cpp, WireText).
  convert::FromMsg(sample.role());
  convert::FromMsg(sample.mode());
  std::optional<convoy::control::StepStatus> status;
  convert::FromMsg(sample.step_status(), status);
  sample.divergence_cause().to_string();
}

void ReceiveCommand(const msg::Command& sample) {
  // The supervisor (supervisor_app.cpp, SupervisorApp::HandleCommand), on a fresh monitor.
  convoy::supervisor::HealthMonitor monitor = TheReceivers().Supervisor();
  const int robot_id = static_cast<int>(sample.target_robot_id());
  switch (sample.kind()) {
    case msg::COMMAND_SET_FORMATION: {
      std::string why;
      const std::optional<convoy::control::FormationReference> reference =
          convert::FromMsg(sample.formation(), &why);
      if (!reference) {
        CheckRefusalSaysWhy(why);
        break;
      }
      convoy::supervisor::FormationProblem(*reference);
      monitor.SetFormation(robot_id, *reference, sample.request_id());
      break;
    }
    case msg::COMMAND_REMOVE_ROBOT:
      monitor.Remove(robot_id, sample.request_id());
      break;
    case msg::COMMAND_REINSERT_ROBOT:
      monitor.Reinsert(robot_id, sample.request_id());
      break;
    default:
      break;  // refused with a command_rejected event
  }
}

void ReceiveRunEvent(const msg::RunEvent& sample) {
  std::string why;
  const std::optional<domain::RunEvent> event = convert::FromMsg(sample, &why);
  if (event) {
    CONVOY_FUZZ_CHECK(sample.kind().to_string() == domain::ToString(event->kind),
                      "an accepted event has a known kind");
    CONVOY_FUZZ_CHECK(event->robot_id >= 0, "an accepted robot id fits an int");
  } else {
    CheckRefusalSaysWhy(why);
  }
  // The supervisor reads a takeover's epoch, `convoy ctl` a command answer's.
  const std::string detail = sample.detail().to_string();
  for (const char* key : {"epoch", "changed", "request"}) {
    convoy::supervisor::DetailValue(detail, key);
  }
}

void ReceiveRecordSummary(const msg::RecordSummary& sample) {
  const std::set<int>& robot_ids = TheReceivers().robot_ids;
  std::string why;
  const std::optional<domain::RecordingSummary> recording =
      convert::FromMsg(sample, robot_ids, &why);
  if (!recording) {
    CheckRefusalSaysWhy(why);
    return;
  }
  CONVOY_FUZZ_CHECK(recording->ticks_written >= 0, "accepted counts are not negative");
  std::set<int> listed;
  for (const auto& [robot_id, gaps] : recording->gaps_per_robot) {
    CONVOY_FUZZ_CHECK(gaps >= 0, "accepted counts are not negative");
    listed.insert(robot_id);
  }
  CONVOY_FUZZ_CHECK(listed == robot_ids, "an accepted summary lists exactly the scenario's robots");
}

void ReceiveFormationReference(const msg::FormationReference& sample) {
  std::string why;
  const std::optional<convoy::control::FormationReference> reference =
      convert::FromMsg(sample, &why);
  if (!reference) {
    CheckRefusalSaysWhy(why);
    return;
  }
  convoy::supervisor::FormationProblem(*reference);
  EvaluateLikeTheController(*reference);
}

void ReceiveLeaderTrajectory(const msg::LeaderTrajectory& sample) {
  std::string why;
  const std::optional<convoy::control::Trajectory> trajectory = convert::FromMsg(sample, &why);
  if (!trajectory) {
    CheckRefusalSaysWhy(why);
    return;
  }
  EvaluateLikeTheController(*trajectory);
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int* /*argc*/, char*** /*argv*/) {
  TheReceivers();  // load the scenario before the first input (not inside its time limit)
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const WireType type = convoy::fuzz::kAllWireTypes[data[0] % convoy::fuzz::kWireTypeCount];
  const std::uint8_t* payload = data + 1;
  const std::size_t payload_size = size - 1;
  switch (type) {
    case WireType::kPose:
      ReceivePose(Receive<msg::Pose>(payload, payload_size));
      break;
    case WireType::kPoseFrame:
      ReceivePoseFrame(Receive<msg::PoseFrame>(payload, payload_size));
      break;
    case WireType::kWheelTorques:
      ReceiveWheelTorques(Receive<msg::WheelTorques>(payload, payload_size));
      break;
    case WireType::kAssignment:
      ReceiveAssignment(Receive<msg::Assignment>(payload, payload_size));
      break;
    case WireType::kAgentStatus:
      ReceiveAgentStatus(Receive<msg::AgentStatus>(payload, payload_size));
      break;
    case WireType::kCommand:
      ReceiveCommand(Receive<msg::Command>(payload, payload_size));
      break;
    case WireType::kRunEvent:
      ReceiveRunEvent(Receive<msg::RunEvent>(payload, payload_size));
      break;
    case WireType::kRecordSummary:
      ReceiveRecordSummary(Receive<msg::RecordSummary>(payload, payload_size));
      break;
    case WireType::kPlantStatus:
      Receive<msg::PlantStatus>(payload, payload_size);
      break;
    case WireType::kFormationReference:
      ReceiveFormationReference(
          ReceiveMember<msg::FormationReferencePubSubType>(payload, payload_size));
      break;
    case WireType::kLeaderTrajectory:
      ReceiveLeaderTrajectory(
          ReceiveMember<msg::LeaderTrajectoryPubSubType>(payload, payload_size));
      break;
    case WireType::kAnswerBatch:
      ReceiveAnswerBatch(Receive<msg::AnswerBatch>(payload, payload_size));
      break;
  }
  return 0;
}
