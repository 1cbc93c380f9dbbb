// The plant's simulated motor boards (SimulatedBoards) seen from the driver's side of the line:
// the test opens each board's link as convoy-driver does and speaks convoy-pwm/1 with the host
// end of idl/driver (PwmHostLink). Times are passed in, so the board-side timeout is exact.
#include "convoy/plant_app/simulated_boards.hpp"

#include <fcntl.h>
#include <poll.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <filesystem>
#include <vector>

#include "convoy/driver/pwm_link.hpp"
#include "convoy/driver/pwm_mapping.hpp"
#include "convoy/scenario/scenario.hpp"

namespace convoy::plant_app {
namespace {

namespace fs = std::filesystem;

const fs::path kScenarios = CONVOY_SCENARIO_DIR;

// The driver's end of a board's line: the link opened as a serial device.
class DriverEnd {
 public:
  explicit DriverEnd(const fs::path& device)
      : fd_(open(device.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC)) {}
  ~DriverEnd() {
    if (fd_ >= 0) close(fd_);
  }
  bool ok() const { return fd_ >= 0; }
  void Write(const std::vector<std::uint8_t>& bytes) const {
    ASSERT_EQ(write(fd_, bytes.data(), bytes.size()), static_cast<ssize_t>(bytes.size()));
  }
  // What the board wrote, waiting up to 1 s for the first byte.
  std::vector<std::uint8_t> Read() const {
    pollfd ready{fd_, POLLIN, 0};
    std::vector<std::uint8_t> bytes;
    if (poll(&ready, 1, 1000) <= 0) return bytes;
    std::array<std::uint8_t, 256> buffer;
    for (ssize_t got; (got = read(fd_, buffer.data(), buffer.size())) > 0;) {
      bytes.insert(bytes.end(), buffer.begin(), buffer.begin() + got);
    }
    return bytes;
  }

 private:
  int fd_;
};

class SimulatedBoardsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    out_ = fs::temp_directory_path() / ("convoy-boards-" + std::to_string(getpid()));
    fs::remove_all(out_);
  }
  void TearDown() override { fs::remove_all(out_); }

  scenario::Scenario hil_ = scenario::LoadScenario(kScenarios / "paper-hil.pbtxt");
  fs::path out_;
  driver::PwmMapping mapping_;  // paper-hil's: Eq. 22 with the paper's coefficients
};

TEST_F(SimulatedBoardsTest, TheDriversCommandsBecomeTheTorqueTheMotorsDeliver) {
  SimulatedBoards boards(hil_, out_);
  ASSERT_FALSE(boards.empty());
  const fs::path device = BoardDevicePath(out_, 2, 0, 1);
  ASSERT_TRUE(fs::is_symlink(device)) << device;
  DriverEnd line(device);
  ASSERT_TRUE(line.ok()) << device;

  // Nothing commanded yet: the motors are off.
  boards.Poll(0.0);
  EXPECT_EQ(boards.DeliveredTorquesNm(1, 0.0), control::Vec3::Zero());

  driver::PwmHostLink host(mapping_, 100.0);
  // Eq. 22 adds the dead zone to every torque, so even a small one moves its wheel.
  const driver::WheelTorques tau_nm{0.5, -1.2, 0.05};
  host.SetTorques(tau_nm, 10.0);
  line.Write(driver::pwm::Encode(host.NextCommand(10.0)));
  boards.Poll(12.0);
  const control::Vec3 delivered = boards.DeliveredTorquesNm(1, 12.0);
  for (int w = 0; w < 3; ++w) {
    const int pwm = driver::TorqueToPwm(mapping_, tau_nm[w]);
    EXPECT_DOUBLE_EQ(delivered[w], driver::PwmToTorque(mapping_, pwm)) << "wheel " << w;
    // The round trip loses at most half a PWM step (the quantisation).
    EXPECT_NEAR(delivered[w], tau_nm[w], 0.5 / mapping_.gain_pwm_per_nm + 1e-12) << "wheel " << w;
  }
  EXPECT_EQ(boards.DeliveredTorquesNm(0, 12.0), control::Vec3::Zero());  // robot 1: no command
  EXPECT_EQ(boards.Counts(1).commands, 1u);
  EXPECT_EQ(boards.Counts(0).commands, 0u);

  // The board answers with the robot's wheel speeds (mrad/s on the wire).
  boards.SendFeedback(1, control::Vec3(1.2345, -20.0, 0.0), 13.0);
  const std::vector<driver::pwm::Feedback> feedback = host.Receive(line.Read());
  ASSERT_EQ(feedback.size(), 1u);
  EXPECT_EQ(feedback[0].wheel_speed_mrad_s, (std::array<std::int16_t, 3>{1235, -20000, 0}));
  EXPECT_EQ(feedback[0].faults, 0);
  EXPECT_EQ(boards.Counts(1).feedback_sent, 1u);
}

TEST_F(SimulatedBoardsTest, WithoutCommandsForTheBoardTimeoutTheMotorsStop) {
  SimulatedBoards boards(hil_, out_);
  DriverEnd line(BoardDevicePath(out_, 1, 0, 1));
  ASSERT_TRUE(line.ok());
  driver::PwmHostLink host(mapping_, 100.0);
  host.SetTorques({1.0, 1.0, 1.0}, 0.0);
  line.Write(driver::pwm::Encode(host.NextCommand(0.0)));
  boards.Poll(0.0);
  const double timeout_ms = driver::pwm::kBoardTimeoutMs;
  EXPECT_GT(boards.DeliveredTorquesNm(0, timeout_ms - 1.0)[0], 0.9);
  EXPECT_EQ(boards.DeliveredTorquesNm(0, timeout_ms + 1.0), control::Vec3::Zero());
  EXPECT_EQ(boards.Counts(0).timeouts, 1u);
  boards.SendFeedback(0, control::Vec3::Zero(), timeout_ms + 1.0);
  const std::vector<driver::pwm::Feedback> feedback = host.Receive(line.Read());
  ASSERT_EQ(feedback.size(), 1u);
  EXPECT_TRUE(feedback[0].faults & driver::pwm::kFaultTimeout);
  // The next command drives the wheels again.
  host.SetTorques({1.0, 1.0, 1.0}, timeout_ms + 2.0);
  line.Write(driver::pwm::Encode(host.NextCommand(timeout_ms + 2.0)));
  boards.Poll(timeout_ms + 2.0);
  EXPECT_GT(boards.DeliveredTorquesNm(0, timeout_ms + 2.0)[0], 0.9);
  EXPECT_EQ(boards.Counts(0).timeouts, 1u);
}

TEST_F(SimulatedBoardsTest, CorruptFramesAreCountedAndNeverApplied) {
  SimulatedBoards boards(hil_, out_);
  DriverEnd line(BoardDevicePath(out_, 1, 0, 1));
  ASSERT_TRUE(line.ok());
  driver::PwmHostLink host(mapping_, 100.0);
  host.SetTorques({1.0, -1.0, 0.5}, 0.0);
  std::vector<std::uint8_t> bad = driver::pwm::Encode(host.NextCommand(0.0));
  bad[5] ^= 0x40;  // a payload bit flipped on the line: the CRC no longer matches
  line.Write(bad);
  boards.Poll(1.0);
  EXPECT_EQ(boards.DeliveredTorquesNm(0, 1.0), control::Vec3::Zero());
  EXPECT_EQ(boards.Counts(0).bad_frames, 1u);
  EXPECT_EQ(boards.Counts(0).commands, 0u);
}

TEST_F(SimulatedBoardsTest, TheLinksAreTheRunsAndGoWithTheBoards) {
  {
    SimulatedBoards boards(hil_, out_);
    EXPECT_TRUE(fs::is_symlink(out_ / "boards" / "robot-1"));
    EXPECT_TRUE(fs::is_symlink(out_ / "boards" / "robot-2"));
    EXPECT_TRUE(fs::exists(out_ / "boards" / "robot-1"));  // the link resolves to the terminal
  }
  EXPECT_FALSE(fs::is_symlink(out_ / "boards" / "robot-1"));
  EXPECT_FALSE(fs::is_symlink(out_ / "boards" / "robot-2"));
  // A scenario without drivers has no boards; one with drivers needs a run directory.
  const scenario::Scenario paper = scenario::LoadScenario(kScenarios / "paper-sim.pbtxt");
  EXPECT_TRUE(SimulatedBoards(paper, out_).empty());
  EXPECT_THROW(SimulatedBoards(hil_, fs::path()), std::runtime_error);
}

}  // namespace
}  // namespace convoy::plant_app
