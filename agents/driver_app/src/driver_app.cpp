#include "convoy/driver_app/driver_app.hpp"

#include <chrono>
#include <cstdio>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "convoy/dds/edge.hpp"
#include "convoy/driver/pwm_link.hpp"
#include "convoy/driver_app/serial_port.hpp"

namespace convoy::driver_app {
namespace {

using Clock = std::chrono::steady_clock;

// A line without a byte this long holds no frame in progress (a frame takes < 2 ms at 115200).
constexpr double kSilenceMs = 20.0;
// The board counts as answering while its latest valid feedback is younger than this.
constexpr double kAnsweringMs = 200.0;
constexpr int kReadWaitMs = 2;

double MsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

driver::PwmMapping MappingOf(const scenario::MotorDriverConfig& driver) {
  driver::PwmMapping mapping;
  mapping.gain_pwm_per_nm = driver.gain_pwm_per_nm;
  mapping.dead_zone_pwm = driver.dead_zone_pwm;
  mapping.max_pwm = driver.max_pwm;
  return mapping;
}

// The latest torques of the robot's agent, from the DDS thread.
struct TorqueInbox {
  std::mutex mutex;
  std::optional<driver::WheelTorques> latest;  // taken by the loop
};

}  // namespace

void DriverAppConfig::Validate() const {
  if (!robot.driver) {
    throw std::invalid_argument("--robot: " + robot.source_path +
                                " has no driver block: nothing to drive");
  }
  if (robot.driver->protocol != scenario::MotorDriverConfig::Protocol::kPwmFrames) {
    throw std::invalid_argument(
        "--robot: " + robot.source_path +
        ": driver.protocol ODRIVE_ASCII is not implemented in convoy-driver yet (the protocol "
        "is, in convoy::driver_protocol); use PWM_FRAMES");
  }
  for (const auto& [name, value] : {std::pair{"--status-period-ms", status_period_ms},
                                    {"--command-period-ms", command_period_ms},
                                    {"--reopen-period-ms", reopen_period_ms}}) {
    if (value <= 0) {
      throw std::invalid_argument(std::string(name) + ": expected > 0, got " +
                                  std::to_string(value));
    }
  }
}

DriverApp::DriverApp(DriverAppConfig config) : config_(std::move(config)) { config_.Validate(); }

int DriverApp::Run(const std::atomic<bool>& stop) {
  const scenario::MotorDriverConfig& board = *config_.robot.driver;
  const int robot_id = config_.robot.id;
  const std::string device = config_.device.empty() ? board.devices.front() : config_.device;
  const std::string who = "convoy-driver " + std::to_string(robot_id);
  driver::PwmHostLink link(MappingOf(board), board.torque_timeout_ms);

  TorqueInbox inbox;
  std::unique_ptr<dds::Participant> participant;
  std::unique_ptr<dds::Reader<msg::WheelTorques>> torques;
  std::unique_ptr<dds::Writer<msg::DriverStatus>> status_writer;
  try {
    participant = std::make_unique<dds::Participant>(
        dds::ParticipantConfigFor(config_, "convoy-driver-" + std::to_string(robot_id)));
    dds::Reader<msg::WheelTorques>::Options options;
    options.robot_ids = {static_cast<dds::RobotId>(robot_id)};
    options.on_sample = [&inbox](const msg::WheelTorques& sample, const dds::SampleMeta&) {
      std::lock_guard lock(inbox.mutex);
      inbox.latest = driver::WheelTorques{sample.tau1_nm(), sample.tau2_nm(), sample.tau3_nm()};
    };
    torques = std::make_unique<dds::Reader<msg::WheelTorques>>(*participant, std::move(options));
    status_writer = std::make_unique<dds::Writer<msg::DriverStatus>>(
        *participant, dds::ForRobots({static_cast<dds::RobotId>(robot_id)}));
  } catch (const std::exception& error) {
    std::fprintf(stderr, "%s: DDS setup failed: %s\n", who.c_str(), error.what());
    torques.reset();
    status_writer.reset();
    return 1;
  }
  std::fprintf(stderr,
               "%s: domain %u, device %s at %d baud (convoy-pwm/1, Eq. 22: %.4f PWM/N m, dead "
               "zone %.3f, +-%d), torque timeout %.0f ms\n",
               who.c_str(), config_.domain_id, device.c_str(), board.baud, board.gain_pwm_per_nm,
               board.dead_zone_pwm, board.max_pwm, board.torque_timeout_ms);

  const Clock::time_point start = Clock::now();
  msg::DriverStatus status;
  status.robot_id(static_cast<std::uint32_t>(robot_id));
  status.device(device.substr(0, 255));
  std::unique_ptr<SerialPort> port;
  bool was_open = false;
  double next_open_ms = 0.0, next_status_ms = 0.0, last_command_ms = -1e9;
  double last_byte_ms = 0.0, last_feedback_ms = -1e9;
  std::vector<std::uint8_t> bytes;

  const auto publish = [&](double now_ms) {
    status.device_open(port != nullptr);
    status.board_answering(port != nullptr && now_ms - last_feedback_ms <= kAnsweringMs);
    status.watchdog_tripped(link.WatchdogTripped(now_ms));
    status.bad_frames(link.counts().Errors());
    status_writer->Write(status);
    next_status_ms = now_ms + config_.status_period_ms;
  };
  const auto lose = [&](double now_ms, const std::string& why) {
    std::fprintf(stderr, "%s: device lost: %s; opening it again every %d ms\n", who.c_str(),
                 why.c_str(), config_.reopen_period_ms);
    status.problem(why.substr(0, 255));
    port.reset();
    next_open_ms = now_ms + config_.reopen_period_ms;
    publish(now_ms);
  };
  const auto send = [&](const driver::pwm::Command& command, double now_ms) {
    if (port->Write(driver::pwm::Encode(command)) == SerialPort::Status::kGone) {
      lose(now_ms, port->error());
      return;
    }
    status.commands_sent(status.commands_sent() + 1);
    last_command_ms = now_ms;
  };

  std::string last_problem;
  while (!stop.load()) {
    const double now_ms = MsSince(start);
    if (!port && now_ms >= next_open_ms) {
      try {
        port = std::make_unique<SerialPort>(device, board.baud);
        if (was_open) status.reopens(status.reopens() + 1);
        std::fprintf(stderr, "%s: %s %s\n", who.c_str(), was_open ? "reopened" : "opened",
                     device.c_str());
        was_open = true;
        last_problem.clear();
        status.problem("");
        last_byte_ms = now_ms;
        publish(now_ms);
      } catch (const std::exception& error) {
        if (error.what() != last_problem) {
          last_problem = error.what();
          std::fprintf(stderr, "%s: cannot open the device: %s; trying again every %d ms\n",
                       who.c_str(), error.what(), config_.reopen_period_ms);
          status.problem(last_problem.substr(0, 255));
          publish(now_ms);
        }
        next_open_ms = now_ms + config_.reopen_period_ms;
      }
    }
    std::optional<driver::WheelTorques> answer;
    {
      std::lock_guard lock(inbox.mutex);
      answer.swap(inbox.latest);
    }
    if (answer) link.SetTorques(*answer, now_ms);
    if (port && (answer || now_ms - last_command_ms >= config_.command_period_ms)) {
      send(link.NextCommand(now_ms), now_ms);
    }
    if (port) {
      bytes.clear();
      if (port->Read(bytes, kReadWaitMs) == SerialPort::Status::kGone) {
        lose(now_ms, port->error());
      } else if (!bytes.empty()) {
        last_byte_ms = now_ms;
        for (const driver::pwm::Feedback& feedback : link.Receive(bytes)) {
          for (std::size_t i = 0; i < 3; ++i) {
            status.wheel_speed_rad_s()[i] = feedback.wheel_speed_mrad_s[i] * 1e-3;
          }
          status.supply_v(feedback.supply_mv * 1e-3);
          status.board_faults(feedback.faults);
          status.feedback_frames(status.feedback_frames() + 1);
          last_feedback_ms = now_ms;
        }
      } else if (MsSince(start) - last_byte_ms > kSilenceMs) {
        link.Silence();
      }
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(kReadWaitMs));
    }
    if (MsSince(start) >= next_status_ms) publish(MsSince(start));
  }
  if (port) {
    driver::pwm::Command zero;  // the wheels stop before the driver goes
    port->Write(driver::pwm::Encode(zero));
    port.reset();
  }
  publish(MsSince(start));
  std::fprintf(stderr,
               "%s: stopping (%llu commands, %llu feedback frames, %llu refused, %llu "
               "zero commands from the watchdog, %llu reopens)\n",
               who.c_str(), static_cast<unsigned long long>(status.commands_sent()),
               static_cast<unsigned long long>(status.feedback_frames()),
               static_cast<unsigned long long>(link.counts().Errors()),
               static_cast<unsigned long long>(link.watchdog_zero_commands()),
               static_cast<unsigned long long>(status.reopens()));
  torques.reset();
  status_writer.reset();
  return 0;
}

}  // namespace convoy::driver_app
