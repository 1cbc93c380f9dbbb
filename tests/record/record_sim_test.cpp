// `convoy sim --record`'s path in process: the paper scenario through run::RecordSink, then
// the file read back against what on_sample saw.
#include <gtest/gtest.h>

#include <unistd.h>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "convoy/run/record_sink.hpp"
#include "convoy/launcher/simulation.hpp"
#include "convoy/record/record_io.hpp"
#include "convoy/scenario/scenario.hpp"

namespace convoy::run {
namespace {

namespace fs = std::filesystem;
namespace pb = record::proto;
using TickSample = domain::RobotTick;
using launcher::RunSimulation;
using launcher::SimulationOptions;
using record::RecordReader;

TEST(RecordSim, PaperSimRecordHoldsEveryTickAsOnSampleSawIt) {
  const fs::path scenario_path = fs::path(CONVOY_SCENARIO_DIR) / "paper-sim.pbtxt";
  const scenario::Scenario sc = scenario::LoadScenario(scenario_path);
  const fs::path dir =
      fs::temp_directory_path() / ("convoy_record_sim_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path path = dir / "run.record";

  // The samples as the run's account handed them to its sinks, and the record sink beside.
  struct Collector final : RunSink {
    std::vector<TickSample> samples;
    void OnRobotTick(const TickSample& s) override { samples.push_back(s); }
    void OnEvent(const domain::RunEvent&) override {}
  } collector;
  std::vector<TickSample>& samples = collector.samples;
  RecordSink sink(path, sc, PlantKind::kModel, "sim");
  SimulationOptions options;
  options.sinks = {&collector, &sink};
  const RunSummary summary = RunSimulation(sc, options);  // finishes the sink too
  ASSERT_EQ(summary.ticks, 6000);
  ASSERT_EQ(samples.size(), 12000u);

  RecordReader reader(path);
  pb::Record r;
  ASSERT_EQ(reader.Next(r), RecordReader::Status::kRecord) << reader.error();
  ASSERT_TRUE(r.has_header());
  const pb::Header& h = r.header();
  EXPECT_EQ(h.scenario_name(), "paper-sim");
  EXPECT_EQ(h.scenario_path(), sc.source_path);
  std::ifstream file(scenario_path, std::ios::binary);
  std::ostringstream text;
  text << file.rdbuf();
  EXPECT_EQ(h.scenario_text(), text.str());
  EXPECT_EQ(h.mode(), "sim");
  EXPECT_EQ(h.plant(), "model");
  EXPECT_EQ(h.controller(), "adrc");
  EXPECT_EQ(h.convoy_version(), record::ConvoyVersion());
  EXPECT_GT(h.start_unix_ns(), 0);
  EXPECT_EQ(h.step_s(), 0.01);
  EXPECT_EQ(h.duration_s(), 60.0);
  ASSERT_EQ(h.robots_size(), 2);
  EXPECT_EQ(h.robots(0).role(), pb::ROLE_LEADER);
  EXPECT_EQ(h.robots(1).role(), pb::ROLE_FOLLOWER);
  EXPECT_EQ(h.robots(1).leader_id(), h.robots(0).id());
  EXPECT_EQ(h.pose_source(), "true");  // the sink is handed the plant's true state
  EXPECT_EQ(h.platforms_size(), 0);

  std::size_t next_sample = 0;
  std::int64_t ticks = 0;
  RecordReader::Status status;
  while ((status = reader.Next(r)) == RecordReader::Status::kRecord && r.has_tick()) {
    const pb::Tick& t = r.tick();
    ASSERT_EQ(t.tick(), ticks);
    ASSERT_EQ(t.robots_size(), 2) << "tick " << ticks;
    for (const pb::RobotTick& rt : t.robots()) {
      ASSERT_LT(next_sample, samples.size());
      const TickSample& s = samples[next_sample++];
      ASSERT_EQ(t.t_s(), s.t_s);
      ASSERT_EQ(rt.robot_id(), s.robot_id);
      ASSERT_EQ(rt.leader_id(), s.leader_id);
      ASSERT_EQ(rt.role(), s.role == domain::Role::kLeader ? pb::ROLE_LEADER : pb::ROLE_FOLLOWER);
      ASSERT_EQ(rt.x_m(), s.q.x());
      ASSERT_EQ(rt.y_m(), s.q.y());
      ASSERT_EQ(rt.theta_rad(), s.q.z());
      ASSERT_EQ(rt.ref1(), s.reference.x());
      ASSERT_EQ(rt.ref3(), s.reference.z());
      ASSERT_EQ(rt.error1(), s.error.x());
      ASSERT_EQ(rt.error2(), s.error.y());
      ASSERT_EQ(rt.error3(), s.error.z());
      ASSERT_EQ(rt.tau1_nm(), s.tau_nm.x());
      ASSERT_EQ(rt.tau2_nm(), s.tau_nm.y());
      ASSERT_EQ(rt.tau3_nm(), s.tau_nm.z());
      ASSERT_EQ(rt.z_hat1(), s.z_hat.x());
      ASSERT_EQ(rt.z_hat2(), s.z_hat.y());
      ASSERT_EQ(rt.z_hat3(), s.z_hat.z());
      ASSERT_EQ(rt.e_hat2_1(), s.e_hat2.x());
      ASSERT_EQ(rt.e_hat2_3(), s.e_hat2.z());
      ASSERT_EQ(rt.saturated(), s.saturated);
      ASSERT_EQ(rt.step_status(), pb::STEP_OK);
    }
    ++ticks;
  }
  EXPECT_EQ(ticks, 6000);
  EXPECT_EQ(next_sample, samples.size());
  std::size_t events = 0;
  while (status == RecordReader::Status::kRecord && r.has_event()) {
    ASSERT_LT(events, summary.events.size());
    EXPECT_EQ(r.event().kind(), domain::ToString(summary.events[events].kind));
    ++events;
    status = reader.Next(r);
  }
  EXPECT_EQ(events, summary.events.size());
  ASSERT_EQ(status, RecordReader::Status::kRecord) << reader.error();
  ASSERT_TRUE(r.has_footer());
  EXPECT_EQ(r.footer().ticks(), 6000);
  EXPECT_EQ(r.footer().wall_s(), summary.wall_s);
  ASSERT_EQ(r.footer().gaps_per_robot_size(), 2);
  for (const pb::RobotGaps& g : r.footer().gaps_per_robot()) EXPECT_EQ(g.gaps(), 0);
  EXPECT_EQ(reader.Next(r), RecordReader::Status::kEnd) << reader.error();
  fs::remove_all(dir);
}

TEST(RecordSim, HeaderHoldsTheScenariosPlatformsAndThePoseSource) {
  // exp2-incline's 10 degree platform, rising towards -x, for the report's 3D figure.
  const scenario::Scenario sc =
      scenario::LoadScenario(fs::path(CONVOY_SCENARIO_DIR) / "exp2-incline.pbtxt");
  ASSERT_EQ(sc.world.platforms.size(), 1u);
  const pb::Header h = MakeHeader(sc, "bullet", "lockstep", "measured");
  EXPECT_EQ(h.pose_source(), "measured");
  ASSERT_EQ(h.platforms_size(), 1);
  const pb::Platform& p = h.platforms(0);
  EXPECT_EQ(p.x_min_m(), -2.0);
  EXPECT_EQ(p.x_max_m(), 0.25);
  EXPECT_EQ(p.y_min_m(), -2.0);
  EXPECT_EQ(p.y_max_m(), 2.0);
  EXPECT_EQ(p.tilt_rad(), sc.world.platforms[0].tilt_rad);
  EXPECT_NEAR(p.tilt_rad(), 10.0 * control::kPi / 180.0, 1e-15);
  EXPECT_EQ(p.uphill_heading_rad(), sc.world.platforms[0].uphill_heading_rad);
  EXPECT_NEAR(p.uphill_heading_rad(), control::kPi, 1e-15);
}

TEST(RecordSim, EventsGoAfterThePendingTickAndGapsAreCounted) {
  // The sink writes what it is given: events after the pending tick, in the order given.
  const scenario::Scenario sc =
      scenario::LoadScenario(fs::path(CONVOY_SCENARIO_DIR) / "paper-sim.pbtxt");
  const fs::path path =
      fs::temp_directory_path() / ("convoy_record_events_" + std::to_string(::getpid()));
  {
    RecordSink sink(path, sc, PlantKind::kBullet, "lockstep");
    TickSample s;
    s.robot_id = sc.robots[0].id;
    s.t_s = 0.0;
    sink.OnRobotTick(s);
    sink.OnEvent({0.005, domain::EventKind::kRobotLost, 2, "lost"});
    s.t_s = 0.01;
    sink.OnRobotTick(s);
    sink.Finish(1.25);
    EXPECT_EQ(sink.ticks_written(), 2);
  }
  RecordReader reader(path);
  pb::Record r;
  std::vector<pb::Record::BodyCase> kinds;
  pb::Record footer;
  while (reader.Next(r) == RecordReader::Status::kRecord) {
    kinds.push_back(r.body_case());
    if (r.has_footer()) footer = r;
  }
  const std::vector<pb::Record::BodyCase> expected{pb::Record::kHeader, pb::Record::kTick,
                                                   pb::Record::kEvent, pb::Record::kTick,
                                                   pb::Record::kFooter};
  EXPECT_EQ(kinds, expected);
  EXPECT_EQ(reader.Next(r), RecordReader::Status::kEnd);
  EXPECT_EQ(footer.footer().ticks(), 2);
  EXPECT_EQ(footer.footer().wall_s(), 1.25);
  ASSERT_EQ(footer.footer().gaps_per_robot_size(), 2);
  for (const pb::RobotGaps& g : footer.footer().gaps_per_robot()) {
    EXPECT_EQ(g.gaps(), g.robot_id() == sc.robots[0].id ? 0 : 2) << g.robot_id();
  }
  fs::remove(path);
}

}  // namespace
}  // namespace convoy::run
