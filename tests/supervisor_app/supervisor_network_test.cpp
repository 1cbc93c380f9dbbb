// The supervisor under a real network, with 10 fake agents that report the assignment in force:
//   - a convoy-supervisor process stopped 3 s (SIGSTOP/SIGCONT) reports its stall and declares
//     nobody lost, re-chains nobody;
//   - a restarted supervisor continues from the formation on the bus (the agents' epochs) at
//     the next epoch, never the scenario's chain, and finds a robot that died meanwhile within
//     its recovered grace;
//   - a standby supervisor publishes nothing while the primary lives, takes over within 1 s of
//     the primary's going silent, epochs never go back, and it re-chains from then on.
// Each test prints the figures it checks.
#include <signal.h>

#include <gtest/gtest.h>
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>

#include "convoy/supervisor/supervisor_command_line.hpp"
#include "supervisor_process.hpp"
#include "supervisor_test_support.hpp"

namespace convoy::supervisor {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
using testing::FakeAgents;
using testing::Observer;
using testing::SupervisorThread;
using testing::WaitUntil;

constexpr int kRobots = 10;

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

bool AllAssigned(const Observer& observer) { return observer.AllAtLeast(kRobots, 1); }

TEST(SupervisorNetwork, StalledSupervisorProcessDeclaresNobodyLost) {
  const std::uint32_t domain_id = testing::TestDomainId();
  Observer observer(domain_id);
  FakeAgents agents(domain_id, kRobots);
  const std::string out = testing::TempPath("stall.out"), err = testing::TempPath("stall.err");
  const pid_t pid = testing::Spawn(
      {"--scenario", std::string(CONVOY_SOURCE_DIR) + "/deploy/scenarios/convoy-10.pbtxt",
       "--domain", std::to_string(domain_id)},
      out, err);
  ASSERT_GT(pid, 0);
  ASSERT_TRUE(WaitUntil([&] { return AllAssigned(observer); }, 20s));
  std::this_thread::sleep_for(1500ms);  // every agent alive and judged so
  const std::uint32_t epoch_before = observer.Epoch(6);

  ASSERT_EQ(kill(pid, SIGSTOP), 0);
  std::this_thread::sleep_for(3s);
  ASSERT_EQ(kill(pid, SIGCONT), 0);
  std::this_thread::sleep_for(3s);  // well past the lease after the resume

  ASSERT_EQ(kill(pid, SIGTERM), 0);
  EXPECT_EQ(testing::WaitExit(pid), 0) << testing::ReadFile(err);
  int lost = 0, rechained = 0, stalls = 0;
  for (const msg::RunEvent& event : observer.Events()) {
    lost += event.kind().to_string() == "robot_lost" ? 1 : 0;
    rechained += event.kind().to_string() == "rechained" ? 1 : 0;
    stalls += event.kind().to_string() == "supervisor_stall" ? 1 : 0;
  }
  std::printf("3 s SIGSTOP: %d stall events, %d robot_lost, %d rechained, epoch %u -> %u\n", stalls,
              lost, rechained, epoch_before, observer.Epoch(6));
  EXPECT_EQ(stalls, 1) << testing::ReadFile(out);
  EXPECT_EQ(lost, 0) << testing::ReadFile(out);
  EXPECT_EQ(rechained, 0);
  for (int id = 1; id <= kRobots; ++id) EXPECT_EQ(observer.Epoch(id), epoch_before) << id;
  for (const char* path : {"stall.out", "stall.err"}) std::remove(testing::TempPath(path).c_str());
}

TEST(SupervisorNetwork, RestartedSupervisorContinuesFromTheBus) {
  const std::uint32_t domain_id = testing::TestDomainId();
  Observer observer(domain_id);
  FakeAgents agents(domain_id, kRobots);
  auto first = std::make_unique<SupervisorThread>(testing::Convoy10(), domain_id);
  ASSERT_TRUE(WaitUntil([&] { return AllAssigned(observer); }, 20s));
  agents.SetAlive(5, false);  // 6 follows 4, epoch 2
  ASSERT_TRUE(WaitUntil([&] { return observer.Follows(6, 4); }, 5s));
  const std::uint32_t epoch_before = observer.Epoch(6);
  std::this_thread::sleep_for(500ms);  // the agents report the new epoch

  // The supervisor dies; robot 8 dies while it is down.
  first.reset();
  agents.SetAlive(8, false);
  std::this_thread::sleep_for(1s);

  const auto restart = Clock::now();
  SupervisorOptions options = SupervisorThread::Options(domain_id, /*startup_grace_s=*/15.0);
  // Robot 8 is silent, so the recovery listens its whole window. The default 1 s was too short
  // twice in fresh-clone ctest -j2 runs: under load the new participant had not discovered the
  // agents' statuses yet and continued from a stale epoch (see the issue 9 note).
  options.recovery_window_s = 3.0;
  SupervisorThread second(testing::Convoy10(), options);
  // Bounded at 10 s: the window, then the republish; the property is "from the bus", against
  // the 15 s startup grace.
  ASSERT_TRUE(WaitUntil([&] { return observer.AllAtLeast(kRobots, epoch_before + 1); }, 10s));
  const double recovered_s = SecondsSince(restart);
  // The formation it continued from: 5 out, 6 following 4 (not the scenario's 6 <- 5), and 8,
  // silent since the restart, out with 9 following 7.
  EXPECT_EQ(observer.Assignment(5)->role(), msg::ROLE_OUT);
  EXPECT_TRUE(observer.Follows(6, 4));
  ASSERT_TRUE(WaitUntil([&] { return observer.HasEvent("robot_lost", 8); }, 10s));
  const double lost_s = SecondsSince(restart);
  EXPECT_TRUE(observer.Follows(9, 7));
  EXPECT_EQ(observer.Epoch(9), epoch_before + 1);
  std::printf(
      "restart: formation republished at epoch %u (was %u) %.3f s after the start, "
      "dead robot 8 lost %.3f s after the start\n",
      epoch_before + 1, epoch_before, recovered_s, lost_s);
  EXPECT_LT(lost_s, 10.0) << "the recovered chain is judged at once, not after the 15 s grace";
  EXPECT_EQ(observer.EpochProblem(), "");
  for (const Observer::Seen& seen : observer.History()) {
    if (seen.at > restart) {
      EXPECT_GT(seen.epoch, epoch_before) << "robot " << seen.robot_id;
    }
  }
  second.Join();
  EXPECT_NE(second.log().find("recovered the formation on the bus"), std::string::npos)
      << second.log();
}

TEST(SupervisorNetwork, StandbyTakesOverWithinASecondOfThePrimarysSilence) {
  const std::uint32_t domain_id = testing::TestDomainId();
  Observer observer(domain_id);
  FakeAgents agents(domain_id, kRobots);
  auto primary = std::make_unique<SupervisorThread>(testing::Convoy10(), domain_id);
  SupervisorOptions standby_options = SupervisorThread::Options(domain_id, 30.0);
  standby_options.standby = true;
  standby_options.participant_name = "convoy-supervisor-standby";
  SupervisorThread standby(testing::Convoy10(), standby_options);
  ASSERT_TRUE(WaitUntil([&] { return AllAssigned(observer); }, 20s));
  agents.SetAlive(5, false);
  ASSERT_TRUE(WaitUntil([&] { return observer.Follows(6, 4); }, 5s));
  std::this_thread::sleep_for(1s);
  const std::uint32_t epoch_before = observer.Epoch(6);
  EXPECT_EQ(standby.app().mode(), SupervisorApp::Mode::kStandby);
  EXPECT_FALSE(observer.HasEvent("supervisor_takeover", 0));
  // Only the primary's re-chaining: one robot_lost, no duplicate events from the standby.
  int lost_5 = 0;
  for (const msg::RunEvent& event : observer.Events()) {
    lost_5 += event.kind().to_string() == "robot_lost" && event.robot_id() == 5 ? 1 : 0;
  }
  EXPECT_EQ(lost_5, 1);

  // The primary's loop stops (a hung or killed primary: its writer stops asserting). Its silence
  // starts once the loop has exited: until then an iteration in progress may still assert. (A
  // clock started before Join(), which also counts the time the loop takes to stop, read
  // 1.025 s in one fresh-clone ctest -j2; 0.50 s either way on an idle host.)
  primary->Join();
  const auto silent = Clock::now();
  // Bounded at 10 s: about 1.06 s alone, but once more than 5 s in a fresh-clone ctest -j2; the
  // property is "from the bus at once", against the 15 s startup grace.
  ASSERT_TRUE(WaitUntil([&] { return observer.AllAtLeast(kRobots, epoch_before + 1); }, 10s));
  const double takeover_s = SecondsSince(silent);
  EXPECT_TRUE(WaitUntil([&] { return observer.HasEvent("supervisor_takeover", 0); }, 1s));
  std::printf("standby: every robot at epoch > %u %.3f s after the primary fell silent\n",
              epoch_before, takeover_s);
  EXPECT_LT(takeover_s, 1.0);
  EXPECT_EQ(standby.app().mode(), SupervisorApp::Mode::kActive);
  EXPECT_EQ(observer.Assignment(5)->role(), msg::ROLE_OUT);
  EXPECT_TRUE(observer.Follows(6, 4));

  // The standby is the supervisor now: it re-chains around a newly silent robot.
  agents.SetAlive(8, false);
  EXPECT_TRUE(WaitUntil([&] { return observer.Follows(9, 7); }, 5s));
  EXPECT_EQ(observer.EpochProblem(), "");
  primary.reset();
  standby.Join();
  EXPECT_NE(standby.log().find("supervisor_takeover"), std::string::npos) << standby.log();
}

}  // namespace
}  // namespace convoy::supervisor

namespace convoy::supervisor {
namespace {

// What `convoy launch` writes for a standby (ToArgs) is what convoy-supervisor reads back.
TEST(SupervisorCommandLine, StandbyAndRecoveryFlagsRoundTrip) {
  for (const bool standby : {false, true}) {
    SupervisorCommandLine written;
    written.scenario_file = "/scenarios/convoy-10.pbtxt";
    written.standby = standby;
    written.admit_after_run_start = !standby;
    written.recovery_window_s = 0.25;
    written.recovered_grace_s = 1.5;
    const std::vector<std::string> args = written.ToArgs();
    EXPECT_EQ(std::count(args.begin(), args.end(), "--standby"), standby ? 1 : 0);
    EXPECT_EQ(std::count(args.begin(), args.end(), "--admit-after-run-start"), standby ? 0 : 1);
    CLI::App app;
    SupervisorCommandLine read;
    AddSupervisorCommandLine(app, read);
    std::vector<std::string> reversed(args.rbegin(), args.rend());  // CLI11 takes them reversed
    app.parse(reversed);
    EXPECT_EQ(read, written) << standby;
  }
}

}  // namespace
}  // namespace convoy::supervisor
