#include "convoy/driver_app/driver_app.hpp"

#include <algorithm>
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
#include "convoy/dds/service_notify.hpp"
#include "convoy/driver/odrive_link.hpp"
#include "convoy/driver/pwm_link.hpp"
#include "convoy/driver_app/serial_port.hpp"

namespace convoy::driver_app {
namespace {

using Clock = std::chrono::steady_clock;
using Protocol = scenario::MotorDriverConfig::Protocol;

// A line without a byte this long holds no frame or reply in progress (< 2 ms at 115200).
constexpr double kSilenceMs = 20.0;
// A board counts as answering while its latest valid feedback is younger than this.
constexpr double kAnsweringMs = 200.0;
constexpr int kReadWaitMs = 2;
// A torque reader that has matched no writer this long (at the start, or since it lost its
// agent's) is logged once, with what discovery found: a driver its agent cannot reach.
constexpr double kUnmatchedReportMs = 5000.0;

double MsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

// The host end of the robot's protocol, over one or two boards (idl/driver): what goes out on
// each line, and what the replies say.
class HostLink {
 public:
  virtual ~HostLink() = default;
  virtual void SetTorques(const driver::WheelTorques& tau_nm, double now_ms) = 0;
  virtual bool WatchdogTripped(double now_ms) const = 0;
  virtual void Opened(int board) = 0;
  virtual std::vector<std::uint8_t> NextCommand(int board, double now_ms) = 0;
  // The bytes that stop the board's motors (sent before the driver goes).
  virtual std::vector<std::uint8_t> ZeroCommand(int board) = 0;
  // Bytes from board b; returns the number of feedback messages they completed.
  virtual int Receive(int board, std::span<const std::uint8_t> bytes) = 0;
  virtual void Silence(int board) = 0;
  // The latest feedback into `status` (wheel speeds, supply, faults, refused messages).
  virtual void Report(msg::DriverStatus& status) const = 0;
  virtual std::uint64_t refused() const = 0;
  virtual std::uint64_t watchdog_zero_commands() const = 0;
};

class PwmLink final : public HostLink {
 public:
  explicit PwmLink(const scenario::MotorDriverConfig& board)
      : link_(driver::PwmMapping{board.gain_pwm_per_nm, board.dead_zone_pwm, board.max_pwm},
              board.torque_timeout_ms) {}
  void SetTorques(const driver::WheelTorques& tau_nm, double now_ms) override {
    link_.SetTorques(tau_nm, now_ms);
  }
  bool WatchdogTripped(double now_ms) const override { return link_.WatchdogTripped(now_ms); }
  void Opened(int) override {}
  std::vector<std::uint8_t> NextCommand(int, double now_ms) override {
    return driver::pwm::Encode(link_.NextCommand(now_ms));
  }
  std::vector<std::uint8_t> ZeroCommand(int) override {
    return driver::pwm::Encode(driver::pwm::Command{});
  }
  int Receive(int, std::span<const std::uint8_t> bytes) override {
    const std::vector<driver::pwm::Feedback> feedback = link_.Receive(bytes);
    if (!feedback.empty()) latest_ = feedback.back();
    return static_cast<int>(feedback.size());
  }
  void Silence(int) override { link_.Silence(); }
  void Report(msg::DriverStatus& status) const override {
    if (!latest_) return;
    for (std::size_t i = 0; i < 3; ++i) {
      status.wheel_speed_rad_s()[i] = latest_->wheel_speed_mrad_s[i] * 1e-3;
    }
    status.supply_v(latest_->supply_mv * 1e-3);
    status.board_faults(latest_->faults);
  }
  std::uint64_t refused() const override { return link_.counts().Errors(); }
  std::uint64_t watchdog_zero_commands() const override { return link_.watchdog_zero_commands(); }

 private:
  driver::PwmHostLink link_;
  std::optional<driver::pwm::Feedback> latest_;
};

class OdriveLink final : public HostLink {
 public:
  explicit OdriveLink(const scenario::MotorDriverConfig& board) : link_(board.torque_timeout_ms) {}
  void SetTorques(const driver::WheelTorques& tau_nm, double now_ms) override {
    link_.SetTorques(tau_nm, now_ms);
  }
  bool WatchdogTripped(double now_ms) const override { return link_.WatchdogTripped(now_ms); }
  void Opened(int board) override { link_.Opened(board); }
  std::vector<std::uint8_t> NextCommand(int board, double now_ms) override {
    return Bytes(link_.NextCommand(board, now_ms));
  }
  std::vector<std::uint8_t> ZeroCommand(int board) override {
    std::string lines;
    for (int axis = 0; axis < driver::odrive::AxesOn(board); ++axis) {
      lines += driver::odrive::TorqueCommand(axis, 0.0);
    }
    return Bytes(lines);
  }
  int Receive(int board, std::span<const std::uint8_t> bytes) override {
    return link_.Receive(board, bytes);
  }
  void Silence(int) override {}  // unanswered requests time out in the link
  void Report(msg::DriverStatus& status) const override {
    for (std::size_t i = 0; i < 3; ++i)
      status.wheel_speed_rad_s()[i] = link_.wheel_speed_rad_s()[i];
    status.supply_v(link_.supply_v());
  }
  std::uint64_t refused() const override {
    std::uint64_t lines = 0;
    for (int board = 0; board < driver::odrive::kBoards; ++board) {
      lines += link_.line_counts(board).overlong + link_.line_counts(board).binary;
    }
    return link_.counts().Errors() + lines;
  }
  std::uint64_t watchdog_zero_commands() const override { return link_.watchdog_zero_commands(); }

 private:
  static std::vector<std::uint8_t> Bytes(const std::string& text) {
    return std::vector<std::uint8_t>(text.begin(), text.end());
  }
  driver::odrive::OdriveHostLink link_;
};

std::unique_ptr<HostLink> MakeLink(const scenario::MotorDriverConfig& board) {
  if (board.protocol == Protocol::kOdriveAscii) return std::make_unique<OdriveLink>(board);
  return std::make_unique<PwmLink>(board);
}

std::string DescribeProtocol(const scenario::MotorDriverConfig& board) {
  char text[160];
  if (board.protocol == Protocol::kOdriveAscii) {
    std::snprintf(text, sizeof text,
                  "ODrive ASCII, torque control: wheels 1, 2 on board 1's axes 0, 1, wheel 3 on "
                  "board 2's axis 0");
  } else {
    std::snprintf(text, sizeof text, "convoy-pwm/1, Eq. 22: %.4f PWM/N m, dead zone %.3f, +-%d",
                  board.gain_pwm_per_nm, board.dead_zone_pwm, board.max_pwm);
  }
  return text;
}

// The latest torques of the robot's agent, from the DDS thread.
struct TorqueInbox {
  std::mutex mutex;
  std::optional<driver::WheelTorques> latest;  // taken by the loop
};

// One board's serial line.
struct BoardLine {
  std::string device;
  std::unique_ptr<SerialPort> port;
  bool was_open = false;
  double next_open_ms = 0.0;
  double last_byte_ms = 0.0;
  double last_feedback_ms = -1e9;
  std::string last_problem;
};

}  // namespace

void DriverAppConfig::Validate() const {
  if (!robot.driver) {
    throw std::invalid_argument("--robot: " + robot.source_path +
                                " has no driver block: nothing to drive");
  }
  const std::size_t boards = static_cast<std::size_t>(robot.driver->Boards());
  if (!devices.empty() && devices.size() != boards) {
    throw std::invalid_argument("--device: expected " + std::to_string(boards) +
                                " device(s) for the robot's board(s), got " +
                                std::to_string(devices.size()));
  }
  if (devices.empty() && robot.driver->devices.size() != boards) {
    throw std::invalid_argument("--device: " + robot.source_path + " names no device for robot " +
                                std::to_string(robot.id) + "'s board(s): give --device");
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
  std::vector<BoardLine> lines;
  for (const std::string& device : config_.devices.empty() ? board.devices : config_.devices) {
    BoardLine line;
    line.device = device;
    lines.push_back(std::move(line));
  }
  const std::string who = "convoy-driver " + std::to_string(robot_id);
  const std::unique_ptr<HostLink> link = MakeLink(board);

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
  std::string devices;
  for (const BoardLine& line : lines) devices += (devices.empty() ? "" : ", ") + line.device;
  std::fprintf(stderr, "%s: domain %u, device%s %s at %d baud (%s), torque timeout %.0f ms\n",
               who.c_str(), config_.domain_id, lines.size() > 1 ? "s" : "", devices.c_str(),
               board.baud, DescribeProtocol(board).c_str(), board.torque_timeout_ms);

  const Clock::time_point start = Clock::now();
  msg::DriverStatus status;
  status.robot_id(static_cast<std::uint32_t>(robot_id));
  status.device(lines.front().device.substr(0, 255));
  double next_status_ms = 0.0, last_command_ms = -1e9;
  std::vector<std::uint8_t> bytes;
  const auto all_open = [&] {
    return std::all_of(lines.begin(), lines.end(),
                       [](const BoardLine& l) { return l.port != nullptr; });
  };

  const auto publish = [&](double now_ms) {
    status.device_open(all_open());
    status.board_answering(std::all_of(lines.begin(), lines.end(), [&](const BoardLine& l) {
      return l.port != nullptr && now_ms - l.last_feedback_ms <= kAnsweringMs;
    }));
    status.watchdog_tripped(link->WatchdogTripped(now_ms));
    status.bad_frames(link->refused());
    link->Report(status);
    status_writer->Write(status);
    next_status_ms = now_ms + config_.status_period_ms;
  };
  const auto problem = [&](const std::string& why) { status.problem(why.substr(0, 255)); };
  const auto lose = [&](BoardLine& line, double now_ms, const std::string& why) {
    std::fprintf(stderr, "%s: device lost: %s; opening it again every %d ms\n", who.c_str(),
                 why.c_str(), config_.reopen_period_ms);
    problem(why);
    line.port.reset();
    line.next_open_ms = now_ms + config_.reopen_period_ms;
    publish(now_ms);
  };
  const auto open = [&](BoardLine& line, int index, double now_ms) {
    try {
      line.port = std::make_unique<SerialPort>(line.device, board.baud);
      if (line.was_open) status.reopens(status.reopens() + 1);
      std::fprintf(stderr, "%s: %s %s\n", who.c_str(), line.was_open ? "reopened" : "opened",
                   line.device.c_str());
      line.was_open = true;
      line.last_problem.clear();
      link->Opened(index);
      if (all_open()) problem("");
      line.last_byte_ms = now_ms;
      publish(now_ms);
    } catch (const std::exception& error) {
      if (error.what() != line.last_problem) {
        line.last_problem = error.what();
        std::fprintf(stderr, "%s: cannot open the device: %s; trying again every %d ms\n",
                     who.c_str(), error.what(), config_.reopen_period_ms);
        problem(line.last_problem);
        publish(now_ms);
      }
      line.next_open_ms = now_ms + config_.reopen_period_ms;
    }
  };

  bool torques_matched = false, unmatched_reported = false;
  double unmatched_since_ms = 0.0;
  const auto report_matching = [&](double now_ms) {
    const bool matched = torques->MatchedCount() > 0;
    if (matched != torques_matched) {
      torques_matched = matched;
      unmatched_since_ms = now_ms;
      unmatched_reported = false;
      std::fprintf(stderr, "%s: %s convoy-agent-%d's torque writer\n", who.c_str(),
                   matched ? "matched" : "lost", robot_id);
    } else if (!matched && !unmatched_reported &&
               now_ms - unmatched_since_ms >= kUnmatchedReportMs) {
      unmatched_reported = true;
      std::fprintf(
          stderr, "%s: no torque writer matched for %.0f s: %s\n", who.c_str(),
          kUnmatchedReportMs / 1000.0,
          participant->DiscoveryReport(dds::TopicTraits<msg::WheelTorques>::kTopic).c_str());
    }
  };

  // Under systemd (Type=notify): ready once DDS is matched, i.e. its agent's torque writer (the
  // board may come later: the loop opens it again); WATCHDOG=1 from the loop itself.
  dds::ServiceNotifier service;
  service.Status("waiting for convoy-agent-" + std::to_string(robot_id) + "'s torques");
  const int read_wait_ms = std::max(1, kReadWaitMs / static_cast<int>(lines.size()));
  while (!stop.load()) {
    if (!service.ready() && torques->MatchedCount() > 0) {
      service.Ready();
      service.Status("matched with convoy-agent-" + std::to_string(robot_id));
    }
    service.Watchdog();
    double now_ms = MsSince(start);
    report_matching(now_ms);
    for (std::size_t b = 0; b < lines.size(); ++b) {
      if (!lines[b].port && now_ms >= lines[b].next_open_ms)
        open(lines[b], static_cast<int>(b), now_ms);
    }
    std::optional<driver::WheelTorques> answer;
    {
      std::lock_guard lock(inbox.mutex);
      answer.swap(inbox.latest);
    }
    if (answer) link->SetTorques(*answer, now_ms);
    if (answer || now_ms - last_command_ms >= config_.command_period_ms) {
      bool sent = false;
      for (std::size_t b = 0; b < lines.size(); ++b) {
        BoardLine& line = lines[b];
        if (!line.port) continue;
        if (line.port->Write(link->NextCommand(static_cast<int>(b), now_ms)) ==
            SerialPort::Status::kGone) {
          lose(line, now_ms, line.port->error());
          continue;
        }
        sent = true;
      }
      if (sent) {
        status.commands_sent(status.commands_sent() + 1);
        last_command_ms = now_ms;
      }
    }
    bool waited = false;
    for (std::size_t b = 0; b < lines.size(); ++b) {
      BoardLine& line = lines[b];
      if (!line.port) continue;
      waited = true;
      bytes.clear();
      if (line.port->Read(bytes, read_wait_ms) == SerialPort::Status::kGone) {
        lose(line, MsSince(start), line.port->error());
        continue;
      }
      now_ms = MsSince(start);
      if (bytes.empty()) {
        if (now_ms - line.last_byte_ms > kSilenceMs) link->Silence(static_cast<int>(b));
        continue;
      }
      line.last_byte_ms = now_ms;
      if (const int feedback = link->Receive(static_cast<int>(b), bytes); feedback > 0) {
        status.feedback_frames(status.feedback_frames() + static_cast<std::uint64_t>(feedback));
        line.last_feedback_ms = now_ms;
      }
    }
    if (!waited) std::this_thread::sleep_for(std::chrono::milliseconds(kReadWaitMs));
    if (MsSince(start) >= next_status_ms) publish(MsSince(start));
  }
  service.Stopping();
  for (std::size_t b = 0; b < lines.size(); ++b) {  // the wheels stop before the driver goes
    if (lines[b].port) lines[b].port->Write(link->ZeroCommand(static_cast<int>(b)));
    lines[b].port.reset();
  }
  publish(MsSince(start));
  std::fprintf(stderr,
               "%s: stopping (%llu commands, %llu feedback messages, %llu refused, %llu zero "
               "commands from the watchdog, %llu reopens)\n",
               who.c_str(), static_cast<unsigned long long>(status.commands_sent()),
               static_cast<unsigned long long>(status.feedback_frames()),
               static_cast<unsigned long long>(link->refused()),
               static_cast<unsigned long long>(link->watchdog_zero_commands()),
               static_cast<unsigned long long>(status.reopens()));
  torques.reset();
  status_writer.reset();
  return 0;
}

}  // namespace convoy::driver_app
