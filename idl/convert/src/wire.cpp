#include "convoy/convert/wire.hpp"

#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <type_traits>
#include <variant>

namespace convoy::convert {
namespace {

template <class... Ts>
struct Overloaded : Ts... {
  using Ts::operator()...;
};

bool Fail(std::string* why, std::string message) {
  if (why != nullptr) *why = std::move(message);
  return false;
}

// Runs a control-library Validate() (which throws) and turns its message into `why`.
template <class F>
bool Valid(std::string* why, const char* what, F&& validate) {
  try {
    validate();
    return true;
  } catch (const std::exception& error) {
    return Fail(why, std::string(what) + ": " + error.what());
  }
}

template <typename Array>
void CopyVec3(const control::Vec3& v, Array& out) {
  out[0] = v.x();
  out[1] = v.y();
  out[2] = v.z();
}

control::Vec3 Vec3Of(const std::array<double, 3>& v) { return {v[0], v[1], v[2]}; }

bool AllFinite(const control::Vec3& v) { return v.allFinite(); }

}  // namespace

msg::RobotRole ToMsg(domain::Role role) {
  switch (role) {
    case domain::Role::kLeader:
      return msg::ROLE_LEADER;
    case domain::Role::kFollower:
      return msg::ROLE_FOLLOWER;
    case domain::Role::kOut:
      return msg::ROLE_OUT;
  }
  return msg::ROLE_OUT;
}

std::optional<domain::Role> FromMsg(msg::RobotRole role) {
  switch (role) {
    case msg::ROLE_LEADER:
      return domain::Role::kLeader;
    case msg::ROLE_FOLLOWER:
      return domain::Role::kFollower;
    case msg::ROLE_OUT:
      return domain::Role::kOut;
  }
  return std::nullopt;
}

msg::AgentMode ToMsg(domain::AgentMode mode) {
  switch (mode) {
    case domain::AgentMode::kRunning:
      return msg::MODE_RUNNING;
    case domain::AgentMode::kSafeStop:
      return msg::MODE_SAFE_STOP;
    case domain::AgentMode::kWaitingAssignment:
      return msg::MODE_WAITING_ASSIGNMENT;
  }
  return msg::MODE_WAITING_ASSIGNMENT;
}

std::optional<domain::AgentMode> FromMsg(msg::AgentMode mode) {
  switch (mode) {
    case msg::MODE_RUNNING:
      return domain::AgentMode::kRunning;
    case msg::MODE_SAFE_STOP:
      return domain::AgentMode::kSafeStop;
    case msg::MODE_WAITING_ASSIGNMENT:
      return domain::AgentMode::kWaitingAssignment;
  }
  return std::nullopt;
}

msg::ControllerStepStatus ToMsg(std::optional<control::StepStatus> status) {
  if (!status) return msg::STEP_NOT_RUN;
  switch (*status) {
    case control::StepStatus::kOk:
      return msg::STEP_OK;
    case control::StepStatus::kInvalidMeasurement:
      return msg::STEP_INVALID_MEASUREMENT;
    case control::StepStatus::kDegenerateGeometry:
      return msg::STEP_DEGENERATE_GEOMETRY;
    case control::StepStatus::kStepMismatch:
      return msg::STEP_STEP_MISMATCH;
  }
  return msg::STEP_NOT_RUN;
}

bool FromMsg(msg::ControllerStepStatus wire, std::optional<control::StepStatus>& status) {
  switch (wire) {
    case msg::STEP_OK:
      status = control::StepStatus::kOk;
      return true;
    case msg::STEP_INVALID_MEASUREMENT:
      status = control::StepStatus::kInvalidMeasurement;
      return true;
    case msg::STEP_DEGENERATE_GEOMETRY:
      status = control::StepStatus::kDegenerateGeometry;
      return true;
    case msg::STEP_STEP_MISMATCH:
      status = control::StepStatus::kStepMismatch;
      return true;
    case msg::STEP_NOT_RUN:
      status.reset();
      return true;
  }
  return false;
}

msg::FormationReference ToMsg(const control::FormationReference& r) {
  msg::FormationReference m;
  m.d_m(r.offset[0]);
  m.alpha_rad(r.offset[1]);
  m.theta_rad(r.offset[2]);
  m.amplitude_d_m(r.amplitude[0]);
  m.amplitude_alpha_rad(r.amplitude[1]);
  m.amplitude_theta_rad(r.amplitude[2]);
  m.omega_d_rad_s(r.omega_rad_s[0]);
  m.omega_alpha_rad_s(r.omega_rad_s[1]);
  m.omega_theta_rad_s(r.omega_rad_s[2]);
  m.phase_d_rad(r.phase_rad[0]);
  m.phase_alpha_rad(r.phase_rad[1]);
  m.phase_theta_rad(r.phase_rad[2]);
  return m;
}

std::optional<control::FormationReference> FromMsg(const msg::FormationReference& m,
                                                   std::string* why) {
  control::FormationReference r;
  r.offset = control::Vec3(m.d_m(), m.alpha_rad(), m.theta_rad());
  r.amplitude = control::Vec3(m.amplitude_d_m(), m.amplitude_alpha_rad(), m.amplitude_theta_rad());
  r.omega_rad_s = control::Vec3(m.omega_d_rad_s(), m.omega_alpha_rad_s(), m.omega_theta_rad_s());
  r.phase_rad = control::Vec3(m.phase_d_rad(), m.phase_alpha_rad(), m.phase_theta_rad());
  if (!Valid(why, "formation", [&] { r.Validate(); })) return std::nullopt;
  return r;
}

msg::LeaderTrajectory ToMsg(const control::Trajectory& trajectory) {
  msg::LeaderTrajectory m;
  std::visit(Overloaded{
                 [&m](const control::Lissajous& l) {
                   m.kind(msg::TRAJECTORY_LISSAJOUS);
                   msg::LissajousTrajectory& w = m.lissajous();
                   w.center_x_m(l.center_x_m);
                   w.center_y_m(l.center_y_m);
                   w.amplitude_x_m(l.amplitude_x_m);
                   w.amplitude_y_m(l.amplitude_y_m);
                   w.omega_x_rad_s(l.omega_x_rad_s);
                   w.omega_y_rad_s(l.omega_y_rad_s);
                   w.phase_x_rad(l.phase_x_rad);
                   w.phase_y_rad(l.phase_y_rad);
                   w.theta_rad(l.theta_rad);
                 },
                 [&m](const control::Circle& c) {
                   m.kind(msg::TRAJECTORY_CIRCLE);
                   msg::CircleTrajectory& w = m.circle();
                   w.center_x_m(c.center_x_m);
                   w.center_y_m(c.center_y_m);
                   w.radius_m(c.radius_m);
                   w.omega_rad_s(c.omega_rad_s);
                   w.phase_rad(c.phase_rad);
                   w.theta_rad(c.theta_rad);
                 },
                 [&m](const control::Line& l) {
                   m.kind(msg::TRAJECTORY_LINE);
                   msg::LineTrajectory& w = m.line();
                   w.start_x_m(l.start[0]);
                   w.start_y_m(l.start[1]);
                   w.start_theta_rad(l.start[2]);
                   w.velocity_x_m_s(l.velocity[0]);
                   w.velocity_y_m_s(l.velocity[1]);
                   w.velocity_theta_rad_s(l.velocity[2]);
                 },
                 [&m](const control::Waypoints& p) {
                   if (p.points.size() > msg::MAX_WAYPOINTS) {
                     throw std::invalid_argument("waypoints trajectory: expected at most " +
                                                 std::to_string(msg::MAX_WAYPOINTS) +
                                                 " waypoints on the wire, got " +
                                                 std::to_string(p.points.size()));
                   }
                   m.kind(msg::TRAJECTORY_WAYPOINTS);
                   for (const control::Waypoints::Point& point : p.points) {
                     msg::Waypoint w;
                     w.t_s(point.t_s);
                     w.x_m(point.q[0]);
                     w.y_m(point.q[1]);
                     w.theta_rad(point.q[2]);
                     m.waypoints().push_back(w);
                   }
                 },
             },
             trajectory);
  return m;
}

std::optional<control::Trajectory> FromMsg(const msg::LeaderTrajectory& m, std::string* why) {
  control::Trajectory trajectory;
  switch (m.kind()) {
    case msg::TRAJECTORY_LISSAJOUS: {
      const msg::LissajousTrajectory& w = m.lissajous();
      trajectory = control::Lissajous{w.center_x_m(),    w.center_y_m(),    w.amplitude_x_m(),
                                      w.amplitude_y_m(), w.omega_x_rad_s(), w.omega_y_rad_s(),
                                      w.phase_x_rad(),   w.phase_y_rad(),   w.theta_rad()};
      break;
    }
    case msg::TRAJECTORY_CIRCLE: {
      const msg::CircleTrajectory& w = m.circle();
      trajectory = control::Circle{w.center_x_m(),  w.center_y_m(), w.radius_m(),
                                   w.omega_rad_s(), w.phase_rad(),  w.theta_rad()};
      break;
    }
    case msg::TRAJECTORY_LINE: {
      const msg::LineTrajectory& w = m.line();
      trajectory = control::Line{
          control::Vec3(w.start_x_m(), w.start_y_m(), w.start_theta_rad()),
          control::Vec3(w.velocity_x_m_s(), w.velocity_y_m_s(), w.velocity_theta_rad_s())};
      break;
    }
    case msg::TRAJECTORY_WAYPOINTS: {
      control::Waypoints waypoints;
      for (const msg::Waypoint& w : m.waypoints()) {
        waypoints.points.push_back({w.t_s(), control::Vec3(w.x_m(), w.y_m(), w.theta_rad())});
      }
      trajectory = std::move(waypoints);
      break;
    }
    default:
      Fail(why, "trajectory kind: expected LISSAJOUS, CIRCLE, LINE or WAYPOINTS, got " +
                    std::to_string(static_cast<int>(m.kind())));
      return std::nullopt;
  }
  if (!Valid(why, "trajectory", [&] { control::Validate(trajectory); })) return std::nullopt;
  return trajectory;
}

msg::Assignment ToMsg(int robot_id, const domain::Assignment& a, std::int64_t time_origin_ns) {
  msg::Assignment m;
  m.robot_id(static_cast<std::uint32_t>(robot_id));
  m.epoch(a.epoch);
  m.role(ToMsg(a.role));
  m.leader_id(static_cast<std::uint32_t>(a.leader_id));
  m.time_origin_ns(time_origin_ns);
  m.formation(ToMsg(a.formation));
  m.trajectory(ToMsg(a.trajectory));
  return m;
}

std::optional<domain::Assignment> FromMsg(const msg::Assignment& m, std::string* why) {
  domain::Assignment a;
  const std::optional<domain::Role> role = FromMsg(m.role());
  if (!role) {
    Fail(why, "assignment role: expected LEADER, FOLLOWER or OUT, got " +
                  std::to_string(static_cast<int>(m.role())));
    return std::nullopt;
  }
  a.role = *role;
  if (m.epoch() > domain::kMaxAssignmentEpoch) {
    Fail(why, "assignment epoch: " + std::to_string(m.epoch()) + " is above " +
                  std::to_string(domain::kMaxAssignmentEpoch) +
                  ", the highest a supervisor assigns (a forged or corrupt sample)");
    return std::nullopt;
  }
  a.epoch = m.epoch();
  if (a.role == domain::Role::kFollower) {
    if (m.leader_id() == 0 || m.leader_id() == m.robot_id()) {
      Fail(why, "assignment leader_id: expected another robot's id, got " +
                    std::to_string(m.leader_id()));
      return std::nullopt;
    }
    a.leader_id = static_cast<int>(m.leader_id());
    std::optional<control::FormationReference> formation = FromMsg(m.formation(), why);
    if (!formation) return std::nullopt;
    a.formation = *formation;
  } else if (a.role == domain::Role::kLeader) {
    std::optional<control::Trajectory> trajectory = FromMsg(m.trajectory(), why);
    if (!trajectory) return std::nullopt;
    a.trajectory = std::move(*trajectory);
  }
  return a;
}

msg::WheelTorques ToMsg(const domain::TorqueAnswer& answer) {
  msg::WheelTorques m;
  m.robot_id(static_cast<std::uint32_t>(answer.robot_id));
  m.tick(answer.tick);
  m.tau1_nm(answer.tau_nm.x());
  m.tau2_nm(answer.tau_nm.y());
  m.tau3_nm(answer.tau_nm.z());
  m.role(ToMsg(answer.role));
  m.leader_id(static_cast<std::uint32_t>(answer.leader_id));
  m.assignment_epoch(answer.epoch);
  m.step_status(ToMsg(answer.step_status));
  m.saturated(answer.saturated);
  CopyVec3(answer.reference, m.reference());
  CopyVec3(answer.z_hat, m.z_hat());
  CopyVec3(answer.e_hat2, m.e_hat2());
  CopyVec3(answer.pose, m.pose());
  CopyVec3(answer.leader_pose, m.leader_pose());
  return m;
}

std::optional<domain::TorqueAnswer> FromMsg(const msg::WheelTorques& m, std::string* why) {
  domain::TorqueAnswer a;
  if (m.robot_id() > static_cast<std::uint32_t>(std::numeric_limits<int>::max()) ||
      m.leader_id() > static_cast<std::uint32_t>(std::numeric_limits<int>::max())) {
    Fail(why, "robot_id or leader_id: expected at most 2^31 - 1");
    return std::nullopt;
  }
  const std::optional<domain::Role> role = FromMsg(m.role());
  if (!role) {
    Fail(why, "role: expected ROLE_LEADER, ROLE_FOLLOWER or ROLE_OUT, got " +
                  std::to_string(static_cast<int>(m.role())));
    return std::nullopt;
  }
  std::optional<control::StepStatus> status;
  if (!FromMsg(m.step_status(), status)) {
    Fail(why, "step_status: expected a ControllerStepStatus, got " +
                  std::to_string(static_cast<int>(m.step_status())));
    return std::nullopt;
  }
  a.robot_id = static_cast<int>(m.robot_id());
  a.tick = m.tick();
  a.tau_nm = control::Vec3(m.tau1_nm(), m.tau2_nm(), m.tau3_nm());
  a.role = *role;
  a.leader_id = static_cast<int>(m.leader_id());
  a.epoch = m.assignment_epoch();
  a.step_status = status;
  a.saturated = m.saturated();
  a.reference = Vec3Of(m.reference());
  a.z_hat = Vec3Of(m.z_hat());
  a.e_hat2 = Vec3Of(m.e_hat2());
  a.pose = Vec3Of(m.pose());
  a.leader_pose = Vec3Of(m.leader_pose());
  if (!AllFinite(a.tau_nm) || !AllFinite(a.reference) || !AllFinite(a.z_hat) ||
      !AllFinite(a.e_hat2) || !AllFinite(a.pose) || !AllFinite(a.leader_pose)) {
    Fail(why, "torques, reference, estimates and poses: expected finite values, got NaN or inf");
    return std::nullopt;
  }
  return a;
}

msg::RunEvent ToMsg(const domain::RunEvent& event) {
  msg::RunEvent m;
  m.stamp_ns(std::llround(event.t_s * 1e9));
  m.kind(std::string(domain::ToString(event.kind)).substr(0, 31));
  m.robot_id(static_cast<std::uint32_t>(event.robot_id));
  m.detail(event.detail.substr(0, 255));
  return m;
}

std::optional<domain::RunEvent> FromMsg(const msg::RunEvent& m, std::string* why) {
  const std::optional<domain::EventKind> kind = domain::EventKindFromString(m.kind().to_string());
  if (!kind) {
    Fail(why, "kind: expected a known event kind, got '" + m.kind().to_string() + "'");
    return std::nullopt;
  }
  if (m.robot_id() > static_cast<std::uint32_t>(std::numeric_limits<int>::max())) {
    Fail(why, "robot_id: expected at most 2^31 - 1, got " + std::to_string(m.robot_id()));
    return std::nullopt;
  }
  domain::RunEvent event;
  event.t_s = static_cast<double>(m.stamp_ns()) / 1e9;
  event.kind = *kind;
  event.robot_id = static_cast<int>(m.robot_id());
  event.detail = m.detail().to_string();
  return event;
}

msg::RecordSummary ToMsg(const domain::RecordingSummary& recording) {
  msg::RecordSummary m;
  m.record_path(recording.record_path.substr(0, 1024));
  m.ticks_written(recording.ticks_written);
  for (const auto& [id, gaps] : recording.gaps_per_robot) {
    if (m.gaps_per_robot().size() >= msg::MAX_RECORDED_ROBOTS) break;
    msg::RecordedRobotGaps robot_gaps;
    robot_gaps.robot_id(static_cast<std::uint32_t>(id));
    robot_gaps.gaps(gaps);
    m.gaps_per_robot().push_back(robot_gaps);
  }
  return m;
}

std::optional<domain::RecordingSummary> FromMsg(const msg::RecordSummary& message,
                                                const std::set<int>& robot_ids, std::string* why) {
  domain::RecordingSummary recording;
  recording.recorder = "convoy-record";
  recording.record_path = message.record_path().to_string();
  recording.ticks_written = message.ticks_written();
  if (recording.ticks_written < 0) {
    Fail(why, "ticks_written: expected >= 0, got " + std::to_string(recording.ticks_written));
    return std::nullopt;
  }
  for (const msg::RecordedRobotGaps& gaps : message.gaps_per_robot()) {
    const auto id = static_cast<std::int64_t>(gaps.robot_id());
    if (id > std::numeric_limits<int>::max() || robot_ids.count(static_cast<int>(id)) == 0) {
      Fail(why, "gaps_per_robot: robot " + std::to_string(id) + " is not in the scenario");
      return std::nullopt;
    }
    if (gaps.gaps() < 0) {
      Fail(why, "gaps_per_robot: robot " + std::to_string(id) + ": expected gaps >= 0, got " +
                    std::to_string(gaps.gaps()));
      return std::nullopt;
    }
    if (!recording.gaps_per_robot.emplace(static_cast<int>(id), gaps.gaps()).second) {
      Fail(why, "gaps_per_robot: robot " + std::to_string(id) + " listed twice");
      return std::nullopt;
    }
  }
  for (int id : robot_ids) {
    if (recording.gaps_per_robot.count(id) == 0) {
      Fail(why, "gaps_per_robot: robot " + std::to_string(id) + " missing");
      return std::nullopt;
    }
  }
  return recording;
}

}  // namespace convoy::convert
