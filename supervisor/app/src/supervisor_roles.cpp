// SupervisorApp's loop and its roles (recovering, standby, active; see supervisor_app.hpp):
// when a primary stops listening for the formation on the bus, when a standby takes over, when
// an active supervisor steps down.
#include <algorithm>
#include <chrono>
#include <sstream>
#include <string>
#include <vector>

#include "convoy/dds/service_notify.hpp"
#include "convoy/supervisor/supervisor_app.hpp"
#include "supervisor_edge.hpp"

namespace convoy::supervisor {
namespace {

// After a takeover, the period of the assignments' repeats (see republish_at_s_).
constexpr double kTakeoverRepublishPeriodS = 0.1;
// The assignment writer's liveliness is asserted at most this often (25 times a 500 ms lease,
// more often than the loop's idle wake-up of 50 ms). Each assertion is a heartbeat to every
// matched reader, which wakes two threads of each: asserted on every loop wake-up, which every
// agent status causes (32 agents in lockstep: about 530 a second), it woke every agent's
// receive and event threads once a tick or so, for nothing.
constexpr double kAssignmentAssertPeriodS = 0.02;

const char* ModeName(SupervisorApp::Mode mode) {
  switch (mode) {
    case SupervisorApp::Mode::kRecovering:
      return "recovering";
    case SupervisorApp::Mode::kStandby:
      return "standby";
    case SupervisorApp::Mode::kActive:
      return "active";
  }
  return "?";
}

}  // namespace

int SupervisorApp::Run(const std::atomic<bool>* external_stop) {
  const FormationPlan& plan = monitor_.plan();
  mode_since_s_ = NowS();
  std::ostringstream line;
  line << "supervisor: domain " << edge_->participant->domain_id() << ", "
       << plan.robot_ids().size() << " robots, ";
  if (options_.standby) {
    mode_ = Mode::kStandby;
    line << "standby (assignment strength " << dds::kStandbyAssignmentStrength
         << "): following the active supervisor's assignments";
  } else if (options_.recovery_window_s > 0.0) {
    mode_ = Mode::kRecovering;
    line << "listening up to " << options_.recovery_window_s << " s for the formation on the bus";
  } else {
    mode_ = Mode::kActive;
    for (int robot_id : plan.robot_ids()) PublishAssignment(robot_id);
    epoch_ = plan.epoch();
    line << "assignments published (epoch " << plan.epoch() << ")";
  }
  line << ", startup grace " << options_.startup_grace_s << " s";
  LogLine(line.str());
  // Under systemd (Type=notify): ready once DDS is matched, i.e. an agent's status writer (until
  // then the unit is "activating", STATUS says why); WATCHDOG=1 from the loop itself.
  dds::ServiceNotifier service;
  service.Status("waiting for an agent");

  const auto idle = std::chrono::duration<double>(options_.idle_period_s);
  auto stopping = [&] {
    return stop_.load() || (external_stop != nullptr && external_stop->load());
  };
  std::deque<Input> batch;
  while (!stopping()) {
    {
      std::unique_lock lock(queue_mutex_);
      queue_cv_.wait_for(lock, idle, [&] { return !queue_.empty() || stop_.load(); });
      batch.swap(queue_);
    }
    // Before the inputs: after a stall of this loop, the losses they report are suspect.
    const HealthOutcome wake = monitor_.OnLoopWake(NowS());
    if (mode_.load() == Mode::kActive) {
      Apply(wake);
    } else {
      for (const SupervisorEvent& event : wake.events) {
        LogLine(std::string("supervisor (") + ModeName(mode_.load()) + "): " + event.detail);
      }
    }
    FollowRunEnd(NowS());  // before the inputs: the agents' silence after the run is no loss
    for (const Input& input : batch) Handle(input, NowS());
    batch.clear();
    Step(NowS());
    const double now_s = NowS();
    if (const std::string why = RejoinCause(now_s); !why.empty()) Rejoin(now_s, why);
    RetireWhenTakenOver(now_s);
    if (!service.ready() && edge_->status_reader->MatchedCount() > 0) {
      service.Ready();
      service.Status("matched with the agents");
    }
    service.Watchdog();
  }
  service.Stopping();
  if (dropped_inputs_ > 0 || rejections_without_event_ > 0) {
    LogLine("supervisor: " + std::to_string(dropped_inputs_.load()) +
            " samples dropped while the loop was behind (queue full), " +
            std::to_string(rejections_without_event_) + " command rejections without an event");
  }
  LogLine("supervisor: stopping");
  return 0;
}

void SupervisorApp::FollowRunEnd(double now_s) {
  const bool finished = plant_finished_.load();
  if (finished == monitor_.run_finished()) return;
  if (finished) {
    Apply(monitor_.OnRunFinished(now_s));
    LogLine(
        "supervisor: the plant finished the run: no robot is judged until a plant runs again "
        "(agents stop as the launch ends)");
  } else {
    Apply(monitor_.OnRunResumed(now_s));
    LogLine("supervisor: a plant runs again: robots are judged again");
  }
}

void SupervisorApp::Step(double now_s) {
  switch (mode_.load()) {
    case Mode::kRecovering: {
      const std::vector<int>& ids = monitor_.plan().robot_ids();
      const bool all_heard =
          std::all_of(ids.begin(), ids.end(), [&](int id) { return last_status_s_.count(id) > 0; });
      // Another assignment writer than ours (one per participant of ours) is matched: wait for
      // its samples too.
      const int own_assignment_writers = retiring_ ? 2 : 1;
      const bool assignments_in =
          followed_writer_.has_value() ||
          edge_->assignment_reader->MatchedCount() <= own_assignment_writers;
      if ((all_heard && assignments_in) || now_s - mode_since_s_ >= options_.recovery_window_s) {
        FinishRecovery(now_s);
      }
      break;
    }
    case Mode::kStandby:
      if (followed_writer_ && followed_writer_lost_) {
        TakeOver(now_s, "the active supervisor's assignment writer lost liveliness", true);
      } else if (!followed_writer_ && now_s - mode_since_s_ >= options_.startup_grace_s) {
        std::ostringstream why;
        why << "no active supervisor's assignments within " << options_.startup_grace_s << " s";
        TakeOver(now_s, why.str(), true);
      }
      break;
    case Mode::kActive:
      if (!run_start_told_ && plant_started_.load()) {
        run_start_told_ = true;
        Apply(monitor_.OnRunStarted(now_s));
      }
      Apply(monitor_.Tick(now_s));
      if (!admission_logged_ && monitor_.admitted()) {
        admission_logged_ = true;
        std::ostringstream admitted;
        admitted << *monitor_.admitted_s() - monitor_.start_s() << " s after start ("
                 << (monitor_.startup_grace_over() ? "at the end of the startup grace"
                                                   : "every robot alive")
                 << (options_.admit_after_run_start
                         ? (run_start_told_ ? ", the plant's tick 0 stepped"
                                            : ", the plant's tick 0 not stepped yet")
                         : "")
                 << "); liveliness and deadline losses absorbed before: "
                 << monitor_.startup_flaps() << " (no re-chain); epoch " << monitor_.plan().epoch();
        // The event (transient-local) also lets a launch's plant go on past tick 0.
        PublishEvent(SupervisorEvent{domain::EventKind::kConvoyAdmitted, 0, admitted.str()});
      }
      if (republish_at_s_ && now_s >= *republish_at_s_) {
        // A reader whose lease of the old owner ran out after our takeover samples arrived
        // dropped them (exclusive ownership): the same assignments again, until every reader's
        // lease of the old owner must have run out.
        republish_at_s_ = now_s + kTakeoverRepublishPeriodS;
        if (*republish_at_s_ > republish_until_s_) republish_at_s_.reset();
        for (int robot_id : monitor_.plan().robot_ids()) PublishAssignment(robot_id);
      }
      ResendLagging(now_s);
      if (now_s - last_assert_s_ >= kAssignmentAssertPeriodS) {
        edge_->assignment_writer->AssertLiveliness();  // our ownership of the assignments
        if (retiring_) retiring_->assignment_writer->AssertLiveliness();
        last_assert_s_ = now_s;
      }
      break;
  }
}

void SupervisorApp::FinishRecovery(double now_s) {
  std::uint32_t max_epoch = 0;
  for (const auto& [id, known] : known_) max_epoch = std::max(max_epoch, known.assignment.epoch);
  if (followed_writer_ && !followed_writer_lost_) {
    mode_ = Mode::kStandby;
    mode_since_s_ = now_s;
    LogLine("supervisor: another supervisor is active (its assignments, up to epoch " +
            std::to_string(max_epoch) + ", are on the bus): standing by");
    return;
  }
  if (max_epoch == 0) {
    mode_ = Mode::kActive;
    mode_since_s_ = now_s;
    for (int robot_id : monitor_.plan().robot_ids()) PublishAssignment(robot_id);
    epoch_ = monitor_.plan().epoch();
    LogLine("supervisor: no formation on the bus: the scenario's assignments published (epoch " +
            std::to_string(monitor_.plan().epoch()) + ")");
    // Robots heard within a lease while listening are alive (matched): startup admission counts
    // them at once instead of at their next status.
    const double lease_s = dds::kStatusLivelinessLeaseMs * 1e-3;
    for (const auto& [id, heard_s] : last_status_s_) {
      if (now_s - heard_s <= lease_s) Apply(monitor_.OnAlive(id, now_s));
    }
    return;
  }
  TakeOver(now_s, "recovered the formation on the bus", false);
}

void SupervisorApp::TakeOver(double now_s, const std::string& why, bool takeover_event) {
  std::vector<KnownAssignment> known;
  std::uint32_t max_epoch = 0;
  std::size_t from_assignments = 0;
  for (const auto& [id, robot] : known_) {
    known.push_back(robot);
    max_epoch = std::max(max_epoch, robot.assignment.epoch);
    if (robot.formation_known) ++from_assignments;
  }
  HealthOutcome outcome = monitor_.Recover(known, now_s);
  if (outcome.publish.empty()) outcome.publish = monitor_.plan().robot_ids();  // nothing known
  mode_ = Mode::kActive;
  mode_since_s_ = now_s;
  republish_at_s_ = now_s + kTakeoverRepublishPeriodS;
  republish_until_s_ = now_s + dds::kAssignmentLivelinessLeaseMs * 1e-3 + kTakeoverRepublishPeriodS;
  std::ostringstream detail;
  detail << why << "; " << known.size() << " robots known (" << from_assignments
         << " from assignments, the rest from their status); formation published at epoch="
         << monitor_.plan().epoch() << " (highest seen " << max_epoch << ")";
  if (takeover_event) {
    outcome.events.push_back(
        SupervisorEvent{domain::EventKind::kSupervisorTakeover, 0, detail.str()});
  } else {
    LogLine("supervisor: " + detail.str());
  }
  Apply(outcome);
  // Robots heard from within a lease are alive; the others must speak within the recovered
  // grace (HealthMonitor::Recover).
  const double lease_s = dds::kStatusLivelinessLeaseMs * 1e-3;
  for (const auto& [id, heard_s] : last_status_s_) {
    if (now_s - heard_s <= lease_s) Apply(monitor_.OnAlive(id, now_s));
  }
}

void SupervisorApp::StepDown(double now_s, const std::string& why) {
  mode_ = Mode::kStandby;
  mode_since_s_ = now_s;
  republish_at_s_.reset();
  followed_writer_lost_ = false;
  resender_.Clear();  // the other supervisor's writes are the ones in force now
  last_written_.clear();
  LogLine("supervisor: stepping down to standby: " + why);
}

}  // namespace convoy::supervisor
