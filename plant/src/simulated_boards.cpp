#include "convoy/plant_app/simulated_boards.hpp"

#include <fcntl.h>
#include <termios.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>
#include <numbers>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <system_error>

#include "convoy/driver/odrive_link.hpp"
#include "convoy/driver/pwm_link.hpp"

namespace convoy::plant_app {
namespace {

namespace fs = std::filesystem;

// The simulated boards' supply: a charged 3-cell pack, as the paper's robots carry.
constexpr double kSupplyV = 12.0;
// A line quiet this long holds no frame in progress (a frame takes < 2 ms at 115200 baud).
constexpr double kSilenceMs = 20.0;

std::string ErrnoText(const std::string& what, int error) {
  return what + ": " + std::strerror(error);
}

// One pseudo-terminal: the board's end (master) and the slave end held open in raw mode.
class Pty {
 public:
  explicit Pty(const fs::path& link) : link_(link) {
    master_ = posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    if (master_ < 0) throw std::runtime_error(ErrnoText("posix_openpt", errno));
    char name[128];
    if (grantpt(master_) != 0 || unlockpt(master_) != 0 ||
        ptsname_r(master_, name, sizeof name) != 0) {
      const int error = errno;
      close(master_);
      throw std::runtime_error(ErrnoText("a pseudo-terminal for " + link.string(), error));
    }
    slave_path_ = name;
    slave_ = open(name, O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    termios tio{};
    if (slave_ < 0 || tcgetattr(slave_, &tio) != 0) {
      const int error = errno;
      Close();
      throw std::runtime_error(ErrnoText(slave_path_, error));
    }
    cfmakeraw(&tio);
    tcsetattr(slave_, TCSANOW, &tio);
    std::error_code ec;
    fs::create_directories(link.parent_path(), ec);
    if (ec) {
      Close();
      throw std::runtime_error(link.parent_path().string() + ": " + ec.message());
    }
    fs::remove(link, ec);  // a link left by an earlier run of the same directory
    fs::create_symlink(slave_path_, link, ec);
    if (ec) {
      Close();
      throw std::runtime_error("linking " + link.string() + " -> " + slave_path_ + ": " +
                               ec.message());
    }
  }
  ~Pty() {
    std::error_code ec;
    fs::remove(link_, ec);
    Close();
  }
  Pty(const Pty&) = delete;
  Pty& operator=(const Pty&) = delete;

  // What the driver wrote, appended to `bytes` (non-blocking).
  void Read(std::vector<std::uint8_t>& bytes) {
    std::array<std::uint8_t, 512> buffer;
    for (;;) {
      const ssize_t got = read(master_, buffer.data(), buffer.size());
      if (got <= 0) return;  // EAGAIN: nothing more; the slave is held open, so no EIO
      bytes.insert(bytes.end(), buffer.begin(), buffer.begin() + got);
    }
  }
  // False when the line is full (the driver does not read): the bytes are dropped whole.
  bool Write(const std::vector<std::uint8_t>& bytes) {
    const ssize_t put = write(master_, bytes.data(), bytes.size());
    return put == static_cast<ssize_t>(bytes.size());
  }

 private:
  void Close() {
    if (slave_ >= 0) close(slave_);
    if (master_ >= 0) close(master_);
    slave_ = master_ = -1;
  }

  fs::path link_;
  std::string slave_path_;
  int master_ = -1;
  int slave_ = -1;
};

}  // namespace

fs::path BoardDevicePath(const fs::path& out_dir, int robot_id, int board, int boards) {
  std::string name = "robot-" + std::to_string(robot_id);
  if (boards > 1) name += "-board-" + std::to_string(board + 1);
  return out_dir / "boards" / name;
}

// One board's line: its pseudo-terminal and what the driver wrote since the last poll.
struct Line {
  explicit Line(const fs::path& link) : pty(link) {}
  Pty pty;
  std::vector<std::uint8_t> bytes;
  double last_byte_ms = 0.0;

  // Reads the line; false when nothing came. A line quiet for kSilenceMs calls `silence`.
  template <typename Silence>
  bool Poll(double now_ms, Silence&& silence) {
    bytes.clear();
    pty.Read(bytes);
    if (bytes.empty()) {
      if (now_ms - last_byte_ms > kSilenceMs) silence();
      return false;
    }
    last_byte_ms = now_ms;
    return true;
  }
};

// One robot's board(s), in its protocol: a PWM board for the three wheels, or two ODrives
// (wheels 1, 2 on the first's axes 0, 1; wheel 3 on the second's axis 0).
struct SimulatedBoards::Robot {
  Robot(const scenario::RobotConfig& robot, const fs::path& out_dir)
      : odrive(robot.driver->protocol == scenario::MotorDriverConfig::Protocol::kOdriveAscii),
        pwm(driver::PwmMapping{robot.driver->gain_pwm_per_nm, robot.driver->dead_zone_pwm,
                               robot.driver->max_pwm}) {
    const int boards = robot.driver->Boards();
    for (int b = 0; b < boards; ++b) {
      lines.push_back(std::make_unique<Line>(BoardDevicePath(out_dir, robot.id, b, boards)));
    }
  }

  void Poll(double now_ms) {
    if (!odrive) {
      Line& line = *lines[0];
      if (!line.Poll(now_ms, [&] { pwm.Silence(); })) return;
      const std::uint64_t applied = pwm.commands_applied();
      pwm.Receive(line.bytes, now_ms);
      if (pwm.commands_applied() > applied) timed_out = false;
      counts.commands = pwm.commands_applied();
      counts.bad_frames = pwm.counts().Errors();
      return;
    }
    for (std::size_t b = 0; b < lines.size(); ++b) {
      Line& line = *lines[b];
      if (!line.Poll(now_ms, [] {})) continue;
      const std::string replies = odrives[b].Receive(line.bytes, now_ms);
      if (!replies.empty() && !line.pty.Write({replies.begin(), replies.end()})) {
        ++counts.feedback_dropped;
      }
    }
    counts.commands = odrives[0].counts().torque_commands + odrives[1].counts().torque_commands;
    counts.bad_frames = odrives[0].counts().refused + odrives[1].counts().refused +
                        odrives[0].line_counts().overlong + odrives[0].line_counts().binary +
                        odrives[1].line_counts().overlong + odrives[1].line_counts().binary;
    counts.timeouts = odrives[0].counts().watchdog_trips + odrives[1].counts().watchdog_trips;
  }

  control::Vec3 Delivered(double now_ms) {
    if (!odrive) {
      if (pwm.TimedOut(now_ms)) {
        if (!timed_out && pwm.commands_applied() > 0) ++counts.timeouts;
        timed_out = true;
      }
      const driver::WheelTorques tau = pwm.DeliveredTorquesNm(now_ms);
      return control::Vec3(tau[0], tau[1], tau[2]);
    }
    control::Vec3 tau;
    for (int w = 0; w < 3; ++w) {
      const driver::odrive::WheelAxis at = driver::odrive::WheelOf(w);
      tau[w] = odrives[static_cast<std::size_t>(at.board)].DeliveredTorqueNm(at.axis, now_ms);
    }
    counts.timeouts = odrives[0].counts().watchdog_trips + odrives[1].counts().watchdog_trips;
    return tau;
  }

  void Feedback(const control::Vec3& wheel_speed_rad_s, double now_ms) {
    if (!odrive) {
      const driver::pwm::Feedback feedback = pwm.MakeFeedback(
          {wheel_speed_rad_s[0], wheel_speed_rad_s[1], wheel_speed_rad_s[2]}, kSupplyV, now_ms);
      if (lines[0]->pty.Write(driver::pwm::Encode(feedback))) {
        ++counts.feedback_sent;
      } else {
        ++counts.feedback_dropped;
      }
      return;
    }
    // An ODrive answers feedback requests (Poll) from the wheels' latest state: positions are
    // the speeds integrated between two calls.
    const double dt_s = last_feedback_ms ? (now_ms - *last_feedback_ms) * 1e-3 : 0.0;
    last_feedback_ms = now_ms;
    for (int w = 0; w < 3; ++w) {
      const double vel_turns_s = wheel_speed_rad_s[w] / (2.0 * std::numbers::pi);
      wheel_pos_turns[static_cast<std::size_t>(w)] += vel_turns_s * dt_s;
      const driver::odrive::WheelAxis at = driver::odrive::WheelOf(w);
      odrives[static_cast<std::size_t>(at.board)].SetAxisState(
          at.axis, wheel_pos_turns[static_cast<std::size_t>(w)], vel_turns_s);
    }
    ++counts.feedback_sent;
  }

  const bool odrive;
  driver::SimulatedPwmBoard pwm;
  std::array<driver::odrive::SimulatedOdriveBoard, driver::odrive::kBoards> odrives;
  std::vector<std::unique_ptr<Line>> lines;
  bool timed_out = true;  // PWM: before the first command the motors are off, not timed out
  std::array<double, 3> wheel_pos_turns{};
  std::optional<double> last_feedback_ms;
  BoardCounts counts;
};

SimulatedBoards::SimulatedBoards(const scenario::Scenario& scenario, const fs::path& out_dir) {
  for (const scenario::RobotConfig& robot : scenario.robots) {
    if (!robot.driver) {
      robots_.push_back(nullptr);
      continue;
    }
    if (out_dir.empty()) {
      throw std::runtime_error("robot " + std::to_string(robot.id) +
                               " has a motor driver: its simulated board needs a run directory "
                               "(--out) to be linked in");
    }
    robots_.push_back(std::make_unique<Robot>(robot, out_dir));
  }
}

SimulatedBoards::~SimulatedBoards() = default;

bool SimulatedBoards::Drives(std::size_t i) const { return robots_.at(i) != nullptr; }

bool SimulatedBoards::empty() const {
  for (const auto& robot : robots_) {
    if (robot) return false;
  }
  return true;
}

void SimulatedBoards::Poll(double now_ms) {
  for (const auto& robot : robots_) {
    if (robot) robot->Poll(now_ms);
  }
}

control::Vec3 SimulatedBoards::DeliveredTorquesNm(std::size_t i, double now_ms) {
  return robots_.at(i)->Delivered(now_ms);
}

void SimulatedBoards::SendFeedback(std::size_t i, const control::Vec3& wheel_speed_rad_s,
                                   double now_ms) {
  robots_.at(i)->Feedback(wheel_speed_rad_s, now_ms);
}

BoardCounts SimulatedBoards::Counts(std::size_t i) const {
  return robots_.at(i) ? robots_[i]->counts : BoardCounts{};
}

std::string SimulatedBoards::Describe(const scenario::Scenario& scenario) const {
  std::ostringstream text;
  for (std::size_t i = 0; i < robots_.size(); ++i) {
    if (!robots_[i]) continue;
    const BoardCounts& c = robots_[i]->counts;
    if (text.tellp() > 0) text << "; ";
    text << "robot " << scenario.robots[i].id << ": " << c.commands << " commands, " << c.bad_frames
         << " bad frames, " << c.timeouts << " board timeouts, " << c.feedback_sent
         << " feedback frames (" << c.feedback_dropped << " dropped)";
  }
  return text.str();
}

}  // namespace convoy::plant_app
