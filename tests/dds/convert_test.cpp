// Wire <-> struct conversions: every field survives a round trip, and bad samples are refused
// with a reason instead of reaching a controller.
#include "convoy/convert/wire.hpp"

#include <gtest/gtest.h>

#include <limits>

#include "convoy/convert/record.hpp"

namespace convoy::convert {
namespace {

using control::Vec3;

domain::Assignment Follower() {
  domain::Assignment a;
  a.role = domain::Role::kFollower;
  a.leader_id = 4;
  a.epoch = 9;
  a.formation.offset = Vec3(0.5, -0.3, 0.1);
  a.formation.amplitude = Vec3(0.1, 0.2, 0.0);
  a.formation.omega_rad_s = Vec3(0.5, 0.25, 0.0);
  a.formation.phase_rad = Vec3(1.0, 0.0, 2.0);
  return a;
}

TEST(Convert, FollowerAssignmentRoundTrip) {
  const domain::Assignment sent = Follower();
  const msg::Assignment wire = ToMsg(5, sent, 123);
  EXPECT_EQ(wire.robot_id(), 5u);
  EXPECT_EQ(wire.time_origin_ns(), 123);
  std::string why;
  const std::optional<domain::Assignment> back = FromMsg(wire, &why);
  ASSERT_TRUE(back) << why;
  EXPECT_EQ(back->role, domain::Role::kFollower);
  EXPECT_EQ(back->leader_id, 4);
  EXPECT_EQ(back->epoch, 9u);
  EXPECT_EQ(back->formation.offset, sent.formation.offset);
  EXPECT_EQ(back->formation.amplitude, sent.formation.amplitude);
  EXPECT_EQ(back->formation.omega_rad_s, sent.formation.omega_rad_s);
  EXPECT_EQ(back->formation.phase_rad, sent.formation.phase_rad);
}

TEST(Convert, EveryTrajectoryKindRoundTrips) {
  control::Waypoints waypoints;
  waypoints.points = {{0.0, Vec3(0, 0, 0)}, {2.0, Vec3(1, 0.5, 0.2)}, {5.0, Vec3(2, 2, 0)}};
  const control::Trajectory trajectories[] = {
      control::Lissajous{0.1, 0.2, 1.0, 0.8, 0.2, 0.4, 0.3, 0.6, 0.05},
      control::Circle{0.5, -0.5, 0.5, 0.3, 1.0, 0.2},
      control::Line{Vec3(1, 2, 0.3), Vec3(0.1, -0.2, 0.01)},
      waypoints,
  };
  for (const control::Trajectory& trajectory : trajectories) {
    domain::Assignment leader;
    leader.role = domain::Role::kLeader;
    leader.trajectory = trajectory;
    std::string why;
    const std::optional<domain::Assignment> back = FromMsg(ToMsg(1, leader, 0), &why);
    ASSERT_TRUE(back) << why;
    ASSERT_EQ(back->trajectory.index(), trajectory.index());
    for (double t : {0.0, 1.3, 4.0, 7.5}) {
      const control::Reference a = control::Evaluate(trajectory, t);
      const control::Reference b = control::Evaluate(back->trajectory, t);
      EXPECT_EQ(a.q, b.q) << "kind " << trajectory.index() << " t " << t;
      EXPECT_EQ(a.qd, b.qd);
      EXPECT_EQ(a.qdd, b.qdd);
    }
  }
}

TEST(Convert, RejectsBadSamplesWithAReason) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::string why;

  msg::Assignment bad_role = ToMsg(2, Follower(), 0);
  bad_role.role(static_cast<msg::RobotRole>(7));
  EXPECT_FALSE(FromMsg(bad_role, &why));
  EXPECT_NE(why.find("role"), std::string::npos) << why;

  msg::Assignment nan_distance = ToMsg(2, Follower(), 0);
  nan_distance.formation().d_m(nan);
  EXPECT_FALSE(FromMsg(nan_distance, &why));
  EXPECT_NE(why.find("formation"), std::string::npos) << why;

  msg::Assignment amplitude_too_big = ToMsg(2, Follower(), 0);
  amplitude_too_big.formation().amplitude_d_m(0.6);  // d* = 0.5: d*(t) would cross 0
  EXPECT_FALSE(FromMsg(amplitude_too_big, &why));

  msg::Assignment self_leader = ToMsg(4, Follower(), 0);  // robot 4 following 4
  EXPECT_FALSE(FromMsg(self_leader, &why));
  EXPECT_NE(why.find("leader_id"), std::string::npos) << why;

  domain::Assignment leader;
  leader.role = domain::Role::kLeader;
  leader.trajectory = control::Circle{};
  msg::Assignment bad_radius = ToMsg(1, leader, 0);
  bad_radius.trajectory().circle().radius_m(-1.0);
  EXPECT_FALSE(FromMsg(bad_radius, &why));
  EXPECT_NE(why.find("radius"), std::string::npos) << why;

  msg::Assignment bad_kind = ToMsg(1, leader, 0);
  bad_kind.trajectory().kind(static_cast<msg::TrajectoryKind>(11));
  EXPECT_FALSE(FromMsg(bad_kind, &why));
  EXPECT_NE(why.find("kind"), std::string::npos) << why;

  control::Waypoints backwards;
  backwards.points = {{1.0, Vec3::Zero()}, {0.5, Vec3::Ones()}};
  leader.trajectory = control::Waypoints{{{0.0, Vec3::Zero()}}};
  msg::Assignment unordered = ToMsg(1, leader, 0);
  unordered.trajectory().waypoints().clear();
  for (const auto& p : backwards.points) {
    msg::Waypoint w;
    w.t_s(p.t_s);
    unordered.trajectory().waypoints().push_back(w);
  }
  EXPECT_FALSE(FromMsg(unordered, &why));
  EXPECT_NE(why.find("increasing"), std::string::npos) << why;
}

TEST(Convert, AssignmentEpochsAboveAnySupervisorsAreRefused) {
  // An epoch of 2^32 - 1 would pin its robot for good: no supervisor's could exceed it.
  std::string why;
  msg::Assignment highest = ToMsg(2, Follower(), 0);
  highest.epoch(domain::kMaxAssignmentEpoch);
  ASSERT_TRUE(FromMsg(highest, &why)) << why;
  msg::Assignment above = highest;
  above.epoch(domain::kMaxAssignmentEpoch + 1);
  EXPECT_FALSE(FromMsg(above, &why));
  msg::Assignment last = highest;
  last.epoch(std::numeric_limits<std::uint32_t>::max());
  why.clear();
  EXPECT_FALSE(FromMsg(last, &why));
  EXPECT_NE(why.find("epoch: 4294967295 is above 2147483647"), std::string::npos) << why;
}

TEST(Convert, OutAssignmentNeedsNoReferences) {
  domain::Assignment out;
  out.role = domain::Role::kOut;
  msg::Assignment wire = ToMsg(3, out, 0);
  wire.formation().d_m(std::numeric_limits<double>::quiet_NaN());  // unused for OUT
  std::string why;
  const auto back = FromMsg(wire, &why);
  ASSERT_TRUE(back) << why;
  EXPECT_EQ(back->role, domain::Role::kOut);
}

TEST(Convert, TooManyWaypointsIsASetupError) {
  control::Waypoints many;
  for (unsigned i = 0; i <= msg::MAX_WAYPOINTS; ++i)
    many.points.push_back({double(i), Vec3::Zero()});
  domain::Assignment leader;
  leader.role = domain::Role::kLeader;
  leader.trajectory = many;
  EXPECT_THROW(ToMsg(1, leader, 0), std::invalid_argument);
}

TEST(Convert, EnumsMapBothWays) {
  for (domain::Role role : {domain::Role::kLeader, domain::Role::kFollower, domain::Role::kOut}) {
    EXPECT_EQ(FromMsg(ToMsg(role)), role);
  }
  EXPECT_EQ(ToMsg(std::optional(control::StepStatus::kDegenerateGeometry)),
            msg::STEP_DEGENERATE_GEOMETRY);
  EXPECT_EQ(ToMsg(std::optional(control::StepStatus::kOk)), msg::STEP_OK);
}

domain::TorqueAnswer SomeAnswer() {
  domain::TorqueAnswer a;
  a.robot_id = 3;
  a.tick = 41;
  a.tau_nm = {0.1, -0.2, 0.3};
  a.role = domain::Role::kFollower;
  a.leader_id = 2;
  a.epoch = 5;
  a.step_status = control::StepStatus::kDegenerateGeometry;
  a.saturated = true;
  a.reference = {0.4, 0.7, 0.0};
  a.z_hat = {1, 2, 3};
  a.e_hat2 = {4, 5, 6};
  a.pose = {7, 8, 9};
  a.leader_pose = {10, 11, 12};
  return a;
}

TEST(Convert, TorqueAnswerRoundTripsEveryField) {
  const domain::TorqueAnswer sent = SomeAnswer();
  std::string why;
  const std::optional<domain::TorqueAnswer> back = FromMsg(ToMsg(sent), &why);
  ASSERT_TRUE(back) << why;
  EXPECT_EQ(back->robot_id, sent.robot_id);
  EXPECT_EQ(back->tick, sent.tick);
  EXPECT_EQ(back->tau_nm, sent.tau_nm);
  EXPECT_EQ(back->role, sent.role);
  EXPECT_EQ(back->leader_id, sent.leader_id);
  EXPECT_EQ(back->epoch, sent.epoch);
  EXPECT_EQ(back->step_status, sent.step_status);
  EXPECT_EQ(back->saturated, sent.saturated);
  EXPECT_EQ(back->reference, sent.reference);
  EXPECT_EQ(back->z_hat, sent.z_hat);
  EXPECT_EQ(back->e_hat2, sent.e_hat2);
  EXPECT_EQ(back->pose, sent.pose);
  EXPECT_EQ(back->leader_pose, sent.leader_pose);
}

TEST(Convert, TorqueAnswerRejectsNonFiniteValuesAndUnknownEnums) {
  std::string why;
  msg::WheelTorques nan_torque = ToMsg(SomeAnswer());
  nan_torque.tau2_nm(std::numeric_limits<double>::quiet_NaN());
  EXPECT_FALSE(FromMsg(nan_torque, &why));
  EXPECT_NE(why.find("finite"), std::string::npos) << why;
  msg::WheelTorques inf_pose = ToMsg(SomeAnswer());
  inf_pose.leader_pose()[1] = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(FromMsg(inf_pose, &why));
  msg::WheelTorques bad_role = ToMsg(SomeAnswer());
  bad_role.role(static_cast<msg::RobotRole>(17));
  EXPECT_FALSE(FromMsg(bad_role, &why));
  EXPECT_NE(why.find("role"), std::string::npos) << why;
  msg::WheelTorques bad_status = ToMsg(SomeAnswer());
  bad_status.step_status(static_cast<msg::ControllerStepStatus>(17));
  EXPECT_FALSE(FromMsg(bad_status, &why));
  EXPECT_NE(why.find("step_status"), std::string::npos) << why;
}

TEST(Convert, RobotTickRoundTripsThroughTheRecord) {
  domain::RobotTick sent;
  sent.t_s = 2.5;
  sent.robot_id = 4;
  sent.role = domain::Role::kLeader;
  sent.leader_id = 0;
  sent.q = {1, 2, 3};
  sent.reference = {4, 5, 6};
  sent.error = {7, 8, 9};
  sent.tau_nm = {0.1, 0.2, 0.3};
  sent.z_hat = {10, 11, 12};
  sent.e_hat2 = {13, 14, 15};
  sent.saturated = true;
  sent.status = std::nullopt;  // no step ran: STEP_STATUS_UNSPECIFIED
  record::proto::RobotTick wire;
  ToProto(sent, &wire);
  EXPECT_EQ(wire.step_status(), record::proto::STEP_STATUS_UNSPECIFIED);
  const std::optional<domain::RobotTick> back = FromProto(wire, 2.5);
  ASSERT_TRUE(back);
  EXPECT_EQ(back->t_s, sent.t_s);
  EXPECT_EQ(back->robot_id, sent.robot_id);
  EXPECT_EQ(back->role, sent.role);
  EXPECT_EQ(back->q, sent.q);
  EXPECT_EQ(back->reference, sent.reference);
  EXPECT_EQ(back->error, sent.error);
  EXPECT_EQ(back->tau_nm, sent.tau_nm);
  EXPECT_EQ(back->z_hat, sent.z_hat);
  EXPECT_EQ(back->e_hat2, sent.e_hat2);
  EXPECT_EQ(back->saturated, sent.saturated);
  EXPECT_EQ(back->status, sent.status);
}

}  // namespace
}  // namespace convoy::convert
