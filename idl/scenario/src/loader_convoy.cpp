// The convoy's blocks of a scenario, each resolved from its protobuf message and checked at its
// position in the text: robots (over robot_defaults) and their topology, the leader
// trajectory, the controller. The world's blocks: loader_world.cpp.
#include "loader_parts.hpp"

namespace convoy::scenario::loader {

// ---------------------------------------------------------------------------------------------
// Robots

// Fields written in `model` override `base`.
control::OmniParams ResolveModel(const Node& node, const proto::RobotModel& model,
                                 control::OmniParams base) {
  auto positive = [&](std::string_view field, bool present, double value, double& target,
                      std::string_view what) {
    if (!present) return;
    RequirePositive(node, field, value, what);
    target = value;
  };
  positive("mass_kg", model.has_mass_kg(), model.mass_kg(), base.mass_kg, "a mass (kg)");
  positive("wheel_radius_m", model.has_wheel_radius_m(), model.wheel_radius_m(),
           base.wheel_radius_m, "a wheel radius (m)");
  positive("center_to_wheel_m", model.has_center_to_wheel_m(), model.center_to_wheel_m(),
           base.center_to_wheel_m, "a centre-to-wheel distance (m)");
  positive("wheel_inertia_kgm2", model.has_wheel_inertia_kgm2(), model.wheel_inertia_kgm2(),
           base.wheel_inertia_kgm2, "an inertia (kg m^2)");
  positive("body_inertia_kgm2", model.has_body_inertia_kgm2(), model.body_inertia_kgm2(),
           base.body_inertia_kgm2, "an inertia (kg m^2)");
  positive("torque_limit_nm", model.has_torque_limit_nm(), model.torque_limit_nm(),
           base.torque_limit_nm, "a torque limit (N m)");
  if (model.has_wheel_offset_rad()) {
    const double delta = model.wheel_offset_rad();
    // Only wheels 120 degrees apart (delta = pi/6) give the constant diagonal M of Eq. 1.
    if (!(std::abs(delta - kPi / 6.0) <= 1e-9)) {
      node.Fail("wheel_offset_rad",
                "expected pi/6 = 0.5235987755982988 rad (wheels 120 degrees apart), got " +
                    Number(delta));
    }
    base.wheel_offset_rad = delta;
  }
  ValidateWithControl(node, [&] { base.Validate(); });
  return base;
}

// Fields written in `formation` override `base`; an oscillation block replaces that component's
// sinusoid.
control::FormationReference ResolveFormation(const Node& node,
                                             const proto::FormationReference& formation,
                                             control::FormationReference base) {
  if (formation.has_d_m()) base.offset[0] = formation.d_m();
  if (formation.has_alpha_rad()) base.offset[1] = formation.alpha_rad();
  if (formation.has_theta_rad()) base.offset[2] = formation.theta_rad();
  const proto::Sinusoid* oscillations[3] = {
      formation.has_d_oscillation() ? &formation.d_oscillation() : nullptr,
      formation.has_alpha_oscillation() ? &formation.alpha_oscillation() : nullptr,
      formation.has_theta_oscillation() ? &formation.theta_oscillation() : nullptr};
  for (int i = 0; i < 3; ++i) {
    if (oscillations[i] == nullptr) continue;
    base.amplitude[i] = oscillations[i]->amplitude();
    base.omega_rad_s[i] = oscillations[i]->omega_rad_s();
    base.phase_rad[i] = oscillations[i]->phase_rad();
  }
  // d*(t) = d_m + a sin(...) must stay > 0 (A_F is singular at d = 0, Eq. 7).
  const double d_min = base.offset[0] - std::abs(base.amplitude[0]);
  if (!(d_min > 0.0)) {
    const std::string problem = "expected d_m > |d_oscillation.amplitude| (d*(t) > 0), got d_m = " +
                                Number(base.offset[0]) + " m and amplitude " +
                                Number(base.amplitude[0]) + " m";
    if (formation.has_d_oscillation()) node.Child("d_oscillation").Fail("amplitude", problem);
    node.Fail("d_m", problem);
  }
  ValidateWithControl(node, [&] { base.Validate(); });
  return base;
}

Disturbance ResolveDisturbance(const Node& node, const proto::Disturbance& disturbance) {
  Disturbance resolved;
  const proto::DisturbanceAxis* axes[3] = {&disturbance.x_mps2(), &disturbance.y_mps2(),
                                           &disturbance.theta_rad_s2()};
  for (int i = 0; i < 3; ++i) {
    resolved.axis[i].constant = axes[i]->constant();
    for (const proto::Sinusoid& term : axes[i]->term()) {
      resolved.axis[i].terms.push_back({term.amplitude(), term.omega_rad_s(), term.phase_rad()});
    }
  }
  if (disturbance.has_start_s()) {
    RequireNonNegative(node, "start_s", disturbance.start_s(), "a start time");
    resolved.start_s = disturbance.start_s();
  }
  if (disturbance.has_end_s()) {
    if (!(disturbance.end_s() > resolved.start_s)) {
      node.Fail("end_s", "expected an end time > start_s = " + Number(resolved.start_s) +
                             " s, got " + Number(disturbance.end_s()) + " s");
    }
    resolved.end_s = disturbance.end_s();
  }
  return resolved;
}

RobotDefaultsResolved ResolveRobotDefaults(const Node& root, const proto::Scenario& scenario) {
  RobotDefaultsResolved defaults;
  const Node node = root.Child("robot_defaults");
  const proto::RobotDefaults& message = scenario.robot_defaults();
  defaults.model = ResolveModel(node.Child("model"), message.model(), control::OmniParams{});
  defaults.formation =
      ResolveFormation(node.Child("formation"), message.formation(), control::FormationReference{});
  if (message.has_disturbance()) {
    defaults.disturbance = ResolveDisturbance(node.Child("disturbance"), message.disturbance());
  }
  if (message.has_driver()) {
    defaults.driver =
        ResolveDriver(node.Child("driver"), message.driver(), DriverDevices::kConnectedByTheLaunch);
  }
  return defaults;
}

std::vector<RobotConfig> ResolveRobots(const Node& root, const proto::Scenario& scenario,
                                       const RobotDefaultsResolved& defaults) {
  if (scenario.robot_size() == 0) {
    root.Fail("robot", "expected at least one robot, got none");
  }
  if (scenario.robot_size() > kMaxRobots) {
    root.Fail("robot",
              "expected at most " + std::to_string(kMaxRobots) + " robots, got " +
                  std::to_string(scenario.robot_size()),
              kMaxRobots);
  }
  std::vector<RobotConfig> robots;
  std::map<int, int> index_of_id;
  for (int i = 0; i < scenario.robot_size(); ++i) {
    const proto::Robot& message = scenario.robot(i);
    const Node node = root.Child("robot", i);
    RobotConfig robot;
    if (!(message.id() > 0)) {
      node.Fail("id", "expected a robot id > 0, got " + std::to_string(message.id()));
    }
    if (const auto [it, inserted] = index_of_id.emplace(message.id(), i); !inserted) {
      node.Fail("id", "expected a unique robot id, got " + std::to_string(message.id()) +
                          ", already used by robot[" + std::to_string(it->second) + "]");
    }
    robot.id = message.id();
    if (message.has_leader_id() && message.leader_id() != 0) {
      if (message.leader_id() < 0) {
        node.Fail("leader_id", "expected a robot id > 0 (or 0 for none), got " +
                                   std::to_string(message.leader_id()));
      }
      robot.leader_id = message.leader_id();
    }
    if (!message.has_initial_pose()) {
      node.Fail("initial_pose", "expected an initial pose {x_m y_m theta_rad}, got none");
    }
    robot.initial_pose = Vec3(message.initial_pose().x_m(), message.initial_pose().y_m(),
                              message.initial_pose().theta_rad());
    robot.model = message.has_model()
                      ? ResolveModel(node.Child("model"), message.model(), defaults.model)
                      : defaults.model;
    robot.formation =
        message.has_formation()
            ? ResolveFormation(node.Child("formation"), message.formation(), defaults.formation)
            : defaults.formation;
    robot.disturbance = message.has_disturbance()
                            ? ResolveDisturbance(node.Child("disturbance"), message.disturbance())
                            : defaults.disturbance;
    robot.driver = message.has_driver() ? ResolveDriver(node.Child("driver"), message.driver(),
                                                        DriverDevices::kConnectedByTheLaunch)
                                        : defaults.driver;
    robots.push_back(std::move(robot));
  }
  return robots;
}

// Topology: each leader_id names another robot; exactly one root; no cycles (so one tree).
void ValidateTopology(const Node& root, const std::vector<RobotConfig>& robots) {
  std::map<int, int> index_of_id;
  for (int i = 0; i < static_cast<int>(robots.size()); ++i) index_of_id[robots[i].id] = i;
  std::vector<int> roots;
  for (int i = 0; i < static_cast<int>(robots.size()); ++i) {
    const RobotConfig& robot = robots[i];
    if (robot.IsRoot()) {
      roots.push_back(i);
      continue;
    }
    const Node node = root.Child("robot", i);
    if (*robot.leader_id == robot.id) {
      node.Fail("leader_id",
                "expected another robot's id, got its own id " + std::to_string(robot.id));
    }
    if (!index_of_id.contains(*robot.leader_id)) {
      node.Fail("leader_id", "expected the id of a robot in this scenario, got " +
                                 std::to_string(*robot.leader_id));
    }
  }
  if (roots.empty()) {
    root.Fail("robot",
              "expected exactly one root robot (without leader_id), got none: every robot "
              "follows another",
              0);
  }
  if (roots.size() > 1) {
    root.Child("robot", roots[1])
        .FailHere("expected exactly one root robot (without leader_id), got " +
                  std::to_string(roots.size()) + ": robots " + std::to_string(robots[roots[0]].id) +
                  " and " + std::to_string(robots[roots[1]].id) + " have no leader");
  }
  // With one root, a robot that does not reach it within N links is on or behind a cycle;
  // report the first robot (file order) that is on one.
  const int n = static_cast<int>(robots.size());
  for (int i = 0; i < n; ++i) {
    std::string chain = std::to_string(robots[i].id);
    int current = i;
    for (int hop = 0; hop < n && !robots[current].IsRoot(); ++hop) {
      current = index_of_id.at(*robots[current].leader_id);
      chain += " -> " + std::to_string(robots[current].id);
      if (current == i) {
        root.Child("robot", i)
            .Fail("leader_id", "expected leader links ending at the root, got a cycle " + chain);
      }
    }
  }
  // A follower on top of its leader has d = 0, where A_F is singular (Eq. 7).
  const double min_distance_m = control::ControllerParams{}.min_distance_m;
  for (int i = 0; i < n; ++i) {
    if (robots[i].IsRoot()) continue;
    const RobotConfig& leader = robots[index_of_id.at(*robots[i].leader_id)];
    const double distance_m =
        (robots[i].initial_pose.head<2>() - leader.initial_pose.head<2>()).norm();
    if (!(distance_m > min_distance_m)) {
      root.Child("robot", i)
          .Fail("initial_pose", "expected a position more than " + Number(min_distance_m) +
                                    " m from its leader (robot " + std::to_string(leader.id) +
                                    "), got " + Number(distance_m) + " m");
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Leader trajectory

control::Trajectory ResolveTrajectory(const Node& root, const proto::Scenario& scenario) {
  const Node node = root.Child("leader_trajectory");
  const proto::Trajectory& trajectory = scenario.leader_trajectory();
  auto value = [](bool present, double written, double fallback) {
    return present ? written : fallback;
  };
  control::Trajectory resolved;
  switch (trajectory.kind_case()) {
    case proto::Trajectory::kLissajous: {
      const proto::Lissajous& m = trajectory.lissajous();
      control::Lissajous l;
      l.center_x_m = value(m.has_center_x_m(), m.center_x_m(), l.center_x_m);
      l.center_y_m = value(m.has_center_y_m(), m.center_y_m(), l.center_y_m);
      l.amplitude_x_m = value(m.has_amplitude_x_m(), m.amplitude_x_m(), l.amplitude_x_m);
      l.amplitude_y_m = value(m.has_amplitude_y_m(), m.amplitude_y_m(), l.amplitude_y_m);
      l.omega_x_rad_s = value(m.has_omega_x_rad_s(), m.omega_x_rad_s(), l.omega_x_rad_s);
      l.omega_y_rad_s = value(m.has_omega_y_rad_s(), m.omega_y_rad_s(), l.omega_y_rad_s);
      l.phase_x_rad = value(m.has_phase_x_rad(), m.phase_x_rad(), l.phase_x_rad);
      l.phase_y_rad = value(m.has_phase_y_rad(), m.phase_y_rad(), l.phase_y_rad);
      l.theta_rad = value(m.has_theta_rad(), m.theta_rad(), l.theta_rad);
      resolved = l;
      break;
    }
    case proto::Trajectory::kCircle: {
      const proto::Circle& m = trajectory.circle();
      control::Circle c;
      c.center_x_m = value(m.has_center_x_m(), m.center_x_m(), c.center_x_m);
      c.center_y_m = value(m.has_center_y_m(), m.center_y_m(), c.center_y_m);
      c.radius_m = value(m.has_radius_m(), m.radius_m(), c.radius_m);
      c.omega_rad_s = value(m.has_omega_rad_s(), m.omega_rad_s(), c.omega_rad_s);
      c.phase_rad = value(m.has_phase_rad(), m.phase_rad(), c.phase_rad);
      c.theta_rad = value(m.has_theta_rad(), m.theta_rad(), c.theta_rad);
      if (!(c.radius_m > 0.0)) {
        node.Child("circle").Fail("radius_m",
                                  "expected a radius > 0 m, got " + Number(c.radius_m) + " m");
      }
      resolved = c;
      break;
    }
    case proto::Trajectory::kLine: {
      const proto::Line& m = trajectory.line();
      control::Line l;
      l.start = Vec3(m.start().x_m(), m.start().y_m(), m.start().theta_rad());
      l.velocity = Vec3(m.velocity().x_mps(), m.velocity().y_mps(), m.velocity().theta_rad_s());
      resolved = l;
      break;
    }
    case proto::Trajectory::kWaypoints: {
      const proto::Waypoints& m = trajectory.waypoints();
      const Node waypoints = node.Child("waypoints");
      if (m.point_size() == 0) {
        waypoints.FailHere("expected at least one point, got none");
      }
      if (m.point_size() > kMaxWaypoints) {
        waypoints.Fail("point",
                       "expected at most " + std::to_string(kMaxWaypoints) +
                           " points (what the wire carries), got " + std::to_string(m.point_size()),
                       kMaxWaypoints);
      }
      control::Waypoints w;
      for (int i = 0; i < m.point_size(); ++i) {
        const proto::Waypoints::Point& p = m.point(i);
        if (i > 0 && !(p.t_s() > m.point(i - 1).t_s())) {
          waypoints.Child("point", i)
              .Fail("t_s", "expected a time > " + Number(m.point(i - 1).t_s()) +
                               " s (strictly increasing), got " + Number(p.t_s()) + " s");
        }
        w.points.push_back({p.t_s(), Vec3(p.x_m(), p.y_m(), p.theta_rad())});
      }
      resolved = std::move(w);
      break;
    }
    case proto::Trajectory::KIND_NOT_SET:
      root.Fail("leader_trajectory",
                "expected one of lissajous, circle, line or waypoints, got none");
  }
  ValidateWithControl(node, [&] { control::Validate(resolved); });
  return resolved;
}

// ---------------------------------------------------------------------------------------------
// Controller

enum class Bound { kNonNegative, kPositive };

// A Gains3 block: absent -> fallback; present -> all three fields, each within `bound`.
Vec3 ResolveGains3(const Node& parent, std::string_view field, bool present,
                   const proto::Gains3& gains, const Vec3& fallback, Bound bound,
                   std::string_view what) {
  if (!present) return fallback;
  const Node node = parent.Child(field);
  const bool has[3] = {gains.has_x(), gains.has_y(), gains.has_theta()};
  const char* names[3] = {"x", "y", "theta"};
  for (int i = 0; i < 3; ++i) {
    if (!has[i]) node.FailHere("expected x, y and theta, got no " + std::string(names[i]));
  }
  const Vec3 values(gains.x(), gains.y(), gains.theta());
  for (int i = 0; i < 3; ++i) {
    if (bound == Bound::kNonNegative) {
      RequireNonNegative(node, names[i], values[i], what);
    } else {
      RequirePositive(node, names[i], values[i], what);
    }
  }
  return values;
}

control::AdrcGains ResolveAdrc(const Node& parent, std::string_view field, bool present,
                               const proto::AdrcGains& m, control::AdrcGains gains) {
  if (!present) return gains;
  const Node node = parent.Child(field);
  gains.kp = ResolveGains3(node, "kp", m.has_kp(), m.kp(), gains.kp, Bound::kNonNegative, "a gain");
  gains.kd = ResolveGains3(node, "kd", m.has_kd(), m.kd(), gains.kd, Bound::kNonNegative, "a gain");
  return gains;
}

control::SlidingModeGains ResolveSlidingMode(const Node& parent, std::string_view field,
                                             bool present, const proto::SlidingModeGains& m,
                                             control::SlidingModeGains gains) {
  if (!present) return gains;
  const Node node = parent.Child(field);
  gains.k = ResolveGains3(node, "k", m.has_k(), m.k(), gains.k, Bound::kNonNegative, "a gain");
  gains.k_bar = ResolveGains3(node, "k_bar", m.has_k_bar(), m.k_bar(), gains.k_bar,
                              Bound::kNonNegative, "a gain");
  gains.beta = ResolveGains3(node, "beta", m.has_beta(), m.beta(), gains.beta, Bound::kNonNegative,
                             "a gain");
  return gains;
}

control::GpioPoles ResolvePoles(const Node& parent, std::string_view field, bool present,
                                const proto::GpioPoles& m, control::GpioPoles poles) {
  if (!present) return poles;
  const Node node = parent.Child(field);
  const std::string_view what = "a pole (stable observer)";
  poles.p = ResolveGains3(node, "p", m.has_p(), m.p(), poles.p, Bound::kPositive, what);
  poles.z = ResolveGains3(node, "z", m.has_z(), m.z(), poles.z, Bound::kPositive, what);
  poles.w = ResolveGains3(node, "w", m.has_w(), m.w(), poles.w, Bound::kPositive, what);
  ValidateWithControl(node, [&] { poles.Validate(); });
  return poles;
}

ControllerConfig ResolveController(const Node& node, const proto::Controller& m) {
  ControllerConfig config;
  switch (m.type()) {
    case proto::Controller::ADRC:
      config.kind = control::ControllerKind::kAdrc;
      break;
    case proto::Controller::SLIDING_MODE:
      config.kind = control::ControllerKind::kSlidingMode;
      break;
    default:
      node.Fail("type", "expected ADRC or SLIDING_MODE, got " + std::to_string(m.type()));
  }
  switch (m.observer_discretisation()) {
    case proto::Controller::ZERO_ORDER_HOLD:
      config.discretisation = control::Discretisation::kExactZeroOrderHold;
      break;
    case proto::Controller::FORWARD_EULER:
      config.discretisation = control::Discretisation::kForwardEuler;
      break;
    default:
      node.Fail("observer_discretisation", "expected ZERO_ORDER_HOLD or FORWARD_EULER, got " +
                                               std::to_string(m.observer_discretisation()));
  }
  config.leader_adrc =
      ResolveAdrc(node, "leader_adrc", m.has_leader_adrc(), m.leader_adrc(), config.leader_adrc);
  config.follower_adrc = ResolveAdrc(node, "follower_adrc", m.has_follower_adrc(),
                                     m.follower_adrc(), config.follower_adrc);
  config.leader_sliding_mode =
      ResolveSlidingMode(node, "leader_sliding_mode", m.has_leader_sliding_mode(),
                         m.leader_sliding_mode(), config.leader_sliding_mode);
  config.follower_sliding_mode =
      ResolveSlidingMode(node, "follower_sliding_mode", m.has_follower_sliding_mode(),
                         m.follower_sliding_mode(), config.follower_sliding_mode);
  config.leader_observer = ResolvePoles(node, "leader_observer", m.has_leader_observer(),
                                        m.leader_observer(), config.leader_observer);
  config.follower_observer = ResolvePoles(node, "follower_observer", m.has_follower_observer(),
                                          m.follower_observer(), config.follower_observer);
  return config;
}

}  // namespace convoy::scenario::loader
