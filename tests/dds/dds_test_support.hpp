#pragma once
// Helpers shared by the DDS tests: a DDS domain of its own per test, robot ids unlikely to
// collide with another process on the same domain, polling with a timeout, filled samples.
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "convoy/dds/edge.hpp"
#include "convoy/msg/convoy.h"

namespace convoy::dds::testing {

// A domain id in 150..229 from the process id: ctest runs each test in its own process, so
// concurrent tests land on different domains (and consecutive calls in one process differ).
// A DDS domain of this test process's own: claimed host-wide (convoy::dds::DomainClaim), so
// tests running at the same time never share a domain; held until the process exits.
inline uint32_t TestDomainId() {
  static std::mutex mutex;
  static std::vector<convoy::dds::DomainClaim> claims;
  std::lock_guard lock(mutex);
  claims.push_back(convoy::dds::DomainClaim::ClaimFree(150, 229, static_cast<uint32_t>(getpid())));
  return claims.back().domain_id();
}

// Robot ids specific to this process, so a stray sample from another test on the same domain
// cannot pass for ours. index < 100.
inline RobotId TestRobotId(int index) {
  return 100000 + static_cast<RobotId>(getpid() % 100000) * 100 + static_cast<RobotId>(index);
}

inline ParticipantConfig TestParticipantConfig(
    uint32_t domain_id, const std::string& name,
    const std::string& profile = kDefaultParticipantProfile) {
  ParticipantConfig config;
  config.domain_id = domain_id;
  config.profiles_file = ResolveProfilesFile();
  config.participant_profile = profile;
  config.name = name;
  return config;
}

template <typename Predicate>
bool WaitUntil(Predicate&& predicate, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!predicate()) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return true;
}

inline msg::FormationReference MakeFormation(double seed) {
  msg::FormationReference formation;
  formation.d_m(0.4 + seed);
  formation.alpha_rad(0.785 + seed);
  formation.theta_rad(-0.1 + seed);
  formation.amplitude_d_m(0.05 + seed);
  formation.amplitude_alpha_rad(0.06 + seed);
  formation.amplitude_theta_rad(0.07 + seed);
  formation.omega_d_rad_s(0.2 + seed);
  formation.omega_alpha_rad_s(0.3 + seed);
  formation.omega_theta_rad_s(0.4 + seed);
  formation.phase_d_rad(1.1 + seed);
  formation.phase_alpha_rad(1.2 + seed);
  formation.phase_theta_rad(1.3 + seed);
  return formation;
}

inline msg::Pose MakePose(RobotId robot_id, uint64_t tick) {
  msg::Pose pose;
  pose.robot_id(robot_id);
  pose.tick(tick);
  pose.stamp_ns(static_cast<int64_t>(tick) * 10'000'000 + 123);
  pose.x_m(1.25 + static_cast<double>(tick));
  pose.y_m(-2.5);
  pose.theta_rad(0.75);
  pose.valid(true);
  return pose;
}

inline msg::WheelTorques MakeTorques(RobotId robot_id, uint64_t tick) {
  msg::WheelTorques torques;
  torques.robot_id(robot_id);
  torques.tick(tick);
  torques.tau1_nm(0.125);
  torques.tau2_nm(-0.25);
  torques.tau3_nm(0.5 + static_cast<double>(tick));
  torques.role(msg::ROLE_FOLLOWER);
  torques.leader_id(robot_id + 1);
  torques.assignment_epoch(7);
  torques.step_status(msg::STEP_DEGENERATE_GEOMETRY);
  torques.saturated(true);
  torques.reference({0.4, 0.785, -0.1});
  torques.z_hat({4.0, -2.5, 1e-9});
  torques.e_hat2({-0.01, 0.02, 3.0});
  return torques;
}

inline msg::Assignment MakeAssignment(RobotId robot_id, uint32_t epoch) {
  msg::Assignment assignment;
  assignment.robot_id(robot_id);
  assignment.epoch(epoch);
  assignment.role(msg::ROLE_FOLLOWER);
  assignment.leader_id(robot_id - 1);
  assignment.time_origin_ns(5'000'000'000);
  assignment.formation(MakeFormation(0.01 * epoch));
  msg::LeaderTrajectory& trajectory = assignment.trajectory();
  trajectory.kind(msg::TRAJECTORY_WAYPOINTS);
  trajectory.lissajous().center_x_m(0.1);
  trajectory.lissajous().center_y_m(0.2);
  trajectory.lissajous().amplitude_x_m(1.0);
  trajectory.lissajous().amplitude_y_m(1.5);
  trajectory.lissajous().omega_x_rad_s(0.21);
  trajectory.lissajous().omega_y_rad_s(0.42);
  trajectory.lissajous().phase_x_rad(0.3);
  trajectory.lissajous().phase_y_rad(0.4);
  trajectory.lissajous().theta_rad(0.5);
  trajectory.circle().center_x_m(-1.0);
  trajectory.circle().center_y_m(-2.0);
  trajectory.circle().radius_m(0.5);
  trajectory.circle().omega_rad_s(0.2);
  trajectory.circle().phase_rad(0.1);
  trajectory.circle().theta_rad(-0.3);
  trajectory.line().start_x_m(3.0);
  trajectory.line().start_y_m(4.0);
  trajectory.line().start_theta_rad(0.6);
  trajectory.line().velocity_x_m_s(0.1);
  trajectory.line().velocity_y_m_s(-0.1);
  trajectory.line().velocity_theta_rad_s(0.01);
  for (int i = 0; i < 3; ++i) {
    msg::Waypoint waypoint;
    waypoint.t_s(2.0 * i);
    waypoint.x_m(0.5 * i);
    waypoint.y_m(-0.5 * i);
    waypoint.theta_rad(0.1 * i);
    trajectory.waypoints().push_back(waypoint);
  }
  return assignment;
}

inline msg::AgentStatus MakeStatus(RobotId robot_id, uint64_t tick) {
  msg::AgentStatus status;
  status.robot_id(robot_id);
  status.tick(tick);
  status.stamp_ns(static_cast<int64_t>(tick) * 10'000'000);
  status.mode(msg::MODE_SAFE_STOP);
  status.step_status(msg::STEP_DEGENERATE_GEOMETRY);
  status.role(msg::ROLE_FOLLOWER);
  status.leader_id(robot_id - 1);
  status.assignment_epoch(7);
  status.e({0.01, -0.02, 0.03});
  status.e_hat2({0.1, -0.2, 0.3});
  status.z_hat({1.0, -2.0, 3.0});
  status.tau_nm({0.4, -0.5, 0.6});
  status.saturated(true);
  status.loop_time_ns(12'345);
  status.rejected_nan_count(1);
  status.rejected_inf_count(2);
  status.rejected_out_of_range_count(3);
  status.rejected_stale_count(4);
  return status;
}

inline msg::Command MakeCommand(RobotId target_robot_id, uint64_t request_id) {
  msg::Command command;
  command.request_id(request_id);
  command.target_robot_id(target_robot_id);
  command.kind(msg::COMMAND_SET_FORMATION);
  command.formation(MakeFormation(0.5));
  return command;
}

}  // namespace convoy::dds::testing
