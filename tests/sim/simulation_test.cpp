// Closed-loop properties of whole scenarios run in one process (`convoy sim`): the paper's
// two-robot scenario converges with both controllers, GPIO-ADRC beats sliding mode on J(e_d)
// (the paper's claim), a 10-robot chain converges, runs are deterministic, and the Bullet plant
// on flat frictionless ground gives the model plant's figures.
#include <gtest/gtest.h>
#include <cstdio>
#include <limits>
#include <vector>

#include <filesystem>
#include <fstream>
#include <functional>
#include <string>

#include "convoy/launcher/simulation.hpp"
#include "convoy/run/tick_csv.hpp"
#include "convoy/scenario/scenario.hpp"

namespace convoy::launcher {
namespace {

using domain::RunEvent;
using run::PlantKind;
using run::RobotSummary;
using run::RunSummary;
using run::TickCsvWriter;
using TickSample = domain::RobotTick;

// Hands every robot-tick of a run to a function.
class SampleSink final : public run::RunSink {
 public:
  explicit SampleSink(std::function<void(const TickSample&)> on_sample)
      : on_sample_(std::move(on_sample)) {}
  void OnRobotTick(const TickSample& sample) override { on_sample_(sample); }
  void OnEvent(const domain::RunEvent&) override {}

 private:
  std::function<void(const TickSample&)> on_sample_;
};

std::filesystem::path ScenarioFile(const std::string& name) {
  return std::filesystem::path(CONVOY_SCENARIO_DIR) / (name + ".pbtxt");
}

RunSummary RunScenario(const std::string& name, PlantKind plant = PlantKind::kModel) {
  SimulationOptions options;
  options.plant = plant;
  return RunSimulation(scenario::LoadScenario(ScenarioFile(name)), options);
}

const RobotSummary& RobotById(const RunSummary& summary, int id) {
  for (const RobotSummary& r : summary.per_robot) {
    if (r.id == id) return r;
  }
  throw std::out_of_range("no robot " + std::to_string(id));
}

TEST(Simulation, PaperScenarioConvergesWithAdrc) {
  const RunSummary s = RunScenario("paper-sim");
  ASSERT_EQ(s.ticks, 6000);
  const RobotSummary& leader = RobotById(s, 1);
  const RobotSummary& follower = RobotById(s, 2);
  EXPECT_EQ(leader.role, domain::Role::kLeader);
  EXPECT_EQ(follower.role, domain::Role::kFollower);
  ASSERT_TRUE(follower.rms_e_d_last10s_m && follower.max_abs_e_alpha_last10s_rad);
  // Measured: 0.50 mm, 1.2 mrad, 1.1 mrad; leader 0.62 mm.
  EXPECT_LT(*follower.rms_e_d_last10s_m, 1e-3);
  EXPECT_LT(*follower.max_abs_e_alpha_last10s_rad, 5e-3);
  EXPECT_LT(follower.max_abs_e_theta_last10s_rad, 5e-3);
  ASSERT_TRUE(leader.rms_e_q_last10s_m);
  EXPECT_LT(*leader.rms_e_q_last10s_m, 1e-3);
  EXPECT_FALSE(leader.j_e_d.has_value());
  EXPECT_FALSE(follower.j_e_q.has_value());
}

TEST(Simulation, AdrcHasSmallerDistanceIndexThanSlidingMode) {
  const RunSummary adrc = RunScenario("paper-sim");
  const RunSummary sm = RunScenario("paper-sim-sm");
  EXPECT_EQ(sm.controller, "sliding_mode");
  const RobotSummary& f_adrc = RobotById(adrc, 2);
  const RobotSummary& f_sm = RobotById(sm, 2);
  // Both converge (SM measured: 1.9 mm rms) ...
  EXPECT_LT(*f_sm.rms_e_d_last10s_m, 5e-3);
  // ... and GPIO-ADRC keeps the distance better: the paper's claim (measured 1.06e-3 vs 7.36e-3).
  EXPECT_LT(*f_adrc.j_e_d, *f_sm.j_e_d);
  // The paper: sliding mode spends more leader energy.
  EXPECT_GT(RobotById(sm, 1).j_tau, RobotById(adrc, 1).j_tau);
}

TEST(Simulation, TenRobotChainConverges) {
  const RunSummary s = RunScenario("convoy-10");
  ASSERT_EQ(s.per_robot.size(), 10u);
  for (const RobotSummary& r : s.per_robot) {
    if (r.role != domain::Role::kFollower) continue;
    ASSERT_TRUE(r.rms_e_d_last10s_m);
    EXPECT_LT(*r.rms_e_d_last10s_m, 5e-3) << "robot " << r.id;
    EXPECT_EQ(*r.leader_id, r.id - 1);
  }
}

TEST(Simulation, ScriptedLossRechainsAndReconverges) {
  const RunSummary s = RunScenario("convoy-10-loss", PlantKind::kBullet);
  auto has_event = [&](const std::string& kind, int robot, const std::string& detail) {
    for (const RunEvent& e : s.events) {
      if (domain::ToString(e.kind) == kind && e.robot_id == robot && e.detail == detail)
        return true;
    }
    return false;
  };
  EXPECT_TRUE(has_event("robot_lost", 5, "follower of 4 -> out"));
  EXPECT_TRUE(has_event("rechained", 6, "follower of 5 -> follower of 4"));
  EXPECT_TRUE(has_event("robot_rejoined", 5, "out -> follower of 4"));
  EXPECT_TRUE(has_event("rechained", 6, "follower of 4 -> follower of 5"));
  // After robot 5 is back (40 s), every follower converges again (last 10 s, measured ~0.25 mm).
  for (const RobotSummary& r : s.per_robot) {
    if (r.role != domain::Role::kFollower) continue;
    EXPECT_LT(*r.rms_e_d_last10s_m, 5e-3) << "robot " << r.id;
    EXPECT_EQ(*r.leader_id, r.id - 1);
  }
}

TEST(Simulation, IsDeterministic) {
  RunSummary a = RunScenario("paper-sim");
  RunSummary b = RunScenario("paper-sim");
  a.wall_s = b.wall_s = 0.0;
  EXPECT_EQ(SummaryJson(a), SummaryJson(b));
}

TEST(Simulation, BulletPlantOnFlatFrictionlessGroundMatchesModelPlant) {
  const RunSummary model = RunScenario("paper-sim", PlantKind::kModel);
  const RunSummary bullet = RunScenario("paper-sim", PlantKind::kBullet);
  EXPECT_EQ(bullet.plant, "bullet");
  for (int id : {1, 2}) {
    const RobotSummary& m = RobotById(model, id);
    const RobotSummary& b = RobotById(bullet, id);
    EXPECT_NEAR(b.j_tau, m.j_tau, 1e-3 * m.j_tau) << "robot " << id;
    EXPECT_NEAR(b.j_z_hat, m.j_z_hat, 1e-3 * m.j_z_hat) << "robot " << id;
  }
  EXPECT_NEAR(*RobotById(bullet, 2).j_e_d, *RobotById(model, 2).j_e_d,
              1e-3 * *RobotById(model, 2).j_e_d);
}

TEST(Simulation, TickSamplesCoverEveryRobotAtEveryTick) {
  const scenario::Scenario sc = scenario::LoadScenario(ScenarioFile("paper-sim"));
  SimulationOptions options;
  long samples = 0;
  double last_t = -1.0;
  bool monotonic = true;
  SampleSink sink([&](const TickSample& sample) {
    ++samples;
    monotonic = monotonic && sample.t_s >= last_t;
    last_t = sample.t_s;
    ASSERT_TRUE(sample.tau_nm.allFinite());
    ASSERT_LE(sample.tau_nm.cwiseAbs().maxCoeff(), 1.4 + 1e-12);
  });
  options.sinks.push_back(&sink);
  const RunSummary s = RunSimulation(sc, options);
  EXPECT_EQ(samples, s.ticks * 2);
  EXPECT_TRUE(monotonic);
}

TEST(Simulation, CsvWriterWritesHeaderAndOneRowPerSample) {
  const auto path = std::filesystem::temp_directory_path() / "convoy_sim_test_ticks.csv";
  {
    TickCsvWriter csv(path);
    TickSample sample;
    sample.robot_id = 3;
    sample.role = domain::Role::kFollower;
    csv.OnRobotTick(sample);
    csv.OnRobotTick(sample);
    csv.Flush();
  }
  std::ifstream in(path);
  std::string header, row;
  std::getline(in, header);
  EXPECT_EQ(header.rfind("t_s,robot_id,role,leader_id,x_m", 0), 0u);
  int rows = 0;
  while (std::getline(in, row)) {
    ++rows;
    EXPECT_EQ(row.rfind("0,3,follower,0,", 0), 0u);
  }
  EXPECT_EQ(rows, 2);
  std::filesystem::remove(path);
}

// Every number of a row as printf's %.10g writes it (the format ticks.csv has always had),
// through the cases where shortest and fixed precision differ: exponents, rounding at the 10th
// digit, signed zero, denormals, the extremes, non-finite values.
TEST(Simulation, CsvRowsWriteEveryNumberAsPercentTenG) {
  const std::vector<double> values = {0.0,
                                      -0.0,
                                      0.5,
                                      1.0 / 3.0,
                                      -2.0 / 3.0,
                                      2.463293405e-18,
                                      1e-5,
                                      123456789012.0,
                                      9999999999.5,
                                      0.00012345678905,
                                      -1.561528847,
                                      4.9e-324,
                                      1.7976931348623157e308,
                                      std::numeric_limits<double>::infinity(),
                                      -std::numeric_limits<double>::infinity(),
                                      std::numeric_limits<double>::quiet_NaN()};
  const auto path = std::filesystem::temp_directory_path() / "convoy_sim_test_format.csv";
  std::vector<std::string> expected;
  {
    TickCsvWriter csv(path);
    for (std::size_t i = 0; i < values.size(); ++i) {
      TickSample sample;
      sample.t_s = values[i];
      sample.robot_id = 7;
      sample.role = domain::Role::kLeader;
      sample.leader_id = 0;
      double fields[18];
      for (int j = 0; j < 18; ++j)
        fields[j] = values[(i + static_cast<std::size_t>(j)) % values.size()];
      sample.q = control::Vec3(fields[0], fields[1], fields[2]);
      sample.reference = control::Vec3(fields[3], fields[4], fields[5]);
      sample.error = control::Vec3(fields[6], fields[7], fields[8]);
      sample.tau_nm = control::Vec3(fields[9], fields[10], fields[11]);
      sample.z_hat = control::Vec3(fields[12], fields[13], fields[14]);
      sample.e_hat2 = control::Vec3(fields[15], fields[16], fields[17]);
      sample.saturated = i % 2 == 1;
      csv.OnRobotTick(sample);
      char buffer[64];
      std::snprintf(buffer, sizeof buffer, "%.10g", values[i]);
      std::string row = std::string(buffer) + ",7,leader,0";
      for (const double field : fields) {
        std::snprintf(buffer, sizeof buffer, ",%.10g", field);
        row += buffer;
      }
      row += sample.saturated ? ",1,ok" : ",0,ok";
      expected.push_back(row);
    }
    csv.Flush();
  }
  std::ifstream in(path);
  std::string header, row;
  std::getline(in, header);
  for (const std::string& want : expected) {
    ASSERT_TRUE(std::getline(in, row));
    EXPECT_EQ(row, want);
  }
  EXPECT_FALSE(std::getline(in, row)) << "an extra row: " << row;
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace convoy::launcher
