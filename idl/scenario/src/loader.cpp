// Scenario text -> protobuf message -> validated plain structs.
// Every error names the file, the 1-based line:column of the offending field (from the text
// parser's ParseInfoTree) and the field path ("robot[2].model.mass_kg").
#include <google/protobuf/descriptor.h>
#include <google/protobuf/descriptor.pb.h>
#include <google/protobuf/dynamic_message.h>
#include <google/protobuf/io/tokenizer.h>
#include <google/protobuf/message.h>
#include <google/protobuf/text_format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "convoy/control/angles.hpp"
#include "convoy/domain/dds_address.hpp"
#include "convoy/physics/plant.hpp"
#include "convoy/scenario/scenario.hpp"
#include "scenario/scenario.pb.h"

namespace convoy::scenario {
namespace {

namespace pb = google::protobuf;
using ParseInfoTree = pb::TextFormat::ParseInfoTree;
using control::kPi;
using control::Vec3;

// ---------------------------------------------------------------------------------------------
// Where things are in the text

struct Position {
  int line = 0;  // 1-based; 0: unknown
  int column = 0;
};

std::string Number(double value) {
  std::ostringstream text;
  text << std::setprecision(12) << value;
  return text.str();
}

// One message of the parsed text: its path, its position, and its parse-info subtree (null
// when the message was not written in the text, e.g. an absent block).
class Node {
 public:
  Node(const pb::Message& message, const ParseInfoTree* tree, std::string path, Position position,
       const std::string& source)
      : message_(message),
        tree_(tree),
        path_(std::move(path)),
        position_(position),
        source_(source) {}

  const std::string& path() const { return path_; }
  Position position() const { return position_; }

  const pb::FieldDescriptor& Field(std::string_view name) const {
    const pb::FieldDescriptor* field = message_.GetDescriptor()->FindFieldByName(std::string(name));
    if (field == nullptr) {
      throw std::logic_error("scenario loader: " + message_.GetDescriptor()->full_name() +
                             " has no field " + std::string(name));
    }
    return *field;
  }

  // Where the field (its index-th element if repeated) was written; this message's position
  // when it was not written.
  Position FieldPosition(const pb::FieldDescriptor& field, int index = -1) const {
    // A repeated field as a whole (index -1) has no single location: use this message's.
    if (tree_ != nullptr && (!field.is_repeated() || index >= 0)) {
      const pb::TextFormat::ParseLocation location =
          tree_->GetLocation(&field, field.is_repeated() ? index : -1);
      if (location.line >= 0) return Position{location.line + 1, location.column + 1};
    }
    return position_;
  }

  std::string FieldPath(const pb::FieldDescriptor& field, int index = -1) const {
    std::string path = path_.empty() ? field.name() : path_ + "." + field.name();
    if (field.is_repeated() && index >= 0) path += "[" + std::to_string(index) + "]";
    return path;
  }

  Node Child(const pb::FieldDescriptor& field, int index = -1) const {
    const pb::Reflection& reflection = *message_.GetReflection();
    const pb::Message& child = field.is_repeated()
                                   ? reflection.GetRepeatedMessage(message_, &field, index)
                                   : reflection.GetMessage(message_, &field);
    const ParseInfoTree* child_tree =
        tree_ == nullptr ? nullptr
                         : tree_->GetTreeForNested(&field, field.is_repeated() ? index : -1);
    return Node(child, child_tree, FieldPath(field, index), FieldPosition(field, index), source_);
  }
  Node Child(std::string_view name, int index = -1) const { return Child(Field(name), index); }

  [[noreturn]] void Fail(std::string_view name, const std::string& problem, int index = -1) const {
    const pb::FieldDescriptor& field = Field(name);
    const Position at = FieldPosition(field, index);
    throw ScenarioError(source_, at.line, at.column, FieldPath(field, index), problem);
  }
  [[noreturn]] void FailHere(const std::string& problem) const {
    throw ScenarioError(source_, position_.line, position_.column, path_, problem);
  }

  const pb::Message& message() const { return message_; }

 private:
  const pb::Message& message_;
  const ParseInfoTree* tree_;
  std::string path_;
  Position position_;
  const std::string& source_;
};

// ---------------------------------------------------------------------------------------------
// Generic checks

// Every double anywhere in the message tree must be finite (text format accepts nan and inf).
void RequireFiniteNumbers(const Node& node) {
  const pb::Message& message = node.message();
  const pb::Reflection& reflection = *message.GetReflection();
  std::vector<const pb::FieldDescriptor*> fields;
  reflection.ListFields(message, &fields);
  for (const pb::FieldDescriptor* field : fields) {
    const bool is_message = field->cpp_type() == pb::FieldDescriptor::CPPTYPE_MESSAGE;
    const bool is_double = field->cpp_type() == pb::FieldDescriptor::CPPTYPE_DOUBLE;
    if (field->is_repeated()) {
      for (int i = 0; i < reflection.FieldSize(message, field); ++i) {
        if (is_message) RequireFiniteNumbers(node.Child(*field, i));
        if (is_double && !std::isfinite(reflection.GetRepeatedDouble(message, field, i))) {
          node.Fail(field->name(),
                    "expected a finite number, got " +
                        Number(reflection.GetRepeatedDouble(message, field, i)),
                    i);
        }
      }
    } else {
      if (is_message) RequireFiniteNumbers(node.Child(*field));
      if (is_double && !std::isfinite(reflection.GetDouble(message, field))) {
        node.Fail(field->name(),
                  "expected a finite number, got " + Number(reflection.GetDouble(message, field)));
      }
    }
  }
}

void RequirePositive(const Node& node, std::string_view field, double value,
                     std::string_view what = "a value") {
  if (!(std::isfinite(value) && value > 0.0)) {
    node.Fail(field, "expected " + std::string(what) + " > 0, got " + Number(value));
  }
}

void RequireNonNegative(const Node& node, std::string_view field, double value,
                        std::string_view what = "a value") {
  if (!(std::isfinite(value) && value >= 0.0)) {
    node.Fail(field, "expected " + std::string(what) + " >= 0, got " + Number(value));
  }
}

// Runs one of control's Validate() functions; its std::invalid_argument becomes a ScenarioError
// at `node`.
template <class ValidateFunction>
void ValidateWithControl(const Node& node, ValidateFunction&& validate) {
  try {
    validate();
  } catch (const std::invalid_argument& error) {
    node.FailHere(error.what());
  }
}

// Runs one of physics's Validate() functions on a config filled from `node`'s message, whose
// fields have the config's names; its ConfigError becomes a ScenarioError at that field.
template <class ValidateFunction>
void ValidateWithPhysics(const Node& node, ValidateFunction&& validate) {
  try {
    validate();
  } catch (const physics::ConfigError& error) {
    node.Fail(error.field(), error.problem());
  }
}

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

struct RobotDefaultsResolved {
  control::OmniParams model;
  control::FormationReference formation;
  Disturbance disturbance;
};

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
  return defaults;
}

std::vector<RobotConfig> ResolveRobots(const Node& root, const proto::Scenario& scenario,
                                       const RobotDefaultsResolved& defaults) {
  if (scenario.robot_size() == 0) {
    root.Fail("robot", "expected at least one robot, got none");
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

ControllerConfig ResolveController(const Node& root, const proto::Scenario& scenario) {
  const Node node = root.Child("controller");
  const proto::Controller& m = scenario.controller();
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

// ---------------------------------------------------------------------------------------------
// Plant, world, sensor, DDS, faults

PlantConfig ResolvePlant(const Node& root, const proto::Scenario& scenario) {
  const Node node = root.Child("plant");
  const proto::Plant& m = scenario.plant();
  PlantConfig plant;
  switch (m.mode()) {
    case proto::Plant::LOCKSTEP:
      plant.mode = PlantConfig::Mode::kLockstep;
      break;
    case proto::Plant::REAL_TIME:
      plant.mode = PlantConfig::Mode::kRealTime;
      break;
    default:
      node.Fail("mode", "expected LOCKSTEP or REAL_TIME, got " + std::to_string(m.mode()));
  }
  if (m.has_lockstep_deadline_ms()) {
    RequirePositive(node, "lockstep_deadline_ms", m.lockstep_deadline_ms(), "a deadline");
    plant.lockstep_deadline_ms = m.lockstep_deadline_ms();
  }
  return plant;
}

// The physics of the plant block, the platforms, the obstacles and plant_substeps, checked by
// physics's own Validate() functions: their limits are the plant's.
physics::BulletConfig ResolveWorld(const Node& root, const proto::Scenario& scenario) {
  const Node plant = root.Child("plant");
  const proto::Plant& m = scenario.plant();
  physics::BulletConfig world;
  if (scenario.has_plant_substeps()) world.substeps = scenario.plant_substeps();
  world.viscous_friction_n_s_per_m = m.viscous_friction_n_s_per_m();
  world.coulomb_friction_n = m.coulomb_friction_n();
  world.angular_viscous_friction_nm_s_per_rad = m.angular_viscous_friction_nm_s_per_rad();
  world.angular_coulomb_friction_nm = m.angular_coulomb_friction_nm();
  if (m.has_gravity_mps2()) world.gravity_mps2 = m.gravity_mps2();
  if (m.has_robot_radius_m()) world.robot_radius_m = m.robot_radius_m();
  if (m.has_robot_height_m()) world.robot_height_m = m.robot_height_m();
  for (int i = 0; i < scenario.inclined_platform_size(); ++i) {
    const proto::InclinedPlatform& p = scenario.inclined_platform(i);
    const physics::BulletConfig::Platform platform{
        p.x_min_m(), p.x_max_m(), p.y_min_m(), p.y_max_m(), p.tilt_rad(), p.uphill_heading_rad()};
    ValidateWithPhysics(root.Child("inclined_platform", i), [&] { platform.Validate(); });
    world.platforms.push_back(platform);
  }
  for (int i = 0; i < scenario.obstacle_size(); ++i) {
    const proto::Obstacle& o = scenario.obstacle(i);
    const physics::BulletConfig::Obstacle obstacle{o.x_m(), o.y_m(), o.radius_m()};
    ValidateWithPhysics(root.Child("obstacle", i), [&] { obstacle.Validate(); });
    world.obstacles.push_back(obstacle);
  }
  // The parts are valid: what is left are the world's own fields, those of the plant block and
  // substeps, which the file writes at the top level as plant_substeps.
  try {
    world.Validate();
  } catch (const physics::ConfigError& error) {
    if (error.field() == "substeps") root.Fail("plant_substeps", error.problem());
    plant.Fail(error.field(), error.problem());
  }
  return world;
}

physics::SensorConfig ResolveSensor(const Node& root, const proto::Scenario& scenario) {
  const Node node = root.Child("sensor");
  const proto::Sensor& m = scenario.sensor();
  physics::SensorConfig sensor;
  sensor.position_noise_stddev_m = m.position_noise_stddev_m();
  sensor.angle_noise_stddev_rad = m.angle_noise_stddev_rad();
  sensor.latency_s = m.latency_s();
  if (m.has_seed()) sensor.seed = m.seed();
  ValidateWithPhysics(node, [&] { sensor.Validate(); });
  return sensor;
}

DdsConfig ResolveDds(const Node& root, const proto::Scenario& scenario) {
  const Node node = root.Child("dds");
  const proto::Dds& m = scenario.dds();
  DdsConfig dds;
  if (m.has_domain_id()) {
    if (m.domain_id() < 0 || m.domain_id() > domain::kMaxDdsDomainId) {
      node.Fail("domain_id", "expected a DDS domain id in 0.." +
                                 std::to_string(domain::kMaxDdsDomainId) + ", got " +
                                 std::to_string(m.domain_id()));
    }
    dds.domain_id = m.domain_id();
  }
  dds.profile = m.profile();
  switch (m.discovery()) {
    case proto::Dds::AUTO:
      dds.discovery = DdsConfig::Discovery::kAuto;
      break;
    case proto::Dds::SIMPLE:
      dds.discovery = DdsConfig::Discovery::kSimple;
      break;
    case proto::Dds::SERVER:
      dds.discovery = DdsConfig::Discovery::kServer;
      break;
    default:
      node.Fail("discovery",
                "expected AUTO, SIMPLE or SERVER, got " + std::to_string(m.discovery()));
  }
  if (m.has_discovery_server()) {
    const std::string& address = m.discovery_server();
    if (!domain::ParseHostPort(address)) {
      node.Fail("discovery_server",
                "expected \"host:port\" with a port in 1..65535, got \"" + address + "\"");
    }
    dds.discovery_server = address;
    dds.discovery_server_given = true;
  }
  return dds;
}

std::vector<Fault> ResolveFaults(const Node& root, const proto::Scenario& scenario,
                                 const std::vector<RobotConfig>& robots, double duration_s) {
  auto known = [&](int id) {
    for (const RobotConfig& robot : robots) {
      if (robot.id == id) return true;
    }
    return false;
  };
  int root_id = 0;
  for (const RobotConfig& robot : robots) {
    if (robot.IsRoot()) root_id = robot.id;
  }
  std::vector<Fault> faults;
  for (int i = 0; i < scenario.fault_size(); ++i) {
    const proto::Fault& m = scenario.fault(i);
    const Node node = root.Child("fault", i);
    if (!(m.at_s() >= 0.0 && m.at_s() <= duration_s)) {
      node.Fail("at_s", "expected a time in [0, duration_s = " + Number(duration_s) + "] s, got " +
                            Number(m.at_s()) + " s");
    }
    Fault fault;
    fault.at_s = m.at_s();
    auto require_known = [&](const Node& where, std::string_view field, int id) {
      if (!known(id)) {
        where.Fail(field, "expected the id of a robot in this scenario, got " + std::to_string(id));
      }
    };
    switch (m.action_case()) {
      case proto::Fault::kKillAgent:
        require_known(node, "kill_agent", m.kill_agent());
        if (m.kill_agent() == root_id) {
          node.Fail("kill_agent", "killing the root leader (robot " + std::to_string(root_id) +
                                      ") is not supported yet: expected a follower's id, got " +
                                      std::to_string(root_id));
        }
        fault.kind = Fault::Kind::kKill;
        fault.robot_id = m.kill_agent();
        break;
      case proto::Fault::kStopAgent: {
        const Node stop = node.Child("stop_agent");
        require_known(stop, "robot_id", m.stop_agent().robot_id());
        RequirePositive(stop, "duration_s", m.stop_agent().duration_s(), "a duration");
        fault.kind = Fault::Kind::kStop;
        fault.robot_id = m.stop_agent().robot_id();
        fault.duration_s = m.stop_agent().duration_s();
        break;
      }
      case proto::Fault::kRestartAgent:
        require_known(node, "restart_agent", m.restart_agent());
        fault.kind = Fault::Kind::kRestart;
        fault.robot_id = m.restart_agent();
        break;
      case proto::Fault::ACTION_NOT_SET:
        node.FailHere("expected one of kill_agent, stop_agent or restart_agent, got none");
    }
    faults.push_back(fault);
  }
  return faults;
}

// ---------------------------------------------------------------------------------------------
// Text -> message

class FirstErrorCollector : public pb::io::ErrorCollector {
 public:
  void AddError(int line, pb::io::ColumnNumber column, const std::string& message) override {
    if (has_error_) return;
    has_error_ = true;
    line_ = line;
    column_ = column;
    message_ = message;
  }
  bool has_error() const { return has_error_; }
  int line() const { return line_; }
  int column() const { return column_; }
  const std::string& message() const { return message_; }

 private:
  bool has_error_ = false;
  int line_ = 0;
  int column_ = 0;
  std::string message_;
};

// The text parser reports an unknown field or enum name, or a name given twice, at the token
// after the name; move the column back to the name itself when it is on the same line.
int ColumnOfReportedName(std::string_view text, int line, int column, const std::string& message) {
  static constexpr std::string_view kNameFirst[] = {
      "has no field named", "Unknown enumeration value", "is specified along with",
      "is specified multiple times"};
  bool names_a_token = false;
  for (std::string_view marker : kNameFirst) {
    names_a_token = names_a_token || message.find(marker) != std::string::npos;
  }
  // The name is the first quoted word, except after "Message type \"T\" has no field named".
  const std::size_t field_named = message.find("has no field named");
  const std::size_t open = message.find('"', field_named == std::string::npos ? 0 : field_named);
  const std::size_t close = open == std::string::npos ? open : message.find('"', open + 1);
  if (!names_a_token || close == std::string::npos) return column;
  const std::string name = message.substr(open + 1, close - open - 1);
  std::size_t line_start = 0;
  for (int i = 0; i < line && line_start != std::string_view::npos; ++i) {
    line_start = text.find('\n', line_start);
    if (line_start != std::string_view::npos) ++line_start;
  }
  if (line_start == std::string_view::npos) return column;
  const std::string_view before = text.substr(line_start, static_cast<std::size_t>(column));
  if (before.find('\t') != std::string_view::npos) return column;  // tabs: columns are not bytes
  const std::size_t at = before.rfind(name);
  return at == std::string_view::npos ? column : static_cast<int>(at);
}

// Parses `text` into `message` (and the fields' locations into `tree`, when given); a syntax or
// schema error becomes a ScenarioError at its line and column.
void ParseText(std::string_view text, const std::string& source, pb::Message& message,
               ParseInfoTree* tree) {
  FirstErrorCollector errors;
  pb::TextFormat::Parser parser;
  parser.RecordErrorsTo(&errors);
  if (tree != nullptr) parser.WriteLocationsTo(tree);
  if (parser.ParseFromString(std::string(text), &message)) return;
  if (errors.has_error()) {
    const int column = ColumnOfReportedName(text, errors.line(), errors.column(), errors.message());
    throw ScenarioError(
        source, errors.line() + 1, column + 1, "",
        "expected a valid scenario text (scenario.proto), got: " + errors.message());
  }
  throw ScenarioError(source, 0, 0, "", "expected a valid scenario text, got a parse failure");
}

void ClearReservedNames(pb::DescriptorProto& message) {
  message.clear_reserved_name();
  for (pb::DescriptorProto& nested : *message.mutable_nested_type()) ClearReservedNames(nested);
}

// A prototype of the Scenario message whose schema reserves no field name. The text parser
// skips a reserved name without a word (protobuf 3.21), so a file that still sets a deleted
// field (sensor.rate_hz) would load as if that line were not there. Parsed against this copy,
// the name is an unknown field, reported with its line and column like any other.
const pb::Message& SchemaWithoutReservedNames() {
  static pb::DescriptorPool pool;
  static pb::DynamicMessageFactory factory;
  static const pb::Message* const prototype = [] {
    const pb::Descriptor& scenario = *proto::Scenario::descriptor();
    pb::FileDescriptorProto file;
    scenario.file()->CopyTo(&file);
    for (pb::DescriptorProto& message : *file.mutable_message_type()) ClearReservedNames(message);
    if (pool.BuildFile(file) == nullptr) {
      throw std::logic_error("scenario loader: cannot rebuild " + scenario.file()->name());
    }
    return factory.GetPrototype(pool.FindMessageTypeByName(scenario.full_name()));
  }();
  return *prototype;
}

// Robots are cylinders of plant.robot_radius_m: none may start inside another or an obstacle.
void ValidateInitialClearance(const Node& root, const std::vector<RobotConfig>& robots,
                              const physics::BulletConfig& world) {
  const double radius_m = world.robot_radius_m;
  for (std::size_t i = 0; i < robots.size(); ++i) {
    const Eigen::Vector2d p = robots[i].initial_pose.head<2>();
    for (std::size_t j = 0; j < i; ++j) {
      const double distance_m = (p - robots[j].initial_pose.head<2>()).norm();
      if (distance_m < 2.0 * radius_m) {
        root.Child("robot", static_cast<int>(i))
            .Fail("initial_pose",
                  "expected at least 2 plant.robot_radius_m = " + Number(2.0 * radius_m) +
                      " m from robot " + std::to_string(robots[j].id) + " (no overlap), got " +
                      Number(distance_m) + " m");
      }
    }
    for (std::size_t k = 0; k < world.obstacles.size(); ++k) {
      const physics::BulletConfig::Obstacle& o = world.obstacles[k];
      const double distance_m = (p - Eigen::Vector2d(o.x_m, o.y_m)).norm();
      if (distance_m < radius_m + o.radius_m) {
        root.Child("robot", static_cast<int>(i))
            .Fail("initial_pose", "expected at least plant.robot_radius_m + radius_m = " +
                                      Number(radius_m + o.radius_m) + " m from obstacle[" +
                                      std::to_string(k) + "] (no overlap), got " +
                                      Number(distance_m) + " m");
      }
    }
  }
}

}  // namespace

Scenario ParseScenario(std::string_view text, std::string_view source_name) {
  const std::string source(source_name);
  proto::Scenario message;
  ParseInfoTree tree;
  ParseText(text, source, message, &tree);
  // Once more for a field deleted from the schema, which the first parse skipped in silence.
  std::unique_ptr<pb::Message> unreserved(SchemaWithoutReservedNames().New());
  ParseText(text, source, *unreserved, nullptr);

  const Node root(message, &tree, "", Position{1, 1}, source);
  RequireFiniteNumbers(root);

  Scenario scenario;
  scenario.source_path = source;
  scenario.name =
      message.name().empty() ? std::filesystem::path(source).stem().string() : message.name();

  if (message.has_step_s()) {
    RequirePositive(root, "step_s", message.step_s(), "a control step");
    scenario.step_s = message.step_s();
  }
  if (!message.has_duration_s()) {
    root.Fail("duration_s", "expected a duration > 0 s, got none");
  }
  RequirePositive(root, "duration_s", message.duration_s(), "a duration");
  const double steps = message.duration_s() / scenario.step_s;
  if (std::abs(steps - std::round(steps)) > 1e-6 * std::max(1.0, steps)) {
    root.Fail("duration_s",
              "expected a whole number of steps of step_s = " + Number(scenario.step_s) +
                  " s, got " + Number(message.duration_s()) + " s (" + Number(steps) + " steps)");
  }
  scenario.duration_s = message.duration_s();

  scenario.leader_trajectory = ResolveTrajectory(root, message);
  const RobotDefaultsResolved defaults = ResolveRobotDefaults(root, message);
  scenario.robots = ResolveRobots(root, message, defaults);
  ValidateTopology(root, scenario.robots);
  scenario.controller = ResolveController(root, message);
  scenario.plant = ResolvePlant(root, message);
  scenario.world = ResolveWorld(root, message);
  ValidateInitialClearance(root, scenario.robots, scenario.world);
  scenario.sensor = ResolveSensor(root, message);
  scenario.dds = ResolveDds(root, message);
  scenario.faults = ResolveFaults(root, message, scenario.robots, scenario.duration_s);
  return scenario;
}

Scenario LoadScenario(const std::filesystem::path& path) {
  const std::string source = path.string();
  std::error_code error;
  if (!std::filesystem::exists(path, error)) {
    throw ScenarioError(source, 0, 0, "", "expected a scenario file, got no such file");
  }
  if (std::filesystem::is_directory(path, error)) {
    throw ScenarioError(source, 0, 0, "", "expected a scenario file, got a directory");
  }
  std::ifstream file(path, std::ios::binary);
  if (!file) {
    throw ScenarioError(source, 0, 0, "",
                        "expected a readable scenario file, got one that cannot be opened");
  }
  std::ostringstream text;
  text << file.rdbuf();
  if (file.bad()) {
    throw ScenarioError(source, 0, 0, "", "expected a readable scenario file, got a read error");
  }
  return ParseScenario(text.str(), source);
}

}  // namespace convoy::scenario
