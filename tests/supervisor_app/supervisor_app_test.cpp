// SupervisorApp on DDS with 10 fake agents (convoy-10): every robot gets its assignment; a
// silent agent is re-chained around within ~2 s (robot_lost + rechained events, new epoch) and
// put back when it asserts again; an alive agent that keeps waiting for its assignment gets the
// same sample again (assignment_resent), about twice a second, and no more once it has it. And
// the convoy-supervisor executable: bad scenario -> exit 2 with file:line:col, SIGTERM -> exit 0.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <string>
#include <thread>

#include "supervisor_process.hpp"
#include "supervisor_test_support.hpp"

extern char** environ;

namespace convoy::supervisor {
namespace {

using namespace std::chrono_literals;
using testing::FakeAgents;
using testing::Observer;
using testing::ReadFile;
using testing::Spawn;
using testing::SupervisorThread;
using testing::TempPath;
using testing::WaitExit;
using testing::WaitUntil;

TEST(SupervisorApp, PlanFromScenarioIsTheConfiguredChain) {
  const FormationPlan plan = PlanFromScenario(testing::Convoy10());
  ASSERT_EQ(plan.robot_ids().size(), 10u);
  EXPECT_EQ(plan.AssignmentOf(1).role, domain::Role::kLeader);
  for (int id = 2; id <= 10; ++id) EXPECT_EQ(plan.AssignmentOf(id).leader_id, id - 1);
}

TEST(SupervisorApp, RechainsAroundASilentAgentAndBack) {
  const std::uint32_t domain_id = testing::TestDomainId();
  Observer observer(domain_id);
  SupervisorThread supervisor(testing::Convoy10(), domain_id);
  FakeAgents agents(domain_id, 10);

  // Every robot gets its scenario assignment.
  ASSERT_TRUE(WaitUntil(
      [&] {
        for (int id = 1; id <= 10; ++id) {
          if (!observer.Assignment(id)) return false;
        }
        return true;
      },
      20s));
  EXPECT_EQ(observer.Assignment(1)->role(), msg::ROLE_LEADER);
  for (int id = 2; id <= 10; ++id) EXPECT_TRUE(observer.Follows(id, id - 1)) << id;
  const std::uint32_t epoch_before = observer.Epoch(6);
  EXPECT_EQ(epoch_before, 1u);

  // All healthy for a while (three leases, past the first deadline): nobody is lost.
  std::this_thread::sleep_for(2s);
  for (int id = 1; id <= 10; ++id) EXPECT_FALSE(observer.HasEvent("robot_lost", id)) << id;
  EXPECT_EQ(supervisor.app().epoch(), 1u);

  // Agent 5 hangs: robot 6 follows 4 with a new epoch, robot 5 is out.
  agents.SetAlive(5, false);
  const auto hang = std::chrono::steady_clock::now();
  ASSERT_TRUE(WaitUntil([&] { return observer.Follows(6, 4); }, 5s));
  const auto detection = std::chrono::steady_clock::now() - hang;
  EXPECT_LT(detection, 2500ms);
  EXPECT_GT(observer.Epoch(6), epoch_before);
  ASSERT_TRUE(WaitUntil([&] { return observer.Assignment(5)->role() == msg::ROLE_OUT; }, 2s));
  EXPECT_EQ(observer.Epoch(5), observer.Epoch(6));
  ASSERT_TRUE(WaitUntil([&] { return observer.HasEvent("robot_lost", 5); }, 2s));
  ASSERT_TRUE(WaitUntil(
      [&] { return observer.HasEvent("rechained", 6, "follower of 5 -> follower of 4"); }, 2s));
  EXPECT_TRUE(observer.HasEvent("rechained", 5, "follower of 4 -> out"));
  for (int id : {1, 2, 3, 4, 7, 8, 9, 10}) {
    EXPECT_FALSE(observer.HasEvent("robot_lost", id)) << id;
    EXPECT_FALSE(observer.HasEvent("rechained", id)) << id;
  }
  // The robots ahead of the change keep their epoch; those behind it get the new one, their
  // leaders unchanged (their divergence watchdogs restart the saturation test).
  for (int id : {1, 2, 3, 4}) EXPECT_EQ(observer.Epoch(id), 1u) << id;
  for (int id : {7, 8, 9, 10}) {
    EXPECT_TRUE(WaitUntil([&] { return observer.Epoch(id) == observer.Epoch(6); }, 2s)) << id;
    EXPECT_TRUE(observer.Follows(id, id - 1)) << id;
  }
  const std::uint32_t epoch_lost = observer.Epoch(6);

  // Agent 5 resumes: robot 5 back as follower of 4, robot 6 follows 5 again.
  agents.SetAlive(5, true);
  ASSERT_TRUE(WaitUntil([&] { return observer.Follows(5, 4) && observer.Follows(6, 5); }, 5s));
  EXPECT_GT(observer.Epoch(6), epoch_lost);
  EXPECT_EQ(observer.Epoch(5), observer.Epoch(6));
  EXPECT_TRUE(WaitUntil([&] { return observer.HasEvent("robot_rejoined", 5); }, 2s));

  // Events are stamped -1: no plant in this test.
  for (const msg::RunEvent& event : observer.Events()) EXPECT_EQ(event.stamp_ns(), -1);

  supervisor.Join();
  EXPECT_EQ(supervisor.exit_code(), 0);
  const std::string log = supervisor.log();
  EXPECT_NE(log.find("robot_lost robot 5"), std::string::npos) << log;
  EXPECT_NE(log.find("rechained robot 6: follower of 5 -> follower of 4"), std::string::npos)
      << log;
  EXPECT_NE(log.find("robot_rejoined robot 5"), std::string::npos) << log;
}

// A rejoin (as after a stuck secured handshake, here forced by the test hook) replaces the
// supervisor's participant without a visible change: no robot lost, no new epoch, the fresh
// writers hold every assignment and event written before (a late observer finds them), the
// replaced participant leaves, and the fresh one re-chains.
TEST(SupervisorApp, ARejoinReplacesTheParticipantAndChangesNothing) {
  const std::uint32_t domain_id = testing::TestDomainId();
  Observer observer(domain_id);
  SupervisorOptions options = SupervisorThread::Options(domain_id, 30.0);
  options.test_rejoin_after_s = 6.0;
  SupervisorThread supervisor(testing::Convoy10(), options);
  FakeAgents agents(domain_id, 10);

  ASSERT_TRUE(WaitUntil([&] { return observer.HasEvent("convoy_admitted", 0); }, 20s));
  ASSERT_EQ(supervisor.app().rejoins(), 0) << "admitted only after the rejoin: nothing to carry";
  ASSERT_TRUE(observer.AllAtLeast(10, 1));
  ASSERT_TRUE(WaitUntil([&] { return supervisor.app().rejoins() == 1; }, 20s));
  // Make before break: both participants' assignment writers, then the fresh one's alone.
  ASSERT_TRUE(WaitUntil([&] { return observer.AssignmentWritersMatched() == 2; }, 10s));
  ASSERT_TRUE(WaitUntil([&] { return observer.AssignmentWritersMatched() == 1; }, 15s));
  std::this_thread::sleep_for(1s);  // two leases: a loss the handover caused would show
  EXPECT_EQ(supervisor.app().epoch(), 1u);
  EXPECT_EQ(observer.EpochProblem(), "");
  for (int id = 1; id <= 10; ++id) {
    EXPECT_EQ(observer.Epoch(id), 1u) << id;
    EXPECT_FALSE(observer.HasEvent("robot_lost", id)) << id;
    EXPECT_FALSE(observer.HasEvent("rechained", id)) << id;
  }

  // A participant that joins now gets, from the fresh writers alone, what was written before.
  Observer late(domain_id);
  ASSERT_TRUE(WaitUntil([&] { return late.AllAtLeast(10, 1); }, 10s));
  EXPECT_EQ(late.Assignment(1)->role(), msg::ROLE_LEADER);
  for (int id = 2; id <= 10; ++id) EXPECT_TRUE(late.Follows(id, id - 1)) << id;
  ASSERT_TRUE(WaitUntil([&] { return late.HasEvent("convoy_admitted", 0); }, 10s));

  // The fresh participant does the work: agent 5 hangs, robot 6 follows 4.
  agents.SetAlive(5, false);
  ASSERT_TRUE(WaitUntil([&] { return observer.Follows(6, 4) && late.Follows(6, 4); }, 5s));
  EXPECT_GT(observer.Epoch(6), 1u);
  EXPECT_TRUE(WaitUntil([&] { return late.HasEvent("robot_lost", 5); }, 2s));

  supervisor.Join();
  EXPECT_EQ(supervisor.exit_code(), 0);
  const std::string log = supervisor.log();
  EXPECT_NE(log.find("rejoining the domain with a fresh participant (1 of at most 3): "
                     "the test hook (test_rejoin_after_s)"),
            std::string::npos)
      << log;
  EXPECT_NE(log.find("the fresh participant took over"), std::string::npos) << log;
}

TEST(SupervisorApp, RestartedAgentIsANewWriterAndRejoins) {
  const std::uint32_t domain_id = testing::TestDomainId();
  Observer observer(domain_id);
  SupervisorThread supervisor(testing::Convoy10(), domain_id);
  FakeAgents agents(domain_id, 10);
  ASSERT_TRUE(WaitUntil([&] { return observer.Assignment(10).has_value(); }, 20s));
  std::this_thread::sleep_for(1s);  // every robot alive

  // The process of agent 7 dies (its writer goes away) and comes back 2 s later.
  std::thread restart([&] { agents.Restart(7, 2s); });
  EXPECT_TRUE(WaitUntil([&] { return observer.Follows(8, 6); }, 5s));
  EXPECT_TRUE(WaitUntil([&] { return observer.HasEvent("robot_lost", 7); }, 2s));
  restart.join();
  // Bounded, not a timing target: under ctest -j2 on 2 cores the rejoin once took over 5 s.
  EXPECT_TRUE(WaitUntil([&] { return observer.Follows(7, 6) && observer.Follows(8, 7); }, 15s));
  // The supervisor writes the assignments before the event, on another writer: the event may
  // arrive a little after them (it once had not, over the transports).
  EXPECT_TRUE(WaitUntil([&] { return observer.HasEvent("robot_rejoined", 7); }, 2s));
}

int CountEvents(const Observer& observer, const std::string& kind, int robot_id) {
  int count = 0;
  for (const msg::RunEvent& event : observer.Events()) {
    count +=
        event.kind().to_string() == kind && event.robot_id() == static_cast<std::uint32_t>(robot_id)
            ? 1
            : 0;
  }
  return count;
}

int CountSamples(const Observer& observer, int robot_id) {
  int count = 0;
  for (const Observer::Seen& seen : observer.History()) count += seen.robot_id == robot_id ? 1 : 0;
  return count;
}

TEST(SupervisorApp, ResendsTheAssignmentOfAnAgentThatKeepsWaiting) {
  const std::uint32_t domain_id = testing::TestDomainId();
  Observer observer(domain_id);
  SupervisorThread supervisor(testing::Convoy10(), domain_id);
  FakeAgents agents(domain_id, 10);
  ASSERT_TRUE(WaitUntil([&] { return observer.AllAtLeast(10, 1); }, 20s));
  std::this_thread::sleep_for(1500ms);  // every robot alive and on epoch 1
  EXPECT_EQ(CountEvents(observer, "assignment_resent", 3), 0) << "nobody lags yet";
  const int samples_before = CountSamples(observer, 3);

  // Agent 3 stops receiving its assignment (alive, waiting): written again, same epoch.
  const auto deaf_at = std::chrono::steady_clock::now();
  agents.SetDeaf(3, true);
  ASSERT_TRUE(WaitUntil([&] { return observer.HasEvent("assignment_resent", 3); }, 5s));
  const double first_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - deaf_at).count();
  std::this_thread::sleep_for(2s);
  agents.SetDeaf(3, false);
  std::this_thread::sleep_for(1s);  // its next statuses report epoch 1 again
  const int resent = CountEvents(observer, "assignment_resent", 3);
  const int samples = CountSamples(observer, 3) - samples_before;
  std::printf(
      "deaf agent 3: first re-send %.2f s after it stopped listening; %d re-sends (%d "
      "samples) in ~%.1f s deaf\n",
      first_s, resent, samples, first_s + 2.0);
  // One per 0.5 s at most, while deaf (plus the one its last lagging status may still cause).
  EXPECT_GE(resent, 3);
  EXPECT_LE(resent, static_cast<int>((first_s + 3.0) / 0.5) + 1);
  EXPECT_GE(samples, resent);
  EXPECT_EQ(observer.Epoch(3), 1u) << "the same epoch, not a re-chain";
  EXPECT_TRUE(observer.Follows(3, 2));
  EXPECT_EQ(observer.EpochProblem(), "");
  EXPECT_EQ(supervisor.app().epoch(), 1u);
  for (int id = 1; id <= 10; ++id) {
    EXPECT_FALSE(observer.HasEvent("robot_lost", id)) << id;
    EXPECT_FALSE(observer.HasEvent("rechained", id)) << id;
    if (id != 3) {
      EXPECT_EQ(CountEvents(observer, "assignment_resent", id), 0) << id;
    }
  }
  // In line again: nothing more.
  std::this_thread::sleep_for(1500ms);
  EXPECT_EQ(CountEvents(observer, "assignment_resent", 3), resent);
  supervisor.Join();
  EXPECT_NE(supervisor.log().find("assignment_resent robot 3: epoch=1 again: status "
                                  "waiting_assignment (epoch 0)"),
            std::string::npos)
      << supervisor.log();
}

TEST(SupervisorApp, RobotSilentThroughTheStartupGraceIsLost) {
  const std::uint32_t domain_id = testing::TestDomainId();
  Observer observer(domain_id);
  FakeAgents agents(domain_id, 10);
  agents.SetAlive(10, false);  // its writer exists but never says anything
  SupervisorThread supervisor(testing::Convoy10(), domain_id, /*startup_grace_s=*/3.0);
  ASSERT_TRUE(WaitUntil(
      [&] {
        const std::optional<msg::Assignment> a = observer.Assignment(10);
        return a && a->role() == msg::ROLE_OUT;
      },
      15s));
  EXPECT_TRUE(WaitUntil([&] { return observer.HasEvent("robot_lost", 10); }, 2s));
  for (int id = 1; id <= 9; ++id) EXPECT_FALSE(observer.HasEvent("robot_lost", id)) << id;
}

// Once the plant's status says finished the run is over: as a launch ends its agents stop, and
// their silence is not a loss. The same silence before it is re-chained around within 2.5 s
// (RechainsAroundASilentAgentAndBack), and so it is again once a plant's status says it runs.
TEST(SupervisorApp, NoRobotIsJudgedAfterThePlantFinishedTheRun) {
  const std::uint32_t domain_id = testing::TestDomainId();
  Observer observer(domain_id);
  SupervisorThread supervisor(testing::Convoy10(), domain_id);
  FakeAgents agents(domain_id, 10);
  ASSERT_TRUE(WaitUntil([&] { return observer.Assignment(10).has_value(); }, 20s));

  dds::Participant plant(testing::TestParticipantConfig(domain_id, "convoy-plant"));
  dds::Writer<msg::PlantStatus> status_writer(plant);
  ASSERT_TRUE(status_writer.WaitForMatched(1, 10s));
  msg::PlantStatus status;
  status.tick(6000);
  status.duration_s(60.0);
  status.finished(true);
  for (int i = 0; i < 10; ++i) {  // best effort, as the plant repeats its last status
    ASSERT_TRUE(status_writer.Write(status));
    std::this_thread::sleep_for(20ms);
  }

  for (int id = 1; id <= 10; ++id) agents.SetAlive(id, false);  // the launch stops them
  std::this_thread::sleep_for(3500ms);
  for (int id = 1; id <= 10; ++id) {
    EXPECT_FALSE(observer.HasEvent("robot_lost", id)) << id;
    EXPECT_FALSE(observer.HasEvent("rechained", id)) << id;
  }
  EXPECT_EQ(supervisor.app().epoch(), 1u);

  // A plant of a later run (finished false): the silent robots are judged again.
  status.tick(1);
  status.finished(false);
  for (int i = 0; i < 10; ++i) {
    ASSERT_TRUE(status_writer.Write(status));
    std::this_thread::sleep_for(20ms);
  }
  EXPECT_TRUE(WaitUntil([&] { return observer.HasEvent("robot_lost", 1); }, 5s));
  supervisor.Join();
  const std::string log = supervisor.log();
  const std::size_t run_end = log.find("the plant finished the run");
  ASSERT_NE(run_end, std::string::npos) << log;
  EXPECT_GT(log.find("robot_lost"), run_end) << log;
}

// ---- the executable ----

TEST(SupervisorExecutable, BadScenarioExitsTwoWithPosition) {
  const std::string scenario = TempPath("bad.pbtxt");
  {
    std::ofstream out(scenario);
    out << "name: \"bad\"\nstep_s: 0.01\nduration_s: 5\nrobot { id: 1 }\nrobot { id: 1 }\n";
  }
  const pid_t pid = Spawn({"--scenario", scenario}, TempPath("bad.out"), TempPath("bad.err"));
  ASSERT_GT(pid, 0);
  EXPECT_EQ(WaitExit(pid), 2);
  const std::string err = ReadFile(TempPath("bad.err"));
  EXPECT_NE(err.find(scenario + ":1:1: "), std::string::npos) << err;
  for (const char* name : {"bad.pbtxt", "bad.out", "bad.err"}) std::remove(TempPath(name).c_str());
}

TEST(SupervisorExecutable, SigtermExitsCleanly) {
  const std::uint32_t domain_id = testing::TestDomainId();
  Observer observer(domain_id);
  const pid_t pid =
      Spawn({"--scenario", std::string(CONVOY_SOURCE_DIR) + "/deploy/scenarios/convoy-10.pbtxt",
             "--domain", std::to_string(domain_id), "--startup-grace-s", "60"},
            TempPath("run.out"), TempPath("run.err"));
  ASSERT_GT(pid, 0);
  EXPECT_TRUE(WaitUntil([&] { return observer.Assignment(10).has_value(); }, 20s));
  ASSERT_EQ(kill(pid, SIGTERM), 0);
  EXPECT_EQ(WaitExit(pid), 0) << ReadFile(TempPath("run.err"));
  EXPECT_NE(ReadFile(TempPath("run.out")).find("assignments published"), std::string::npos);
  for (const char* name : {"run.out", "run.err"}) std::remove(TempPath(name).c_str());
}

}  // namespace
}  // namespace convoy::supervisor
