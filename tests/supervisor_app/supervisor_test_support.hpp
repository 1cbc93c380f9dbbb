#pragma once
// A supervisor under test: SupervisorApp on its own thread and DDS domain with the convoy-10
// scenario, 10 fake agents (one status writer each, asserting liveliness every 100 ms and
// writing a status every 300 ms while "alive"; a "deaf" one ignores its assignments), and an
// observer of the assignments and events.
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "convoy/dds/edge.hpp"
#include "convoy/msg/convoy.h"
#include "convoy/scenario/scenario.hpp"
#include "convoy/supervisor/supervisor_app.hpp"
#include "dds_test_support.hpp"

namespace convoy::supervisor::testing {

using namespace std::chrono_literals;

// A domain in 150..229 from the process id (ctest runs each test in its own process).
// A DDS domain of this test process's own, the same on every call: claimed host-wide
// (convoy::dds::DomainClaim), so tests running at the same time never share a domain; held
// until the process exits.
inline std::uint32_t TestDomainId() {
  static const convoy::dds::DomainClaim claim =
      convoy::dds::DomainClaim::ClaimFree(150, 229, static_cast<std::uint32_t>(getpid()));
  return claim.domain_id();
}

// Participants on the default profile, and polling with a timeout: as in the DDS tests.
using dds::testing::TestParticipantConfig;
using dds::testing::WaitUntil;

inline scenario::Scenario Convoy10() {
  return scenario::LoadScenario(std::string(CONVOY_SOURCE_DIR) +
                                "/deploy/scenarios/convoy-10.pbtxt");
}

// The status side of N agents: one participant, one status writer per robot (liveliness is
// per writer). Each reports the assignment in force as an agent does: the latest it read,
// unless older than the one it has (role, leader, epoch in its status).
class FakeAgents {
 public:
  FakeAgents(std::uint32_t domain_id, int robot_count)
      : participant_(TestParticipantConfig(domain_id, "fake_agents")), assignments_(participant_) {
    for (int id = 1; id <= robot_count; ++id) {
      agents_.push_back(std::make_unique<Agent>(id, participant_));
    }
    thread_ = std::thread([this] { Run(); });
  }
  ~FakeAgents() {
    stop_ = true;
    thread_.join();
  }
  void SetAlive(int robot_id, bool alive) { agents_.at(robot_id - 1)->alive = alive; }
  // A deaf agent receives no assignment (as a restarted agent whose reader the writes never
  // reach): it drops the one in force and reports waiting_assignment, alive, until undeafened.
  void SetDeaf(int robot_id, bool deaf) { agents_.at(robot_id - 1)->deaf = deaf; }
  // A hijacked agent: it holds an assignment of `epoch` that the supervisor did not issue (as
  // one forged by another participant on plain DDS), ignores the supervisor's and reports it.
  void Pin(int robot_id, std::uint32_t epoch) { agents_.at(robot_id - 1)->pinned_epoch = epoch; }
  // A restarted agent: its status writer is deleted, then a new one (a new writer for the
  // supervisor) starts after `down`.
  void Restart(int robot_id, std::chrono::milliseconds down) {
    {
      std::lock_guard lock(mutex_);
      agents_.at(robot_id - 1).reset();
    }
    std::this_thread::sleep_for(down);
    std::lock_guard lock(mutex_);
    agents_.at(robot_id - 1) = std::make_unique<Agent>(robot_id, participant_);
  }

 private:
  struct Agent {
    Agent(int id, dds::Participant& participant)
        : robot_id(id), writer(participant, dds::ForRobots({static_cast<dds::RobotId>(id)})) {}
    int robot_id;
    dds::Writer<msg::AgentStatus> writer;
    std::atomic<bool> alive = true;
    std::atomic<bool> deaf = false;
    std::atomic<std::uint32_t> pinned_epoch = 0;  // 0: not pinned
    std::optional<msg::Assignment> in_force;
  };
  void Run() {
    for (std::uint64_t tick = 0; !stop_; ++tick) {
      std::unique_lock lock(mutex_);
      for (auto& agent : agents_) {
        if (!agent || !agent->alive) continue;
        agent->writer.AssertLiveliness();
        const std::optional<msg::Assignment> latest =
            agent->deaf ? std::nullopt
                        : assignments_.Latest(static_cast<dds::RobotId>(agent->robot_id));
        if (agent->deaf) agent->in_force.reset();
        if (latest && (!agent->in_force || latest->epoch() >= agent->in_force->epoch())) {
          agent->in_force = latest;
        }
        if (agent->pinned_epoch != 0 && agent->in_force) {
          agent->in_force->epoch(agent->pinned_epoch);
        }
        if (tick % 3 == 0) {
          msg::AgentStatus status;
          if (agent->in_force) {
            status.role(agent->in_force->role());
            status.leader_id(agent->in_force->leader_id());
            status.assignment_epoch(agent->in_force->epoch());
          } else {
            status.role(msg::ROLE_OUT);
            status.mode(msg::MODE_WAITING_ASSIGNMENT);
          }
          status.robot_id(static_cast<std::uint32_t>(agent->robot_id));
          status.tick(tick);
          status.stamp_ns(static_cast<std::int64_t>(tick) * 100'000'000);
          if (agent->in_force) status.mode(msg::MODE_RUNNING);
          status.e({0.003, -0.004, 0.0});
          agent->writer.Write(status);
        }
      }
      lock.unlock();
      std::this_thread::sleep_for(100ms);
    }
  }

  dds::Participant participant_;
  dds::Reader<msg::Assignment> assignments_;
  std::mutex mutex_;
  std::vector<std::unique_ptr<Agent>> agents_;  // guarded by mutex_ (Restart) but SetAlive
  std::atomic<bool> stop_ = false;
  std::thread thread_;
};

// Sees what the supervisor publishes.
class Observer {
 public:
  explicit Observer(std::uint32_t domain_id)
      : participant_(TestParticipantConfig(domain_id, "observer")),
        assignments_(participant_, AssignmentOptions()),
        events_(participant_, EventOptions()) {}

  // Every assignment sample taken, in order, with its arrival on the steady clock.
  struct Seen {
    int robot_id;
    std::uint32_t epoch;
    msg::RobotRole role;
    std::uint32_t leader_id;
    std::chrono::steady_clock::time_point at;
  };
  std::vector<Seen> History() const {
    std::lock_guard lock(mutex_);
    return history_;
  }
  // Per robot, epochs never go back and one epoch never carries two different assignments.
  // Returns the first violation, or empty.
  std::string EpochProblem() const {
    std::map<int, Seen> last;
    for (const Seen& seen : History()) {
      auto it = last.find(seen.robot_id);
      if (it != last.end()) {
        const Seen& before = it->second;
        std::ostringstream problem;
        problem << "robot " << seen.robot_id << ": epoch " << before.epoch << " then "
                << seen.epoch;
        if (seen.epoch < before.epoch) return problem.str() + " (went back)";
        if (seen.epoch == before.epoch &&
            (seen.role != before.role || seen.leader_id != before.leader_id)) {
          return problem.str() + " with another assignment";
        }
      }
      last[seen.robot_id] = seen;
    }
    return {};
  }
  // Whether every robot 1..n has an assignment of at least `epoch`.
  bool AllAtLeast(int n, std::uint32_t epoch) const {
    for (int id = 1; id <= n; ++id) {
      if (Epoch(id) < epoch) return false;
    }
    return true;
  }

  std::optional<msg::Assignment> Assignment(int robot_id) const {
    return assignments_.Latest(static_cast<dds::RobotId>(robot_id));
  }
  bool Follows(int robot_id, int leader_id) const {
    const std::optional<msg::Assignment> a = Assignment(robot_id);
    return a && a->role() == msg::ROLE_FOLLOWER &&
           a->leader_id() == static_cast<std::uint32_t>(leader_id);
  }
  std::uint32_t Epoch(int robot_id) const {
    const std::optional<msg::Assignment> a = Assignment(robot_id);
    return a ? a->epoch() : 0;
  }
  std::vector<msg::RunEvent> Events() const {
    std::lock_guard lock(mutex_);
    return events_seen_;
  }
  // The assignment writers matched (one per supervisor participant).
  int AssignmentWritersMatched() const { return assignments_.MatchedCount(); }
  bool HasEvent(const std::string& kind, int robot_id, const std::string& detail = {}) const {
    for (const msg::RunEvent& event : Events()) {
      if (event.kind().to_string() == kind &&
          event.robot_id() == static_cast<std::uint32_t>(robot_id) &&
          (detail.empty() || event.detail().to_string() == detail)) {
        return true;
      }
    }
    return false;
  }

 private:
  dds::Reader<msg::Assignment>::Options AssignmentOptions() {
    dds::Reader<msg::Assignment>::Options options;
    options.on_sample = [this](const msg::Assignment& a, const dds::SampleMeta&) {
      std::lock_guard lock(mutex_);
      history_.push_back(Seen{static_cast<int>(a.robot_id()), a.epoch(), a.role(), a.leader_id(),
                              std::chrono::steady_clock::now()});
    };
    return options;
  }
  dds::Reader<msg::RunEvent>::Options EventOptions() {
    dds::Reader<msg::RunEvent>::Options options;
    options.on_sample = [this](const msg::RunEvent& event, const dds::SampleMeta&) {
      std::lock_guard lock(mutex_);
      events_seen_.push_back(event);
    };
    return options;
  }

  dds::Participant participant_;
  mutable std::mutex mutex_;
  std::vector<Seen> history_;
  std::vector<msg::RunEvent> events_seen_;
  dds::Reader<msg::Assignment> assignments_;  // after the members their callbacks use
  dds::Reader<msg::RunEvent> events_;
};

// SupervisorApp on a thread, stopped and joined on destruction.
class SupervisorThread {
 public:
  SupervisorThread(const scenario::Scenario& scenario, std::uint32_t domain_id,
                   double startup_grace_s = 30.0)
      : SupervisorThread(scenario, Options(domain_id, startup_grace_s)) {}
  SupervisorThread(const scenario::Scenario& scenario, const SupervisorOptions& options)
      : app_(scenario, options, log_), thread_([this] { exit_code_ = app_.Run(); }) {}
  ~SupervisorThread() { Join(); }
  void Join() {
    if (!thread_.joinable()) return;
    app_.Stop();
    thread_.join();
  }
  // After Join().
  std::string log() const { return log_.str(); }
  int exit_code() const { return exit_code_; }
  SupervisorApp& app() { return app_; }

 private:
 public:
  static SupervisorOptions Options(std::uint32_t domain_id, double startup_grace_s) {
    SupervisorOptions options;
    options.domain_id = domain_id;
    options.startup_grace_s = startup_grace_s;
    return options;
  }

 private:
  std::ostringstream log_;
  SupervisorApp app_;
  int exit_code_ = -1;
  std::thread thread_;
};

}  // namespace convoy::supervisor::testing
