// PlantApp on DDS, in a thread of the test, against the two agents of paper-sim played by the
// test with convoy::agents::AgentCore (the same core as the agent process and `convoy sim`).
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <unordered_map>
#include <utility>
#include <vector>

#include "convoy/agents/agent_core.hpp"
#include "convoy/convert/wire.hpp"
#include "convoy/dds/edge.hpp"
#include "convoy/launcher/simulation.hpp"
#include "convoy/msg/convoy.h"
#include "convoy/plant_app/plant_app.hpp"
#include "convoy/scenario/scenario.hpp"
#include "plant_test_support.hpp"

namespace convoy::plant_app {
namespace {

using control::Vec3;
using test::PaperSim;
using test::ReadFile;
using test::Replace;
using test::TestAgents;
using test::TestDomainId;

std::filesystem::path TempDir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("convoy_plant_app_test_" + std::to_string(getpid()) + "_" + name);
  std::filesystem::remove_all(dir);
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

void ExpectClose(const std::optional<double>& a, const std::optional<double>& b,
                 const std::string& what) {
  ASSERT_EQ(a.has_value(), b.has_value()) << what;
  if (!a) return;
  EXPECT_LE(std::abs(*a - *b), 1e-9 * std::max(std::abs(*a), std::abs(*b))) << what;
  EXPECT_EQ(*a, *b) << what << " (not bit-identical)";
}

TEST(PlantApp, LockstepLaunchReproducesConvoySim) {
  const scenario::Scenario scenario = PaperSim(2.0);
  const auto out = TempDir("sim");
  TestAgents agents(scenario, TestDomainId());
  PlantApp app(AppConfig(scenario, out));
  int code = -1;
  std::thread runner([&] { code = app.Run(); });
  runner.join();
  ASSERT_EQ(code, domain::ExitCode::kOk) << app.error();
  EXPECT_EQ(app.ticks_done(), 200u);
  EXPECT_EQ(app.deadline_misses(), 0u);
  EXPECT_EQ(app.rejected_samples(), 0u);

  launcher::SimulationOptions options;
  options.plant = run::PlantKind::kModel;
  const run::RunSummary sim = launcher::RunSimulation(scenario, options);
  const run::RunSummary& launch = app.summary();
  EXPECT_EQ(launch.mode, "launch");
  EXPECT_EQ(launch.plant, "model");
  EXPECT_EQ(launch.ticks, sim.ticks);
  ASSERT_EQ(launch.per_robot.size(), sim.per_robot.size());
  for (std::size_t i = 0; i < sim.per_robot.size(); ++i) {
    const run::RobotSummary& a = launch.per_robot[i];
    const run::RobotSummary& b = sim.per_robot[i];
    const std::string r = "robot " + std::to_string(b.id) + " ";
    EXPECT_EQ(a.id, b.id);
    EXPECT_EQ(a.role, b.role);
    EXPECT_EQ(a.leader_id, b.leader_id);
    ExpectClose(a.j_e_d, b.j_e_d, r + "j_e_d");
    ExpectClose(a.j_e_alpha_theta, b.j_e_alpha_theta, r + "j_e_alpha_theta");
    ExpectClose(a.j_e_q, b.j_e_q, r + "j_e_q");
    ExpectClose(a.j_tau, b.j_tau, r + "j_tau");
    ExpectClose(a.j_z_hat, b.j_z_hat, r + "j_z_hat");
    ExpectClose(a.rms_e_d_last10s_m, b.rms_e_d_last10s_m, r + "rms_e_d");
    ExpectClose(a.max_abs_e_alpha_last10s_rad, b.max_abs_e_alpha_last10s_rad, r + "max_e_alpha");
    ExpectClose(a.rms_e_q_last10s_m, b.rms_e_q_last10s_m, r + "rms_e_q");
    ExpectClose(a.max_abs_e_theta_last10s_rad, b.max_abs_e_theta_last10s_rad, r + "max_e_theta");
    ExpectClose(a.saturated_fraction, b.saturated_fraction, r + "saturated_fraction");
  }
  // The files: summary.json equal to the sim's but for mode and wall time; the table; the CSV.
  EXPECT_TRUE(std::filesystem::exists(out / "summary.json"));
  EXPECT_TRUE(std::filesystem::exists(out / "summary.txt"));
  EXPECT_TRUE(std::filesystem::exists(out / "ticks.csv"));
  std::ifstream csv(out / "ticks.csv");
  std::size_t lines = 0;
  for (std::string line; std::getline(csv, line);) ++lines;
  EXPECT_EQ(lines, 1u + 200u * 2u);
  std::filesystem::remove_all(out);
}

// More robots than one PoseFrame holds (msg::MAX_FRAME_POSES = 256): the plant writes each tick
// in several frames, and every robot gets its pose of every tick once (robot 256 is the last of
// the first frame, 257 the first of the second), so the launch still equals `convoy sim`.
TEST(PlantApp, AConvoyOfMoreRobotsThanAFrameHoldsGetsEveryPoseOnceAndEqualsConvoySim) {
  constexpr int kRobots = static_cast<int>(msg::MAX_FRAME_POSES) + 44;
  std::string text =
      "name: \"frames-300\" step_s: 0.01 duration_s: 0.05 plant_substeps: 5\n"
      "leader_trajectory { lissajous { amplitude_x_m: 1 amplitude_y_m: 1 "
      "omega_x_rad_s: 0.20943951023931953 omega_y_rad_s: 0.41887902047863906 } }\n"
      "robot_defaults { formation { d_m: 0.5 alpha_rad: 0.7853981633974483 theta_rad: 0 } }\n"
      "plant { mode: LOCKSTEP lockstep_deadline_ms: 5000 }\n";
  for (int id = 1; id <= kRobots; ++id) {
    const double s = 0.5 * (id - 1);
    text += "robot { id: " + std::to_string(id) +
            (id > 1 ? " leader_id: " + std::to_string(id - 1) : std::string()) +
            " initial_pose { x_m: " + std::to_string(1 - s * std::cos(control::kPi / 4)) +
            " y_m: " + std::to_string(s * std::sin(control::kPi / 4)) + " theta_rad: 0 } }\n";
  }
  const scenario::Scenario scenario = scenario::ParseScenario(text, "frames-300 (test)");
  TestAgents agents(scenario, TestDomainId());
  PlantAppConfig config = AppConfig(scenario, {});
  config.startup_timeout_s = 60.0;
  PlantApp app(config);
  ASSERT_EQ(app.Run(), domain::ExitCode::kOk) << app.error();
  ASSERT_EQ(app.ticks_done(), 5u);
  EXPECT_EQ(app.deadline_misses(), 0u);
  for (int id = 1; id <= kRobots; ++id) {
    for (std::uint64_t k = 0; k < 5; ++k) {
      ASSERT_EQ(agents.PosesReceived(id, k), 1) << "robot " << id << ", tick " << k;
    }
  }
  launcher::SimulationOptions options;
  options.plant = run::PlantKind::kModel;
  const run::RunSummary sim = launcher::RunSimulation(scenario, options);
  ASSERT_EQ(app.summary().per_robot.size(), sim.per_robot.size());
  for (std::size_t i = 0; i < sim.per_robot.size(); ++i) {
    const std::string r = "robot " + std::to_string(sim.per_robot[i].id) + " ";
    ExpectClose(app.summary().per_robot[i].j_e_d, sim.per_robot[i].j_e_d, r + "j_e_d");
    ExpectClose(app.summary().per_robot[i].j_tau, sim.per_robot[i].j_tau, r + "j_tau");
  }
}

TEST(PlantApp, SilentRobotCountsDeadlineMissesAndTheRunFinishes) {
  const scenario::Scenario scenario = PaperSim(2.0, 10.0);
  const auto out = TempDir("miss");
  TestAgents agents(scenario, TestDomainId(), /*silent_robot=*/2, /*silent_after=*/50);
  PlantApp app(AppConfig(scenario, out));
  const int code = app.Run();
  ASSERT_EQ(code, domain::ExitCode::kOk) << app.error();
  EXPECT_EQ(app.ticks_done(), 200u);
  ASSERT_EQ(app.deadline_misses_per_robot().size(), 2u);
  EXPECT_EQ(app.deadline_misses_per_robot()[0], 0u);
  EXPECT_EQ(app.deadline_misses_per_robot()[1], 149u);  // ticks 51..199
  EXPECT_EQ(app.deadline_misses(), 149u);
  int miss_events = 0;
  for (const domain::RunEvent& e : app.summary().events) {
    if (domain::ToString(e.kind) != std::string("deadline_miss")) continue;
    ++miss_events;
    EXPECT_EQ(e.robot_id, 2);
    EXPECT_EQ(e.detail, "tick 51; 1 consecutive");
    EXPECT_DOUBLE_EQ(e.t_s, 0.51);
  }
  EXPECT_EQ(miss_events, 1);  // one per streak, not one per tick
  EXPECT_TRUE(std::filesystem::exists(out / "summary.json"));
  std::filesystem::remove_all(out);
}

// A robot that answered keeps receiving its pose of the tick while the plant waits for a silent
// one (every 100 ms), so that its pose feed never looks stale to it during a long deadline.
// The leader is the silent one: the follower's pose is then not re-sent with the retries (those
// re-send the missing robots' poses and their leaders').
TEST(PlantApp, PosesOfAnOutstandingTickAreKeptAliveForTheRobotsThatAnswered) {
  const scenario::Scenario scenario = PaperSim(0.53, /*deadline_ms=*/600.0);
  TestAgents agents(scenario, TestDomainId(), /*silent_robot=*/1, /*silent_after=*/50);
  PlantApp app(AppConfig(scenario, {}));
  ASSERT_EQ(app.Run(), domain::ExitCode::kOk) << app.error();
  EXPECT_EQ(app.deadline_misses_per_robot()[0], 2u);  // ticks 51 and 52
  // Tick 51: sent once, then re-sent every 100 ms of the 600 ms deadline.
  EXPECT_GE(agents.PosesReceived(2, 51), 4);
  EXPECT_LE(agents.PosesReceived(2, 51), 8);
  // A tick answered at once is sent once.
  EXPECT_EQ(agents.PosesReceived(2, 10), 1);
}

TEST(PlantApp, StartupTimeoutNamesTheRobotsThatNeverAnswered) {
  const scenario::Scenario scenario = PaperSim(1.0);
  PlantAppConfig config = AppConfig(scenario, {});  // no agents on this domain
  config.startup_timeout_s = 0.5;
  PlantApp app(config);
  EXPECT_EQ(app.Run(), domain::ExitCode::kRunFailed);
  EXPECT_NE(app.error().find("robot(s) 1, 2"), std::string::npos) << app.error();
  EXPECT_EQ(app.ticks_done(), 0u);
}

TEST(PlantApp, StopEndsTheRunAndStillWritesTheSummary) {
  const scenario::Scenario scenario = PaperSim(600.0);
  const auto out = TempDir("stop");
  TestAgents agents(scenario, TestDomainId());
  PlantApp app(AppConfig(scenario, out));
  std::thread stopper([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    app.Stop(143);
  });
  const int code = app.Run();
  stopper.join();
  EXPECT_EQ(code, 143) << app.error();
  EXPECT_GT(app.ticks_done(), 0u);
  EXPECT_LT(app.ticks_done(), 60000u);
  EXPECT_EQ(app.summary().ticks, static_cast<std::int64_t>(app.ticks_done()));
  EXPECT_TRUE(std::filesystem::exists(out / "summary.json"));
  std::filesystem::remove_all(out);
}

TEST(PlantApp, RealTimeModeRunsOnTheWallClock) {
  const scenario::Scenario scenario = PaperSim(1.0);
  TestAgents agents(scenario, TestDomainId());
  PlantAppConfig config = AppConfig(scenario, {});
  config.mode = scenario::PlantConfig::Mode::kRealTime;
  PlantApp app(config);
  const auto start = std::chrono::steady_clock::now();
  ASSERT_EQ(app.Run(), domain::ExitCode::kOk) << app.error();
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(app.ticks_done(), 100u);
  EXPECT_GE(wall_s, 0.95);  // ~1 s of sim time took ~1 s of wall time
  bool stats = false;
  for (const domain::RunEvent& e : app.summary().events) {
    if (domain::ToString(e.kind) == std::string("realtime_stats")) stats = true;
  }
  EXPECT_TRUE(stats);
  // Agents answer within ~0.1 ms: hardly any tick should see torques older than k - 1.
  EXPECT_LT(app.deadline_misses(), 10u);
}

// ---- the recorder's account (msg::RecordSummary) in the summary ----

std::set<int> RobotIds(const scenario::Scenario& scenario) {
  std::set<int> ids;
  for (const scenario::RobotConfig& robot : scenario.robots) ids.insert(robot.id);
  return ids;
}

msg::RecordSummary RecordSummaryOf(
    std::int64_t ticks, const std::vector<std::pair<std::uint32_t, std::int64_t>>& gaps) {
  msg::RecordSummary message;
  message.record_path("/runs/x/run.record");
  message.ticks_written(ticks);
  for (const auto& [id, count] : gaps) {
    msg::RecordedRobotGaps g;
    g.robot_id(id);
    g.gaps(count);
    message.gaps_per_robot().push_back(g);
  }
  return message;
}

TEST(RecordingFromMessage, AcceptsEveryRobotOfTheScenarioOnce) {
  const scenario::Scenario scenario = PaperSim(1.0);
  std::string why;
  const auto recording =
      convert::FromMsg(RecordSummaryOf(100, {{1, 0}, {2, 3}}), RobotIds(scenario), &why);
  ASSERT_TRUE(recording) << why;
  EXPECT_EQ(recording->recorder, "convoy-record");
  EXPECT_EQ(recording->record_path, "/runs/x/run.record");
  EXPECT_EQ(recording->ticks_written, 100);
  EXPECT_EQ(recording->gaps_per_robot, (std::map<int, std::int64_t>{{1, 0}, {2, 3}}));
  EXPECT_EQ(recording->total_gaps(), 3);
}

TEST(RecordingFromMessage, RejectsWhatDoesNotFitTheScenario) {
  const scenario::Scenario scenario = PaperSim(1.0);
  const std::vector<std::pair<msg::RecordSummary, std::string>> cases{
      {RecordSummaryOf(-1, {{1, 0}, {2, 0}}), "ticks_written: expected >= 0, got -1"},
      {RecordSummaryOf(10, {{1, 0}, {2, 0}, {7, 0}}), "robot 7 is not in the scenario"},
      {RecordSummaryOf(10, {{1, 0}}), "robot 2 missing"},
      {RecordSummaryOf(10, {{1, 0}, {2, -4}}), "robot 2: expected gaps >= 0, got -4"},
      {RecordSummaryOf(10, {{1, 0}, {1, 0}, {2, 0}}), "robot 1 listed twice"},
  };
  for (const auto& [message, expected] : cases) {
    std::string why;
    EXPECT_FALSE(convert::FromMsg(message, RobotIds(scenario), &why)) << expected;
    EXPECT_NE(why.find(expected), std::string::npos) << why;
  }
}

// A stand-in for convoy-record: once the plant says finished, publishes its account.
class TestRecorder {
 public:
  TestRecorder(std::uint32_t domain, msg::RecordSummary summary) : summary_(std::move(summary)) {
    participant_ = test::TestParticipant(domain, "test-recorder");
    writer_ = std::make_unique<dds::Writer<msg::RecordSummary>>(*participant_);
    dds::Reader<msg::PlantStatus>::Options options;
    options.on_sample = [this](const msg::PlantStatus& status, const dds::SampleMeta&) {
      if (status.finished() && !published_.exchange(true)) writer_->Write(summary_);
    };
    reader_ = std::make_unique<dds::Reader<msg::PlantStatus>>(*participant_, std::move(options));
  }
  ~TestRecorder() { reader_.reset(); }
  bool published() const { return published_.load(); }

 private:
  msg::RecordSummary summary_;
  std::atomic<bool> published_{false};
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Writer<msg::RecordSummary>> writer_;
  std::unique_ptr<dds::Reader<msg::PlantStatus>> reader_;
};

bool HasEvent(const run::RunSummary& summary, const std::string& kind) {
  for (const domain::RunEvent& e : summary.events) {
    if (domain::ToString(e.kind) == kind) return true;
  }
  return false;
}

TEST(PlantApp, RecorderSummaryReachesSummaryJson) {
  const scenario::Scenario scenario = PaperSim(1.0);
  const auto out = TempDir("recording");
  TestAgents agents(scenario, TestDomainId());
  TestRecorder recorder(TestDomainId(), RecordSummaryOf(100, {{1, 0}, {2, 2}}));
  PlantAppConfig config = AppConfig(scenario, out);
  config.recorder_wait_s = 10.0;
  PlantApp app(config);
  ASSERT_EQ(app.Run(), domain::ExitCode::kOk) << app.error();
  EXPECT_TRUE(recorder.published());
  ASSERT_TRUE(app.summary().recording);
  EXPECT_EQ(app.summary().recording->ticks_written, 100);
  EXPECT_EQ(app.summary().recording->total_gaps(), 2);
  EXPECT_FALSE(HasEvent(app.summary(), "recording_unreported"));
  const std::string json = ReadFile(out / "summary.json");
  EXPECT_NE(json.find("\"recording\": {\"recorder\": \"convoy-record\", \"record_path\": "
                      "\"/runs/x/run.record\", \"ticks_written\": 100, \"total_gaps\": 2, "
                      "\"gaps_per_robot\": [{\"id\": 1, \"gaps\": 0}, {\"id\": 2, \"gaps\": 2}]}"),
            std::string::npos)
      << json;
  EXPECT_NE(ReadFile(out / "summary.txt")
                .find("recorded by convoy-record: 100 ticks, 2 gaps; robot 2: 2"),
            std::string::npos);
  std::filesystem::remove_all(out);
}

// A stand-in for convoy launch's fault injection: it watches the plant's status, and once sim
// time has reached `fault_at_s` it notes the stamp, watches `watch` longer, and only then says
// (a faults_applied event) that the faults due are applied.
class TestFaultInjector {
 public:
  TestFaultInjector(std::uint32_t domain, double fault_at_s, std::chrono::milliseconds watch) {
    participant_ = test::TestParticipant(domain, "test-fault-injector");
    writer_ = std::make_unique<dds::Writer<msg::RunEvent>>(*participant_);
    dds::Reader<msg::PlantStatus>::Options options;
    options.on_sample = [this](const msg::PlantStatus& status, const dds::SampleMeta&) {
      std::int64_t known = newest_stamp_ns_.load();
      while (status.stamp_ns() > known &&
             !newest_stamp_ns_.compare_exchange_weak(known, status.stamp_ns())) {
      }
    };
    reader_ = std::make_unique<dds::Reader<msg::PlantStatus>>(*participant_, std::move(options));
    thread_ = std::thread([this, fault_at_s, watch] {
      const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(30);
      while (static_cast<double>(newest_stamp_ns_.load()) * 1e-9 < fault_at_s) {
        if (std::chrono::steady_clock::now() > give_up) return;
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
      }
      held_at_ns_ = newest_stamp_ns_.load();
      std::this_thread::sleep_for(watch);
      after_watch_ns_ = newest_stamp_ns_.load();
      writer_->Write(
          convert::ToMsg(domain::RunEvent{static_cast<double>(held_at_ns_) * 1e-9,
                                          domain::EventKind::kFaultsApplied, 0, "test: applied"}));
    });
  }
  ~TestFaultInjector() {
    if (thread_.joinable()) thread_.join();
    reader_.reset();
  }
  // After the plant's run (the thread has then written its event):
  std::int64_t held_at_ns() const { return held_at_ns_; }
  std::int64_t after_watch_ns() const { return after_watch_ns_; }

 private:
  std::atomic<std::int64_t> newest_stamp_ns_{-1};
  std::int64_t held_at_ns_ = -1, after_watch_ns_ = -1;
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Writer<msg::RunEvent>> writer_;
  std::unique_ptr<dds::Reader<msg::PlantStatus>> reader_;
  std::thread thread_;
};

// Lockstep at many times real time: the tick that reaches a scripted fault's time is held until
// the launcher says it applied it, so that the fault lands on that tick.
TEST(PlantApp, LockstepHoldsAtAFaultsTickUntilTheLauncherAppliedIt) {
  const scenario::Scenario scenario = PaperSim(1.0);
  TestAgents agents(scenario, TestDomainId());
  PlantAppConfig config = AppConfig(scenario, {});
  config.fault_hold_s = {0.5};
  TestFaultInjector injector(TestDomainId(), 0.5, std::chrono::milliseconds(300));
  PlantApp app(config);
  const auto started = std::chrono::steady_clock::now();
  ASSERT_EQ(app.Run(), domain::ExitCode::kOk) << app.error();
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  EXPECT_EQ(app.ticks_done(), 100u);
  const double dt_ns = scenario.step_s * 1e9;
  EXPECT_GE(injector.held_at_ns(), 500'000'000) << "the status at the hold reached t = 0.5 s";
  EXPECT_LE(static_cast<double>(injector.held_at_ns()), 5e8 + dt_ns) << "...by one tick at most";
  EXPECT_EQ(injector.after_watch_ns(), injector.held_at_ns())
      << "sim time stood still while the fault was not yet applied";
  EXPECT_GE(wall_s, 0.3) << "the run waited for the faults_applied event";
  EXPECT_TRUE(HasEvent(app.summary(), "faults_applied"));
}

// No supervisor admits the convoy: after its wait the plant runs on, and says so in an event
// (convoy launch fails such a run: the supervisor reached no one).
TEST(PlantApp, AnAdmissionThatNeverComesIsAnEventAndTheRunGoesOn) {
  const scenario::Scenario scenario = PaperSim(0.2);
  TestAgents agents(scenario, TestDomainId());
  PlantAppConfig config = AppConfig(scenario, {});
  config.admission_wait_s = 0.3;
  PlantApp app(config);
  const auto started = std::chrono::steady_clock::now();
  ASSERT_EQ(app.Run(), domain::ExitCode::kOk) << app.error();
  EXPECT_GE(std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count(), 0.3);
  EXPECT_EQ(app.ticks_done(), 20u);
  EXPECT_TRUE(HasEvent(app.summary(), "admission_timeout"));
}

// Other processes' events: one that arrives from two writers (as a rejoined supervisor's
// history does) counts once; past kMaxReceivedEvents they are refused and counted, and what the
// plant acts on (here the admission, written last) still takes effect. On plain DDS anyone may
// write events: a flood of them cannot grow the plant without bound.
TEST(PlantApp, EventsFromOthersCountOnceAndAtMostTheirLimit) {
  const scenario::Scenario scenario = PaperSim(0.2);
  TestAgents agents(scenario, TestDomainId());
  PlantAppConfig config = AppConfig(scenario, {});
  config.admission_wait_s = 60.0;  // tick 0 waits for the admission, written after the flood
  const std::unique_ptr<dds::Participant> participant =
      test::TestParticipant(TestDomainId(), "test-event-writers");
  dds::Writer<msg::RunEvent> first(*participant), second(*participant);
  constexpr std::size_t kFlood = kMaxReceivedEvents + 99;
  std::atomic<bool> all_acknowledged = false;
  std::thread writer([&] {
    if (!first.WaitForMatched(1, std::chrono::seconds(30)) ||
        !second.WaitForMatched(1, std::chrono::seconds(30))) {
      return;
    }
    const auto event = [](domain::EventKind kind, const std::string& detail) {
      return convert::ToMsg(domain::RunEvent{0.0, kind, 1, detail});
    };
    first.Write(event(domain::EventKind::kRobotRejoined, "test: twice"));
    second.Write(event(domain::EventKind::kRobotRejoined, "test: twice"));
    bool acknowledged = true;
    for (std::size_t i = 0; i < kFlood; ++i) {
      first.Write(event(domain::EventKind::kRobotRejoined, "test: flood " + std::to_string(i)));
      // In steps within the writer's history (keep-last 4096): none is overwritten unsent.
      if (i % 1000 == 999) acknowledged &= first.WaitForAcknowledgments(std::chrono::seconds(30));
    }
    acknowledged &= first.WaitForAcknowledgments(std::chrono::seconds(30));
    all_acknowledged = acknowledged && second.WaitForAcknowledgments(std::chrono::seconds(30));
    second.Write(event(domain::EventKind::kConvoyAdmitted, "test: admitted"));
  });
  PlantApp app(config);
  const int code = app.Run();
  writer.join();
  ASSERT_EQ(code, domain::ExitCode::kOk) << app.error();
  ASSERT_TRUE(all_acknowledged) << "the plant did not acknowledge every event written";
  EXPECT_EQ(app.ticks_done(), 20u);
  EXPECT_FALSE(HasEvent(app.summary(), "admission_timeout")) << "the admission took effect";
  std::size_t twice = 0, flood = 0, admitted = 0;
  std::string stats;
  for (const domain::RunEvent& e : app.summary().events) {
    if (e.detail == "test: twice") ++twice;
    if (e.detail.rfind("test: flood ", 0) == 0) ++flood;
    if (e.detail == "test: admitted") ++admitted;
    if (e.kind == domain::EventKind::kLockstepStats) stats = e.detail;
  }
  EXPECT_EQ(twice, 1u);
  EXPECT_EQ(flood, kMaxReceivedEvents - 1);  // "twice" took the first place
  EXPECT_EQ(admitted, 0u);                   // past the limit: acted on, not kept
  EXPECT_NE(stats.find("; events_refused 101"), std::string::npos) << stats;
}

TEST(PlantApp, SilentRecorderIsAnEventAndTheSummaryIsStillWritten) {
  const scenario::Scenario scenario = PaperSim(1.0);
  const auto out = TempDir("no-recorder");
  TestAgents agents(scenario, TestDomainId());
  PlantAppConfig config = AppConfig(scenario, out);
  config.recorder_wait_s = 0.3;
  PlantApp app(config);
  ASSERT_EQ(app.Run(), domain::ExitCode::kOk) << app.error();
  EXPECT_FALSE(app.summary().recording);
  EXPECT_TRUE(HasEvent(app.summary(), "recording_unreported"));
  EXPECT_NE(ReadFile(out / "summary.json").find("\"recording\": null"), std::string::npos);
  std::filesystem::remove_all(out);
}

TEST(PlantApp, RecorderSummaryThatDoesNotFitIsRejected) {
  const scenario::Scenario scenario = PaperSim(1.0);
  TestAgents agents(scenario, TestDomainId());
  TestRecorder recorder(TestDomainId(), RecordSummaryOf(100, {{1, 0}, {9, 0}}));
  PlantAppConfig config = AppConfig(scenario, {});
  config.recorder_wait_s = 10.0;
  PlantApp app(config);
  ASSERT_EQ(app.Run(), domain::ExitCode::kOk) << app.error();
  EXPECT_FALSE(app.summary().recording);
  EXPECT_TRUE(HasEvent(app.summary(), "record_summary_rejected"));
}

// ---- convoy-plant as a child process: DDS over the real transports (SHM/UDP) ----

extern "C" char** environ;

// Starts `args` (args[0]: the program); returns its pid or -1.
pid_t Spawn(const std::vector<std::string>& args) {
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = -1;
  if (posix_spawn(&pid, argv[0], nullptr, nullptr, argv.data(), environ) != 0) return -1;
  return pid;
}

// Exit code of the child (128 + signal if killed by one).
int WaitExit(pid_t pid) {
  int status = 0;
  if (waitpid(pid, &status, 0) != pid) return -1;
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return -1;
}

std::string PerRobotJson(const std::string& json) {
  const auto begin = json.find("\"per_robot\"");
  const auto end = json.find("\"events\"");
  if (begin == std::string::npos || end == std::string::npos) return "<no per_robot>";
  return json.substr(begin, end - begin);
}

std::filesystem::path WriteScenario(const std::filesystem::path& dir, double duration_s) {
  std::string text = ReadFile(std::filesystem::path(CONVOY_SCENARIO_DIR) / "paper-sim.pbtxt");
  Replace(text, "duration_s: 60", "duration_s: " + std::to_string(duration_s));
  std::filesystem::create_directories(dir);
  const auto path = dir / "scenario.pbtxt";
  std::ofstream(path) << text;
  return path;
}

// CONVOY_PLANT_TEST_DURATION_S (default 2) and CONVOY_PLANT_TEST_PLANT (model|bullet, default
// model) make this the full-length check by hand, e.g. 60 s of paper-sim on Bullet.
TEST(PlantAppProcess, LaunchSummaryJsonEqualsConvoySim) {
  const char* duration_env = std::getenv("CONVOY_PLANT_TEST_DURATION_S");
  const char* plant_env = std::getenv("CONVOY_PLANT_TEST_PLANT");
  const double duration_s = duration_env != nullptr ? std::atof(duration_env) : 2.0;
  const std::string plant = plant_env != nullptr ? plant_env : "model";
  const auto dir = TempDir("process");
  const auto scenario_path = WriteScenario(dir, duration_s);
  const scenario::Scenario scenario = scenario::LoadScenario(scenario_path);
  TestAgents agents(scenario, TestDomainId());
  const pid_t pid = Spawn({CONVOY_PLANT_EXE, "--scenario", scenario_path.string(), "--domain",
                           std::to_string(TestDomainId()), "--plant", plant, "--out",
                           (dir / "out").string(), "--startup-timeout-s", "20", "--quiet"});
  ASSERT_GT(pid, 0);
  ASSERT_EQ(WaitExit(pid), 0);
  const std::string launch = ReadFile(dir / "out" / "summary.json");
  launcher::SimulationOptions options;
  options.plant = plant == "bullet" ? run::PlantKind::kBullet : run::PlantKind::kModel;
  const std::string sim = run::SummaryJson(launcher::RunSimulation(scenario, options));
  // Numbers are written with 17 significant digits: equal text is bit-identical figures.
  EXPECT_EQ(PerRobotJson(launch), PerRobotJson(sim));
  EXPECT_NE(launch.find("\"mode\": \"launch\""), std::string::npos);
  EXPECT_NE(launch.find("deadline_misses 0"), std::string::npos) << launch;
  EXPECT_TRUE(std::filesystem::exists(dir / "out" / "summary.txt"));
  std::filesystem::remove_all(dir);
}

TEST(PlantAppProcess, SigtermStopsAndWritesTheSummary) {
  const auto dir = TempDir("sigterm");
  const auto scenario_path = WriteScenario(dir, 600.0);
  const scenario::Scenario scenario = scenario::LoadScenario(scenario_path);
  TestAgents agents(scenario, TestDomainId());
  const pid_t pid = Spawn({CONVOY_PLANT_EXE, "--scenario", scenario_path.string(), "--domain",
                           std::to_string(TestDomainId()), "--plant", "model", "--out",
                           (dir / "out").string(), "--quiet"});
  ASSERT_GT(pid, 0);
  // Wait until it runs (the agents answered some ticks), then stop it.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (agents.answers() < 100 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_GE(agents.answers(), 100u);
  ASSERT_EQ(kill(pid, SIGTERM), 0);
  EXPECT_EQ(WaitExit(pid), 143);
  const std::string json = ReadFile(dir / "out" / "summary.json");
  EXPECT_NE(json.find("plant_stopped"), std::string::npos) << json;
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace convoy::plant_app
