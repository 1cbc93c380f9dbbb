#include "convoy/run/record_sink.hpp"

#include <chrono>
#include <fstream>
#include <sstream>

#include "convoy/domain/assignment.hpp"

namespace convoy::run {
namespace {

namespace pb = record::proto;

pb::Role ToProto(domain::Role role) {
  switch (role) {
    case domain::Role::kLeader:
      return pb::ROLE_LEADER;
    case domain::Role::kFollower:
      return pb::ROLE_FOLLOWER;
    case domain::Role::kOut:
      return pb::ROLE_OUT;
  }
  return pb::ROLE_UNSPECIFIED;
}

pb::StepStatus ToProto(control::StepStatus status) {
  switch (status) {
    case control::StepStatus::kOk:
      return pb::STEP_OK;
    case control::StepStatus::kInvalidMeasurement:
      return pb::STEP_INVALID_MEASUREMENT;
    case control::StepStatus::kDegenerateGeometry:
      return pb::STEP_DEGENERATE_GEOMETRY;
    case control::StepStatus::kStepMismatch:
      return pb::STEP_STEP_MISMATCH;
  }
  return pb::STEP_STATUS_UNSPECIFIED;
}

std::string FileText(const std::string& path) {
  if (path.empty()) return {};
  std::ifstream file(path, std::ios::binary);
  if (!file) return {};
  std::ostringstream text;
  text << file.rdbuf();
  return text.str();
}

}  // namespace

void ToProto(const TickSample& s, pb::RobotTick* out) {
  out->set_robot_id(s.robot_id);
  out->set_role(ToProto(s.role));
  out->set_leader_id(s.leader_id);
  out->set_x_m(s.q.x());
  out->set_y_m(s.q.y());
  out->set_theta_rad(s.q.z());
  out->set_ref1(s.reference.x());
  out->set_ref2(s.reference.y());
  out->set_ref3(s.reference.z());
  out->set_error1(s.error.x());
  out->set_error2(s.error.y());
  out->set_error3(s.error.z());
  out->set_tau1_nm(s.tau_nm.x());
  out->set_tau2_nm(s.tau_nm.y());
  out->set_tau3_nm(s.tau_nm.z());
  out->set_z_hat1(s.z_hat.x());
  out->set_z_hat2(s.z_hat.y());
  out->set_z_hat3(s.z_hat.z());
  out->set_e_hat2_1(s.e_hat2.x());
  out->set_e_hat2_2(s.e_hat2.y());
  out->set_e_hat2_3(s.e_hat2.z());
  out->set_saturated(s.saturated);
  out->set_step_status(ToProto(s.status));
}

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

void RecordSink::Add(const TickSample& sample) {
  if (has_pending_ && pending_.tick().t_s() != sample.t_s) FlushTick();
  if (!has_pending_) {
    pb::Tick* tick = pending_.mutable_tick();
    tick->Clear();
    tick->set_tick(ticks_);
    tick->set_t_s(sample.t_s);
    has_pending_ = true;
  }
  ToProto(sample, pending_.mutable_tick()->add_robots());
  ++samples_per_robot_[sample.robot_id];
}

void RecordSink::FlushTick() {
  if (!has_pending_) return;
  writer_.Write(pending_);
  has_pending_ = false;
  ++ticks_;
}

void RecordSink::AddEvent(const RunEvent& event) {
  FlushTick();
  pb::Record record;
  pb::Event* out = record.mutable_event();
  out->set_t_s(event.t_s);
  out->set_kind(event.kind);
  out->set_robot_id(event.robot_id);
  out->set_detail(event.detail);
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

RecordingSummary RecordSink::Recording() const {
  RecordingSummary recording;
  recording.recorder = "convoy sim";
  recording.record_path = writer_.path().string();
  recording.ticks_written = ticks_;
  for (const auto& [robot_id, samples] : samples_per_robot_) {
    recording.gaps_per_robot[robot_id] = ticks_ - samples;
  }
  return recording;
}

}  // namespace convoy::run
