// PlantApp under faults, in a thread of the test against agents played by the test
// (plant_test_support.hpp): the board-side torque timeout in real time, a robot the supervisor
// declares lost in lockstep, and run outputs that cannot be written.
#include <unistd.h>

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "convoy/dds/edge.hpp"
#include "convoy/msg/convoy.h"
#include "convoy/plant_app/plant_app.hpp"
#include "convoy/scenario/scenario.hpp"
#include "plant_test_support.hpp"

namespace convoy::plant_app {
namespace {

using test::PaperSim;
using test::ReadFile;
using test::TestAgents;
using test::TestDomainId;

std::filesystem::path TempDir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("convoy_plant_faults_test_" + std::to_string(getpid()) + "_" + name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

PlantAppConfig AppConfig(const scenario::Scenario& scenario, const std::filesystem::path& out) {
  PlantAppConfig config;
  config.scenario = scenario;
  config.plant = run::PlantKind::kModel;
  config.domain_id = TestDomainId();
  config.out_dir = out;
  config.startup_timeout_s = 20.0;
  config.retry_ms = 5.0;
  config.quiet = true;
  return config;
}

std::vector<domain::RunEvent> EventsOf(const run::RunSummary& summary, domain::EventKind kind) {
  std::vector<domain::RunEvent> events;
  for (const domain::RunEvent& e : summary.events) {
    if (e.kind == kind) events.push_back(e);
  }
  return events;
}

std::string Describe(const run::RunSummary& summary) {
  std::string text;
  for (const domain::RunEvent& e : summary.events) {
    text += std::string(domain::ToString(e.kind)) + " t=" + std::to_string(e.t_s) + " robot " +
            std::to_string(e.robot_id) + ": " + e.detail + "\n";
  }
  return text;
}

// Robot `id`'s true position per tick time, from ticks.csv.
std::map<double, std::pair<double, double>> Track(const std::filesystem::path& csv, int id) {
  std::map<double, std::pair<double, double>> track;
  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::stringstream row(line);
    std::vector<std::string> cells;
    for (std::string cell; std::getline(row, cell, ',');) cells.push_back(cell);
    if (cells.size() < 6 || std::stoi(cells[1]) != id) continue;
    track[std::stod(cells[0])] = {std::stod(cells[4]), std::stod(cells[5])};
  }
  return track;
}

// How far robot `id` moved between the tick times nearest to t0_s and t1_s.
double Moved(const std::map<double, std::pair<double, double>>& track, double t0_s, double t1_s) {
  const auto a = track.lower_bound(t0_s - 1e-9);
  const auto b = track.lower_bound(t1_s - 1e-9);
  if (a == track.end() || b == track.end()) return -1.0;
  return std::hypot(b->second.first - a->second.first, b->second.second - a->second.second);
}

// Robot 2's agent silent for ticks 51..150 (dt 10 ms): its board timed out 100 ms after the last
// answer (tick 50) and braked its wheels until the answers resumed (tick 151): one
// torque_timeout event for the episode, and the robot at rest in between, not driving on the
// torque it last had; it moves before and after.
void ExpectRobot2BrakedWhileSilent(const run::RunSummary& summary,
                                   const std::filesystem::path& out) {
  const auto timeouts = EventsOf(summary, domain::EventKind::kTorqueTimeout);
  ASSERT_EQ(timeouts.size(), 1u) << Describe(summary);
  EXPECT_EQ(timeouts[0].robot_id, 2);
  EXPECT_NE(timeouts[0].detail.find("until answers resumed at t = 1.5"), std::string::npos)
      << timeouts[0].detail;
  // It tripped 100 ms (10 ticks, give or take the scheduler in real time) after the last answer.
  EXPECT_NE(timeouts[0].detail.find("braked from t = 0.6"), std::string::npos)
      << timeouts[0].detail;

  const auto track = Track(out / "ticks.csv", 2);
  const double before = Moved(track, 0.2, 0.45);
  const double unpowered = Moved(track, 1.15, 1.45);
  const double after = Moved(track, 1.8, 2.4);
  std::printf("robot 2 moved: %.4f m before, %.6f m unpowered, %.4f m after\n", before, unpowered,
              after);
  EXPECT_GT(before, 0.01);
  EXPECT_GE(unpowered, 0.0);
  EXPECT_LT(unpowered, 1e-3);
  EXPECT_GT(after, 0.01);
}

bool Robot2SilentFor51To150(int id, std::uint64_t k) { return id == 2 && k > 50 && k <= 150; }

// Real time, Bullet with ground friction and no disturbance.
TEST(PlantAppFaults, TorqueTimeoutBrakesASilentRobotUntilItsAnswersResume) {
  scenario::Scenario scenario = PaperSim(2.5);
  for (scenario::RobotConfig& robot : scenario.robots) robot.disturbance = {};
  scenario.world.coulomb_friction_n = 3.0;  // stops a 1.82 kg robot at 1.6 m/s^2
  scenario.plant.torque_timeout_ms = 100.0;
  const auto out = TempDir("torque_timeout");
  TestAgents agents(scenario, TestDomainId(), Robot2SilentFor51To150);
  PlantAppConfig config = AppConfig(scenario, out);
  config.mode = scenario::PlantConfig::Mode::kRealTime;
  config.plant = run::PlantKind::kBullet;
  PlantApp app(config);
  ASSERT_EQ(app.Run(), domain::ExitCode::kOk) << app.error();
  ExpectRobot2BrakedWhileSilent(app.summary(), out);
  std::filesystem::remove_all(out);
}

// Lockstep, model plant (no friction: a held torque would drive it on for good), deadline 5 ms:
// the same timeout on sim time. Every silent tick is a deadline miss; from 100 ms of sim time
// on the wheels are braked instead of the last torque held. (Until then lockstep held it for as
// long as the robot was silent: a robot cut off for minutes of sim time drove on.)
TEST(PlantAppFaults, LockstepBrakesARobotSilentForTheTorqueTimeoutOfSimTime) {
  scenario::Scenario scenario = PaperSim(2.5, /*deadline_ms=*/5.0);
  for (scenario::RobotConfig& robot : scenario.robots) robot.disturbance = {};
  scenario.plant.torque_timeout_ms = 100.0;
  const auto out = TempDir("lockstep_torque_timeout");
  TestAgents agents(scenario, TestDomainId(), Robot2SilentFor51To150);
  PlantApp app(AppConfig(scenario, out));
  ASSERT_EQ(app.Run(), domain::ExitCode::kOk) << app.error();
  ExpectRobot2BrakedWhileSilent(app.summary(), out);
  const auto misses = EventsOf(app.summary(), domain::EventKind::kDeadlineMiss);
  ASSERT_FALSE(misses.empty()) << Describe(app.summary());
  std::filesystem::remove_all(out);
}

// The supervisor's part, played by the test: robot 2's assignments.
class TestSupervisor {
 public:
  explicit TestSupervisor(std::uint32_t domain) {
    participant_ = test::TestParticipant(domain, "test-supervisor");
    writer_ = std::make_unique<dds::Writer<msg::Assignment>>(*participant_);
  }
  void Assign(int robot_id, msg::RobotRole role, int leader_id, std::uint64_t epoch) {
    msg::Assignment a;
    a.robot_id(static_cast<std::uint32_t>(robot_id));
    a.role(role);
    a.leader_id(static_cast<std::uint32_t>(leader_id));
    a.epoch(epoch);
    writer_->Write(a);
  }

 private:
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Writer<msg::Assignment>> writer_;
};

double SecondsBetween(TestAgents& agents, std::uint64_t a, std::uint64_t b) {
  const auto ta = agents.FirstPoseAt(a);
  const auto tb = agents.FirstPoseAt(b);
  if (!ta || !tb) return -1.0;
  return std::chrono::duration<double>(*tb - *ta).count();
}

// Lockstep, deadline 50 ms, agents answering 1 ms late (so that the test's supervisor keeps
// up with the plant): robot 2 falls silent at tick 51 (cut off). The plant waits the deadline
// each tick until the supervisor declares it lost (ROLE_OUT), then steps without it at full
// speed; once its answers and its new assignment are back, it is waited for again: a second
// silence of 5 ticks is 5 misses again.
TEST(PlantAppFaults, LockstepStopsWaitingForALostRobotAndWaitsAgainOnceItIsBack) {
  const scenario::Scenario scenario = PaperSim(5.0, /*deadline_ms=*/50.0);
  constexpr std::uint64_t kNever = std::numeric_limits<std::uint64_t>::max() - 10;
  std::atomic<bool> rejoined{false};
  std::atomic<std::uint64_t> second_from{kNever};
  TestAgents agents(scenario, TestDomainId(), [&](int id, std::uint64_t k) {
    const std::uint64_t from = second_from.load();
    return id == 2 && ((k > 50 && !rejoined.load()) || (k > from && k <= from + 5));
  });
  agents.SetAnswerDelay(std::chrono::milliseconds(1));
  TestSupervisor supervisor(TestDomainId());
  PlantApp app(AppConfig(scenario, {}));
  std::atomic<bool> done{false};
  std::uint64_t out_at = 0;
  std::thread plan([&] {
    auto wait_for_tick = [&](std::uint64_t k) {
      while (!done.load() && agents.LatestTick() < k) {
        std::this_thread::sleep_for(std::chrono::microseconds(200));
      }
    };
    wait_for_tick(55);
    supervisor.Assign(2, msg::ROLE_OUT, 0, 2);  // declared lost
    out_at = agents.LatestTick();
    wait_for_tick(out_at + 100);
    second_from.store(agents.LatestTick() + 50);
    rejoined.store(true);
    supervisor.Assign(2, msg::ROLE_FOLLOWER, 1, 3);  // back
  });
  const int code = app.Run();
  done.store(true);
  plan.join();
  ASSERT_EQ(code, domain::ExitCode::kOk) << app.error();
  EXPECT_EQ(app.ticks_done(), 500u);
  const std::uint64_t misses = app.deadline_misses_per_robot()[1];
  const std::uint64_t from = second_from.load();
  ASSERT_LT(from + 70, 500u);
  const double lost_s = SecondsBetween(agents, out_at + 10, out_at + 90);
  const double waiting_s = SecondsBetween(agents, 51, 55);
  const double back_s = SecondsBetween(agents, from + 10, from + 60);
  std::printf(
      "robot 2: %llu misses; out at tick %llu, second silence from tick %llu; ticks 51..55 in "
      "%.3f s (waited), 80 ticks out in %.3f s, 50 ticks back in %.3f s\n",
      static_cast<unsigned long long>(misses), static_cast<unsigned long long>(out_at),
      static_cast<unsigned long long>(from), waiting_s, lost_s, back_s);
  EXPECT_EQ(app.deadline_misses_per_robot()[0], 0u);
  // Ticks 51..54 at least (ROLE_OUT is sent once tick 55 began), a few more at most, and the 5
  // of the second silence.
  EXPECT_GE(misses, 4u + 5u);
  EXPECT_LE(misses, 5u + 20u);
  const auto streaks = EventsOf(app.summary(), domain::EventKind::kDeadlineMiss);
  ASSERT_EQ(streaks.size(), 2u) << Describe(app.summary());
  EXPECT_EQ(streaks[0].detail, "tick 51; 1 consecutive");
  EXPECT_EQ(streaks[1].detail, "tick " + std::to_string(from + 1) + "; 1 consecutive");
  EXPECT_GE(waiting_s, 4 * 0.05 * 0.9);  // waited the deadline while not yet declared lost
  // Not waited for while out: 80 ticks would take 4 s at the deadline; ~1 ms each.
  EXPECT_GE(lost_s, 0.0);
  EXPECT_LT(lost_s, 1.0);
  EXPECT_GE(back_s, 0.0);
  EXPECT_LT(back_s, 1.0);
}

// ticks.csv on a full disk (a symlink to /dev/full: every write fails with ENOSPC). The plant
// stops, says why (the file and the errno text) in error() and in an io_error event, still
// writes summary.json (another file) and fails the run.
TEST(PlantAppFaults, TicksCsvOnAFullDiskStopsTheRunWithTheCause) {
  const scenario::Scenario scenario = PaperSim(10.0);
  const auto out = TempDir("full_csv");
  std::filesystem::create_symlink("/dev/full", out / "ticks.csv");
  TestAgents agents(scenario, TestDomainId());
  PlantApp app(AppConfig(scenario, out));
  EXPECT_EQ(app.Run(), domain::ExitCode::kRunFailed);
  const std::string cause =
      "cannot write " + (out / "ticks.csv").string() + ": No space left on device";
  EXPECT_EQ(app.error(), cause);
  EXPECT_GT(app.ticks_done(), 0u);
  EXPECT_LT(app.ticks_done(), 1000u);  // stopped when the first buffer could not be written
  const auto io_errors = EventsOf(app.summary(), domain::EventKind::kIoError);
  ASSERT_EQ(io_errors.size(), 1u) << Describe(app.summary());
  EXPECT_EQ(io_errors[0].detail, cause);
  const std::string json = ReadFile(out / "summary.json");
  EXPECT_NE(json.find("io_error"), std::string::npos) << json;
  EXPECT_NE(json.find("No space left on device"), std::string::npos) << json;
  std::filesystem::remove_all(out);
}

}  // namespace
}  // namespace convoy::plant_app
