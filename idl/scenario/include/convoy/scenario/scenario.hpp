#pragma once
// A convoy scenario as plain structs, loaded from a protobuf text file
// (idl/scenario/scenario.proto, deploy/scenarios/*.pbtxt) and validated once, at load.
// Nothing here exposes protobuf: the rest of the code sees only these structs.
//
// Bad input throws ScenarioError, whose what() reads
//   "<file>:<line>:<column>: <field.path>: expected X, got Y"
// (1-based line and column of the offending field, e.g. "robot[2].model.mass_kg", robot index
// 0-based in file order).
#include <array>
#include <cstddef>
#include <filesystem>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "convoy/control/controller.hpp"
#include "convoy/control/gpio.hpp"
#include "convoy/control/omni_model.hpp"
#include "convoy/control/trajectory.hpp"
#include "convoy/control/types.hpp"
#include "convoy/physics/plant.hpp"

namespace convoy::scenario {

// amplitude * sin(omega_rad_s * t + phase_rad).
struct SinusoidTerm {
  double amplitude = 0.0;
  double omega_rad_s = 0.0;
  double phase_rad = 0.0;
};

// constant + sum of the terms.
struct DisturbanceAxis {
  double constant = 0.0;
  std::vector<SinusoidTerm> terms;
};

// The paper's psi(t) (Eq. 1-2), an acceleration: axis 0, 1 in m/s^2 (x, y), axis 2 in rad/s^2.
struct Disturbance {
  std::array<DisturbanceAxis, 3> axis;
  double start_s = 0.0;  // active for start_s <= t < end_s
  double end_s = std::numeric_limits<double>::infinity();

  // psi(t_s); zero outside the active window. No allocation, no throw.
  control::Vec3 Evaluate(double t_s) const;
};

// A robot's motor board(s) and how torques become commands (convoy-driver; in a scenario, the
// hardware-in-the-loop path through the plant's simulated boards).
struct MotorDriverConfig {
  enum class Protocol {
    kPwmFrames,    // convoy-pwm/1 frames, one board for the three wheels
    kOdriveAscii,  // ODrive ASCII, torque control: two boards (wheels 1, 2 | wheel 3)
  };
  Protocol protocol = Protocol::kPwmFrames;
  // One (PWM frames) or two (ODrive) serial devices. Empty in a scenario: the launch connects
  // the driver to the plant's simulated board(s).
  std::vector<std::string> devices;
  int baud = 115200;
  // Eq. 22 (PWM frames only): PWM = gain tau + dead_zone sign(tau), clamped to +-max_pwm.
  double gain_pwm_per_nm = 72.7802;
  double dead_zone_pwm = 10.917;
  int max_pwm = 255;
  double torque_timeout_ms = 100.0;  // no torque this long: the driver commands zero

  int Boards() const { return protocol == Protocol::kOdriveAscii ? 2 : 1; }
};

// One robot, resolved at load from its `robot` block over `robot_defaults`: model and formation
// fields the robot does not set come from robot_defaults, then from the paper (Section 5.1);
// the disturbance block is taken whole from the robot, else from robot_defaults, else none.
struct RobotConfig {
  int id = 0;
  std::optional<int> leader_id;  // none: the convoy's root (the leader tracking the trajectory)
  control::OmniParams model;
  control::Vec3 initial_pose = control::Vec3::Zero();  // (x_m, y_m, theta_rad)
  control::FormationReference formation;               // eta* to its leader (followers only)
  Disturbance disturbance;
  // Hardware in the loop: its torques go through convoy-driver and a simulated board.
  std::optional<MotorDriverConfig> driver;

  bool IsRoot() const { return !leader_id.has_value(); }
};

// Defaults are the paper's Section 5.1 gains.
struct ControllerConfig {
  control::ControllerKind kind = control::ControllerKind::kAdrc;
  control::AdrcGains leader_adrc = control::PaperLeaderAdrc();
  control::AdrcGains follower_adrc = control::PaperFollowerAdrc();
  control::SlidingModeGains leader_sliding_mode;    // K = 30, K_bar = 0.01, beta = 6
  control::SlidingModeGains follower_sliding_mode;  // same
  control::GpioPoles leader_observer = control::PaperLeaderPoles();
  control::GpioPoles follower_observer = control::PaperFollowerPoles();
  control::Discretisation discretisation = control::Discretisation::kExactZeroOrderHold;
};

// How the plant process steps the world (its physics is Scenario::world).
struct PlantConfig {
  enum class Mode { kLockstep, kRealTime };
  Mode mode = Mode::kLockstep;
  double lockstep_deadline_ms = 100.0;
  // Real time: a robot whose latest torque answer is older than this gets zero wheel torque.
  double torque_timeout_ms = 100.0;
};

struct DdsConfig {
  enum class Discovery { kAuto, kSimple, kServer };
  int domain_id = 0;
  std::string profile;  // empty: the default profile
  Discovery discovery = Discovery::kAuto;
  std::string discovery_server = "127.0.0.1:11811";
  // The file sets discovery_server: a launch uses that server. Otherwise a launch that needs one
  // starts its own on a port of its own (convoy/launcher/launch_plan.hpp).
  bool discovery_server_given = false;
  // The plant's ROS 2-visible mirrors (dds.ros2_names; plant_app/ros2_mirror.hpp).
  bool ros2_names = false;
};

// The scenario's security block: absent, plain DDS.
struct SecurityConfig {
  // The keystore directory, resolved against the scenario file's folder; empty: none.
  std::string keystore;
};

struct Fault {
  enum class Kind {
    kKill,
    kStop,
    kRestart,  // an agent (robot_id)
    kKillSupervisor,
    kStopSupervisor,  // the (primary) supervisor
    kPartition,
    kPacketLoss,
    kHostDown,  // network faults: hosts, need --hosts netns
  };
  Kind kind = Kind::kKill;
  // Sim time for the process faults; for the network faults (IsNetwork()) the launcher's wall
  // clock since tick 0.
  double at_s = 0.0;
  int robot_id = 0;         // kKill, kStop, kRestart
  double duration_s = 0.0;  // kStop, kStopSupervisor, kPartition; kPacketLoss: 0 = to the end
  std::vector<std::string> hosts;      // kPartition; kPacketLoss (empty: all); kHostDown (one)
  double loss_percent = 0.0;           // kPacketLoss, in (0, 100]
  std::optional<double> restart_at_s;  // kHostDown: when its processes start again

  bool IsNetwork() const {
    return kind == Kind::kPartition || kind == Kind::kPacketLoss || kind == Kind::kHostDown;
  }
};

// A host of a distributed launch (scenario.proto, Host). Its name is at most this long (it is
// part of network-namespace and interface names).
inline constexpr std::size_t kMaxHostNameLength = 12;
struct HostConfig {
  std::string name;
  std::vector<int> robot_ids;  // the agents placed here
  bool base_station = false;   // plant, supervisors, recorder, discovery server
  std::string address;         // IPv4 on a real network; empty if the file gives none
};

// Resource limits of a scenario, checked at load with the file's line and field: what is past
// them is refused before anything starts (a 100 000-robot file used to start spawning agents,
// a tiny step_s made the plant abort on bad_alloc, /dev/zero was read without end).
inline constexpr std::size_t kMaxScenarioFileBytes = std::size_t{1} << 20;  // 1 MiB
inline constexpr int kMaxRobots = 1024;        // MAX_RECORDED_ROBOTS of the wire (convoy.idl)
inline constexpr int kMaxWaypoints = 64;       // MAX_WAYPOINTS of the wire (convoy.idl)
inline constexpr double kMinStepS = 1e-4;      // 10 kHz
inline constexpr double kMaxStepS = 1.0;       // 1 Hz
inline constexpr long kMaxSteps = 10'000'000;  // 27.8 h at 100 Hz

struct SupervisorConfig {
  bool standby = false;  // run a standby supervisor beside the primary
};

struct Scenario {
  std::string name, source_path;
  double step_s = 0.01;
  double duration_s = 0.0;
  control::Trajectory leader_trajectory;
  std::vector<RobotConfig> robots;  // in file order
  ControllerConfig controller;
  PlantConfig plant;
  // The plant's physics, in the plant's own config: the plant block's friction, gravity and robot
  // cylinder, inclined_platform, obstacle, and plant_substeps as world.substeps (the model plant
  // uses only that one). Its limits are physics's own (BulletConfig::Validate()).
  physics::BulletConfig world;
  physics::SensorConfig sensor;  // the pose sensor's, validated by SensorConfig::Validate()
  DdsConfig dds;
  SecurityConfig security;
  std::vector<Fault> faults;  // in file order
  // Empty: everything on one host. Otherwise one base station and every robot placed once.
  std::vector<HostConfig> hosts;
  SupervisorConfig supervisor;

  // The host a robot's agent runs on, and the base station; nullptr without hosts.
  const HostConfig* HostOfRobot(int robot_id) const;
  const HostConfig* BaseStation() const;
  bool HasNetworkFaults() const;

  // The number of control steps, duration_s / step_s rounded.
  long StepCount() const;
  int RootId() const;
  // Throws std::out_of_range for an id that is not in the scenario.
  const RobotConfig& Robot(int id) const;
  // Ids of the robots whose leader is `id`, in file order.
  std::vector<int> FollowersOf(int id) const;
  // All ids, leaders before their followers: breadth first from the root, each robot's
  // followers in file order.
  std::vector<int> TopologicalOrder() const;
};

class ScenarioError : public std::runtime_error {
 public:
  // line and column are 1-based; 0 means "no position" (e.g. a file that cannot be read).
  ScenarioError(std::string source, int line, int column, std::string field_path,
                std::string problem);

  const std::string& source() const { return source_; }
  int line() const { return line_; }
  int column() const { return column_; }
  const std::string& field_path() const { return field_path_; }
  const std::string& problem() const { return problem_; }

 private:
  std::string source_;
  int line_;
  int column_;
  std::string field_path_;
  std::string problem_;
};

// Reads, parses and validates a scenario file. source_path is set to `path`.
Scenario LoadScenario(const std::filesystem::path& path);
// Parses and validates scenario text; source_name names it in errors (and is source_path).
Scenario ParseScenario(std::string_view text, std::string_view source_name);

// Controller parameters of one robot in a role, discretised at the scenario's step_s.
control::ControllerParams LeaderParams(const Scenario& scenario, const RobotConfig& robot);
control::ControllerParams FollowerParams(const Scenario& scenario, const RobotConfig& robot);

}  // namespace convoy::scenario
