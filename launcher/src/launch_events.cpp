// What a launch does when a child ends or a scripted fault is due, and how it tells the user
// (stderr) and the run (RunEvents on convoy/event, which the plant puts into summary.json).
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "convoy/convert/wire.hpp"
#include "launch_run.hpp"

namespace convoy::launcher {

namespace fs = std::filesystem;

LaunchRun::Child* LaunchRun::AgentChild(int robot_id) {
  for (Child& c : children_) {
    if (c.planned->kind == ProcessKind::kAgent && c.planned->robot_id == robot_id) return &c;
  }
  return nullptr;
}

void LaunchRun::Publish(domain::EventKind kind, int robot_id, const std::string& detail) {
  const domain::RunEvent event{static_cast<double>(last_stamp_ns_) * 1e-9, kind, robot_id, detail};
  if (events_ && !events_->Write(convert::ToMsg(event))) {
    Report(std::string("could not publish event ") + domain::ToString(kind));
  }
}

void LaunchRun::Report(const std::string& line) {
  if (tty_) std::fprintf(stderr, "\r%78s\r", "");
  std::fprintf(stderr, "convoy launch: %s\n", line.c_str());
}

void LaunchRun::ReapChildren() {
  for (const ProcessGroup::Exit& exit : group_.Reap()) OnExit(children_[exit.id], exit.wait_status);
}

void LaunchRun::RestartDueChildren() {
  for (Child& child : children_) {
    if (!child.restart_at || std::chrono::steady_clock::now() < *child.restart_at) continue;
    child.restart_at.reset();
    std::string error;
    if (group_.Start(child.id, &error)) {
      Report("restarted " + child.planned->name);
    } else {
      Report("could not restart " + child.planned->name + ": " + error);
      if (child.planned->kind == ProcessKind::kDiscoveryServer) {
        run_failed_ = true;
      } else {
        unexpected_losses_.insert(child.planned->robot_id);
      }
    }
  }
}

void LaunchRun::OnExit(Child& child, int wait_status) {
  const std::string how = DescribeExit(wait_status);
  // "see LOG", and what the child said last if it failed: the cause, not only an exit status.
  const std::string log = child.planned->log_file.string() +
                          (ExitedCleanly(wait_status) ? "" : LogTail(child.planned->log_file));
  switch (child.planned->kind) {
    case ProcessKind::kPlant:
      if (ExitedCleanly(wait_status)) {
        plant_finished_ = true;
      } else {
        Report("the plant died (" + how + "): the run ends; see " + log);
        run_failed_ = true;
      }
      break;
    case ProcessKind::kDiscoveryServer:
      if (child.killed_by_fault || plant_finished_) break;
      if (child.restarts < kMaxDiscoveryServerRestarts) {
        ++child.restarts;
        child.restart_at = std::chrono::steady_clock::now() + kDriverRestartDelay;
        Report("the discovery server died (" + how + "): restarting it in " +
               std::to_string(kDriverRestartDelay.count()) + " ms (restart " +
               std::to_string(child.restarts) + " of " +
               std::to_string(kMaxDiscoveryServerRestarts) + "); see " + log);
        Publish(domain::EventKind::kProcessDied, 0, "discovery server " + how + ": restarted");
        break;
      }
      Report("the discovery server died (" + how + ") after " +
             std::to_string(kMaxDiscoveryServerRestarts) + " restarts: the run ends; see " + log);
      run_failed_ = true;
      break;
    case ProcessKind::kSupervisor:
      if (child.killed_by_fault) break;  // scripted: reported when injected
      if (!plant_finished_) {
        Report("the " + child.planned->name + " died (" + how + "): the run ends; see " + log);
        run_failed_ = true;
      }
      break;
    case ProcessKind::kRecorder:
      // A lost recorder costs the record, not the run: reported, and the run goes on (the
      // launch's exit code does not change; run.record ends at its last whole entry). Exit 0:
      // it saw the plant finish and wrote its footer.
      if (!ExitedCleanly(wait_status)) {
        Report("the recorder died (" + how + "): the run goes on without a complete " +
               (fs::path(options_.out_dir) / "run.record").string() + "; see " + log);
        Publish(domain::EventKind::kRecorderDied, 0, "recorder " + how);
        recorder_lost_ = true;
      }
      break;
    case ProcessKind::kAgent:
      if (child.killed_by_fault) break;  // scripted: reported when injected
      Report(child.planned->name + " died (" + how + "): robot " +
             std::to_string(child.planned->robot_id) + " is lost from the convoy; see " + log);
      Publish(domain::EventKind::kProcessDied, child.planned->robot_id,
              child.planned->name + " " + how);
      unexpected_losses_.insert(child.planned->robot_id);
      break;
    case ProcessKind::kDriver:
      // Its board times out and stops the motors; its agent safe-stops (board unavailable).
      // Restarted as its service manager would on the robot (Restart=on-failure), a few times.
      if (plant_finished_) break;
      if (child.restarts < kMaxDriverRestarts) {
        ++child.restarts;
        child.restart_at = std::chrono::steady_clock::now() + kDriverRestartDelay;
        Report(child.planned->name + " died (" + how + "): robot " +
               std::to_string(child.planned->robot_id) +
               "'s motors stop (its board times out); restarting it in " +
               std::to_string(kDriverRestartDelay.count()) + " ms (restart " +
               std::to_string(child.restarts) + " of " + std::to_string(kMaxDriverRestarts) +
               "); see " + log);
        Publish(domain::EventKind::kProcessDied, child.planned->robot_id,
                child.planned->name + " " + how + ": restarted");
        break;
      }
      Report(child.planned->name + " died (" + how + ") after " +
             std::to_string(kMaxDriverRestarts) + " restarts: robot " +
             std::to_string(child.planned->robot_id) + "'s motors stay stopped; see " + log);
      Publish(domain::EventKind::kProcessDied, child.planned->robot_id,
              child.planned->name + " " + how);
      unexpected_losses_.insert(child.planned->robot_id);
      break;
  }
}

void LaunchRun::InjectFaults(double sim_time_s) {
  const double wall_s =
      tick0_wall_
          ? std::chrono::duration<double>(std::chrono::steady_clock::now() - *tick0_wall_).count()
          : -1.0;
  bool sim_time_action = false;
  for (const FaultAction& action : faults_.Due(sim_time_s, wall_s)) {
    sim_time_action = sim_time_action || !action.on_wall_clock;
    if (action.IsAgentAction()) {
      if (Child* agent = AgentChild(action.robot_id)) Inject(action, *agent);
    } else if (action.on_wall_clock) {
      InjectNetworkFault(action);
    } else {
      InjectSupervisorFault(action);
    }
  }
  // A lockstep plant holds at this tick until it hears so (convoy-plant --hold-at-s).
  if (sim_time_action) {
    Publish(domain::EventKind::kFaultsApplied, 0, "the scripted faults due by now are applied");
  }
}

void LaunchRun::InjectSupervisorFault(const FaultAction& action) {
  Child* supervisor = nullptr;
  for (Child& child : children_) {
    // The primary: the first supervisor of the plan (a standby comes after it).
    if (child.planned->kind == ProcessKind::kSupervisor) {
      supervisor = &child;
      break;
    }
  }
  if (supervisor == nullptr) return;  // --host NAME of a robot host: it runs elsewhere
  const ProcessGroup::Id id = supervisor->id;
  std::ostringstream at;
  at << "at t = " << action.fault_at_s << " s";
  switch (action.kind) {
    case FaultAction::Kind::kKillSupervisor:
      if (!group_.running(id)) return;
      supervisor->killed_by_fault = true;
      group_.Kill(id);
      Report("fault: killed the supervisor " + at.str());
      Publish(domain::EventKind::kFaultKill, 0, "scripted kill of the supervisor " + at.str());
      return;
    case FaultAction::Kind::kStopSupervisor:
      if (!group_.running(id) || group_.paused(id)) return;
      group_.Pause(id);
      stops_done_.insert(action.fault_index);
      Report("fault: stopped the supervisor " + at.str() + " for " +
             std::to_string(action.duration_s) + " s");
      Publish(domain::EventKind::kFaultStop, 0, "scripted stop of the supervisor " + at.str());
      return;
    case FaultAction::Kind::kContinueSupervisor:
      if (stops_done_.erase(action.fault_index) == 0) return;
      group_.Resume(id);
      Report("fault: continued the supervisor");
      Publish(domain::EventKind::kFaultContinue, 0, "scripted continue of the supervisor");
      return;
    default:
      return;
  }
}

void LaunchRun::SetHostState(const std::vector<std::string>& hosts, const std::string& state) {
  if (hosts.empty()) {
    for (auto& [name, current] : host_state_) current = state;
    return;
  }
  for (const std::string& name : hosts) host_state_[name] = state;
}

std::string LaunchRun::HostStates() const {
  std::string text;
  for (const auto& [name, state] : host_state_) {
    if (state == "up") continue;
    text += (text.empty() ? "" : ", ") + name + " " + state;
  }
  return text;
}

void LaunchRun::InjectNetworkFault(const FaultAction& action) {
  std::ostringstream at;
  at << "at " << action.fault_at_s << " s after tick 0";
  std::string names;
  for (const std::string& host : action.hosts) names += (names.empty() ? "" : ", ") + host;
  if (names.empty()) names = "every host";
  std::string error;
  bool ok = true;
  switch (action.kind) {
    case FaultAction::Kind::kPartition:
      ok = network_ && network_->Partition(action.hosts, &error);
      SetHostState(action.hosts, "cut off");
      Report("fault: cut off " + names + " " + at.str() + " for " +
             std::to_string(action.duration_s) + " s");
      Publish(domain::EventKind::kFaultPartition, 0, "partition of " + names + " " + at.str());
      break;
    case FaultAction::Kind::kHeal:
      ok = network_ && network_->Heal(action.hosts, &error);
      SetHostState(action.hosts, "up");
      Report("fault: healed the partition of " + names);
      Publish(domain::EventKind::kFaultHeal, 0, "partition of " + names + " healed");
      break;
    case FaultAction::Kind::kLoss: {
      ok = network_ && network_->StartLoss(action.hosts, action.loss_percent, &error);
      std::ostringstream percent;
      percent << action.loss_percent << " %";
      SetHostState(action.hosts, "lossy " + percent.str());
      Report("fault: " + percent.str() + " packet loss at " + names + " " + at.str());
      Publish(domain::EventKind::kFaultLoss, 0,
              percent.str() + " loss at " + names + " " + at.str());
      break;
    }
    case FaultAction::Kind::kLossEnd:
      ok = network_ && network_->EndLoss(action.hosts, &error);
      SetHostState(action.hosts, "up");
      Report("fault: packet loss at " + names + " ended");
      Publish(domain::EventKind::kFaultHeal, 0, "loss at " + names + " ended");
      break;
    case FaultAction::Kind::kHostDown:
      for (Child& child : children_) {
        if (child.planned->host != action.hosts.at(0) || !group_.running(child.id)) continue;
        child.killed_by_fault = true;
        group_.Kill(child.id);
        Publish(domain::EventKind::kFaultHostDown, child.planned->robot_id,
                "host " + names + " down: " + child.planned->name + " killed");
      }
      SetHostState(action.hosts, "down");
      Report("fault: host " + names + " down " + at.str() + " (every process killed)");
      break;
    case FaultAction::Kind::kHostUp:
      for (Child& child : children_) {
        if (child.planned->host != action.hosts.at(0) || group_.running(child.id)) continue;
        child.killed_by_fault = false;
        if (!group_.Start(child.id, &error)) {
          Report("could not restart " + child.planned->name + " on host " + names + ": " + error);
          run_failed_ = true;
          continue;
        }
        Publish(domain::EventKind::kFaultHostUp, child.planned->robot_id,
                "host " + names + " up: " + child.planned->name + " started");
        unexpected_losses_.erase(child.planned->robot_id);
      }
      SetHostState(action.hosts, "up");
      Report("fault: host " + names + " up again (its processes started)");
      break;
    default:
      break;
  }
  if (!ok) {
    Report("could not inject the network fault on " + names + ": " +
           (network_ ? error : std::string("no netns network")));
    run_failed_ = true;
  }
}

void LaunchRun::Inject(const FaultAction& action, Child& agent) {
  const ProcessGroup::Id id = agent.id;
  const std::string& name = agent.planned->name;
  std::ostringstream at;
  at << "at t = " << action.fault_at_s << " s";
  switch (action.kind) {
    case FaultAction::Kind::kKill:
      if (!group_.running(id)) return;
      agent.killed_by_fault = true;
      group_.Kill(id);
      Report("fault: killed " + name + " " + at.str());
      Publish(domain::EventKind::kFaultKill, action.robot_id, "scripted kill " + at.str());
      return;
    case FaultAction::Kind::kStop:
      if (!group_.running(id) || group_.paused(id)) return;
      group_.Pause(id);
      stops_done_.insert(action.fault_index);
      Report("fault: stopped " + name + " " + at.str() + " for " +
             std::to_string(action.duration_s) + " s");
      Publish(domain::EventKind::kFaultStop, action.robot_id, "scripted stop " + at.str());
      return;
    case FaultAction::Kind::kContinue:
      if (stops_done_.erase(action.fault_index) == 0) return;  // its stop was not injected
      group_.Resume(id);
      Report("fault: continued " + name);
      Publish(domain::EventKind::kFaultContinue, action.robot_id, "scripted continue");
      return;
    case FaultAction::Kind::kRestart: {
      if (group_.running(id)) return;
      agent.killed_by_fault = false;
      std::string error;
      if (group_.Start(id, &error)) {
        Report("fault: restarted " + name + " " + at.str());
        Publish(domain::EventKind::kFaultRestart, action.robot_id, "scripted restart " + at.str());
        unexpected_losses_.erase(action.robot_id);
      } else {
        Report("could not restart " + name + ": " + error);
        run_failed_ = true;
      }
      return;
    }
    default:  // not an agent's: InjectSupervisorFault, InjectNetworkFault
      return;
  }
}

void LaunchRun::ShowProgress(const msg::PlantStatus& status, bool force) {
  if (options_.quiet) return;
  const auto now = std::chrono::steady_clock::now();
  const auto period = tty_ ? std::chrono::milliseconds(200) : std::chrono::milliseconds(5000);
  if (!force && now - last_progress_ < period) return;
  last_progress_ = now;
  const std::string hosts = HostStates();
  std::fprintf(stderr, "%slaunch t = %6.1f / %.1f s  (%.1fx real time, %llu deadline misses%s%s)%s",
               tty_ ? "\r" : "", static_cast<double>(status.stamp_ns()) * 1e-9, status.duration_s(),
               status.real_time_factor(), static_cast<unsigned long long>(status.deadline_misses()),
               hosts.empty() ? "" : "; ", hosts.c_str(), tty_ ? "" : "\n");
}

}  // namespace convoy::launcher
