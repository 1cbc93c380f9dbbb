#pragma once
// What the PlantApp tests share: their DDS domain, paper-sim shortened, and the agents of a
// scenario played by the test with convoy::agents::AgentCore (the same core as the agent
// process and `convoy sim`), answering the plant's poses on DDS.
#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <memory>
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
#include "convoy/msg/convoy.h"
#include "convoy/scenario/scenario.hpp"

namespace convoy::plant_app::test {

using control::Vec3;

// A DDS domain of this test process's own, the same on every call: claimed host-wide
// (convoy::dds::DomainClaim), so tests running at the same time never share a domain; held
// until the process exits.
inline std::uint32_t TestDomainId() {
  static const convoy::dds::DomainClaim claim =
      convoy::dds::DomainClaim::ClaimFree(150, 229, static_cast<std::uint32_t>(getpid()));
  return claim.domain_id();
}

inline std::string ReadFile(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

inline void Replace(std::string& text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  ASSERT_NE(at, std::string::npos) << from;
  text.replace(at, from.size(), to);
}

// paper-sim, shortened to `duration_s`, with an optional lockstep deadline.
// A participant of the test's own, on `domain`, with the default profile.
inline std::unique_ptr<dds::Participant> TestParticipant(std::uint32_t domain,
                                                         const std::string& name) {
  dds::ParticipantConfig config;
  config.domain_id = domain;
  config.profiles_file = dds::ResolveProfilesFile();
  config.participant_profile = dds::kDefaultParticipantProfile;
  config.name = name;
  return std::make_unique<dds::Participant>(config);
}

inline scenario::Scenario PaperSim(double duration_s, std::optional<double> deadline_ms = {}) {
  std::string text = ReadFile(std::filesystem::path(CONVOY_SCENARIO_DIR) / "paper-sim.pbtxt");
  Replace(text, "duration_s: 60", "duration_s: " + std::to_string(duration_s));
  if (deadline_ms) {
    Replace(text, "mode: LOCKSTEP",
            "mode: LOCKSTEP\n  lockstep_deadline_ms: " + std::to_string(*deadline_ms));
  }
  return scenario::ParseScenario(text, "paper-sim (test)");
}

inline domain::Assignment InitialAssignment(const scenario::Scenario& scenario,
                                            const scenario::RobotConfig& robot) {
  domain::Assignment assignment;
  if (robot.leader_id) {
    assignment.role = domain::Role::kFollower;
    assignment.leader_id = *robot.leader_id;
    assignment.formation = robot.formation;
  } else {
    assignment.role = domain::Role::kLeader;
    assignment.trajectory = scenario.leader_trajectory;
  }
  return assignment;
}

// The agents of a scenario on one participant: each answers the pose of tick k (its own and,
// for a follower, its leader's) with its torques and telemetry; a duplicate tick gets the
// cached answer. `silent_robot` stops answering after tick `silent_after`; more generally,
// robot `id` does not answer tick k while silent(id, k).
class TestAgents {
 public:
  using Silence = std::function<bool(int robot_id, std::uint64_t tick)>;

  TestAgents(const scenario::Scenario& scenario, std::uint32_t domain,
             std::optional<int> silent_robot = {}, std::uint64_t silent_after = 0)
      : TestAgents(scenario, domain, [silent_robot, silent_after](int id, std::uint64_t k) {
          return silent_robot && id == *silent_robot && k > silent_after;
        }) {}

  TestAgents(const scenario::Scenario& scenario, std::uint32_t domain, Silence silent)
      : scenario_(scenario), silent_(std::move(silent)) {
    for (const scenario::RobotConfig& robot : scenario.robots) {
      Agent agent{
          agents::AgentCore(agents::AgentParams{robot.id, scenario::LeaderParams(scenario, robot),
                                                scenario::FollowerParams(scenario, robot)}),
          robot.id, robot.leader_id.value_or(0), std::numeric_limits<std::uint64_t>::max(),
          msg::WheelTorques()};
      agent.core.Assign(InitialAssignment(scenario, robot));
      agents_.push_back(std::move(agent));
    }
    participant_ = TestParticipant(domain, "test-agents");
    std::vector<dds::RobotId> robot_ids;
    for (const Agent& agent : agents_) robot_ids.push_back(static_cast<dds::RobotId>(agent.id));
    writer_ =
        std::make_unique<dds::Writer<msg::WheelTorques>>(*participant_, dds::ForRobots(robot_ids));
    dds::Reader<msg::PoseFrame>::Options options;
    options.on_sample = [this](const msg::PoseFrame& frame, const dds::SampleMeta&) {
      for (const msg::Pose& pose : frame.poses()) OnPose(pose);
    };
    reader_ = std::make_unique<dds::Reader<msg::PoseFrame>>(*participant_, std::move(options));
  }
  ~TestAgents() {
    reader_.reset();
    writer_.reset();
  }

  std::uint64_t answers() {
    std::lock_guard lock(mutex_);
    return answers_;
  }
  // Each batch of answers is sent this much later (a slower agent; default none).
  void SetAnswerDelay(std::chrono::microseconds delay) {
    std::lock_guard lock(mutex_);
    answer_delay_ = delay;
  }
  // When the pose of `tick` (any robot's) first arrived; nullopt if it did not (yet).
  std::optional<std::chrono::steady_clock::time_point> FirstPoseAt(std::uint64_t tick) {
    std::lock_guard lock(mutex_);
    const auto it = first_pose_at_.find(tick);
    if (it == first_pose_at_.end()) return std::nullopt;
    return it->second;
  }
  // The highest tick of any pose received so far (0 before the first).
  std::uint64_t LatestTick() {
    std::lock_guard lock(mutex_);
    return latest_tick_;
  }
  // The torques robot_id answered `tick` with, and the torques robot_id's pose of `tick`
  // reported as applied over the interval before it (nullopt: not known, or never received).
  std::optional<Vec3> Answered(int robot_id, std::uint64_t tick) {
    std::lock_guard lock(mutex_);
    const auto it = answered_tau_.find({robot_id, tick});
    if (it == answered_tau_.end()) return std::nullopt;
    return it->second;
  }
  std::optional<Vec3> ReportedApplied(int robot_id, std::uint64_t tick) {
    std::lock_guard lock(mutex_);
    const auto it = reported_applied_.find({robot_id, tick});
    if (it == reported_applied_.end()) return std::nullopt;
    return it->second;
  }
  // Robot robot_id's agent does not see the first delivery of each of its poses (a pose lost
  // on the way): it answers a tick only when the plant re-sends its pose.
  void LoseFirstDelivery(int robot_id) {
    std::lock_guard lock(mutex_);
    lose_first_delivery_.insert(robot_id);
  }
  // Robot robot_id's agent answers every tick with `tau_nm` instead of its controller's torques
  // (a faulty or forged answer; the controller still steps).
  void ForgeTorques(int robot_id, const Vec3& tau_nm) {
    std::lock_guard lock(mutex_);
    forged_tau_[robot_id] = tau_nm;
  }
  // Writes `torques` as they are, from the agents' participant (a forged answer).
  void Inject(const msg::WheelTorques& torques) { writer_->Write(torques); }
  // How often the plant sent robot_id's pose of `tick`.
  int PosesReceived(int robot_id, std::uint64_t tick) {
    std::lock_guard lock(mutex_);
    const auto it = poses_received_.find({robot_id, tick});
    return it == poses_received_.end() ? 0 : it->second;
  }

 private:
  struct Agent {
    agents::AgentCore core;
    int id;
    int leader_id;  // 0: none
    std::uint64_t answered_tick = std::numeric_limits<std::uint64_t>::max();
    msg::WheelTorques cached;
  };

  void OnPose(const msg::Pose& pose) {
    std::vector<msg::WheelTorques> to_send;
    {
      std::lock_guard lock(mutex_);
      latest_[static_cast<int>(pose.robot_id())] = pose;
      ++poses_received_[{static_cast<int>(pose.robot_id()), pose.tick()}];
      first_pose_at_.try_emplace(pose.tick(), std::chrono::steady_clock::now());
      if (pose.applied_tau_known()) {
        const auto& a = pose.applied_tau_nm();
        reported_applied_.try_emplace({static_cast<int>(pose.robot_id()), pose.tick()},
                                      Vec3(a[0], a[1], a[2]));
      }
      latest_tick_ = std::max<std::uint64_t>(latest_tick_, pose.tick());
      for (Agent& agent : agents_) {
        const auto own = latest_.find(agent.id);
        if (own == latest_.end()) continue;
        const std::uint64_t k = own->second.tick();
        if (silent_(agent.id, k)) continue;
        if (lose_first_delivery_.count(agent.id) != 0 && poses_received_[{agent.id, k}] < 2) {
          continue;
        }
        if (agent.answered_tick == k) {
          if (static_cast<int>(pose.robot_id()) == agent.id) to_send.push_back(agent.cached);
          continue;
        }
        if (agent.answered_tick != std::numeric_limits<std::uint64_t>::max() &&
            k <= agent.answered_tick) {
          continue;
        }
        Vec3 leader_pose = Vec3::Zero();
        if (agent.leader_id != 0) {
          const auto leader = latest_.find(agent.leader_id);
          if (leader == latest_.end() || leader->second.tick() != k) continue;
          leader_pose =
              Vec3(leader->second.x_m(), leader->second.y_m(), leader->second.theta_rad());
        }
        const Vec3 own_pose(own->second.x_m(), own->second.y_m(), own->second.theta_rad());
        // Time from the tick number, as convoy sim computes it (k * step_s).
        const double t_s = static_cast<double>(k) * scenario_.step_s;
        const agents::AgentStep step =
            agent.core.Step(t_s, own_pose, leader_pose, scenario_.step_s);
        const auto forged = forged_tau_.find(agent.id);
        const Vec3 tau_nm = forged == forged_tau_.end() ? step.control.tau_nm : forged->second;
        msg::WheelTorques t;
        t.robot_id(static_cast<std::uint32_t>(agent.id));
        t.tick(k);
        t.tau1_nm(tau_nm[0]);
        t.tau2_nm(tau_nm[1]);
        t.tau3_nm(tau_nm[2]);
        t.role(convert::ToMsg(step.role));
        t.leader_id(static_cast<std::uint32_t>(agent.leader_id));
        t.assignment_epoch(0);
        t.step_status(msg::STEP_OK);
        t.saturated(step.control.saturated);
        t.reference({step.reference[0], step.reference[1], step.reference[2]});
        t.z_hat({step.control.z_hat[0], step.control.z_hat[1], step.control.z_hat[2]});
        t.e_hat2({step.control.e_hat2[0], step.control.e_hat2[1], step.control.e_hat2[2]});
        agent.answered_tick = k;
        agent.cached = t;
        answered_tau_[{agent.id, k}] = tau_nm;
        to_send.push_back(t);
        ++answers_;
      }
    }
    std::chrono::microseconds delay{};
    {
      std::lock_guard lock(mutex_);
      delay = answer_delay_;
    }
    if (!to_send.empty() && delay.count() > 0) std::this_thread::sleep_for(delay);
    for (const msg::WheelTorques& t : to_send) writer_->Write(t);
  }

  const scenario::Scenario& scenario_;
  Silence silent_;
  std::mutex mutex_;
  std::vector<Agent> agents_;
  std::unordered_map<int, msg::Pose> latest_;
  std::map<std::pair<int, std::uint64_t>, int> poses_received_;
  std::set<int> lose_first_delivery_;
  std::map<int, Vec3> forged_tau_;
  std::map<std::uint64_t, std::chrono::steady_clock::time_point> first_pose_at_;
  std::map<std::pair<int, std::uint64_t>, Vec3> answered_tau_, reported_applied_;
  std::uint64_t latest_tick_ = 0;
  std::chrono::microseconds answer_delay_{};
  std::uint64_t answers_ = 0;
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Writer<msg::WheelTorques>> writer_;
  std::unique_ptr<dds::Reader<msg::PoseFrame>> reader_;
};

}  // namespace convoy::plant_app::test
