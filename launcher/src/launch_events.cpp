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

void LaunchRun::OnExit(Child& child, int wait_status) {
  const std::string how = DescribeExit(wait_status);
  const std::string log = child.planned->log_file.string();
  switch (child.planned->kind) {
    case ProcessKind::kPlant:
      if (ExitedCleanly(wait_status)) {
        plant_finished_ = true;
      } else {
        Report("the plant died (" + how + "): the run ends; see " + log);
        run_failed_ = true;
      }
      break;
    case ProcessKind::kSupervisor:
    case ProcessKind::kDiscoveryServer:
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
      Publish(domain::EventKind::kProcessDied, child.planned->robot_id, child.planned->name + " " + how);
      unexpected_losses_.insert(child.planned->robot_id);
      break;
  }
}

void LaunchRun::InjectFaults(double sim_time_s) {
  for (const FaultAction& action : faults_.Due(sim_time_s)) {
    if (Child* agent = AgentChild(action.robot_id)) Inject(action, *agent);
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
  }
}

void LaunchRun::ShowProgress(const msg::PlantStatus& status, bool force) {
  if (options_.quiet) return;
  const auto now = std::chrono::steady_clock::now();
  const auto period = tty_ ? std::chrono::milliseconds(200) : std::chrono::milliseconds(5000);
  if (!force && now - last_progress_ < period) return;
  last_progress_ = now;
  std::fprintf(stderr, "%slaunch t = %6.1f / %.1f s  (%.1fx real time, %llu deadline misses)%s",
               tty_ ? "\r" : "", static_cast<double>(status.stamp_ns()) * 1e-9, status.duration_s(),
               status.real_time_factor(), static_cast<unsigned long long>(status.deadline_misses()),
               tty_ ? "" : "\n");
}

}  // namespace convoy::launcher
