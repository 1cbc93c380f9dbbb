// convoy-plant as a child process: the real-time tick order (which answer each step applies),
// and faults of its own: stopped (SIGSTOP) in real time, and run outputs on a full disk (a
// symlink to /dev/full: every write fails with ENOSPC). Also the run outputs' own error
// reporting (convoy::run::OutputFile, TickCsvWriter, summary.json).
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <regex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "convoy/run/output_file.hpp"
#include "convoy/run/run_summary.hpp"
#include "convoy/run/tick_csv.hpp"
#include "plant_test_support.hpp"

extern "C" char** environ;

namespace convoy::plant_app {
namespace {

using test::ReadFile;
using test::Replace;
using test::TestAgents;
using test::TestDomainId;

const std::string kEnospc = "No space left on device";

std::filesystem::path TempDir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("convoy_plant_process_faults_" + std::to_string(getpid()) + "_" + name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

// Starts `args` with its stderr into `stderr_path`; returns its pid or -1.
pid_t Spawn(const std::vector<std::string>& args, const std::filesystem::path& stderr_path) {
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, stderr_path.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  return rc == 0 ? pid : -1;
}

// Exit code of the child (128 + signal if killed by one).
int WaitExit(pid_t pid) {
  int status = 0;
  if (waitpid(pid, &status, 0) != pid) return -1;
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return -1;
}

std::filesystem::path WriteScenario(const std::filesystem::path& dir, double duration_s,
                                    const std::string& mode) {
  std::string text = ReadFile(std::filesystem::path(CONVOY_SCENARIO_DIR) / "paper-sim.pbtxt");
  Replace(text, "duration_s: 60", "duration_s: " + std::to_string(duration_s));
  Replace(text, "mode: LOCKSTEP", "mode: " + mode);
  const auto path = dir / "scenario.pbtxt";
  std::ofstream(path) << text;
  return path;
}

std::vector<std::string> PlantArgs(const std::filesystem::path& scenario,
                                   const std::filesystem::path& out) {
  return {CONVOY_PLANT_EXE,
          "--scenario",
          scenario.string(),
          "--domain",
          std::to_string(TestDomainId()),
          "--plant",
          "model",
          "--out",
          out.string(),
          "--startup-timeout-s",
          "20"};
}

double NumberAfter(const std::string& text, const std::string& key) {
  std::smatch m;
  if (!std::regex_search(text, m, std::regex(key + "\\s*([-0-9.eE+]+)"))) return -1.0;
  return std::stod(m[1]);
}

// Pose k goes out when tick k is due; the step over [t_k, t_k+1] waits a period and applies
// the answer to pose k (as lockstep does, and as the agents' observers assume), and pose k + 1
// reports it. Stepping at once with the answer to k - 1 put a one-tick delay into every loop.
// (A child process: in one process DDS delivers intraprocess, synchronously inside the plant's
// write, so any order would see the answer in time.)
TEST(PlantAppProcess, RealTimeStepsEachTickWithTheAnswerToItsOwnPose) {
  const auto dir = TempDir("tick_order");
  const auto scenario_path = WriteScenario(dir, 1.0, "REAL_TIME");
  const scenario::Scenario scenario = scenario::LoadScenario(scenario_path);
  TestAgents agents(scenario, TestDomainId());
  const pid_t pid = Spawn(PlantArgs(scenario_path, dir / "out"), dir / "plant.stderr");
  ASSERT_GT(pid, 0);
  ASSERT_EQ(WaitExit(pid), 0) << ReadFile(dir / "plant.stderr");
  const int robot = scenario.robots.front().id;
  EXPECT_FALSE(agents.ReportedApplied(robot, 0).has_value());  // nothing applied before tick 0
  int compared = 0, same = 0, one_tick_late = 0;
  for (std::uint64_t k = 1; k + 1 < 100; ++k) {
    const std::optional<control::Vec3> answer = agents.Answered(robot, k);
    const std::optional<control::Vec3> previous = agents.Answered(robot, k - 1);
    const std::optional<control::Vec3> applied = agents.ReportedApplied(robot, k + 1);
    if (!answer || !previous || !applied || *answer == *previous) continue;
    ++compared;
    same += *applied == *answer ? 1 : 0;
    one_tick_late += *applied == *previous ? 1 : 0;
  }
  std::printf(
      "real time, robot %d: %d ticks compared; applied the answer to its own pose on %d, "
      "the previous answer on %d\n",
      robot, compared, same, one_tick_late);
  EXPECT_GT(compared, 80);
  // An answer takes well under a millisecond of a 10 ms period: hardly any misses its step.
  EXPECT_GE(same, compared - 10);
  std::filesystem::remove_all(dir);
}

// Real time, a lossy link: robot 1's agent never sees the first delivery of its pose. The
// plant re-sends a pose whose answer has not come within the period (a quarter of it in), so
// the answer still arrives before the tick is due and the step applies it: hardly a miss.
// (Without the re-sends every tick of robot 1 would miss and its pose reports would lag.)
TEST(PlantAppProcess, RealTimeResendsAnUnansweredPoseWithinTheTick) {
  const auto dir = TempDir("resend");
  const auto scenario_path = WriteScenario(dir, 1.0, "REAL_TIME");
  const scenario::Scenario scenario = scenario::LoadScenario(scenario_path);
  TestAgents agents(scenario, TestDomainId());
  const int robot = scenario.robots.front().id;
  agents.LoseFirstDelivery(robot);
  const pid_t pid = Spawn(PlantArgs(scenario_path, dir / "out"), dir / "plant.stderr");
  ASSERT_GT(pid, 0);
  ASSERT_EQ(WaitExit(pid), 0) << ReadFile(dir / "plant.stderr");
  int compared = 0, applied_in_time = 0;
  for (std::uint64_t k = 1; k + 1 < 100; ++k) {
    const std::optional<control::Vec3> answer = agents.Answered(robot, k);
    const std::optional<control::Vec3> applied = agents.ReportedApplied(robot, k + 1);
    if (!answer || !applied) continue;
    ++compared;
    applied_in_time += *applied == *answer ? 1 : 0;
  }
  const std::string json = ReadFile(dir / "out" / "summary.json");
  const double resends = NumberAfter(json, "pose_resends");
  const double misses = NumberAfter(json, "deadline_misses");
  std::printf("robot %d: %d ticks compared, %d applied in time; pose_resends %.0f, misses %.0f\n",
              robot, compared, applied_in_time, resends, misses);
  EXPECT_GT(compared, 80);
  EXPECT_GE(applied_in_time, compared - 10);
  EXPECT_GE(resends, 98.0);  // at least one re-send of every tick's pose
  EXPECT_LT(misses, 10.0);
  std::filesystem::remove_all(dir);
}

// A motor cannot exceed its limit: robot 1's agent answers 50 N m on every wheel (faulty, or
// forged by anyone on the network), and the plant applies each wheel clamped to the robot's
// torque_limit_nm (1.4 N m), reports that as applied, and counts every clamped answer.
TEST(PlantAppProcess, TorquesPastTheLimitAreClampedAndCounted) {
  const auto dir = TempDir("clamp");
  const auto scenario_path = WriteScenario(dir, 1.0, "LOCKSTEP");
  const scenario::Scenario scenario = scenario::LoadScenario(scenario_path);
  TestAgents agents(scenario, TestDomainId());
  const int robot = scenario.robots.front().id;
  const double limit_nm = scenario.robots.front().model.torque_limit_nm;
  agents.ForgeTorques(robot, control::Vec3(50.0, -1e300, 0.5));
  const pid_t pid = Spawn(PlantArgs(scenario_path, dir / "out"), dir / "plant.stderr");
  ASSERT_GT(pid, 0);
  ASSERT_EQ(WaitExit(pid), 0) << ReadFile(dir / "plant.stderr");
  int checked = 0;
  for (std::uint64_t k = 1; k < 100; ++k) {
    const std::optional<control::Vec3> applied = agents.ReportedApplied(robot, k);
    if (!applied) continue;
    ++checked;
    EXPECT_EQ(*applied, control::Vec3(limit_nm, -limit_nm, 0.5)) << "tick " << k;
  }
  EXPECT_GT(checked, 90);
  const std::string json = ReadFile(dir / "out" / "summary.json");
  const double clamped = NumberAfter(json, "torque_clamped");
  std::printf("robot %d: %d applied torques checked; torque_clamped %.0f\n", robot, checked,
              clamped);
  EXPECT_GE(clamped, 99.0);  // every answered tick (100 in all)
  EXPECT_LE(clamped, 100.0);
  std::filesystem::remove_all(dir);
}

// An answer to a tick the plant has not published (forged: tick 10^9) is refused and counted.
// Kept, it would be the newest answer for good: in real time the plant applied it in place of
// every real answer after it, without counting a miss.
TEST(PlantAppProcess, AnAnswerToAFutureTickIsRefusedAndCounted) {
  const auto dir = TempDir("future");
  const auto scenario_path = WriteScenario(dir, 1.0, "REAL_TIME");
  const scenario::Scenario scenario = scenario::LoadScenario(scenario_path);
  TestAgents agents(scenario, TestDomainId());
  const int robot = scenario.robots.front().id;
  const pid_t pid = Spawn(PlantArgs(scenario_path, dir / "out"), dir / "plant.stderr");
  ASSERT_GT(pid, 0);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (agents.LatestTick() < 20 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  msg::WheelTorques forged;
  forged.robot_id(static_cast<std::uint32_t>(robot));
  forged.tick(1'000'000'000);
  forged.tau1_nm(1.0);
  forged.tau2_nm(-1.0);
  forged.tau3_nm(1.0);
  forged.step_status(msg::STEP_OK);
  const std::uint64_t forged_at = agents.LatestTick();
  for (int i = 0; i < 5; ++i) agents.Inject(forged);
  ASSERT_EQ(WaitExit(pid), 0) << ReadFile(dir / "plant.stderr");
  int compared = 0, applied_real = 0;
  for (std::uint64_t k = forged_at + 2; k + 1 < 100; ++k) {
    const std::optional<control::Vec3> answer = agents.Answered(robot, k);
    const std::optional<control::Vec3> applied = agents.ReportedApplied(robot, k + 1);
    if (!answer || !applied) continue;
    ++compared;
    applied_real += *applied == *answer ? 1 : 0;
  }
  const std::string json = ReadFile(dir / "out" / "summary.json");
  const double future = NumberAfter(json, "future_answers");
  std::printf(
      "forged at tick %llu; after it %d of %d ticks applied the real answer; "
      "future_answers %.0f\n",
      static_cast<unsigned long long>(forged_at), applied_real, compared, future);
  EXPECT_GT(compared, 50);
  EXPECT_GE(applied_real, compared - 10);
  EXPECT_GE(future, 1.0);  // keep-last 1: a burst may be taken as fewer samples
  EXPECT_LE(future, 5.0);
  std::filesystem::remove_all(dir);
}

// Real time, 3 s: the plant is stopped for 1.5 s a second into the run. It resumes from now
// (no fast-forward through the lost time with held torques): one plant_stall event, wall_s is
// the real wall time, the real-time factor shows the stall, and the stall is not a streak of
// deadline misses.
TEST(PlantAppProcess, StalledRealtimePlantResumesFromNowAndCountsOneStall) {
  const auto dir = TempDir("stall");
  const auto scenario_path = WriteScenario(dir, 3.0, "REAL_TIME");
  const scenario::Scenario scenario = scenario::LoadScenario(scenario_path);
  TestAgents agents(scenario, TestDomainId());
  const pid_t pid = Spawn(PlantArgs(scenario_path, dir / "out"), dir / "plant.stderr");
  ASSERT_GT(pid, 0);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (agents.LatestTick() < 100 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_GE(agents.LatestTick(), 100u);
  ASSERT_EQ(kill(pid, SIGSTOP), 0);
  const std::uint64_t stopped_at = agents.LatestTick();
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  ASSERT_EQ(kill(pid, SIGCONT), 0);
  // 0.3 s after the resume: at most ~30 more ticks, not the 150 a fast-forward would run.
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const std::uint64_t resumed_by = agents.LatestTick();
  EXPECT_EQ(WaitExit(pid), 0) << ReadFile(dir / "plant.stderr");
  const std::string json = ReadFile(dir / "out" / "summary.json");
  const double wall_s = NumberAfter(json, "\"wall_s\":");
  const double rtf = NumberAfter(json, "real_time_factor");
  const double misses = NumberAfter(json, "deadline_misses");
  const double stalls = NumberAfter(json, "stalls");
  const double lost_s = NumberAfter(json, "stalls [0-9]+ \\(");
  std::printf(
      "ticks %llu -> %llu in the 0.3 s after the resume; wall_s %.3f, rtf %.4f, "
      "misses %.0f, stalls %.0f (%.3f s lost)\n",
      static_cast<unsigned long long>(stopped_at), static_cast<unsigned long long>(resumed_by),
      wall_s, rtf, misses, stalls, lost_s);
  EXPECT_LT(resumed_by - stopped_at, 60u);
  EXPECT_NE(json.find("\"ticks\": 300"), std::string::npos);
  EXPECT_NE(json.find("plant_stall"), std::string::npos) << json;
  EXPECT_EQ(stalls, 1.0) << json;
  EXPECT_GT(lost_s, 1.3);
  EXPECT_LT(lost_s, 2.5);
  EXPECT_GT(wall_s, 3.0 + 1.3);  // the real wall time, stall included
  EXPECT_LT(rtf, 3.0 / 4.3);
  EXPECT_GE(misses, 0.0);
  EXPECT_LT(misses, 10.0);
  std::filesystem::remove_all(dir);
}

// summary.json on a full disk: convoy-plant says which file and why on stderr (the launcher
// prints a dead process's last stderr lines) and exits 1.
TEST(PlantAppProcess, SummaryOnAFullDiskIsReportedOnStderrWithTheFileAndTheCause) {
  const auto dir = TempDir("full_summary");
  const auto scenario_path = WriteScenario(dir, 0.5, "LOCKSTEP");
  const scenario::Scenario scenario = scenario::LoadScenario(scenario_path);
  std::filesystem::create_directories(dir / "out");
  std::filesystem::create_symlink("/dev/full", dir / "out" / "summary.json");
  TestAgents agents(scenario, TestDomainId());
  std::vector<std::string> args = PlantArgs(scenario_path, dir / "out");
  args.push_back("--quiet");
  const pid_t pid = Spawn(args, dir / "plant.stderr");
  ASSERT_GT(pid, 0);
  EXPECT_EQ(WaitExit(pid), 1);
  const std::string stderr_text = ReadFile(dir / "plant.stderr");
  EXPECT_NE(stderr_text.find("convoy-plant: cannot write " +
                             (dir / "out" / "summary.json").string() + ": " + kEnospc),
            std::string::npos)
      << stderr_text;
  std::filesystem::remove_all(dir);
}

// ---- the run outputs' error reporting ----

TEST(RunOutputFile, AFullDiskIsReportedAtTheFlushWithTheFileAndTheCause) {
  run::OutputFile file("/dev/full");
  EXPECT_TRUE(file.Write("buffered, not yet written\n"));  // buffered: no error yet
  EXPECT_TRUE(file.ok());
  EXPECT_FALSE(file.Flush());
  EXPECT_EQ(file.error(), "cannot write /dev/full: " + kEnospc);
  EXPECT_FALSE(file.Write("more"));  // nothing more is written; the first cause stays
  EXPECT_FALSE(file.Close());
  EXPECT_EQ(file.error(), "cannot write /dev/full: " + kEnospc);
  EXPECT_THROW(file.ThrowIfFailed(), std::runtime_error);
}

TEST(RunOutputFile, AFileThatCannotBeCreatedNamesItselfAndTheCause) {
  try {
    run::OutputFile file("/nonexistent-dir/summary.json");
    FAIL() << "created";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()),
              "cannot create /nonexistent-dir/summary.json: No such file or directory");
  }
}

TEST(RunOutputFile, WrittenTextIsThereAfterClose) {
  const auto dir = TempDir("text");
  run::WriteTextFile(dir / "a.txt", "line 1\nline 2\n");
  EXPECT_EQ(ReadFile(dir / "a.txt"), "line 1\nline 2\n");
  std::filesystem::remove_all(dir);
}

TEST(RunOutputFile, TickCsvOnAFullDiskFailsOnceItsBufferIsWrittenAndSaysWhy) {
  const auto dir = TempDir("csv");
  std::filesystem::create_symlink("/dev/full", dir / "ticks.csv");
  run::TickCsvWriter csv(dir / "ticks.csv");
  domain::RobotTick tick;
  tick.robot_id = 1;
  int rows = 0;
  for (; rows < 100000 && csv.ok(); ++rows) {
    tick.t_s = rows * 0.01;
    csv.OnRobotTick(tick);  // never throws in the loop
  }
  EXPECT_FALSE(csv.ok());
  EXPECT_LT(rows, 2000);  // noticed when the first buffer (64 KiB) went to the OS
  EXPECT_EQ(csv.error(), "cannot write " + (dir / "ticks.csv").string() + ": " + kEnospc);
  EXPECT_THROW(csv.Flush(), std::runtime_error);
  std::filesystem::remove_all(dir);
}

TEST(RunOutputFile, SummaryJsonOnAFullDiskThrowsWithTheFileAndTheCause) {
  const auto dir = TempDir("json");
  std::filesystem::create_symlink("/dev/full", dir / "summary.json");
  try {
    run::WriteSummaryJson(run::RunSummary{}, dir / "summary.json");
    FAIL() << "written";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()),
              "cannot write " + (dir / "summary.json").string() + ": " + kEnospc);
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace convoy::plant_app
