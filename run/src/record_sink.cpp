#include "convoy/run/record_sink.hpp"

#include <chrono>
#include <fstream>
#include <sstream>

#include "convoy/convert/record.hpp"

namespace convoy::run {
namespace {

namespace pb = record::proto;

std::string FileText(const std::string& path) {
  if (path.empty()) return {};
  std::ifstream file(path, std::ios::binary);
  if (!file) return {};
  std::ostringstream text;
  text << file.rdbuf();
  return text.str();
}

}  // namespace

pb::Header MakeHeader(const scenario::Scenario& scenario, const std::string& plant,
                      const std::string& mode, const std::string& pose_source) {
  pb::Header header;
  header.set_scenario_name(scenario.name);
  header.set_scenario_path(scenario.source_path);
  header.set_scenario_text(FileText(scenario.source_path));
  header.set_controller(control::ToString(scenario.controller.kind));
  header.set_plant(plant);
  header.set_mode(mode);
  header.set_convoy_version(record::ConvoyVersion());
  header.set_start_unix_ns(std::chrono::duration_cast<std::chrono::nanoseconds>(
                               std::chrono::system_clock::now().time_since_epoch())
                               .count());
  header.set_step_s(scenario.step_s);
  header.set_duration_s(scenario.duration_s);
  for (const scenario::RobotConfig& robot : scenario.robots) {
    pb::RobotInfo* info = header.add_robots();
    info->set_id(robot.id);
    info->set_leader_id(robot.leader_id.value_or(0));
    info->set_role(robot.IsRoot() ? pb::ROLE_LEADER : pb::ROLE_FOLLOWER);
  }
  // The report lifts the paths onto the platforms (the plant itself stays planar).
  for (const physics::BulletConfig::Platform& platform : scenario.world.platforms) {
    pb::Platform* out = header.add_platforms();
    out->set_x_min_m(platform.x_min_m);
    out->set_x_max_m(platform.x_max_m);
    out->set_y_min_m(platform.y_min_m);
    out->set_y_max_m(platform.y_max_m);
    out->set_tilt_rad(platform.tilt_rad);
    out->set_uphill_heading_rad(platform.uphill_heading_rad);
  }
  header.set_pose_source(pose_source);
  return header;
}

RecordSink::RecordSink(const std::filesystem::path& path, const scenario::Scenario& scenario,
                       PlantKind plant, const std::string& mode)
    : writer_(path) {
  pb::Record record;
  // The simulation hands the sink the plant's true state (the agents see the measured one).
  *record.mutable_header() = MakeHeader(scenario, ToString(plant), mode, "true");
  for (const scenario::RobotConfig& robot : scenario.robots) samples_per_robot_[robot.id] = 0;
  writer_.Write(record);
}

void RecordSink::OnRobotTick(const domain::RobotTick& sample) {
  if (has_pending_ && pending_.tick().t_s() != sample.t_s) FlushTick();
  if (!has_pending_) {
    pb::Tick* tick = pending_.mutable_tick();
    tick->Clear();
    tick->set_tick(ticks_);
    tick->set_t_s(sample.t_s);
    has_pending_ = true;
  }
  convert::ToProto(sample, pending_.mutable_tick()->add_robots());
  ++samples_per_robot_[sample.robot_id];
}

void RecordSink::FlushTick() {
  if (!has_pending_) return;
  writer_.Write(pending_);
  has_pending_ = false;
  ++ticks_;
}

void RecordSink::OnEvent(const domain::RunEvent& event) {
  FlushTick();
  pb::Record record;
  convert::ToProto(event, record.mutable_event());
  writer_.Write(record);
}

void RecordSink::Finish(double wall_s) {
  FlushTick();
  pb::Record record;
  pb::Footer* footer = record.mutable_footer();
  footer->set_ticks(ticks_);
  footer->set_wall_s(wall_s);
  for (const auto& [robot_id, gaps] : Recording().gaps_per_robot) {
    pb::RobotGaps* robot_gaps = footer->add_gaps_per_robot();
    robot_gaps->set_robot_id(robot_id);
    robot_gaps->set_gaps(gaps);
  }
  writer_.Write(record);
  writer_.Close();
}

domain::RecordingSummary RecordSink::Recording() const {
  domain::RecordingSummary recording;
  recording.recorder = "convoy sim";
  recording.record_path = writer_.path().string();
  recording.ticks_written = ticks_;
  for (const auto& [robot_id, samples] : samples_per_robot_) {
    recording.gaps_per_robot[robot_id] = ticks_ - samples;
  }
  return recording;
}

}  // namespace convoy::run
