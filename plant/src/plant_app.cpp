#include "convoy/plant_app/plant_app.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <exception>
#include <fstream>
#include <iostream>
#include <limits>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <unordered_map>
#include <utility>

#include "convoy/domain/assignment.hpp"
#include "convoy/control/types.hpp"
#include "convoy/convert/wire.hpp"
#include "convoy/dds/edge.hpp"
#include "convoy/domain/dds_address.hpp"
#include "convoy/run/metrics.hpp"
#include "convoy/msg/convoy.h"
#include "convoy/physics/plant.hpp"
#include "convoy/plant_app/lockstep_scheduler.hpp"

namespace convoy::plant_app {

namespace {

using Clock = std::chrono::steady_clock;
using control::Vec3;
constexpr std::size_t kNoRobot = std::numeric_limits<std::size_t>::max();
// Lockstep: while a tick is outstanding, every robot's pose of it is re-sent this often (the
// agents that answered already answer again from their cache). Otherwise an agent that answered
// sees its pose feed go stale (convoy-agent --stale-ms, 500 ms by default) and brakes into safe
// stop merely because the plant waits for a slow robot: lockstep_deadline_ms may be longer than
// that, and a single slow agent then put the whole convoy into safe stop.
constexpr auto kPoseKeepAlive = std::chrono::milliseconds(100);

control::StepStatus StatusFromMsg(msg::ControllerStepStatus status) {
  switch (status) {
    case msg::STEP_INVALID_MEASUREMENT:
      return control::StepStatus::kInvalidMeasurement;
    case msg::STEP_DEGENERATE_GEOMETRY:
      return control::StepStatus::kDegenerateGeometry;
    case msg::STEP_STEP_MISMATCH:
      return control::StepStatus::kStepMismatch;
    default:  // STEP_OK, STEP_NOT_RUN (no controller step: nothing went wrong)
      return control::StepStatus::kOk;
  }
}

bool AllFinite(const std::array<double, 3>& v) {
  return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]);
}

// Torques and the telemetry the figures use must be finite; anything else is rejected.
bool Finite(const msg::WheelTorques& t) {
  return std::isfinite(t.tau1_nm()) && std::isfinite(t.tau2_nm()) && std::isfinite(t.tau3_nm()) &&
         AllFinite(t.reference()) && AllFinite(t.z_hat()) && AllFinite(t.e_hat2());
}

Vec3 TauOf(const msg::WheelTorques& t) { return Vec3(t.tau1_nm(), t.tau2_nm(), t.tau3_nm()); }
Vec3 ToVec3(const std::array<double, 3>& v) { return Vec3(v[0], v[1], v[2]); }

std::int64_t StampNs(double t_s) { return std::llround(t_s * 1e9); }

std::string JoinIds(const scenario::Scenario& scenario, const std::vector<std::size_t>& indices) {
  std::string out;
  for (std::size_t i : indices) {
    if (!out.empty()) out += ", ";
    out += std::to_string(scenario.robots[i].id);
  }
  return out;
}

std::string FormatSeconds(double s) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%g s", s);
  return buffer;
}

double Percentile(std::vector<double> values, double fraction) {
  if (values.empty()) return 0.0;
  const auto rank = static_cast<std::size_t>(
      std::min<double>(static_cast<double>(values.size() - 1),
                       std::ceil(fraction * static_cast<double>(values.size())) - 1.0));
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(rank),
                   values.end());
  return values[rank];
}

}  // namespace

std::optional<run::RecordingSummary> RecordingFromMessage(const msg::RecordSummary& message,
                                                             const scenario::Scenario& scenario,
                                                             std::string* why) {
  run::RecordingSummary recording;
  recording.recorder = "convoy-record";
  recording.record_path = message.record_path().to_string();
  recording.ticks_written = message.ticks_written();
  if (recording.ticks_written < 0) {
    *why = "ticks_written: expected >= 0, got " + std::to_string(recording.ticks_written);
    return std::nullopt;
  }
  std::set<int> expected;
  for (const scenario::RobotConfig& robot : scenario.robots) expected.insert(robot.id);
  for (const msg::RecordedRobotGaps& gaps : message.gaps_per_robot()) {
    const auto id = static_cast<std::int64_t>(gaps.robot_id());
    if (id > std::numeric_limits<int>::max() || expected.count(static_cast<int>(id)) == 0) {
      *why = "gaps_per_robot: robot " + std::to_string(id) + " is not in the scenario";
      return std::nullopt;
    }
    if (gaps.gaps() < 0) {
      *why = "gaps_per_robot: robot " + std::to_string(id) + ": expected gaps >= 0, got " +
             std::to_string(gaps.gaps());
      return std::nullopt;
    }
    if (!recording.gaps_per_robot.emplace(static_cast<int>(id), gaps.gaps()).second) {
      *why = "gaps_per_robot: robot " + std::to_string(id) + " listed twice";
      return std::nullopt;
    }
  }
  for (int id : expected) {
    if (recording.gaps_per_robot.count(id) == 0) {
      *why = "gaps_per_robot: robot " + std::to_string(id) + " missing";
      return std::nullopt;
    }
  }
  return recording;
}

void PlantAppConfig::Validate() const {
  if (scenario.robots.empty()) {
    throw std::invalid_argument("plant: expected a scenario with at least 1 robot, got 0");
  }
  if (!(scenario.step_s > 0.0) || !std::isfinite(scenario.step_s)) {
    throw std::invalid_argument("plant: expected step_s > 0, got " +
                                std::to_string(scenario.step_s));
  }
  if (domain_id > static_cast<std::uint32_t>(domain::kMaxDdsDomainId)) {
    throw std::invalid_argument("plant: expected a DDS domain id in 0.." +
                                std::to_string(domain::kMaxDdsDomainId) + ", got " +
                                std::to_string(domain_id));
  }
  if (!(startup_timeout_s > 0.0) || !std::isfinite(startup_timeout_s)) {
    throw std::invalid_argument("plant: expected a startup timeout > 0 s, got " +
                                std::to_string(startup_timeout_s));
  }
  if (!(retry_ms > 0.0) || !std::isfinite(retry_ms)) {
    throw std::invalid_argument("plant: expected a retry period > 0 ms, got " +
                                std::to_string(retry_ms));
  }
  if (!(scenario.plant.lockstep_deadline_ms > 0.0)) {
    throw std::invalid_argument("plant: expected plant.lockstep_deadline_ms > 0, got " +
                                std::to_string(scenario.plant.lockstep_deadline_ms));
  }
  if (summary_mode.empty()) throw std::invalid_argument("plant: expected a summary mode, got ''");
  if (!(recorder_wait_s >= 0.0) || !std::isfinite(recorder_wait_s)) {
    throw std::invalid_argument("plant: expected a recorder wait >= 0 s, got " +
                                std::to_string(recorder_wait_s));
  }
}

// Everything of one run. Member order matters: the DDS readers (last) are destroyed first, so
// no callback runs into a half-destroyed object; the participant outlives its endpoints.
struct PlantApp::Impl {
  explicit Impl(const PlantAppConfig& config_in)
      : config(config_in),
        scenario(config_in.scenario),
        n(scenario.robots.size()),
        scheduler(LockstepScheduler::Config{
            n,
            std::chrono::duration_cast<Clock::duration>(
                std::chrono::duration<double, std::milli>(scenario.plant.lockstep_deadline_ms)),
            std::chrono::duration_cast<Clock::duration>(
                std::chrono::duration<double, std::milli>(config_in.retry_ms)),
            std::chrono::duration_cast<Clock::duration>(
                std::chrono::duration<double>(config_in.startup_timeout_s))}) {
    for (std::size_t i = 0; i < n; ++i) {
      index_of[static_cast<std::uint32_t>(scenario.robots[i].id)] = i;
    }
    answer.resize(n);
    latest.resize(n);
    has_latest.assign(n, 0);
    assigned_epoch.assign(n, -1);
    retry_leader.assign(n, kNoRobot);
    for (std::size_t i = 0; i < n; ++i) {
      if (scenario.robots[i].leader_id) retry_leader[i] = IndexOf(*scenario.robots[i].leader_id);
    }
  }

  std::size_t IndexOf(long id) const {
    if (id < 0 || id > std::numeric_limits<std::uint32_t>::max()) return kNoRobot;
    const auto it = index_of.find(static_cast<std::uint32_t>(id));
    return it == index_of.end() ? kNoRobot : it->second;
  }

  // ---- DDS callbacks (Fast DDS threads): copy under the mutex, notify, nothing else ----

  void OnTorques(const msg::WheelTorques& sample) {
    const std::size_t i = IndexOf(sample.robot_id());
    if (i == kNoRobot) {
      unknown_samples.fetch_add(1, std::memory_order_relaxed);
      return;
    }
    if (!Finite(sample)) {
      nonfinite_samples.fetch_add(1, std::memory_order_relaxed);
      return;
    }
    bool complete = false;
    {
      std::lock_guard lock(mutex);
      latest[i] = sample;
      has_latest[i] = 1;
      if (scheduler.OnAnswer(i, sample.tick())) {
        answer[i] = sample;
        complete = scheduler.Complete();
      }
    }
    if (complete) cv.notify_one();
  }

  void OnAssignment(const msg::Assignment& sample) {
    const std::size_t i = IndexOf(sample.robot_id());
    if (i == kNoRobot) return;
    {
      std::lock_guard lock(mutex);
      const auto epoch = static_cast<std::int64_t>(sample.epoch());
      if (epoch < assigned_epoch[i]) return;  // an older epoch than the one in force
      assigned_epoch[i] = epoch;
      // Takes effect at once (also while waiting): an out robot is not waited for.
      scheduler.SetOut(i, sample.role() == msg::ROLE_OUT);
      if (sample.role() == msg::ROLE_FOLLOWER)
        retry_leader[i] = IndexOf(sample.leader_id());
      else
        retry_leader[i] = kNoRobot;
    }
    cv.notify_one();
  }

  void OnEvent(const msg::RunEvent& sample, const dds::SampleMeta& meta) {
    if (meta.publication_handle == own_event_writer) return;  // ours: already recorded
    run::RunEvent event;
    event.t_s = static_cast<double>(sample.stamp_ns()) / 1e9;
    event.kind = sample.kind().to_string();
    event.robot_id = static_cast<int>(sample.robot_id());
    event.detail = sample.detail().to_string();
    if (event.kind == dds::kEventRecorderDied) recorder_died.store(true);
    std::lock_guard lock(mutex);
    events.push_back(std::move(event));
  }

  void SetUpDds() {
    dds::ParticipantConfig pc;
    pc.domain_id = config.domain_id;
    pc.profiles_file = dds::ResolveProfilesFile(config.profiles_file);
    pc.participant_profile = config.participant_profile;
    pc.name = config.participant_name;
    pc.discovery_server = config.discovery_server;
    participant = std::make_unique<dds::Participant>(pc);
    pose_writer = std::make_unique<dds::Writer<msg::Pose>>(*participant);
    event_writer = std::make_unique<dds::Writer<msg::RunEvent>>(*participant);
    status_writer = std::make_unique<dds::Writer<msg::PlantStatus>>(*participant);
    own_event_writer = event_writer->handle();

    dds::Reader<msg::WheelTorques>::Options torque_options;
    torque_options.on_sample = [this](const msg::WheelTorques& s, const dds::SampleMeta&) {
      OnTorques(s);
    };
    torque_reader =
        std::make_unique<dds::Reader<msg::WheelTorques>>(*participant, std::move(torque_options));
    dds::Reader<msg::Assignment>::Options assignment_options;
    assignment_options.on_sample = [this](const msg::Assignment& s, const dds::SampleMeta&) {
      OnAssignment(s);
    };
    assignment_reader =
        std::make_unique<dds::Reader<msg::Assignment>>(*participant, std::move(assignment_options));
    dds::Reader<msg::RunEvent>::Options event_options;
    event_options.on_sample = [this](const msg::RunEvent& s, const dds::SampleMeta& meta) {
      OnEvent(s, meta);
    };
    event_reader =
        std::make_unique<dds::Reader<msg::RunEvent>>(*participant, std::move(event_options));
    if (config.recorder_wait_s > 0.0) {
      record_summary_reader = std::make_unique<dds::Reader<msg::RecordSummary>>(*participant);
    }
  }

  // After the last tick: says "finished" (the recorder then writes its footer) until the
  // recorder's RecordSummary arrives, at most config.recorder_wait_s or until stopped.
  // Meanwhile the convoy is held, not dropped: the last tick's poses are re-sent, which the
  // agents answer from their cache, so that their pose feed does not go stale (they would brake
  // into safe stop, and say so in events, merely because the plant is winding down).
  std::optional<run::RecordingSummary> AwaitRecording(std::uint64_t ticks_done, double rtf,
                                                         std::int64_t stamp_ns,
                                                         const std::atomic<int>& stop_code) {
    const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                             std::chrono::duration<double>(config.recorder_wait_s));
    if (!config.quiet) {
      std::fprintf(stderr, "convoy-plant: waiting up to %s for the recorder's summary\n",
                   FormatSeconds(config.recorder_wait_s).c_str());
    }
    msg::RecordSummary message;
    while (true) {
      PublishStatus(ticks_done, rtf, true);  // best effort: repeated until the recorder answers
      WritePoses();
      if (record_summary_reader->TryGetLatest(0, message)) {
        std::string why;
        std::optional<run::RecordingSummary> recording =
            RecordingFromMessage(message, scenario, &why);
        if (!recording) Event(stamp_ns, "record_summary_rejected", 0, why);
        return recording;
      }
      if (Clock::now() >= deadline || stop_code.load() >= 0 || recorder_died.load()) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    Event(stamp_ns, "recording_unreported", 0,
          recorder_died.load()
              ? std::string("the recorder died: summary.json has no recording section")
              : "no record summary from convoy-record within " +
                    FormatSeconds(config.recorder_wait_s) +
                    ": summary.json has no recording section");
    return std::nullopt;
  }

  // Publishes and records one of the plant's own events (rare: allocation is fine).
  void Event(std::int64_t stamp_ns, const char* kind, int robot_id, const std::string& detail) {
    msg::RunEvent sample;
    sample.stamp_ns(stamp_ns);
    sample.kind(kind);
    sample.robot_id(static_cast<std::uint32_t>(robot_id));
    sample.detail(detail.substr(0, 255).c_str());
    if (!event_writer->Write(sample)) ++event_write_failures;
    std::lock_guard lock(mutex);
    events.push_back({static_cast<double>(stamp_ns) / 1e9, kind, robot_id, detail});
  }

  void PublishStatus(std::uint64_t ticks_done, double rtf, bool finished) {
    msg::PlantStatus status;
    status.tick(ticks_done);
    status.stamp_ns(StampNs(static_cast<double>(ticks_done) * scenario.step_s));
    status.duration_s(scenario.duration_s);
    status.real_time_factor(rtf);
    status.deadline_misses(total_misses);
    status.finished(finished);
    status_writer->Write(status);  // best effort: the next one supersedes a refused one
  }

  // Metrics and ticks.csv of robot i at tick time t_s from telemetry `t`, before the step;
  // the same arithmetic as launcher::RunSimulation.
  void Record(std::size_t i, double t_s, double dt_s, const msg::WheelTorques& t,
              const Vec3& tau_nm) {
    const domain::Role role = convert::FromMsg(t.role()).value_or(domain::Role::kOut);
    std::optional<int> leader_id;
    std::size_t leader = kNoRobot;
    if (role == domain::Role::kFollower) {
      leader = IndexOf(t.leader_id());
      if (leader == kNoRobot) {  // a leader the plant does not know: no figures for this tick
        ++unknown_leader_ticks;
        return;
      }
      leader_id = static_cast<int>(t.leader_id());
    }
    const Vec3 reference = ToVec3(t.reference());
    const Vec3 z_hat = ToVec3(t.z_hat());
    const Vec3& q = world->state(i).q;
    const Vec3 error = role == domain::Role::kFollower
                           ? run::FollowerError(world->state(leader).q, q, reference)
                           : run::LeaderError(q, reference);
    metrics[i].Add(t_s, dt_s, role, leader_id, error, tau_nm, z_hat, t.saturated());
    if (csv) {
      run::TickSample sample;
      sample.t_s = t_s;
      sample.robot_id = scenario.robots[i].id;
      sample.role = role;
      sample.leader_id = leader_id.value_or(0);
      sample.q = q;
      sample.reference = reference;
      sample.error = error;
      sample.tau_nm = tau_nm;
      sample.z_hat = z_hat;
      sample.e_hat2 = ToVec3(t.e_hat2());
      sample.saturated = t.saturated();
      sample.status = StatusFromMsg(t.step_status());
      csv->Write(sample);
    }
  }

  void MeasureAndPublish(std::uint64_t k, std::int64_t stamp_ns) {
    for (std::size_t i = 0; i < n; ++i) {
      const Vec3 m = sensor->Measure(i, world->state(i));
      msg::Pose& pose = poses[i];
      pose.robot_id(static_cast<std::uint32_t>(scenario.robots[i].id));
      pose.tick(k);
      pose.stamp_ns(stamp_ns);
      pose.x_m(m[0]);
      pose.y_m(m[1]);
      pose.theta_rad(m[2]);
      pose.valid(true);
    }
  }

  void WritePoses() {
    for (std::size_t i = 0; i < n; ++i) {
      if (!pose_writer->Write(poses[i])) ++pose_write_failures;
    }
  }

  enum class WaitResult { kDone, kStartupTimeout, kStopped };

  // Waits for the answers of the current tick (scheduler.BeginTick done, poses published),
  // re-publishing missing robots' poses (and their leaders') every retry period. On kDone the
  // tick is ended (misses counted) and the answers are copied into the loop's buffers.
  WaitResult WaitForAnswers(const std::atomic<int>& stop_code) {
    std::unique_lock lock(mutex);
    Clock::time_point keep_alive_at = Clock::now() + kPoseKeepAlive;
    while (true) {
      const LockstepScheduler::Action action = scheduler.Poll(Clock::now());
      if (action == LockstepScheduler::Action::kStep ||
          action == LockstepScheduler::Action::kDeadline) {
        break;
      }
      if (action == LockstepScheduler::Action::kStartupTimeout) {
        missing_at_startup = scheduler.Missing();
        return WaitResult::kStartupTimeout;
      }
      if (stop_code.load() >= 0) return WaitResult::kStopped;
      if (action == LockstepScheduler::Action::kRetry) {
        retry_list.clear();
        auto add = [this](std::size_t j) {
          if (j != kNoRobot &&
              std::find(retry_list.begin(), retry_list.end(), j) == retry_list.end()) {
            retry_list.push_back(j);
          }
        };
        for (std::size_t i = 0; i < n; ++i) {
          if (!scheduler.missing(i)) continue;
          add(i);
          add(retry_leader[i]);  // the follower may have lost its leader's pose
        }
        lock.unlock();  // never hold the mutex while in DDS (intraprocess delivery calls back)
        for (std::size_t j : retry_list) {
          if (!pose_writer->Write(poses[j])) ++pose_write_failures;
        }
        lock.lock();
        continue;
      }
      if (const Clock::time_point now = Clock::now(); now >= keep_alive_at) {
        keep_alive_at = now + kPoseKeepAlive;
        lock.unlock();
        WritePoses();
        lock.lock();
        continue;
      }
      cv.wait_until(lock, std::min(scheduler.NextWakeup(), keep_alive_at));
    }
    scheduler.EndTick();
    total_misses = scheduler.total_deadline_misses();
    for (std::size_t i = 0; i < n; ++i) {
      answered[i] = scheduler.answered(i) ? 1 : 0;
      if (answered[i]) telemetry[i] = answer[i];
      out[i] = scheduler.out(i) ? 1 : 0;
      streak_started[i] = scheduler.streak_started(i) ? 1 : 0;
      consecutive[i] = scheduler.consecutive_misses(i);
      misses[i] = scheduler.deadline_misses(i);
    }
    return WaitResult::kDone;
  }

  void ApplyActive() {
    for (std::size_t i = 0; i < n; ++i) {
      const bool active = out[i] == 0;
      if (world->active(i) != active) world->SetActive(i, active);
    }
  }

  void MissEvents(std::uint64_t k, std::int64_t stamp_ns) {
    for (std::size_t i = 0; i < n; ++i) {
      if (!streak_started[i]) continue;
      char detail[96];
      std::snprintf(detail, sizeof detail, "tick %llu; %llu consecutive",
                    static_cast<unsigned long long>(k),
                    static_cast<unsigned long long>(consecutive[i]));
      Event(stamp_ns, "deadline_miss", scenario.robots[i].id, detail);
    }
  }

  const PlantAppConfig& config;
  const scenario::Scenario& scenario;
  const std::size_t n;
  std::unordered_map<std::uint32_t, std::size_t> index_of;

  // Shared with the DDS callbacks, guarded by `mutex`.
  std::mutex mutex;
  std::condition_variable cv;
  LockstepScheduler scheduler;
  std::vector<msg::WheelTorques> answer;  // answers of the current lockstep tick
  std::vector<msg::WheelTorques> latest;  // latest valid torques, any tick (real time)
  std::vector<char> has_latest;
  std::vector<std::int64_t> assigned_epoch;
  std::vector<std::size_t> retry_leader;  // whose pose to re-publish with robot i's
  std::vector<run::RunEvent> events;
  std::vector<std::size_t> missing_at_startup;
  std::atomic<std::uint64_t> nonfinite_samples{0}, unknown_samples{0};
  std::atomic<bool> recorder_died{false};  // the launcher said so (kEventRecorderDied)

  // The loop's own state (no lock).
  std::unique_ptr<physics::Plant> world;
  std::optional<physics::PoseSensor> sensor;
  std::vector<run::RobotMetrics> metrics;
  std::unique_ptr<run::TickCsvWriter> csv;
  std::vector<msg::Pose> poses;
  std::vector<msg::WheelTorques> telemetry;
  std::vector<Vec3> tau, psi, held_tau;
  std::vector<char> answered, out, streak_started;
  std::vector<std::uint64_t> consecutive, misses;
  std::vector<std::size_t> retry_list;
  std::uint64_t total_misses = 0, pose_write_failures = 0, event_write_failures = 0,
                unknown_leader_ticks = 0;

  // DDS (destroyed first: readers, then writers, then the participant).
  std::unique_ptr<dds::Participant> participant;
  std::unique_ptr<dds::Writer<msg::Pose>> pose_writer;
  std::unique_ptr<dds::Writer<msg::RunEvent>> event_writer;
  std::unique_ptr<dds::Writer<msg::PlantStatus>> status_writer;
  eprosima::fastdds::dds::InstanceHandle_t own_event_writer;
  std::unique_ptr<dds::Reader<msg::WheelTorques>> torque_reader;
  std::unique_ptr<dds::Reader<msg::Assignment>> assignment_reader;
  std::unique_ptr<dds::Reader<msg::RunEvent>> event_reader;
  std::unique_ptr<dds::Reader<msg::RecordSummary>> record_summary_reader;  // recorder_wait_s > 0
};

PlantApp::PlantApp(PlantAppConfig config) : config_(std::move(config)) { config_.Validate(); }

PlantApp::~PlantApp() = default;

void PlantApp::Stop(int exit_code) noexcept {
  int expected = -1;
  stop_code_.compare_exchange_strong(expected, exit_code < 0 ? kExitInterrupted : exit_code);
}

int PlantApp::Run() {
  if (ran_) {
    error_ = "PlantApp::Run called twice";
    return kExitRunFailed;
  }
  ran_ = true;
  const scenario::Scenario& scenario = config_.scenario;
  const std::size_t n = scenario.robots.size();
  const double dt_s = scenario.step_s;
  const auto ticks = static_cast<std::uint64_t>(scenario.StepCount());
  const double window_start_s = std::max(0.0, scenario.duration_s - 10.0);
  const bool realtime = config_.mode == scenario::PlantConfig::Mode::kRealTime;
  misses_per_robot_.assign(n, 0);

  std::unique_ptr<Impl> impl;
  try {
    impl = std::make_unique<Impl>(config_);
    Impl& s = *impl;
    s.world = run::MakePlant(scenario, config_.plant);
    s.sensor.emplace(run::MakeSensorConfig(scenario), n, dt_s);
    for (const scenario::RobotConfig& robot : scenario.robots) {
      s.metrics.emplace_back(robot.id, window_start_s);
    }
    s.poses.resize(n);
    s.telemetry.resize(n);
    s.tau.assign(n, Vec3::Zero());
    s.psi.assign(n, Vec3::Zero());
    s.held_tau.assign(n, Vec3::Zero());
    s.answered.assign(n, 0);
    s.out.assign(n, 0);
    s.streak_started.assign(n, 0);
    s.consecutive.assign(n, 0);
    s.misses.assign(n, 0);
    s.retry_list.reserve(n);
    if (!config_.out_dir.empty()) {
      std::filesystem::create_directories(config_.out_dir);
      s.csv = std::make_unique<run::TickCsvWriter>(config_.out_dir / "ticks.csv");
    }
    s.SetUpDds();
  } catch (const std::exception& e) {
    error_ = std::string("setting up: ") + e.what();
    return kExitRunFailed;
  }
  Impl& s = *impl;

  const auto run_start = Clock::now();
  Clock::time_point first_step{};  // when tick 0 was answered (after discovery and startup)
  std::vector<double> periods_ms;  // real time: wall time between consecutive tick starts
  if (realtime) periods_ms.reserve(ticks);
  // Lockstep: wall time from writing the poses of a tick to having every answer (the loop
  // round trip plant -> agents -> plant), tick 0 (discovery, startup) excluded.
  std::vector<double> round_trips_us;
  if (!realtime) round_trips_us.reserve(ticks);
  std::vector<std::uint64_t> rt_consecutive(n, 0);
  std::vector<char> have(n, 0);
  std::uint64_t k = 0;
  int result = kExitOk;
  auto last_status = run_start;
  auto last_progress = run_start;
  const Clock::duration period =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(dt_s));
  Clock::time_point rt_origin{}, previous_start{};

  for (; k < ticks; ++k) {
    if (stop_code_.load() >= 0) break;
    const double t_s = static_cast<double>(k) * dt_s;
    const std::int64_t stamp_ns = StampNs(t_s);

    if (!realtime || k == 0) {
      // ---- lockstep tick (also the real-time startup tick) ----
      s.MeasureAndPublish(k, stamp_ns);
      {
        std::lock_guard lock(s.mutex);
        s.scheduler.BeginTick(k, Clock::now());
      }
      const auto poses_written = Clock::now();
      s.WritePoses();
      const Impl::WaitResult wait = s.WaitForAnswers(stop_code_);
      if (k > 0 && !realtime) {
        round_trips_us.push_back(
            std::chrono::duration<double, std::micro>(Clock::now() - poses_written).count());
      }
      if (wait == Impl::WaitResult::kStopped) break;
      if (wait == Impl::WaitResult::kStartupTimeout) {
        error_ = "no torques for tick 0 from robot(s) " + JoinIds(scenario, s.missing_at_startup) +
                 " within the startup timeout of " + FormatSeconds(config_.startup_timeout_s) +
                 " (are their agents running on DDS domain " + std::to_string(config_.domain_id) +
                 "?)";
        result = kExitRunFailed;
        break;
      }
      if (k == 0) first_step = Clock::now();
      s.ApplyActive();
      for (std::size_t i = 0; i < n; ++i) {
        if (s.answered[i]) {
          s.tau[i] = TauOf(s.telemetry[i]);
          s.held_tau[i] = s.tau[i];
        } else {
          s.tau[i] = s.held_tau[i];  // deadline miss: hold the last torque (zero if none)
        }
        s.psi[i] = scenario.robots[i].disturbance.Evaluate(t_s);
        if (s.answered[i]) s.Record(i, t_s, dt_s, s.telemetry[i], s.tau[i]);
      }
      s.world->Step(s.tau, s.psi, dt_s);
      s.MissEvents(k, stamp_ns);
      if (realtime) {
        rt_origin = Clock::now();
        previous_start = rt_origin;
      }
    } else {
      // ---- real-time tick: on the wall clock, latest torques (zero-order hold) ----
      std::this_thread::sleep_until(rt_origin + static_cast<std::int64_t>(k) * period);
      const auto start = Clock::now();
      periods_ms.push_back(
          std::chrono::duration<double, std::milli>(start - previous_start).count());
      previous_start = start;
      s.MeasureAndPublish(k, stamp_ns);
      s.WritePoses();
      {
        std::lock_guard lock(s.mutex);
        for (std::size_t i = 0; i < n; ++i) {
          have[i] = s.has_latest[i];
          if (have[i]) s.telemetry[i] = s.latest[i];
          s.out[i] = s.scheduler.out(i) ? 1 : 0;
        }
      }
      s.ApplyActive();
      for (std::size_t i = 0; i < n; ++i) {
        s.streak_started[i] = 0;
        const bool late = !have[i] || s.telemetry[i].tick() + 1 < k;  // older than k - 1
        if (s.out[i] == 0 && late) {
          ++s.misses[i];
          ++s.total_misses;
          s.consecutive[i] = ++rt_consecutive[i];
          s.streak_started[i] = rt_consecutive[i] == 1 ? 1 : 0;
        } else {
          rt_consecutive[i] = 0;
        }
        s.tau[i] = have[i] ? TauOf(s.telemetry[i]) : Vec3::Zero();
        s.psi[i] = scenario.robots[i].disturbance.Evaluate(t_s);
        if (have[i]) s.Record(i, t_s, dt_s, s.telemetry[i], s.tau[i]);
      }
      s.world->Step(s.tau, s.psi, dt_s);
      s.MissEvents(k, stamp_ns);
    }

    const auto now = Clock::now();
    const double wall_s = std::chrono::duration<double>(now - first_step).count();
    const double rtf = wall_s > 0.0 ? static_cast<double>(k) * dt_s / wall_s : 0.0;
    if (!realtime || now - last_status >= std::chrono::milliseconds(100) || k + 1 == ticks) {
      last_status = now;
      s.PublishStatus(k + 1, rtf, false);
    }
    if (!config_.quiet && now - last_progress >= std::chrono::seconds(1)) {
      last_progress = now;
      std::fprintf(stderr, "convoy-plant: t = %6.1f / %.1f s  (%.2fx real time, %llu misses)\n",
                   static_cast<double>(k + 1) * dt_s, scenario.duration_s, rtf,
                   static_cast<unsigned long long>(s.total_misses));
    }
  }
  ticks_done_ = k;
  const auto end = Clock::now();
  const Clock::time_point wall_origin = first_step == Clock::time_point{} ? run_start : first_step;
  const double wall_s = std::chrono::duration<double>(end - wall_origin).count();
  const double rtf = wall_s > 0.0 && k > 0 ? static_cast<double>(k - 1) * dt_s / wall_s : 0.0;

  deadline_misses_ = s.total_misses;
  misses_per_robot_ = s.misses;
  rejected_samples_ = s.nonfinite_samples.load() + s.unknown_samples.load();
  if (result != kExitOk) return result;  // startup failure: no summary

  const int stop_code = stop_code_.load();
  std::int64_t end_stamp_ns = StampNs(static_cast<double>(k) * dt_s);
  if (stop_code >= 0 && k < ticks) {
    s.Event(end_stamp_ns, "plant_stopped", 0,
            "stopped after " + std::to_string(k) + " of " + std::to_string(ticks) + " ticks");
  }
  {
    std::ostringstream detail;
    detail << "deadline_misses " << s.total_misses;
    for (std::size_t i = 0; i < n; ++i) {
      if (s.misses[i] > 0) detail << "; robot " << scenario.robots[i].id << ": " << s.misses[i];
    }
    detail << "; retries " << s.scheduler.retries() << "; rejected_nonfinite "
           << s.nonfinite_samples.load() << "; unknown_robot " << s.unknown_samples.load()
           << "; plant_nonfinite_inputs " << s.world->nonfinite_input_count();
    std::string stats = detail.str();
    if (!realtime) {
      char buffer[200];
      std::snprintf(buffer, sizeof buffer,
                    "ticks_per_s %.1f; round_trip p50 %.1f us, p99 %.1f us; startup_s %.3f; ",
                    wall_s > 0.0 ? static_cast<double>(k) / wall_s : 0.0,
                    Percentile(round_trips_us, 0.50), Percentile(round_trips_us, 0.99),
                    std::chrono::duration<double>(wall_origin - run_start).count());
      stats = buffer + stats;
    }
    if (realtime) {
      char buffer[160];
      std::snprintf(buffer, sizeof buffer,
                    "real_time_factor %.4f; tick period p50 %.3f ms, p99 %.3f ms; ", rtf,
                    Percentile(periods_ms, 0.50), Percentile(periods_ms, 0.99));
      stats = buffer + stats;
    }
    s.Event(end_stamp_ns, realtime ? "realtime_stats" : "lockstep_stats", 0, stats);
    if (!config_.quiet) {
      std::fprintf(stderr, "convoy-plant: %llu ticks in %.3f s; %s\n",
                   static_cast<unsigned long long>(k), wall_s, stats.c_str());
    }
  }

  std::optional<run::RecordingSummary> recording;
  if (config_.recorder_wait_s > 0.0 && stop_code >= 0) {
    s.Event(end_stamp_ns, "recording_unreported", 0,
            "the plant was stopped: it did not wait for the recorder's summary");
  } else if (config_.recorder_wait_s > 0.0) {
    recording = s.AwaitRecording(k, rtf, end_stamp_ns, stop_code_);
  }

  summary_.scenario = scenario.name;
  summary_.mode = config_.summary_mode;
  summary_.plant = run::ToString(config_.plant);
  summary_.controller = control::ToString(scenario.controller.kind);
  summary_.robots = static_cast<int>(n);
  summary_.duration_s = scenario.duration_s;
  summary_.ticks = static_cast<std::int64_t>(k);
  summary_.wall_s = wall_s;
  for (const run::RobotMetrics& m : s.metrics) summary_.per_robot.push_back(m.Summary());
  {
    std::lock_guard lock(s.mutex);
    summary_.events = s.events;
  }
  summary_.recording = std::move(recording);

  if (!config_.out_dir.empty()) {
    try {
      if (s.csv) s.csv->Flush();
      run::WriteSummaryJson(summary_, config_.out_dir / "summary.json");
      const std::filesystem::path txt = config_.out_dir / "summary.txt";
      std::ofstream table(txt);
      run::PrintSummaryTable(summary_, table);
      table.flush();
      if (!table) throw std::runtime_error("cannot write " + txt.string());
    } catch (const std::exception& e) {
      error_ = std::string("writing the summary: ") + e.what();
      result = kExitRunFailed;
    }
  }
  // The run is over (and the summary written): say so a few times, the status is best effort.
  for (int i = 0; i < 5; ++i) {
    s.PublishStatus(k, rtf, true);
    std::this_thread::sleep_for(std::chrono::milliseconds(60));
  }
  if (result != kExitOk) return result;
  return stop_code >= 0 ? stop_code : kExitOk;
}

}  // namespace convoy::plant_app
