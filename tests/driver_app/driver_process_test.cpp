// convoy-driver (the process) against a simulated convoy-pwm/1 board on a pseudo-terminal that
// this test serves, with the test playing the robot's agent on DDS. The device is a symlink to
// the pty's slave, as udev's /dev/serial/by-id/ links are, so that a board that comes back on
// another pty is the same device to the driver.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <termios.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "child_process.hpp"
#include "convoy/dds/edge.hpp"
#include "convoy/driver/pwm_link.hpp"

namespace convoy::driver {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

const double kHalfStepNm = 0.5 / PwmMapping{}.gain_pwm_per_nm;

std::uint32_t TestDomainId() {
  static const dds::DomainClaim claim =
      dds::DomainClaim::ClaimFree(150, 229, static_cast<std::uint32_t>(getpid()));
  return claim.domain_id();
}

double NowMs() {
  return std::chrono::duration<double, std::milli>(Clock::now().time_since_epoch()).count();
}

std::string ReadText(const fs::path& path) {
  std::ifstream file(path);
  std::ostringstream text;
  text << file.rdbuf();
  return text.str();
}

// A simulated board on a fresh pseudo-terminal: the driver opens the slave, this side the master.
class PtyBoard {
 public:
  PtyBoard() {
    master_ = posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK);
    if (master_ < 0 || grantpt(master_) != 0 || unlockpt(master_) != 0) {
      ADD_FAILURE() << "no pseudo-terminal: " << std::strerror(errno);
      return;
    }
    // Not inherited by the driver: a child holding the master would keep an unplugged board
    // alive.
    fcntl(master_, F_SETFD, FD_CLOEXEC);
    slave_ = ptsname(master_);
    termios tty{};
    tcgetattr(master_, &tty);
    cfmakeraw(&tty);  // no echo, no line editing, whatever the driver has not set yet
    tcsetattr(master_, TCSANOW, &tty);
  }
  ~PtyBoard() { Unplug(); }
  const std::string& slave() const { return slave_; }
  // The board disappears (a USB cable pulled): the driver's reads see a hang-up.
  void Unplug() {
    if (master_ >= 0) ::close(master_);
    master_ = -1;
  }
  // Takes what the driver wrote; answers with feedback every 10 ms.
  void Serve(const std::array<double, 3>& wheel_speed_rad_s) {
    if (master_ < 0) return;
    std::uint8_t buffer[512];
    ssize_t n;
    while ((n = ::read(master_, buffer, sizeof buffer)) > 0) {
      board.Receive(std::span(buffer, static_cast<std::size_t>(n)), NowMs());
    }
    if (NowMs() - last_feedback_ms_ >= 10.0) {
      const std::vector<std::uint8_t> frame =
          pwm::Encode(board.MakeFeedback(wheel_speed_rad_s, 12.0, NowMs()));
      (void)!::write(master_, frame.data(), frame.size());
      last_feedback_ms_ = NowMs();
    }
  }

  SimulatedPwmBoard board{PwmMapping{}};

 private:
  int master_ = -1;
  std::string slave_;
  double last_feedback_ms_ = 0.0;
};

// convoy-driver as a child, stderr into a file; SIGKILL on destruction if still running.
class DriverProcess : public convoy::testing::ChildProcess {
 public:
  DriverProcess(const std::vector<std::string>& args, const fs::path& log)
      : ChildProcess(CONVOY_DRIVER_EXECUTABLE, args, log.string()) {}
};

// Points `link` at `target` atomically (a board that comes back under the same name).
void PointLink(const fs::path& link, const std::string& target) {
  const fs::path fresh = link.string() + ".new";
  fs::remove(fresh);
  fs::create_symlink(target, fresh);
  fs::rename(fresh, link);
}

// The participant of the test's stand-in for the robot's agent.
dds::ParticipantConfig AgentParticipantConfig() {
  dds::ParticipantConfig config;
  config.domain_id = TestDomainId();
  config.profiles_file = dds::ResolveProfilesFile();
  config.participant_profile = dds::kDefaultParticipantProfile;
  config.name = "test-agent";
  return config;
}

msg::WheelTorques Torques(const WheelTorques& tau) {
  msg::WheelTorques sample;
  sample.robot_id(1);
  sample.tau1_nm(tau[0]);
  sample.tau2_nm(tau[1]);
  sample.tau3_nm(tau[2]);
  return sample;
}

class DriverProcessTest : public ::testing::Test {
 protected:
  DriverProcessTest()
      : dir_(fs::temp_directory_path() / ("convoy-driver-" + std::to_string(getpid()))) {
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  ~DriverProcessTest() override { fs::remove_all(dir_); }

  fs::path WriteRobotFile(const std::string& driver_block) {
    const fs::path path = dir_ / "robot.pbtxt";
    std::ofstream(path) << "id: 1\ndds { domain_id: " << TestDomainId() << " }\n" << driver_block;
    return path;
  }

  fs::path dir_;
};

TEST_F(DriverProcessTest, DrivesTheBoardStopsWithoutTorquesAndReopensADeviceThatCameBack) {
  auto board = std::make_unique<PtyBoard>();
  const fs::path device = dir_ / "board";
  PointLink(device, board->slave());
  const fs::path robot_file = WriteRobotFile("driver { protocol: PWM_FRAMES device: \"" +
                                             device.string() + "\" torque_timeout_ms: 100 }\n");
  dds::Participant participant(AgentParticipantConfig());
  dds::Writer<msg::WheelTorques> torques(participant, dds::ForRobots({1}));
  dds::Reader<msg::DriverStatus>::Options options;
  options.robot_ids = {1};
  dds::Reader<msg::DriverStatus> statuses(participant, std::move(options));

  const fs::path log = dir_ / "driver.log";
  DriverProcess driver({"--robot", robot_file.string()}, log);
  ASSERT_GT(driver.pid(), 0);
  ASSERT_TRUE(torques.WaitForMatched(1, 20s)) << ReadText(log);
  const std::array<double, 3> speeds{1.0, -2.0, 0.5};
  msg::DriverStatus status;
  // Serves the board(s) and publishes `tau` (none: the agent is silent) until `done` or the
  // timeout; true when done.
  const auto run_until = [&](std::optional<WheelTorques> tau, auto&& done,
                             std::chrono::milliseconds timeout) {
    const auto deadline = Clock::now() + timeout;
    double next_torque_ms = 0.0;
    while (Clock::now() < deadline) {
      if (tau && NowMs() >= next_torque_ms) {
        EXPECT_TRUE(torques.Write(Torques(*tau)));
        next_torque_ms = NowMs() + 10.0;
      }
      if (board) board->Serve(speeds);
      statuses.TryGetLatest(1, status);
      if (done()) return true;
      std::this_thread::sleep_for(1ms);
    }
    return false;
  };

  // 1. The agent's torques reach the wheels (Eq. 22 and back, within half a PWM step), and the
  // board's feedback reaches DDS.
  const WheelTorques tau{0.5, -0.3, 1.0};
  ASSERT_TRUE(run_until(
      tau,
      [&] {
        return status.device_open() && status.board_answering() && status.feedback_frames() > 5 &&
               board->board.commands_applied() > 20;
      },
      10s))
      << ReadText(log);
  const WheelTorques delivered = board->board.DeliveredTorquesNm(NowMs());
  for (std::size_t i = 0; i < 3; ++i) EXPECT_NEAR(delivered[i], tau[i], kHalfStepNm) << i;
  EXPECT_DOUBLE_EQ(status.wheel_speed_rad_s()[1], -2.0);
  EXPECT_DOUBLE_EQ(status.supply_v(), 12.0);
  EXPECT_FALSE(status.watchdog_tripped());
  EXPECT_EQ(status.bad_frames(), 0u);

  // 2. The agent falls silent: within the torque timeout (100 ms) the driver commands zero, and
  // keeps commanding it, so the board's own timeout never fires.
  const auto silent_since = Clock::now();
  ASSERT_TRUE(run_until(
      std::nullopt,
      [&] {
        return board->board.pwm() == std::array<std::int16_t, 3>{0, 0, 0};
      },
      2s));
  const double stopped_after_ms =
      std::chrono::duration<double, std::milli>(Clock::now() - silent_since).count();
  EXPECT_LT(stopped_after_ms, 100.0 + 150.0) << "the timeout plus a loaded host's slack";
  run_until(
      std::nullopt, [] { return false; }, 300ms);
  EXPECT_FALSE(board->board.TimedOut(NowMs())) << "zero commands keep coming";
  EXPECT_TRUE(status.watchdog_tripped());

  // 3. The board goes away: reported, with the cause.
  board.reset();
  ASSERT_TRUE(run_until(
      std::nullopt, [&] { return !status.device_open(); }, 5s))
      << ReadText(log);
  EXPECT_NE(std::string(status.problem()).find(device.string()), std::string::npos)
      << status.problem();

  // 4. It comes back (another pty, the same name): reopened without a restart, driven again.
  board = std::make_unique<PtyBoard>();
  PointLink(device, board->slave());
  ASSERT_TRUE(run_until(
      tau,
      [&] {
        return status.device_open() && status.reopens() == 1 &&
               board->board.commands_applied() > 10 && board->board.pwm()[0] != 0;
      },
      10s))
      << ReadText(log);

  // 5. SIGTERM: the last command is zero, exit 0.
  EXPECT_EQ(driver.SignalAndWait(SIGTERM, 10s), 0) << ReadText(log);
  board->Serve(speeds);
  EXPECT_EQ(board->board.pwm(), (std::array<std::int16_t, 3>{0, 0, 0}));
  const std::string text = ReadText(log);
  EXPECT_NE(text.find("device lost"), std::string::npos) << text;
  EXPECT_NE(text.find("reopened"), std::string::npos) << text;
  std::printf("%s", text.c_str());
}

// A driver its agent cannot reach says so in its log (not only in its systemd status): once its
// torque reader has matched no writer for 5 s, with what discovery found; then when the agent's
// torque writer matches, and when it goes.
TEST_F(DriverProcessTest, LogsWhenNoTorqueWriterMatchesAndWhenOneDoes) {
  auto board = std::make_unique<PtyBoard>();
  const fs::path device = dir_ / "board";
  PointLink(device, board->slave());
  const fs::path robot_file =
      WriteRobotFile("driver { protocol: PWM_FRAMES device: \"" + device.string() + "\" }\n");
  const fs::path log = dir_ / "driver.log";
  DriverProcess driver({"--robot", robot_file.string()}, log);
  ASSERT_GT(driver.pid(), 0);
  const auto log_has = [&](const std::string& text, std::chrono::milliseconds timeout) {
    const auto deadline = Clock::now() + timeout;
    while (Clock::now() < deadline) {
      board->Serve({0.0, 0.0, 0.0});
      if (ReadText(log).find(text) != std::string::npos) return true;
      std::this_thread::sleep_for(20ms);
    }
    return false;
  };
  ASSERT_TRUE(
      log_has("convoy-driver 1: no torque writer matched for 5 s: remote participants "
              "discovered: ",
              20s))
      << ReadText(log);
  EXPECT_NE(ReadText(log).find("remote writers of 'convoy/torques' discovered: 0"),
            std::string::npos)
      << ReadText(log);
  EXPECT_EQ(ReadText(log).find("matched convoy-agent-1"), std::string::npos) << ReadText(log);
  {
    dds::Participant participant(AgentParticipantConfig());
    dds::Writer<msg::WheelTorques> torques(participant, dds::ForRobots({1}));
    EXPECT_TRUE(log_has("convoy-driver 1: matched convoy-agent-1's torque writer", 20s))
        << ReadText(log);
  }
  EXPECT_TRUE(log_has("convoy-driver 1: lost convoy-agent-1's torque writer", 20s))
      << ReadText(log);
  EXPECT_EQ(driver.SignalAndWait(SIGTERM, 10s), 0) << ReadText(log);
}

TEST_F(DriverProcessTest, NoDriverBlockOrNotOneDevicePerBoardIsRefusedWithTheReason) {
  const fs::path log = dir_ / "driver.log";
  {
    DriverProcess driver({"--robot", WriteRobotFile("").string()}, log);
    EXPECT_EQ(driver.SignalAndWait(0, 10s), 2);
    EXPECT_NE(ReadText(log).find("has no driver block"), std::string::npos) << ReadText(log);
  }
  {
    // Two ODrives, one --device.
    DriverProcess driver(
        {"--robot",
         WriteRobotFile("driver { protocol: ODRIVE_ASCII device: \"/dev/a\" device: \"/dev/b\" }")
             .string(),
         "--device", "/dev/c"},
        log);
    EXPECT_EQ(driver.SignalAndWait(0, 10s), 2);
    EXPECT_NE(ReadText(log).find("--device: expected 2 device(s) for the robot's board(s), got 1"),
              std::string::npos)
        << ReadText(log);
  }
  {
    DriverProcess driver({"--robot", (dir_ / "missing.pbtxt").string()}, log);
    EXPECT_EQ(driver.SignalAndWait(0, 10s), 2);
    EXPECT_NE(ReadText(log).find("missing.pbtxt: expected a robot config file, got no such file"),
              std::string::npos)
        << ReadText(log);
  }
}

}  // namespace
}  // namespace convoy::driver
