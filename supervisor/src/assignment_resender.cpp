#include "convoy/supervisor/assignment_resender.hpp"

#include <cmath>
#include <iomanip>
#include <sstream>
#include <stdexcept>

namespace convoy::supervisor {

void ResendConfig::Validate() const {
  auto check = [](const char* field, double value) {
    if (std::isfinite(value) && value > 0.0) return;
    std::ostringstream message;
    message << "resend: " << field << ": expected a finite number > 0, got " << value;
    throw std::invalid_argument(message.str());
  };
  check("grace_s", grace_s);
  check("interval_s", interval_s);
}

std::string Resend::Describe() const {
  std::ostringstream detail;
  detail << "epoch=" << epoch << " again: status " << domain::ToString(reported_mode) << " (epoch "
         << reported_epoch << ") for " << std::fixed << std::setprecision(2) << behind_for_s
         << " s, re-send " << count;
  return detail.str();
}

AssignmentResender::AssignmentResender(const ResendConfig& config) : config_(config) {
  config_.Validate();
}

void AssignmentResender::OnPublished(int robot_id, std::uint32_t epoch) {
  Robot& robot = robots_[robot_id];
  robot.published_epoch = epoch;
  // Statuses sent before this write arrived cannot show it yet: the lag starts with the next
  // status that is behind.
  robot.behind_since_s.reset();
}

void AssignmentResender::OnStatus(int robot_id, domain::AgentMode mode, std::uint32_t epoch,
                                  double now_s) {
  Robot& robot = robots_[robot_id];
  robot.reported_mode = mode;
  robot.reported_epoch = epoch;
  // A newer epoch than ours is another supervisor's write: not ours to repeat.
  const bool behind = robot.published_epoch && (mode == domain::AgentMode::kWaitingAssignment ||
                                                epoch < *robot.published_epoch);
  if (!behind) {
    robot.behind_since_s.reset();
    robot.resends = 0;
    return;
  }
  if (!robot.behind_since_s) robot.behind_since_s = now_s;
}

void AssignmentResender::OnSilent(int robot_id) {
  const auto it = robots_.find(robot_id);
  if (it == robots_.end()) return;
  it->second.behind_since_s.reset();
  it->second.resends = 0;
}

void AssignmentResender::Clear() { robots_.clear(); }

std::vector<Resend> AssignmentResender::Due(double now_s) {
  std::vector<Resend> due;
  for (auto& [id, robot] : robots_) {
    if (!robot.published_epoch || !robot.behind_since_s) continue;
    const double behind_for_s = now_s - *robot.behind_since_s;
    if (behind_for_s < config_.grace_s) continue;
    if (robot.last_resend_s && now_s - *robot.last_resend_s < config_.interval_s) continue;
    robot.last_resend_s = now_s;
    ++robot.resends;
    due.push_back(Resend{id, *robot.published_epoch, robot.reported_mode, robot.reported_epoch,
                         behind_for_s, robot.resends});
  }
  return due;
}

std::optional<std::uint32_t> AssignmentResender::published_epoch(int robot_id) const {
  const auto it = robots_.find(robot_id);
  if (it == robots_.end()) return std::nullopt;
  return it->second.published_epoch;
}

}  // namespace convoy::supervisor
