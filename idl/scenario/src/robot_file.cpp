// Robot config file text -> RobotFile (robot_file.hpp), with the scenario loader's parts: the
// same parser, positions and checks, and the same blocks (model, controller, dds, security).
#include "convoy/scenario/robot_file.hpp"

#include <cmath>
#include <limits>

#include "loader_parts.hpp"

namespace convoy::scenario {

using namespace loader;

namespace {
constexpr int kStandardBauds[] = {9600, 19200, 38400, 57600, 115200, 230400, 460800, 921600};
constexpr int kMaxBoardPwm = 32767;  // the frames' int16
}  // namespace

MotorDriverConfig loader::ResolveDriver(const Node& node, const proto::MotorDriver& m,
                                        DriverDevices devices) {
  MotorDriverConfig driver;
  switch (m.protocol()) {
    case proto::MotorDriver::PWM_FRAMES:
      driver.protocol = MotorDriverConfig::Protocol::kPwmFrames;
      break;
    case proto::MotorDriver::ODRIVE_ASCII:
      driver.protocol = MotorDriverConfig::Protocol::kOdriveAscii;
      break;
    default:
      node.Fail("protocol",
                "expected PWM_FRAMES or ODRIVE_ASCII, got " + std::to_string(m.protocol()));
  }
  const bool odrive = driver.protocol == MotorDriverConfig::Protocol::kOdriveAscii;
  const int boards = driver.Boards();
  if (devices == DriverDevices::kConnectedByTheLaunch && m.device_size() > 0) {
    node.Fail("device",
              "expected no device in a scenario (convoy launch connects each robot's "
              "convoy-driver to the plant's simulated board), got \"" +
                  m.device(0) + "\"",
              0);
  }
  if (devices == DriverDevices::kRequired && m.device_size() != boards) {
    node.Fail("device",
              std::string("expected ") +
                  (odrive ? "two serial devices (ODRIVE_ASCII: "
                            "wheels 1 and 2 | wheel 3)"
                          : "one serial device (PWM_FRAMES)") +
                  ", got " + std::to_string(m.device_size()),
              m.device_size() > 0 ? 0 : -1);  // at the first one written, if any
  }
  for (int i = 0; i < m.device_size(); ++i) {
    const std::string& device = m.device(i);
    if (device.empty() || device.front() != '/') {
      node.Fail("device",
                "expected an absolute device path (e.g. /dev/ttyUSB0), got \"" + device + "\"", i);
    }
    driver.devices.push_back(device);
  }
  if (m.has_baud()) {
    bool standard = false;
    for (int rate : kStandardBauds) standard = standard || rate == m.baud();
    if (!standard) {
      node.Fail("baud",
                "expected a standard rate (9600, 19200, 38400, 57600, 115200, 230400, "
                "460800 or 921600), got " +
                    std::to_string(m.baud()));
    }
    driver.baud = m.baud();
  }
  if (m.has_pwm()) {
    if (odrive) node.Fail("pwm", "expected no pwm block with ODRIVE_ASCII (torque set-points)");
    const Node pwm = node.Child("pwm");
    const proto::PwmMapping& p = m.pwm();
    if (p.has_gain_pwm_per_nm()) {
      RequirePositive(pwm, "gain_pwm_per_nm", p.gain_pwm_per_nm(), "a PWM per N m");
      driver.gain_pwm_per_nm = p.gain_pwm_per_nm();
    }
    if (p.has_dead_zone_pwm()) {
      RequireNonNegative(pwm, "dead_zone_pwm", p.dead_zone_pwm(), "a PWM");
      driver.dead_zone_pwm = p.dead_zone_pwm();
    }
    if (p.has_max_pwm()) {
      if (p.max_pwm() < 1 || p.max_pwm() > kMaxBoardPwm) {
        pwm.Fail("max_pwm", "expected 1.." + std::to_string(kMaxBoardPwm) + ", got " +
                                std::to_string(p.max_pwm()));
      }
      driver.max_pwm = p.max_pwm();
    }
    if (driver.dead_zone_pwm >= driver.max_pwm) {
      pwm.Fail("dead_zone_pwm", "expected less than max_pwm = " + std::to_string(driver.max_pwm) +
                                    " (no torque could move the wheel), got " +
                                    Number(driver.dead_zone_pwm));
    }
  }
  if (m.has_torque_timeout_ms()) {
    RequirePositive(node, "torque_timeout_ms", m.torque_timeout_ms(), "a timeout (ms)");
    driver.torque_timeout_ms = m.torque_timeout_ms();
  }
  return driver;
}

std::uint64_t RobotFile::MaxTick() const {
  if (!duration_s) return std::numeric_limits<std::uint64_t>::max();
  return static_cast<std::uint64_t>(std::llround(*duration_s / step_s));
}

RobotFile ParseRobotFile(std::string_view text, std::string_view source_name) {
  const std::string source(source_name);
  proto::RobotFile message;
  ParseInfoTree tree;
  ParseSchemaText(text, source, message, tree, "a robot config");
  const Node root(message, &tree, "", Position{1, 1}, source);
  RequireFiniteNumbers(root);

  RobotFile robot;
  robot.source_path = source;
  if (message.id() <= 0)
    root.Fail("id", "expected a robot id > 0, got " + std::to_string(message.id()));
  robot.id = message.id();
  robot.step_s = ResolveStep(root, message.has_step_s(), message.step_s());
  robot.model = ResolveModel(root.Child("model"), message.model(), control::OmniParams{});
  robot.controller = ResolveController(root.Child("controller"), message.controller());
  robot.dds = ResolveDds(root.Child("dds"), message.dds());
  robot.security = ResolveSecurity(root, message.has_security(), message.security(), source_name);
  if (message.has_driver())
    robot.driver = ResolveDriver(root.Child("driver"), message.driver(), DriverDevices::kRequired);
  if (!message.pose_source().empty()) robot.pose_source = message.pose_source();
  switch (message.timing()) {
    case proto::RobotFile::REAL_TIME:
      robot.real_time = true;
      break;
    case proto::RobotFile::LOCKSTEP:
      robot.real_time = false;
      break;
    default:
      root.Fail("timing",
                "expected REAL_TIME or LOCKSTEP, got " + std::to_string(message.timing()));
  }
  if (message.has_duration_s()) {
    ValidateDuration(root, message.duration_s(), robot.step_s);
    robot.duration_s = message.duration_s();
  }
  return robot;
}

RobotFile LoadRobotFile(const std::filesystem::path& path) {
  return ParseRobotFile(ReadSchemaFile(path, "a robot config file"), path.string());
}

RobotFile RobotFileFor(const Scenario& scenario, int id) {
  const RobotConfig& config = scenario.Robot(id);
  RobotFile robot;
  robot.id = config.id;
  robot.step_s = scenario.step_s;
  robot.model = config.model;
  robot.controller = scenario.controller;
  robot.dds = scenario.dds;
  robot.security = scenario.security;
  robot.real_time = scenario.plant.mode == PlantConfig::Mode::kRealTime;
  robot.duration_s = scenario.duration_s;
  robot.driver =
      config.driver;  // hardware in the loop: devices are the launch's (DriverCommandLine)
  return robot;
}

namespace {

// One robot's controller in one role: its controller kind with that role's gains and observer
// poles, discretised at its step.
control::ControllerParams RoleParams(const RobotFile& robot, const control::AdrcGains& adrc,
                                     const control::SlidingModeGains& sliding_mode,
                                     const control::DiscreteGpio& observer) {
  control::ControllerParams params;
  params.robot = control::OmniConstants(robot.model);
  params.kind = robot.controller.kind;
  params.adrc = adrc;
  params.sliding_mode = sliding_mode;
  params.observer = observer;
  return params;
}

}  // namespace

control::ControllerParams LeaderParams(const RobotFile& robot) {
  const ControllerConfig& c = robot.controller;
  return RoleParams(robot, c.leader_adrc, c.leader_sliding_mode,
                    control::LeaderObserver(c.leader_observer, robot.step_s, c.discretisation));
}

control::ControllerParams FollowerParams(const RobotFile& robot) {
  const ControllerConfig& c = robot.controller;
  return RoleParams(robot, c.follower_adrc, c.follower_sliding_mode,
                    control::FollowerObserver(c.follower_observer, robot.step_s, c.discretisation));
}

}  // namespace convoy::scenario
