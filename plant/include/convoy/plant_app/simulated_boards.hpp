#pragma once
// Hardware in the loop: the plant's simulated motor boards. For every robot whose scenario
// block has a driver, the plant opens one pseudo-terminal per board and links it at
// BoardDevicePath(out_dir, robot, board); `convoy launch` starts that robot's convoy-driver on
// the same paths. Each board speaks the robot's protocol (docs/driver-protocols.md) through the
// pure board ends of idl/driver:
//   - PWM frames (SimulatedPwmBoard): decodes the driver's frames, maps PWM back to the torque
//     the motors deliver (the inverse of Eq. 22, with the dead zone and the PWM quantisation),
//     stops the motors when no valid command came for the board's timeout, and answers each
//     tick with feedback (wheel speeds of the simulated robot, supply voltage, faults);
//   - ODrive ASCII (two SimulatedOdriveBoard: wheels 1, 2 | wheel 3): applies each armed axis's
//     torque set-point, disarms an axis whose watchdog expires, and answers the driver's
//     feedback and supply requests from the wheels' latest state.
//
// The plant holds the slave end of each pseudo-terminal open in raw mode, so the line keeps its
// settings and nothing is echoed before the driver opens it, and a driver that closes and
// reopens the device (a restart) finds the same board. All I/O is non-blocking: a driver that
// is not there, or does not read, never holds up a tick (feedback it does not take is dropped
// and counted).
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "convoy/control/types.hpp"
#include "convoy/scenario/scenario.hpp"

namespace convoy::plant_app {

// Where board `board` (0-based; ODrive robots have two) of robot `robot_id` is linked in a
// run's directory: OUT/boards/robot-<id> (one board) or OUT/boards/robot-<id>-board-<b+1>.
std::filesystem::path BoardDevicePath(const std::filesystem::path& out_dir, int robot_id, int board,
                                      int boards);

// What the boards of one robot saw, for the plant's log and summary.
struct BoardCounts {
  std::uint64_t commands = 0;          // valid commands applied (ODrive: torque set-points)
  std::uint64_t bad_frames = 0;        // corrupt frames or lines refused
  std::uint64_t feedback_sent = 0;     // feedback written (ODrive: wheel states updated)
  std::uint64_t feedback_dropped = 0;  // not written: the driver did not read (line full)
  std::uint64_t timeouts = 0;          // board-side timeouts after a first command (ODrive: axes)
};

class SimulatedBoards {
 public:
  // Opens the boards of every robot of `scenario` with a driver (robot index i of
  // scenario.robots), linked under out_dir. Throws std::runtime_error naming the path and the
  // errno text when a pseudo-terminal or its link cannot be made.
  SimulatedBoards(const scenario::Scenario& scenario, const std::filesystem::path& out_dir);
  ~SimulatedBoards();  // closes the terminals and removes the links
  SimulatedBoards(const SimulatedBoards&) = delete;
  SimulatedBoards& operator=(const SimulatedBoards&) = delete;

  bool Drives(std::size_t i) const;  // robot i's torques come from its boards
  bool empty() const;

  // Reads what every driver wrote since the last call (non-blocking), at now_ms of the plant's
  // monotonic clock.
  void Poll(double now_ms);
  // What robot i's motors deliver at now_ms (N m per wheel): zero before the first command and
  // while the board-side timeout is in force.
  control::Vec3 DeliveredTorquesNm(std::size_t i, double now_ms);
  // Robot i's board(s) answer: wheel speeds (rad/s) of the simulated robot.
  void SendFeedback(std::size_t i, const control::Vec3& wheel_speed_rad_s, double now_ms);

  BoardCounts Counts(std::size_t i) const;
  // "robot 1: 3000 commands, 0 bad frames, ..." for every driven robot.
  std::string Describe(const scenario::Scenario& scenario) const;

 private:
  struct Robot;
  std::vector<std::unique_ptr<Robot>> robots_;  // per scenario robot; null: not driven
};

}  // namespace convoy::plant_app
