// The convoy-agent executable on its own DDS domain: this test plays the supervisor (one
// Assignment) and a lockstep plant (a model of the robot driven by the agent's torques), and
// checks the torques bit for bit against an AgentCore run here on the same poses, the answer
// to a re-sent tick, the status stream and its liveliness, safe stop when the pose feed stops,
// liveliness lost while the process is stopped (SIGSTOP), and a clean exit on SIGTERM.
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "child_process.hpp"
#include "convoy/agents/agent_core.hpp"
#include "convoy/control/omni_model.hpp"
#include "convoy/convert/wire.hpp"
#include "convoy/dds/edge.hpp"
#include "convoy/msg/convoy.h"
#include "convoy/scenario/robot_file.hpp"
#include "convoy/scenario/scenario.hpp"
#include "model_robot.hpp"

namespace convoy::agents {

using domain::Assignment;
using domain::Role;
namespace {

using control::Vec3;
using namespace std::chrono_literals;

const std::string kScenarioFile = std::string(CONVOY_SCENARIO_DIR) + "/paper-sim.pbtxt";
constexpr int kRobotId = 1;

// A DDS domain of this test process's own, the same on every call: claimed host-wide
// (convoy::dds::DomainClaim), so tests running at the same time never share a domain; held
// until the process exits.
inline std::uint32_t TestDomainId() {
  static const convoy::dds::DomainClaim claim =
      convoy::dds::DomainClaim::ClaimFree(150, 229, static_cast<std::uint32_t>(getpid()));
  return claim.domain_id();
}

template <typename Predicate>
bool WaitUntil(Predicate&& predicate, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!predicate()) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(1ms);
  }
  return true;
}

// The agent as a child process; SIGKILL on destruction if still running.
class AgentProcess : public convoy::testing::ChildProcess {
 public:
  explicit AgentProcess(const std::vector<std::string>& args)
      : ChildProcess(CONVOY_AGENT_EXECUTABLE, args) {}
};

struct Received {
  std::mutex mutex;
  std::vector<msg::WheelTorques> torques;
  std::vector<msg::AgentStatus> statuses;
  std::vector<msg::RunEvent> events;
  std::atomic<int> alive_events = 0;
  std::atomic<int> lost_events = 0;
  std::atomic<int> lost_robot_events = 0;  // lost events that name a robot (a robot lost)

  std::vector<msg::WheelTorques> TorquesOfTick(std::uint64_t tick) {
    std::lock_guard lock(mutex);
    std::vector<msg::WheelTorques> out;
    for (const msg::WheelTorques& t : torques) {
      if (t.tick() == tick) out.push_back(t);
    }
    return out;
  }
  std::vector<msg::RunEvent> EventsOfKind(const std::string& kind) {
    std::lock_guard lock(mutex);
    std::vector<msg::RunEvent> out;
    for (const msg::RunEvent& e : events) {
      if (e.kind().to_string() == kind) out.push_back(e);
    }
    return out;
  }
  std::optional<msg::AgentStatus> LastStatus() {
    std::lock_guard lock(mutex);
    if (statuses.empty()) return std::nullopt;
    return statuses.back();
  }
};

// The test's side of the bus: supervisor (assignments), plant (poses), torque and status
// readers recording every sample.
struct TestBus {
  static dds::ParticipantConfig Config(std::uint32_t domain) {
    dds::ParticipantConfig config;
    config.domain_id = domain;
    config.profiles_file = dds::ResolveProfilesFile();
    config.participant_profile = dds::kDefaultParticipantProfile;
    config.name = "agent-process-test";
    return config;
  }
  dds::Reader<msg::WheelTorques>::Options TorqueOptions() {
    dds::Reader<msg::WheelTorques>::Options options;
    options.on_sample = [this](const msg::WheelTorques& t, const dds::SampleMeta&) {
      std::lock_guard lock(received.mutex);
      received.torques.push_back(t);
    };
    return options;
  }
  dds::Reader<msg::AgentStatus>::Options StatusOptions() {
    dds::Reader<msg::AgentStatus>::Options options;
    options.on_sample = [this](const msg::AgentStatus& s, const dds::SampleMeta&) {
      std::lock_guard lock(received.mutex);
      received.statuses.push_back(s);
    };
    options.on_liveliness_changed = [this](const dds::LivelinessChange& change) {
      (change.alive ? received.alive_events : received.lost_events)++;
      if (!change.alive && !change.robot_ids.empty()) received.lost_robot_events++;
    };
    return options;
  }
  dds::Reader<msg::RunEvent>::Options EventOptions() {
    dds::Reader<msg::RunEvent>::Options options;
    options.on_sample = [this](const msg::RunEvent& e, const dds::SampleMeta&) {
      std::lock_guard lock(received.mutex);
      received.events.push_back(e);
    };
    return options;
  }
  explicit TestBus(std::uint32_t domain)
      : participant(Config(domain)),
        assignments(participant),
        poses(participant),
        frames(participant),
        torques(participant, TorqueOptions()),
        statuses(participant, StatusOptions()),
        events(participant, EventOptions()) {}

  Received received;
  dds::Participant participant;
  dds::Writer<msg::Assignment> assignments;
  dds::Writer<msg::Pose> poses;
  dds::Writer<msg::PoseFrame> frames;  // as the plant writes them
  dds::Reader<msg::WheelTorques> torques;
  dds::Reader<msg::AgentStatus> statuses;
  dds::Reader<msg::RunEvent> events;
};

using testing::ModelRobot;

msg::Pose PoseMsg(std::uint64_t tick, std::int64_t stamp_ns, const Vec3& q,
                  int robot_id = kRobotId) {
  msg::Pose pose;
  pose.robot_id(static_cast<std::uint32_t>(robot_id));
  pose.tick(tick);
  pose.stamp_ns(stamp_ns);
  pose.x_m(q.x());
  pose.y_m(q.y());
  pose.theta_rad(q.z());
  pose.valid(true);
  return pose;
}

Vec3 TorquesOf(const msg::WheelTorques& t) { return Vec3(t.tau1_nm(), t.tau2_nm(), t.tau3_nm()); }

// The supervisor's first assignment of robot 1: leader on the scenario's curve, epoch 1.
Assignment LeaderAssignment(const scenario::Scenario& scenario) {
  Assignment assignment;
  assignment.role = Role::kLeader;
  assignment.trajectory = scenario.leader_trajectory;
  assignment.epoch = 1;
  return assignment;
}

// Best effort: publishes robot 1's pose of tick `k` until the agent answers that tick (at most
// 20 times, 250 ms each; the agent answers a re-sent tick from its cache, so re-sending cannot
// change the torques). The first answer, or nullopt; `resends` counts the re-sends.
std::optional<msg::WheelTorques> AnswerTo(TestBus& bus, std::uint64_t k, std::int64_t stamp_ns,
                                          const Vec3& q, int* resends = nullptr,
                                          const std::function<void()>& before_each_attempt = {}) {
  for (int attempt = 0; attempt < 20; ++attempt) {
    if (attempt > 0 && resends != nullptr) ++*resends;
    if (before_each_attempt) before_each_attempt();
    if (!bus.poses.Write(PoseMsg(k, stamp_ns, q))) {
      ADD_FAILURE() << "the pose of tick " << k << " was refused";
      return std::nullopt;
    }
    if (WaitUntil([&] { return !bus.received.TorquesOfTick(k).empty(); }, 250ms)) {
      return bus.received.TorquesOfTick(k).front();
    }
  }
  return std::nullopt;
}

TEST(AgentProcessTest, LeaderAnswersEveryTickLikeAgentCoreThenSafeStopsWithoutPoses) {
  const scenario::Scenario scenario = scenario::LoadScenario(kScenarioFile);
  const scenario::RobotConfig& robot = scenario.Robot(kRobotId);
  const std::uint32_t domain = TestDomainId();

  TestBus bus(domain);
  Received& received = bus.received;
  dds::Writer<msg::Assignment>& assignments = bus.assignments;
  dds::Writer<msg::Pose>& poses = bus.poses;
  dds::Reader<msg::WheelTorques>& torques = bus.torques;
  dds::Reader<msg::AgentStatus>& statuses = bus.statuses;

  AgentProcess agent({"--robot-id", std::to_string(kRobotId), "--scenario", kScenarioFile,
                      "--domain", std::to_string(domain), "--stale-ms", "500"});
  ASSERT_GT(agent.pid(), 0) << "could not start " << CONVOY_AGENT_EXECUTABLE;

  ASSERT_TRUE(poses.WaitForMatched(1, 20s));
  ASSERT_TRUE(torques.WaitForMatched(1, 20s));
  ASSERT_TRUE(statuses.WaitForMatched(1, 20s));
  ASSERT_TRUE(assignments.WaitForMatched(1, 20s));

  // Before any assignment: MODE_WAITING_ASSIGNMENT, every 100 ms.
  ASSERT_TRUE(WaitUntil([&] { return received.LastStatus().has_value(); }, 5s));
  EXPECT_EQ(received.LastStatus()->mode(), msg::MODE_WAITING_ASSIGNMENT);
  EXPECT_EQ(received.LastStatus()->step_status(), msg::STEP_NOT_RUN);

  // An invalid assignment (NaN in the trajectory) is rejected: still waiting.
  {
    Assignment bad;
    bad.role = Role::kLeader;
    control::Lissajous curve;
    curve.amplitude_x_m = std::numeric_limits<double>::quiet_NaN();
    bad.trajectory = curve;
    bad.epoch = 1;
    ASSERT_TRUE(assignments.Write(convert::ToMsg(kRobotId, bad, 0)));
    std::this_thread::sleep_for(300ms);
    EXPECT_EQ(received.LastStatus()->mode(), msg::MODE_WAITING_ASSIGNMENT);
  }

  // The supervisor: robot 1 leads on the scenario's Lissajous curve, t = 0 at sim time 0.
  const Assignment assignment = LeaderAssignment(scenario);
  ASSERT_TRUE(assignments.Write(convert::ToMsg(kRobotId, assignment, 0)));
  ASSERT_TRUE(WaitUntil(
      [&] {
        const auto s = received.LastStatus();
        return s && s->role() == msg::ROLE_LEADER && s->assignment_epoch() == 1u &&
               s->mode() != msg::MODE_WAITING_ASSIGNMENT;
      },
      5s));

  // The plant: ticks 0..N-1 in lockstep, the agent's torques drive a model of the robot.
  AgentCore reference(AgentParams{kRobotId, scenario::LeaderParams(scenario, robot),
                                  scenario::FollowerParams(scenario, robot)});
  reference.Assign(assignment);
  ModelRobot model{robot.model, robot.initial_pose, Vec3::Zero()};
  constexpr std::uint64_t kTicks = 60;
  constexpr std::uint64_t kResentTick = 20;
  const std::int64_t step_ns = std::llround(scenario.step_s * 1e9);
  int resends = 0;
  for (std::uint64_t k = 0; k < kTicks; ++k) {
    const std::int64_t stamp_ns = static_cast<std::int64_t>(k) * step_ns;
    const Vec3 q = model.q;
    const AgentStep expected =
        reference.Step(static_cast<double>(stamp_ns) * 1e-9, q, Vec3::Zero(), scenario.step_s);
    const std::optional<msg::WheelTorques> answered = AnswerTo(bus, k, stamp_ns, q, &resends);
    ASSERT_TRUE(answered.has_value()) << "no answer to tick " << k;
    const msg::WheelTorques answer = *answered;
    ASSERT_EQ(answer.robot_id(), static_cast<std::uint32_t>(kRobotId));
    // Bit-identical to the same core run here.
    EXPECT_EQ(TorquesOf(answer), expected.control.tau_nm) << "tick " << k;
    EXPECT_EQ(answer.z_hat()[0], expected.control.z_hat.x());
    EXPECT_EQ(answer.z_hat()[2], expected.control.z_hat.z());
    EXPECT_EQ(answer.e_hat2()[1], expected.control.e_hat2.y());
    EXPECT_EQ(answer.reference()[0], expected.reference.x());
    EXPECT_EQ(answer.reference()[1], expected.reference.y());
    EXPECT_EQ(answer.saturated(), expected.control.saturated);
    EXPECT_EQ(answer.step_status(), msg::STEP_OK);
    EXPECT_EQ(answer.role(), msg::ROLE_LEADER);
    EXPECT_EQ(answer.assignment_epoch(), 1u);

    if (k == kResentTick) {
      // The plant re-sends a tick whose answer it lost: the same torques come back.
      const std::size_t before = received.TorquesOfTick(k).size();
      ASSERT_TRUE(poses.Write(PoseMsg(k, stamp_ns, q)));
      ASSERT_TRUE(WaitUntil([&] { return received.TorquesOfTick(k).size() > before; }, 2s));
      for (const msg::WheelTorques& again : received.TorquesOfTick(k)) {
        EXPECT_EQ(TorquesOf(again), TorquesOf(answer));
        EXPECT_EQ(again.z_hat()[0], answer.z_hat()[0]);
      }
    }
    model.Step(TorquesOf(answer), scenario.step_s);
  }
  const auto last_good_pose = std::chrono::steady_clock::now();  // the watchdog's clock starts
  EXPECT_LE(resends, 5);

  // Status: one per control step, running, with the step's telemetry; liveliness alive.
  ASSERT_TRUE(WaitUntil([&] { return received.LastStatus()->tick() == kTicks - 1; }, 2s));
  {
    const msg::AgentStatus s = *received.LastStatus();
    EXPECT_EQ(s.mode(), msg::MODE_RUNNING);
    EXPECT_EQ(s.step_status(), msg::STEP_OK);
    EXPECT_EQ(s.robot_id(), static_cast<std::uint32_t>(kRobotId));
    EXPECT_GT(s.loop_time_ns(), 0);
    EXPECT_LT(s.loop_time_ns(), 100'000'000);
    EXPECT_EQ(s.rejected_nan_count(), 0u);
    const msg::WheelTorques last = received.TorquesOfTick(kTicks - 1).front();
    EXPECT_EQ(s.tau_nm()[0], last.tau1_nm());
  }
  EXPECT_GE(received.alive_events.load(), 1);
  EXPECT_EQ(received.lost_events.load(), 0);

  // A NaN pose is rejected, counted, and not answered.
  {
    msg::Pose bad = PoseMsg(kTicks, static_cast<std::int64_t>(kTicks) * step_ns, model.q);
    bad.x_m(std::numeric_limits<double>::quiet_NaN());
    ASSERT_TRUE(poses.Write(bad));
    ASSERT_TRUE(WaitUntil([&] { return received.LastStatus()->rejected_nan_count() == 1u; }, 2s));
    EXPECT_TRUE(received.TorquesOfTick(kTicks).empty());
  }

  // The pose feed stops: within stale-ms the agent reports safe stop and answers zero torque.
  ASSERT_TRUE(WaitUntil([&] { return received.LastStatus()->mode() == msg::MODE_SAFE_STOP; }, 3s));
  const auto safe_after = std::chrono::steady_clock::now() - last_good_pose;
  EXPECT_GE(safe_after, 450ms);  // not before stale-ms (500 ms) after the last good pose
  {
    const msg::AgentStatus s = *received.LastStatus();
    EXPECT_EQ(s.step_status(), msg::STEP_NOT_RUN);
    EXPECT_EQ(s.tau_nm()[0], 0.0);
    EXPECT_EQ(s.tau_nm()[1], 0.0);
    EXPECT_EQ(s.tau_nm()[2], 0.0);
    const std::vector<msg::WheelTorques> last_tick = received.TorquesOfTick(kTicks - 1);
    ASSERT_GE(last_tick.size(), 2u);
    EXPECT_EQ(TorquesOf(last_tick.back()), Vec3::Zero());
    EXPECT_EQ(last_tick.back().step_status(), msg::STEP_NOT_RUN);
  }
  // ... and says so as a run event (the plant's summary and the record keep it).
  ASSERT_TRUE(WaitUntil([&] { return !received.EventsOfKind("safe_stop").empty(); }, 2s));
  {
    const std::vector<msg::RunEvent> entered = received.EventsOfKind("safe_stop");
    ASSERT_EQ(entered.size(), 1u);
    EXPECT_EQ(entered[0].robot_id(), static_cast<std::uint32_t>(kRobotId));
    EXPECT_EQ(entered[0].detail().to_string(), "braking to standstill: own pose stale");
    EXPECT_EQ(entered[0].stamp_ns(), static_cast<std::int64_t>(kTicks - 1) * step_ns);
  }
  // Still alive while waiting: statuses keep coming and liveliness holds.
  std::this_thread::sleep_for(700ms);
  EXPECT_EQ(received.lost_events.load(), 0);

  // A stopped (hung) process loses its liveliness; it is back when it continues.
  kill(agent.pid(), SIGSTOP);
  EXPECT_TRUE(WaitUntil([&] { return received.lost_events.load() >= 1; }, 3s));
  const int alive_before = received.alive_events.load();
  kill(agent.pid(), SIGCONT);
  EXPECT_TRUE(WaitUntil([&] { return received.alive_events.load() > alive_before; }, 3s));

  EXPECT_EQ(agent.SignalAndWait(SIGTERM, 5s), 0);
}

// The follower of the follower tests.
constexpr int kFollowerId = 2;

// Once the agent of robot kFollowerId matched the test's torque, status and assignment
// endpoints: assigns it as the follower of robot 1 (epoch 1, into `assignment`) and waits until
// its status says so. False (with the failure reported) if any of it does not happen.
bool FollowRobot1(TestBus& bus, const scenario::RobotConfig& robot, Assignment& assignment) {
  if (!bus.torques.WaitForMatched(1, 20s) || !bus.statuses.WaitForMatched(1, 20s) ||
      !bus.assignments.WaitForMatched(1, 20s)) {
    ADD_FAILURE() << "the agent did not match the test's torques, status or assignments";
    return false;
  }
  assignment.role = Role::kFollower;
  assignment.leader_id = 1;
  assignment.formation = robot.formation;
  assignment.epoch = 1;
  if (!bus.assignments.Write(convert::ToMsg(kFollowerId, assignment, 0))) {
    ADD_FAILURE() << "the assignment was refused";
    return false;
  }
  const bool following = WaitUntil(
      [&] {
        const auto s = bus.received.LastStatus();
        return s && s->role() == msg::ROLE_FOLLOWER && s->leader_id() == 1u;
      },
      5s);
  if (!following) ADD_FAILURE() << "the agent's status never said: follower of robot 1";
  return following;
}

// Robot 2 as a follower: it waits for its leader's pose of each tick (sent before or after its
// own), follows a re-chain to another leader (pose filter re-set), and brakes in safe stop when
// only its leader's feed stops.
TEST(AgentProcessTest, FollowerUsesItsLeadersPoseOfTheTickFollowsARechainAndSafeStops) {
  const scenario::Scenario scenario = scenario::LoadScenario(kScenarioFile);
  const scenario::RobotConfig& robot = scenario.Robot(kFollowerId);
  const std::uint32_t domain = TestDomainId();
  TestBus bus(domain);
  Received& received = bus.received;

  AgentProcess agent({"--robot-id", std::to_string(kFollowerId), "--scenario", kScenarioFile,
                      "--domain", std::to_string(domain)});
  ASSERT_GT(agent.pid(), 0);
  ASSERT_TRUE(bus.poses.WaitForMatched(1, 20s));
  Assignment assignment;
  ASSERT_TRUE(FollowRobot1(bus, robot, assignment));
  std::this_thread::sleep_for(200ms);  // the pose filter change reaches the test's writer

  AgentCore reference(AgentParams{kFollowerId, scenario::LeaderParams(scenario, robot),
                                  scenario::FollowerParams(scenario, robot)});
  reference.Assign(assignment);
  ModelRobot model{robot.model, robot.initial_pose, Vec3::Zero()};
  const std::int64_t step_ns = std::llround(scenario.step_s * 1e9);
  const auto leader_at = [](int leader, std::uint64_t k) {
    const double t = 0.01 * static_cast<double>(k);
    return leader == 1 ? Vec3(0.6 + 0.1 * t, 0.4, 0.0) : Vec3(0.7, 0.5 - 0.1 * t, 0.1);
  };
  // One tick of the lockstep plant; `leader` < 0: the leader's feed is gone.
  const auto run_tick = [&](std::uint64_t k, int leader, bool leader_first) {
    const std::int64_t stamp_ns = static_cast<std::int64_t>(k) * step_ns;
    const Vec3 own = model.q;
    bool answered = false;
    for (int attempt = 0; attempt < 20 && !answered; ++attempt) {
      if (leader > 0 && leader_first) {
        EXPECT_TRUE(bus.poses.Write(PoseMsg(k, stamp_ns, leader_at(leader, k), leader)));
      }
      EXPECT_TRUE(bus.poses.Write(PoseMsg(k, stamp_ns, own, kFollowerId)));
      if (leader > 0 && !leader_first) {
        std::this_thread::sleep_for(2ms);
        EXPECT_TRUE(bus.poses.Write(PoseMsg(k, stamp_ns, leader_at(leader, k), leader)));
      }
      // A third robot's pose, which the agent's filter keeps away (or it ignores).
      EXPECT_TRUE(bus.poses.Write(PoseMsg(k, stamp_ns, Vec3(9, 9, 0), 78)));
      answered = WaitUntil([&] { return !received.TorquesOfTick(k).empty(); }, 300ms);
    }
    EXPECT_TRUE(answered) << "no answer to tick " << k;
    if (!answered) return msg::WheelTorques{};
    const msg::WheelTorques answer = received.TorquesOfTick(k).front();
    model.Step(TorquesOf(answer), scenario.step_s);
    if (leader > 0) {
      const AgentStep expected = reference.Step(static_cast<double>(stamp_ns) * 1e-9, own,
                                                leader_at(leader, k), scenario.step_s);
      EXPECT_EQ(TorquesOf(answer), expected.control.tau_nm) << "tick " << k;
      EXPECT_EQ(answer.z_hat()[1], expected.control.z_hat.y());
      EXPECT_EQ(answer.reference()[0], expected.reference.x());
      EXPECT_EQ(answer.leader_id(), static_cast<std::uint32_t>(leader));
    }
    return answer;
  };

  std::uint64_t k = 0;
  for (; k < 30; ++k) run_tick(k, 1, k % 2 == 0);

  // Re-chain: robot 2 now follows robot 77 (epoch 2); the controller restarts (new leader).
  assignment.leader_id = 77;
  assignment.epoch = 2;
  reference.Assign(assignment);
  ASSERT_TRUE(bus.assignments.Write(convert::ToMsg(kFollowerId, assignment, 0)));
  ASSERT_TRUE(WaitUntil([&] { return received.LastStatus()->assignment_epoch() == 2u; }, 5s));
  EXPECT_EQ(received.LastStatus()->leader_id(), 77u);
  // An older epoch is ignored.
  Assignment stale = assignment;
  stale.epoch = 1;
  stale.leader_id = 1;
  ASSERT_TRUE(bus.assignments.Write(convert::ToMsg(kFollowerId, stale, 0)));
  std::this_thread::sleep_for(300ms);
  EXPECT_EQ(received.LastStatus()->leader_id(), 77u);
  EXPECT_EQ(received.LastStatus()->assignment_epoch(), 2u);
  // (Transient-local keep-last 1: the rejected epoch-1 sample is what a late reader would get;
  // put epoch 2 back in force on the topic.)
  ASSERT_TRUE(bus.assignments.Write(convert::ToMsg(kFollowerId, assignment, 0)));

  for (const std::uint64_t end = k + 20; k < end; ++k) {
    // Robot 77 moves on another path (leader_at(2, k)).
    const std::int64_t stamp_ns = static_cast<std::int64_t>(k) * step_ns;
    const Vec3 own = model.q;
    const Vec3 lead = leader_at(2, k);
    bool answered = false;
    for (int attempt = 0; attempt < 20 && !answered; ++attempt) {
      EXPECT_TRUE(bus.poses.Write(PoseMsg(k, stamp_ns, lead, 77)));
      EXPECT_TRUE(bus.poses.Write(PoseMsg(k, stamp_ns, own, kFollowerId)));
      answered = WaitUntil([&] { return !received.TorquesOfTick(k).empty(); }, 300ms);
    }
    ASSERT_TRUE(answered) << "no answer to tick " << k << " after the re-chain";
    const msg::WheelTorques answer = received.TorquesOfTick(k).front();
    const AgentStep expected =
        reference.Step(static_cast<double>(stamp_ns) * 1e-9, own, lead, scenario.step_s);
    EXPECT_EQ(TorquesOf(answer), expected.control.tau_nm) << "tick " << k;
    // The measured poses the step used travel with the answer (for the recorder).
    EXPECT_EQ(Vec3(answer.pose()[0], answer.pose()[1], answer.pose()[2]), own) << "tick " << k;
    EXPECT_EQ(Vec3(answer.leader_pose()[0], answer.leader_pose()[1], answer.leader_pose()[2]), lead)
        << "tick " << k;
    EXPECT_EQ(answer.leader_id(), 77u);
    EXPECT_EQ(answer.assignment_epoch(), 2u);
    model.Step(TorquesOf(answer), scenario.step_s);
  }
  EXPECT_EQ(received.LastStatus()->mode(), msg::MODE_RUNNING);

  // The leader's feed stops, the follower's own poses keep coming: safe stop, braking answers.
  bool safe = false;
  for (const std::uint64_t end = k + 120; k < end && !safe; ++k) {
    const msg::WheelTorques answer = run_tick(k, -1, false);
    safe = answer.step_status() == msg::STEP_OK &&
           received.LastStatus()->mode() == msg::MODE_SAFE_STOP;
  }
  EXPECT_TRUE(safe) << "no safe stop without the leader's pose";
  for (int i = 0; i < 5; ++i, ++k) {
    const msg::WheelTorques answer = run_tick(k, -1, false);
    EXPECT_EQ(answer.step_status(), msg::STEP_OK);  // the hold-position brake steps
  }
  EXPECT_EQ(received.LastStatus()->mode(), msg::MODE_SAFE_STOP);
  ASSERT_TRUE(WaitUntil([&] { return !received.EventsOfKind("safe_stop").empty(); }, 2s));
  EXPECT_EQ(received.EventsOfKind("safe_stop").front().detail().to_string(),
            "braking to standstill: leader pose stale");
  EXPECT_TRUE(received.EventsOfKind("safe_stop_left").empty());
  EXPECT_EQ(agent.SignalAndWait(SIGINT, 5s), 0);
}

// A rejoin (the repair of a stuck DDS Security handshake, forced here by the test hook) is
// make before break: the fresh participant takes over mid-run, every tick is still answered
// with the torques of the same loop (bit-identical to AgentCore across the handover), and the
// status readers never see this robot lost.
TEST(AgentProcessTest, ARejoinHandsOverToAFreshParticipantWithoutLosingTheRobot) {
  const scenario::Scenario scenario = scenario::LoadScenario(kScenarioFile);
  const scenario::RobotConfig& robot = scenario.Robot(kRobotId);
  const std::uint32_t domain = TestDomainId();
  TestBus bus(domain);
  Received& received = bus.received;
  AgentProcess agent({"--robot-id", std::to_string(kRobotId), "--scenario", kScenarioFile,
                      "--domain", std::to_string(domain), "--test-rejoin-after-s", "1"});
  ASSERT_GT(agent.pid(), 0) << "could not start " << CONVOY_AGENT_EXECUTABLE;
  ASSERT_TRUE(bus.poses.WaitForMatched(1, 20s));
  ASSERT_TRUE(bus.statuses.WaitForMatched(1, 20s));
  ASSERT_TRUE(bus.assignments.WaitForMatched(1, 20s));

  const Assignment assignment = LeaderAssignment(scenario);
  ASSERT_TRUE(bus.assignments.Write(convert::ToMsg(kRobotId, assignment, 0)));
  AgentCore reference(AgentParams{kRobotId, scenario::LeaderParams(scenario, robot),
                                  scenario::FollowerParams(scenario, robot)});
  reference.Assign(assignment);
  ModelRobot model{robot.model, robot.initial_pose, Vec3::Zero()};
  const std::int64_t step_ns = std::llround(scenario.step_s * 1e9);
  const auto start = std::chrono::steady_clock::now();
  int max_torque_writers = 0, max_status_writers = 0;
  std::uint64_t k = 0;
  // Ticks every 20 ms for 4 s: the rejoin starts 1 s after the assignment.
  for (; std::chrono::steady_clock::now() - start < 4s; ++k) {
    const std::int64_t stamp_ns = static_cast<std::int64_t>(k) * step_ns;
    const Vec3 q = model.q;
    const AgentStep expected =
        reference.Step(static_cast<double>(stamp_ns) * 1e-9, q, Vec3::Zero(), scenario.step_s);
    const std::optional<msg::WheelTorques> answer = AnswerTo(bus, k, stamp_ns, q);
    ASSERT_TRUE(answer.has_value()) << "no answer to tick " << k;
    EXPECT_EQ(TorquesOf(*answer), expected.control.tau_nm) << "tick " << k;
    model.Step(expected.control.tau_nm, scenario.step_s);
    max_torque_writers = std::max(max_torque_writers, bus.torques.MatchedCount());
    max_status_writers = std::max(max_status_writers, bus.statuses.MatchedCount());
    std::this_thread::sleep_for(20ms);
  }
  EXPECT_GT(k, 100u);
  // Both participants were there at once, and the old one is gone.
  EXPECT_EQ(max_torque_writers, 2);
  EXPECT_EQ(max_status_writers, 2);
  EXPECT_TRUE(WaitUntil([&] { return bus.statuses.MatchedCount() == 1; }, 5s));
  EXPECT_EQ(received.lost_robot_events.load(), 0) << "the handover lost the robot";
  const std::optional<msg::AgentStatus> last = received.LastStatus();
  ASSERT_TRUE(last.has_value());
  EXPECT_EQ(last->mode(), msg::MODE_RUNNING);
  EXPECT_EQ(agent.SignalAndWait(SIGTERM, 10s), 0);
}

// On a robot computer the agent starts from its robot config file (--robot): a file that says
// what the scenario says of robot 1 gives the same torques, bit for bit, as the scenario's
// agent (RobotFileFor, what every agent of a launch works from).
// The plant's way: one frame of every robot's pose per tick. The follower steps on its own pose
// and its leader's from the frame, ignores the rest, and follows a re-chain at once (the frame
// needs no filter change on the wire).
TEST(AgentProcessTest, AFollowerStepsOnThePlantsPoseFramesAndFollowsARechainAtOnce) {
  const scenario::Scenario scenario = scenario::LoadScenario(kScenarioFile);
  const scenario::RobotConfig& robot = scenario.Robot(kFollowerId);
  const std::uint32_t domain = TestDomainId();
  TestBus bus(domain);
  Received& received = bus.received;

  AgentProcess agent({"--robot-id", std::to_string(kFollowerId), "--scenario", kScenarioFile,
                      "--domain", std::to_string(domain)});
  ASSERT_GT(agent.pid(), 0);
  ASSERT_TRUE(bus.frames.WaitForMatched(1, 20s));
  Assignment assignment;
  ASSERT_TRUE(FollowRobot1(bus, robot, assignment));

  AgentCore reference(AgentParams{kFollowerId, scenario::LeaderParams(scenario, robot),
                                  scenario::FollowerParams(scenario, robot)});
  reference.Assign(assignment);
  ModelRobot model{robot.model, robot.initial_pose, Vec3::Zero()};
  const std::int64_t step_ns = std::llround(scenario.step_s * 1e9);
  // Robot 1 and robot 77 move on different paths; robot 78 is a bystander.
  const auto path_of = [](int id, std::uint64_t k) {
    const double t = 0.01 * static_cast<double>(k);
    return id == 1 ? Vec3(0.6 + 0.1 * t, 0.4, 0.0) : Vec3(0.7, 0.5 - 0.1 * t, 0.1);
  };
  const auto run_ticks = [&](std::uint64_t& k, std::uint64_t end, int leader, int bystander) {
    for (; k < end; ++k) {
      const std::int64_t stamp_ns = static_cast<std::int64_t>(k) * step_ns;
      const Vec3 own = model.q;
      const Vec3 lead = path_of(leader, k);
      msg::PoseFrame frame;
      frame.tick(k);
      // The leader's pose before or after the follower's, and another robot's in between.
      std::vector<msg::Pose>& poses = frame.poses();
      poses.push_back(PoseMsg(k, stamp_ns, lead, leader));
      poses.push_back(PoseMsg(k, stamp_ns, path_of(bystander, k), bystander));
      poses.push_back(PoseMsg(k, stamp_ns, Vec3(9, 9, 0), 78));
      poses.insert(k % 2 == 0 ? poses.end() : poses.begin(),
                   PoseMsg(k, stamp_ns, own, kFollowerId));
      bool answered = false;
      for (int attempt = 0; attempt < 20 && !answered; ++attempt) {
        ASSERT_TRUE(bus.frames.Write(frame));
        answered = WaitUntil([&] { return !received.TorquesOfTick(k).empty(); }, 300ms);
      }
      ASSERT_TRUE(answered) << "no answer to tick " << k << " (leader " << leader << ")";
      const msg::WheelTorques answer = received.TorquesOfTick(k).front();
      const AgentStep expected =
          reference.Step(static_cast<double>(stamp_ns) * 1e-9, own, lead, scenario.step_s);
      EXPECT_EQ(TorquesOf(answer), expected.control.tau_nm) << "tick " << k;
      EXPECT_EQ(Vec3(answer.pose()[0], answer.pose()[1], answer.pose()[2]), own) << "tick " << k;
      EXPECT_EQ(Vec3(answer.leader_pose()[0], answer.leader_pose()[1], answer.leader_pose()[2]),
                lead)
          << "tick " << k;
      EXPECT_EQ(answer.leader_id(), static_cast<std::uint32_t>(leader));
      model.Step(TorquesOf(answer), scenario.step_s);
    }
  };
  std::uint64_t k = 0;
  run_ticks(k, 20, /*leader=*/1, /*bystander=*/77);

  // Re-chain: robot 2 now follows robot 77 (epoch 2); the very next frames carry both.
  assignment.leader_id = 77;
  assignment.epoch = 2;
  reference.Assign(assignment);
  ASSERT_TRUE(bus.assignments.Write(convert::ToMsg(kFollowerId, assignment, 0)));
  ASSERT_TRUE(WaitUntil([&] { return received.LastStatus()->assignment_epoch() == 2u; }, 5s));
  run_ticks(k, 40, /*leader=*/77, /*bystander=*/1);
  EXPECT_EQ(received.LastStatus()->mode(), msg::MODE_RUNNING);
}

TEST(AgentProcessTest, ARobotFileGivesTheTorquesOfTheScenariosRobot) {
  const scenario::Scenario scenario = scenario::LoadScenario(kScenarioFile);
  const scenario::RobotConfig& robot = scenario.Robot(kRobotId);
  const std::uint32_t domain = TestDomainId();
  const std::string robot_file =
      ::testing::TempDir() + "convoy-robot-" + std::to_string(getpid()) + ".pbtxt";
  {
    std::ofstream file(robot_file);
    file << "id: " << kRobotId << "\nstep_s: 0.01\ntiming: LOCKSTEP\n"
         << "model { mass_kg: 1.82 wheel_radius_m: 0.03 center_to_wheel_m: 0.11 "
            "wheel_inertia_kgm2: 3.06e-5 body_inertia_kgm2: 0.0071 torque_limit_nm: 1.4 }\n"
         << "dds { domain_id: " << domain << " }\n";
  }
  TestBus bus(domain);
  AgentProcess agent({"--robot", robot_file});
  ASSERT_GT(agent.pid(), 0);
  ASSERT_TRUE(bus.poses.WaitForMatched(1, 20s)) << "the agent joined the file's domain";
  ASSERT_TRUE(bus.torques.WaitForMatched(1, 20s));
  ASSERT_TRUE(bus.assignments.WaitForMatched(1, 20s));
  const Assignment assignment = LeaderAssignment(scenario);
  ASSERT_TRUE(bus.assignments.Write(convert::ToMsg(kRobotId, assignment, 0)));
  ASSERT_TRUE(WaitUntil(
      [&] {
        const auto s = bus.received.LastStatus();
        return s && s->role() == msg::ROLE_LEADER && s->mode() != msg::MODE_WAITING_ASSIGNMENT;
      },
      5s));
  AgentCore reference(AgentParams{kRobotId, scenario::LeaderParams(scenario, robot),
                                  scenario::FollowerParams(scenario, robot)});
  reference.Assign(assignment);
  ModelRobot model{robot.model, robot.initial_pose, Vec3::Zero()};
  const std::int64_t step_ns = std::llround(scenario.step_s * 1e9);
  int resends = 0;
  for (std::uint64_t k = 0; k < 30; ++k) {
    const std::int64_t stamp_ns = static_cast<std::int64_t>(k) * step_ns;
    const AgentStep expected = reference.Step(static_cast<double>(stamp_ns) * 1e-9, model.q,
                                              Vec3::Zero(), scenario.step_s);
    const std::optional<msg::WheelTorques> answer = AnswerTo(bus, k, stamp_ns, model.q, &resends);
    ASSERT_TRUE(answer.has_value()) << "no answer to tick " << k;
    EXPECT_EQ(TorquesOf(*answer), expected.control.tau_nm) << "tick " << k;
    EXPECT_EQ(answer->z_hat()[1], expected.control.z_hat.y()) << "tick " << k;
    model.Step(TorquesOf(*answer), scenario.step_s);
  }
  EXPECT_EQ(agent.SignalAndWait(SIGTERM, 10s), 0);
  std::remove(robot_file.c_str());
}

// A robot with a motor board: its agent answers no pose until its driver (played here) has had
// the board's device open (the plant's tick 0 waits and re-sends, as AnswerTo does), and is not
// braked for it; it safe-stops if the board then does not answer within a second, runs while
// the board is there, and safe-stops when it goes away.
// A robot config file of kRobotId on `domain` with a PWM board (the test plays its driver).
std::string RobotFileWithABoard(const std::string& name, std::uint32_t domain) {
  const std::string robot_file =
      ::testing::TempDir() + "convoy-robot-" + name + "-" + std::to_string(getpid()) + ".pbtxt";
  std::ofstream file(robot_file);
  file << "id: " << kRobotId << "\ndds { domain_id: " << domain << " }\n"
       << "driver { protocol: PWM_FRAMES device: \"/dev/ttyUSB9\" }\n";
  return robot_file;
}

TEST(AgentProcessTest, ARobotWithAMotorBoardRunsOnlyWhileItsDriverHasTheBoard) {
  const scenario::Scenario scenario = scenario::LoadScenario(kScenarioFile);
  const scenario::RobotConfig& robot = scenario.Robot(kRobotId);
  const std::uint32_t domain = TestDomainId();
  const std::string robot_file = RobotFileWithABoard("board", domain);
  TestBus bus(domain);
  dds::Writer<msg::DriverStatus> driver(bus.participant, dds::ForRobots({kRobotId}));
  AgentProcess agent({"--robot", robot_file});
  ASSERT_GT(agent.pid(), 0);
  ASSERT_TRUE(bus.poses.WaitForMatched(1, 20s));
  ASSERT_TRUE(driver.WaitForMatched(1, 20s)) << "the agent reads its driver's status";
  ASSERT_TRUE(bus.assignments.Write(convert::ToMsg(kRobotId, LeaderAssignment(scenario), 0)));
  ModelRobot model{robot.model, robot.initial_pose, Vec3::Zero()};
  const std::int64_t step_ns = std::llround(scenario.step_s * 1e9);
  std::uint64_t k = 0;
  msg::DriverStatus board;
  board.robot_id(kRobotId);
  // Runs the plant's ticks and the driver's status (the device open, the board answering)
  // until the agent's mode is `mode`; false after 5 s.
  const auto until_mode = [&](bool device_open, bool answering, msg::AgentMode mode) {
    const auto deadline = std::chrono::steady_clock::now() + 5s;
    while (std::chrono::steady_clock::now() < deadline) {
      board.device_open(device_open);
      board.board_answering(answering);
      EXPECT_TRUE(driver.Write(board));
      const std::optional<msg::WheelTorques> answer =
          AnswerTo(bus, k, static_cast<std::int64_t>(k) * step_ns, model.q);
      if (!answer) return false;
      model.Step(TorquesOf(*answer), scenario.step_s);
      ++k;
      const std::optional<msg::AgentStatus> last = bus.received.LastStatus();
      if (last && last->mode() == mode && last->tick() + 1 == k) return true;
    }
    return false;
  };
  EXPECT_FALSE(AnswerTo(bus, k, 0, model.q).has_value()) << "answered before a driver was heard";
  const std::optional<msg::AgentStatus> starting = bus.received.LastStatus();
  ASSERT_TRUE(starting.has_value());
  EXPECT_EQ(starting->mode(), msg::MODE_RUNNING) << "braked while no driver was heard yet";
  // The device is open: the agent answers (the board answers the plant's steps), and a board
  // that has not answered within a second of it is unavailable.
  EXPECT_TRUE(until_mode(true, false, msg::MODE_SAFE_STOP)) << "a board that never answers";
  EXPECT_GE(k, 50u) << "braked before the board's first answer was due";
  EXPECT_TRUE(until_mode(true, true, msg::MODE_RUNNING)) << "the driver has the board";
  EXPECT_TRUE(until_mode(false, false, msg::MODE_SAFE_STOP)) << "the board went away";
  EXPECT_TRUE(until_mode(true, true, msg::MODE_RUNNING)) << "the board is back";
  EXPECT_EQ(agent.SignalAndWait(SIGTERM, 10s), 0);
  std::remove(robot_file.c_str());
}

// A restarted convoy-driver that is discovered but never heard (Fast DDS's shared-memory fault
// after a SIGKILL, once in a CI run): the agent rejoins with a fresh participant after
// kDriverSilentRejoinS (6 s), and runs again once the driver is heard.
TEST(AgentProcessTest, ADiscoveredButSilentDriverMakesTheAgentRejoin) {
  const scenario::Scenario scenario = scenario::LoadScenario(kScenarioFile);
  const scenario::RobotConfig& robot = scenario.Robot(kRobotId);
  const std::uint32_t domain = TestDomainId();
  const std::string robot_file = RobotFileWithABoard("silent", domain);
  TestBus bus(domain);
  dds::ParticipantConfig driver_config = TestBus::Config(domain);
  driver_config.name = "convoy-driver-" + std::to_string(kRobotId);
  dds::Participant driver_participant(driver_config);
  dds::Writer<msg::DriverStatus> driver(driver_participant, dds::ForRobots({kRobotId}));
  AgentProcess agent({"--robot", robot_file});
  ASSERT_GT(agent.pid(), 0);
  ASSERT_TRUE(bus.poses.WaitForMatched(1, 20s));
  ASSERT_TRUE(driver.WaitForMatched(1, 20s));
  ASSERT_TRUE(bus.statuses.WaitForMatched(1, 20s));
  ASSERT_TRUE(bus.assignments.Write(convert::ToMsg(kRobotId, LeaderAssignment(scenario), 0)));
  ModelRobot model{robot.model, robot.initial_pose, Vec3::Zero()};
  const std::int64_t step_ns = std::llround(scenario.step_s * 1e9);
  std::uint64_t k = 0;
  msg::DriverStatus board;
  board.robot_id(kRobotId);
  board.device_open(true);
  board.board_answering(true);
  int status_writers = 0;
  // Ticks every 10 ms for up to `limit`, the driver heard or not, until `done`. Heard, the
  // driver's status goes out again with every re-sent pose: the agent holds its answers until
  // it has heard the driver, and a single status written just after the writer's side of the
  // match may be dropped by a reader whose side has not matched yet (a CI run: no answer for 5 s).
  const auto run = [&](bool heard, std::chrono::seconds limit, const std::function<bool()>& done) {
    const auto deadline = std::chrono::steady_clock::now() + limit;
    const auto write_board = [&] { EXPECT_TRUE(driver.Write(board)); };
    while (std::chrono::steady_clock::now() < deadline) {
      const std::optional<msg::WheelTorques> answer =
          AnswerTo(bus, k, static_cast<std::int64_t>(k) * step_ns, model.q, nullptr,
                   heard ? std::function<void()>(write_board) : std::function<void()>());
      if (answer) model.Step(TorquesOf(*answer), scenario.step_s);
      ++k;
      status_writers = std::max(status_writers, bus.statuses.MatchedCount());
      if (done()) return true;
      std::this_thread::sleep_for(10ms);
    }
    return false;
  };
  const auto mode_is = [&](msg::AgentMode mode) {
    const std::optional<msg::AgentStatus> last = bus.received.LastStatus();
    return last && last->mode() == mode;
  };
  ASSERT_TRUE(run(true, 5s, [&] { return mode_is(msg::MODE_RUNNING) && k > 50; }));
  // The driver goes silent: safe stop at once (0.5 s), a rejoin after 6 s, not before.
  const auto silent_from = std::chrono::steady_clock::now();
  EXPECT_TRUE(run(false, 3s, [&] { return mode_is(msg::MODE_SAFE_STOP); }));
  EXPECT_TRUE(run(false, 12s, [&] { return status_writers == 2; }))
      << "no fresh participant while the discovered driver was silent";
  const double rejoin_after_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - silent_from).count();
  EXPECT_GE(rejoin_after_s, 5.5);
  // Heard again (by the fresh participant): running again.
  EXPECT_TRUE(run(true, 10s, [&] { return mode_is(msg::MODE_RUNNING); }));
  std::printf("agent rejoined %.1f s after its driver went silent\n", rejoin_after_s);
  EXPECT_EQ(agent.SignalAndWait(SIGTERM, 10s), 0);
  std::remove(robot_file.c_str());
}

// The scenario file with robots 3..robots appended, a chain behind robot 2, so that robot 1's
// agent is one of a convoy of `robots`.
std::string ScenarioWithRobots(int robots) {
  std::ifstream in(kScenarioFile);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (int id = 3; id <= robots; ++id) {
    text += "robot { id: " + std::to_string(id) + " leader_id: " + std::to_string(id - 1) +
            " initial_pose { x_m: " + std::to_string(0.85 - 0.7 * (id - 2)) +
            " y_m: 0.032 theta_rad: 0 } }\n";
  }
  const std::string path = ::testing::TempDir() + "convoy-agent-" + std::to_string(robots) +
                           "-robots-" + std::to_string(getpid()) + ".pbtxt";
  std::ofstream(path) << text;
  return path;
}

// Seconds from robot 1's assignment to its agent's fresh participant (a second status writer),
// the plant's pose writer matched and silent; nullopt if none came within `limit`.
std::optional<double> NoPoseRejoinAfterS(const std::string& scenario_file,
                                         std::chrono::seconds limit) {
  const scenario::Scenario scenario = scenario::LoadScenario(scenario_file);
  const std::uint32_t domain = TestDomainId();
  TestBus bus(domain);
  AgentProcess agent({"--robot-id", std::to_string(kRobotId), "--scenario", scenario_file,
                      "--domain", std::to_string(domain)});
  EXPECT_GT(agent.pid(), 0) << "could not start " << CONVOY_AGENT_EXECUTABLE;
  if (!(bus.poses.WaitForMatched(1, 20s) && bus.statuses.WaitForMatched(1, 20s) &&
        bus.assignments.WaitForMatched(1, 20s))) {
    ADD_FAILURE() << "the agent's readers and status writer did not match";
    return std::nullopt;
  }
  EXPECT_TRUE(bus.assignments.Write(convert::ToMsg(kRobotId, LeaderAssignment(scenario), 0)));
  const auto assigned = std::chrono::steady_clock::now();
  const bool rejoined = WaitUntil([&] { return bus.statuses.MatchedCount() == 2; }, limit);
  const double after_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - assigned).count();
  EXPECT_EQ(agent.SignalAndWait(SIGTERM, 10s), 0);
  if (!rejoined) return std::nullopt;
  return after_s;
}

// An agent assigned, its pose source matched and silent, rejoins (the shared-memory fault of a
// restarted process, above) after 3 s in a convoy of up to 10 robots, and after 3 s per 10
// robots in a larger one: with 100 agents starting on one host, matching itself took longer
// than 3 s and the rejoins of nearly every agent kept the convoy from starting.
TEST(AgentProcessTest, ALargerConvoyWaitsLongerBeforeRejoiningForAMissingPose) {
  const std::optional<double> small_s = NoPoseRejoinAfterS(kScenarioFile, 15s);
  ASSERT_TRUE(small_s.has_value()) << "no rejoin within 15 s in the 2-robot scenario";
  EXPECT_GE(*small_s, 2.5);
  EXPECT_LT(*small_s, 6.0);
  const std::string thirty = ScenarioWithRobots(30);
  const std::optional<double> large_s = NoPoseRejoinAfterS(thirty, 25s);
  std::remove(thirty.c_str());
  ASSERT_TRUE(large_s.has_value()) << "no rejoin within 25 s in the 30-robot scenario";
  EXPECT_GE(*large_s, 8.5) << "a 30-robot convoy waits 9 s";
  EXPECT_LT(*large_s, 14.0);
  std::printf("no-pose rejoin after %.1f s (2 robots) and %.1f s (30 robots)\n", *small_s,
              *large_s);
}

TEST(AgentProcessTest, BadRobotFileOrBothSourcesExitWithCodeTwo) {
  const std::string robot_file =
      ::testing::TempDir() + "convoy-bad-robot-" + std::to_string(getpid()) + ".pbtxt";
  {
    std::ofstream file(robot_file);
    file << "id: 1\nmodel { mass_kg: -2 }\n";
  }
  {
    AgentProcess agent({"--robot", robot_file});
    EXPECT_EQ(agent.SignalAndWait(0, 10s), 2);
  }
  {
    AgentProcess agent({"--robot", robot_file, "--scenario", kScenarioFile});
    EXPECT_EQ(agent.SignalAndWait(0, 10s), 2);
  }
  if (!std::filesystem::exists(scenario::kInstalledRobotFile)) {
    // Neither a robot file nor a scenario: the installed robot file, which is not there.
    AgentProcess agent({"--robot-id", "1"});
    EXPECT_EQ(agent.SignalAndWait(0, 10s), 2);
  }
  std::remove(robot_file.c_str());
}

TEST(AgentProcessTest, BadScenarioOrRobotIdExitsWithCodeTwo) {
  {
    AgentProcess agent({"--robot-id", "9", "--scenario", kScenarioFile});
    ASSERT_GT(agent.pid(), 0);
    EXPECT_EQ(agent.SignalAndWait(0, 10s), 2);
  }
  {
    AgentProcess agent({"--robot-id", "1", "--scenario", "/nonexistent/scenario.pbtxt"});
    EXPECT_EQ(agent.SignalAndWait(0, 10s), 2);
  }
}

}  // namespace
}  // namespace convoy::agents
