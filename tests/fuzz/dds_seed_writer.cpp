// Writes the seed corpus of fuzz_dds_samples: valid samples of every type it selects
// (dds_wire_types.hpp), each file the selector byte and then the payload as a DataWriter
// serializes it (encapsulation header + CDR), from paper-sim's convoy. Not a fuzz target and not
// a test: `tests/fuzz/run_fuzz.sh seeds` builds and runs it to refresh
// tests/fuzz/corpus/fuzz_dds_samples (after a change of convoy.idl, say).
// Usage: fuzz_dds_seed_writer DIR
#include <fastdds/rtps/common/SerializedPayload.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <stdexcept>
#include <string>

#include "convoy/control/trajectory.hpp"
#include "convoy/convert/wire.hpp"
#include "convoy/domain/assignment.hpp"
#include "convoy/domain/recording.hpp"
#include "convoy/domain/run_event.hpp"
#include "convoy/domain/torque_answer.hpp"
#include "convoy/msg/convoyPubSubTypes.h"
#include "convoy/scenario/scenario.hpp"
#include "dds_wire_types.hpp"

namespace {

namespace msg = convoy::msg;
namespace convert = convoy::convert;
namespace control = convoy::control;
namespace domain = convoy::domain;
using convoy::fuzz::WireType;

class SeedWriter {
 public:
  explicit SeedWriter(std::filesystem::path dir) : dir_(std::move(dir)) {
    std::filesystem::create_directories(dir_);
  }

  template <class PubSubType>
  void Write(WireType type, const std::string& variant, typename PubSubType::type sample) {
    PubSubType pub_sub_type;
    eprosima::fastrtps::rtps::SerializedPayload_t payload(
        pub_sub_type.getSerializedSizeProvider(&sample)());
    if (!pub_sub_type.serialize(&sample, &payload)) {
      throw std::runtime_error(std::string("cannot serialize the ") + ToString(type) + " seed");
    }
    const std::filesystem::path path =
        dir_ / (std::string(ToString(type)) + "-" + variant + ".cdr");
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.put(static_cast<char>(type));
    out.write(reinterpret_cast<const char*>(payload.data), payload.length);
    if (!out) throw std::runtime_error("cannot write " + path.string());
    ++written_;
  }

  int written() const { return written_; }

 private:
  std::filesystem::path dir_;
  int written_ = 0;
};

msg::Pose PoseOf(std::uint32_t robot_id, std::uint64_t tick, bool applied_tau_known) {
  msg::Pose pose;
  pose.robot_id(robot_id);
  pose.tick(tick);
  pose.stamp_ns(static_cast<std::int64_t>(tick) * 10'000'000);
  pose.x_m(0.85);
  pose.y_m(0.032);
  pose.theta_rad(0.01);
  pose.valid(true);
  pose.applied_tau_known(applied_tau_known);
  pose.applied_tau_nm({0.1, -0.2, 0.05});
  return pose;
}

control::Waypoints SomeWaypoints() {
  control::Waypoints waypoints;
  waypoints.points = {{0.0, control::Vec3(0.0, 0.0, 0.0)},
                      {5.0, control::Vec3(1.0, 0.5, 0.2)},
                      {10.0, control::Vec3(2.0, 0.0, 0.0)}};
  return waypoints;
}

void WriteSeeds(SeedWriter& seeds, const convoy::scenario::Scenario& scenario) {
  const int leader_id = scenario.RootId();
  const int follower_id = scenario.FollowersOf(leader_id).at(0);
  const control::FormationReference& formation = scenario.Robot(follower_id).formation;

  seeds.Write<msg::PosePubSubType>(WireType::kPose, "follower", PoseOf(follower_id, 5, true));
  seeds.Write<msg::PosePubSubType>(WireType::kPose, "leader", PoseOf(leader_id, 5, false));
  msg::PoseFrame frame;
  frame.tick(5);
  frame.poses().push_back(PoseOf(leader_id, 5, false));
  frame.poses().push_back(PoseOf(follower_id, 5, true));
  seeds.Write<msg::PoseFramePubSubType>(WireType::kPoseFrame, "leader_and_follower", frame);

  domain::TorqueAnswer answer;
  answer.robot_id = follower_id;
  answer.tick = 5;
  answer.tau_nm = control::Vec3(0.3, -0.1, 0.2);
  answer.role = domain::Role::kFollower;
  answer.leader_id = leader_id;
  answer.epoch = 1;
  answer.step_status = control::StepStatus::kOk;
  answer.reference = formation.offset;
  answer.pose = control::Vec3(0.85, 0.032, 0.0);
  answer.leader_pose = control::Vec3(1.0, 0.5, 0.1);
  seeds.Write<msg::WheelTorquesPubSubType>(WireType::kWheelTorques, "follower",
                                           convert::ToMsg(answer));
  msg::AnswerBatch batch;
  batch.sequence_number(7);
  batch.answers().push_back(convert::ToMsg(answer));
  answer.tick = 6;
  batch.answers().push_back(convert::ToMsg(answer));
  seeds.Write<msg::AnswerBatchPubSubType>(WireType::kAnswerBatch, "two_answers", batch);

  domain::Assignment leader;
  leader.role = domain::Role::kLeader;
  leader.trajectory = scenario.leader_trajectory;
  leader.epoch = 1;
  seeds.Write<msg::AssignmentPubSubType>(WireType::kAssignment, "leader",
                                         convert::ToMsg(leader_id, leader, 0));
  leader.trajectory = SomeWaypoints();
  seeds.Write<msg::AssignmentPubSubType>(WireType::kAssignment, "leader_waypoints",
                                         convert::ToMsg(leader_id, leader, 0));
  domain::Assignment follower;
  follower.role = domain::Role::kFollower;
  follower.leader_id = leader_id;
  follower.formation = formation;
  follower.epoch = 2;
  seeds.Write<msg::AssignmentPubSubType>(WireType::kAssignment, "follower",
                                         convert::ToMsg(follower_id, follower, 0));

  msg::AgentStatus status;
  status.robot_id(follower_id);
  status.tick(5);
  status.stamp_ns(50'000'000);
  status.mode(msg::MODE_RUNNING);
  status.step_status(msg::STEP_OK);
  status.role(msg::ROLE_FOLLOWER);
  status.leader_id(leader_id);
  status.assignment_epoch(2);
  status.divergence_cause("none");
  seeds.Write<msg::AgentStatusPubSubType>(WireType::kAgentStatus, "follower", status);

  msg::Command command;
  command.request_id(7);
  command.target_robot_id(follower_id);
  command.kind(msg::COMMAND_SET_FORMATION);
  command.formation(convert::ToMsg(formation));
  seeds.Write<msg::CommandPubSubType>(WireType::kCommand, "set_formation", command);
  command.kind(msg::COMMAND_REMOVE_ROBOT);
  seeds.Write<msg::CommandPubSubType>(WireType::kCommand, "remove", command);
  command.kind(msg::COMMAND_REINSERT_ROBOT);
  seeds.Write<msg::CommandPubSubType>(WireType::kCommand, "reinsert", command);

  domain::RunEvent event;
  event.t_s = 12.5;
  event.kind = domain::EventKind::kCommand;
  event.robot_id = follower_id;
  event.detail = "request=7 set-formation robot 2: epoch=3 changed=1";
  seeds.Write<msg::RunEventPubSubType>(WireType::kRunEvent, "command", convert::ToMsg(event));
  event.kind = domain::EventKind::kSupervisorTakeover;
  event.robot_id = 0;
  event.detail = "standby took over at epoch=5";
  seeds.Write<msg::RunEventPubSubType>(WireType::kRunEvent, "takeover", convert::ToMsg(event));

  domain::RecordingSummary recording;
  recording.record_path = "out/run.record";
  recording.ticks_written = 6000;
  for (const convoy::scenario::RobotConfig& robot : scenario.robots) {
    recording.gaps_per_robot[robot.id] = 0;
  }
  seeds.Write<msg::RecordSummaryPubSubType>(WireType::kRecordSummary, "complete",
                                            convert::ToMsg(recording));

  msg::PlantStatus plant;
  plant.tick(6000);
  plant.stamp_ns(60'000'000'000);
  plant.duration_s(60.0);
  plant.real_time_factor(12.0);
  plant.finished(true);
  seeds.Write<msg::PlantStatusPubSubType>(WireType::kPlantStatus, "finished", plant);

  control::FormationReference oscillating = formation;
  oscillating.amplitude = control::Vec3(0.1, 0.2, 0.0);
  oscillating.omega_rad_s = control::Vec3(0.5, 0.25, 0.0);
  seeds.Write<msg::FormationReferencePubSubType>(WireType::kFormationReference, "oscillating",
                                                 convert::ToMsg(oscillating));

  seeds.Write<msg::LeaderTrajectoryPubSubType>(WireType::kLeaderTrajectory, "lissajous",
                                               convert::ToMsg(scenario.leader_trajectory));
  seeds.Write<msg::LeaderTrajectoryPubSubType>(WireType::kLeaderTrajectory, "circle",
                                               convert::ToMsg(control::Circle{}));
  seeds.Write<msg::LeaderTrajectoryPubSubType>(
      WireType::kLeaderTrajectory, "line",
      convert::ToMsg(control::Line{control::Vec3(0.0, 0.0, 0.0), control::Vec3(0.1, 0.0, 0.0)}));
  seeds.Write<msg::LeaderTrajectoryPubSubType>(WireType::kLeaderTrajectory, "waypoints",
                                               convert::ToMsg(SomeWaypoints()));
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s DIR\n", argv[0]);
    return 2;
  }
  try {
    SeedWriter seeds(argv[1]);
    WriteSeeds(seeds, convoy::scenario::LoadScenario(CONVOY_SCENARIO_DIR "/paper-sim.pbtxt"));
    std::printf("fuzz_dds_seed_writer: %d seeds in %s\n", seeds.written(), argv[1]);
  } catch (const std::exception& error) {
    std::fprintf(stderr, "fuzz_dds_seed_writer: %s\n", error.what());
    return 1;
  }
  return 0;
}
