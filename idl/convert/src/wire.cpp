#include "convoy/convert/wire.hpp"

#include <cmath>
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

msg::ControllerStepStatus ToMsg(control::StepStatus status) {
  switch (status) {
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

}  // namespace convoy::convert
