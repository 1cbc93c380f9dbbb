#pragma once
// Which robots must be sent their assignment again, without DDS and without a clock: the
// supervisor's answer to an assignment that was written but never delivered.
//
// Why: the assignment topic is reliable and transient-local, so a robot should always end up
// with the sample last written for it. In practice a restarted agent has been seen to receive
// neither the sample in the writer's history nor the next one written for it, and to wait for
// an assignment for the rest of the run (the lockstep plant waiting on it). What the agent
// reports in its status (mode waiting_assignment, or the epoch in force) shows this, so the
// supervisor compares it with what it wrote: a robot whose every status for `grace_s` says it
// is waiting, or holds an older epoch than the one last written for it, gets that same sample
// written again (same epoch, same content; an agent accepts an equal epoch), at most once per
// `interval_s`. A new write is new data with a new sequence number for Fast DDS, which a matched
// reader receives even when the first delivery got stuck.
//
// The epoch compared is the one last written for that robot, not the plan's: a re-chain
// publishes only the robots whose assignment changed, so the others rightly stay at older
// epochs. Times are seconds on the caller's monotonic clock.
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "convoy/domain/enums.hpp"

namespace convoy::supervisor {

struct ResendConfig {
  double grace_s = 0.5;     // a robot behind its assignment this long gets it again
  double interval_s = 0.5;  // at most one re-send per robot per this long
  // Throws std::invalid_argument ("resend: <field>: expected ..., got ...").
  void Validate() const;
};

// One re-send due: the robot, the epoch of the assignment last written for it (the sample to
// write again), and what its statuses said.
struct Resend {
  int robot_id = 0;
  std::uint32_t epoch = 0;
  domain::AgentMode reported_mode = domain::AgentMode::kWaitingAssignment;
  std::uint32_t reported_epoch = 0;
  double behind_for_s = 0.0;  // since its first status behind the write
  int count = 0;              // re-sends of this robot's lag so far, this one included
  // The run event's detail, e.g. "epoch=3 again: status waiting_assignment (epoch 0) for
  // 0.61 s, re-send 1".
  std::string Describe() const;
};

class AssignmentResender {
 public:
  explicit AssignmentResender(const ResendConfig& config = {});  // config validated here

  // The supervisor wrote `robot_id`'s assignment at `epoch`. Its statuses are judged against
  // this epoch from now on, and from scratch: a status that crossed the write is no lag.
  void OnPublished(int robot_id, std::uint32_t epoch);
  // A status of `robot_id`: its mode and the epoch of the assignment in force (0: none).
  void OnStatus(int robot_id, domain::AgentMode mode, std::uint32_t epoch, double now_s);
  // The robot's status liveliness was lost or its status deadline missed: a dead agent's last
  // status is no lag; its next status (a restarted agent's) starts the judgement over.
  void OnSilent(int robot_id);
  // Forgets every write: the supervisor stepped down, its writes are not the ones in force.
  void Clear();

  // The robots behind their last write for at least the grace, each at most once per
  // interval; marks them re-sent at `now_s`. Ordered by robot id.
  std::vector<Resend> Due(double now_s);

  // The epoch last written for `robot_id`; empty before the first write (or after Clear).
  std::optional<std::uint32_t> published_epoch(int robot_id) const;

 private:
  struct Robot {
    std::optional<std::uint32_t> published_epoch;
    std::optional<double> behind_since_s;  // first status behind the write, since the write
    domain::AgentMode reported_mode = domain::AgentMode::kWaitingAssignment;
    std::uint32_t reported_epoch = 0;
    std::optional<double> last_resend_s;
    int resends = 0;  // re-sends since the robot was last seen in line with its write
  };

  ResendConfig config_;
  std::map<int, Robot> robots_;
};

}  // namespace convoy::supervisor
