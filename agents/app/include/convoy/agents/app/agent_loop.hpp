#pragma once
// The per-tick decision logic of the agent process, without DDS and without a clock: samples
// and the wall time (any monotonic nanosecond count) go in, what to publish comes out. The
// DDS edge (agent_app.hpp) only converts messages and calls this; the unit tests drive it
// directly.
//
// Lockstep protocol (docs/architecture.md, "One tick of lockstep"):
//   - own pose of a NEW tick k: a follower waits up to leader_wait_ns for its leader's pose of
//     tick k, then steps the AgentCore once and answers tick k;
//   - own pose of the tick already answered (the plant re-sent it): the cached answer again,
//     the observer is NOT stepped again;
//   - own pose of an older tick: ignored (counted as stale).
// Bad samples (NaN, inf, |x|,|y| > max_abs_position_m, valid = false, out-of-order ticks) are
// rejected and counted by cause; they never reach the controller.
// Watchdog: with an assignment in force (leader or follower), an own pose or (follower) a leader
// pose older than stale_ns of wall time puts the agent in safe stop. It brakes with a
// hold-position controller: the leader law tracking a constant Line at the own pose of the first
// safe-stop step (the robot's pose when braking began), which decelerates it under the torque
// saturation. Without an own pose nothing better than zero torque is possible: on entering safe
// stop because the own pose is stale, one zero-torque answer (for the last answered tick) is
// published, so a zero-order-hold consumer (real-time plant, wheel driver) stops driving. Safe
// stop ends when own (and leader) poses are fresh again; the controller then restarts from a
// reset state.
// ROLE_OUT: zero torque, no controller step. No throw and no allocation per tick (assignments
// copy their trajectory, rarely).
#include <cstdint>
#include <optional>
#include <vector>

#include "convoy/agents/agent_core.hpp"
#include "convoy/domain/torque_answer.hpp"
#include "convoy/control/types.hpp"

namespace convoy::agents {

struct AgentLoopConfig {
  int robot_id = 0;
  double step_s = 0.01;                 // the dt every controller was discretised for
  std::int64_t stale_ns = 500'000'000;  // watchdog: a pose older than this is stale
  std::int64_t leader_wait_ns = 50'000'000;
  double max_abs_position_m = 1e4;  // |x|, |y| beyond this: out of range
  double max_abs_angle_rad = 1e4;   // |theta| beyond this: out of range

  // Throws std::invalid_argument ("expected X, got Y").
  void Validate() const;
};

// A measured pose as it came off the wire.
struct PoseSample {
  int robot_id = 0;
  std::uint64_t tick = 0;
  std::int64_t stamp_ns = 0;  // sim time of the measurement
  control::Vec3 q = control::Vec3::Zero();
  bool valid = true;
};

enum class PoseVerdict {
  kAccepted,
  kIgnored,     // not a robot this agent listens to
  kNan,         // rejected: a NaN coordinate
  kInf,         // rejected: an infinite coordinate
  kOutOfRange,  // rejected: beyond the limits, or valid = false
  kStale,       // rejected: an older tick than one already seen for that robot
};
const char* ToString(PoseVerdict verdict);

struct RejectCounts {
  std::uint64_t nan = 0;
  std::uint64_t inf = 0;
  std::uint64_t out_of_range = 0;
  std::uint64_t stale = 0;
};

// What Poll() asks the edge to do.
struct LoopOutput {
  bool publish = false;    // publish `torques`
  bool stepped = false;    // a controller step (normal or brake) produced them
  bool duplicate = false;  // a re-sent tick answered from the cache
  domain::TorqueAnswer torques;
  std::int64_t pose_wall_ns = 0;  // when the own pose being answered arrived (loop time)
};

// Health and telemetry for the status message.
struct LoopStatus {
  domain::AgentMode mode = domain::AgentMode::kWaitingAssignment;
  bool own_pose_stale = false;                     // safe stop cause (either or both)
  bool leader_pose_stale = false;                  // safe stop cause
  std::optional<control::StepStatus> step_status;  // of the last step; empty: none ran
  domain::Role role = domain::Role::kOut;
  int leader_id = 0;
  std::uint32_t epoch = 0;
  std::uint64_t tick = 0;     // own pose tick of the last answer
  std::int64_t stamp_ns = 0;  // its sim time
  control::Vec3 e = control::Vec3::Zero();
  control::Vec3 e_hat2 = control::Vec3::Zero();
  control::Vec3 z_hat = control::Vec3::Zero();
  control::Vec3 tau_nm = control::Vec3::Zero();
  bool saturated = false;
  RejectCounts rejected;
  std::uint64_t steps = 0;                    // controller steps run (normal + brake)
  std::uint64_t duplicates_answered = 0;      // re-sent ticks answered from the cache
  std::uint64_t assignments_rejected = 0;     // invalid assignments (RejectAssignment)
  std::uint64_t assignments_older_epoch = 0;  // ignored: epoch older than the one in force
  std::uint64_t safe_stop_entries = 0;
};

class AgentLoop {
 public:
  // params.robot_id must equal config.robot_id; config must be valid (Validate()).
  AgentLoop(AgentParams params, AgentLoopConfig config);

  enum class AssignResult {
    kAccepted,    // in force now (same-loop update or a new role/leader)
    kOlderEpoch,  // ignored: epoch older than the one in force
  };
  // An assignment (already validated, e.g. by convoy::dds FromMsg) whose t = 0 is the sim time
  // time_origin_ns. Equal epochs are accepted (a re-delivery or a same-epoch update).
  AssignResult Assign(const domain::Assignment& assignment, std::int64_t time_origin_ns,
                      std::int64_t now_ns);
  // Counts an assignment that failed validation (the one in force stays).
  void RejectAssignment() { ++status_.assignments_rejected; }

  // Hands one pose sample over. Accepted own poses of a new tick become pending (Poll answers
  // them); accepted leader poses are kept for the pending tick.
  PoseVerdict OnPose(const PoseSample& sample, std::int64_t now_ns);

  // Decides what to publish now: the answer to the pending tick (once its leader pose is here,
  // or the wait is over), a cached answer to a re-sent tick, or the zero-torque answer of a
  // watchdog entry into safe stop. Call after every OnPose and whenever NextWakeNs() passes.
  LoopOutput Poll(std::int64_t now_ns);

  // The next wall time after now_ns at which Poll() has something to decide without a new
  // sample (leader wait over, a pose becoming stale); empty if none.
  std::optional<std::int64_t> NextWakeNs(std::int64_t now_ns) const;

  bool has_assignment() const { return has_assignment_; }
  const domain::Assignment& assignment() const { return core_.assignment(); }
  // The robots whose poses this agent needs: itself, and its leader when following.
  std::vector<int> PoseRobotIds() const;
  const LoopStatus& status() const { return status_; }
  const AgentLoopConfig& config() const { return config_; }

 private:
  struct Latest {
    bool has = false;
    std::uint64_t tick = 0;
    std::int64_t stamp_ns = 0;
    control::Vec3 q = control::Vec3::Zero();
    std::int64_t wall_ns = 0;  // when it arrived
  };

  PoseVerdict Check(const PoseSample& sample) const;
  bool OwnFresh(std::int64_t now_ns) const;
  bool LeaderFresh(std::int64_t now_ns) const;
  bool Watched() const;  // an assignment that needs poses (leader or follower)
  void EnterSafeStop(bool own_stale, bool leader_stale);
  void LeaveSafeStop();
  LoopOutput AnswerPending(std::int64_t now_ns);
  void Record(const AgentStep& step, const LoopOutput& output);

  AgentLoopConfig config_;
  AgentCore core_;
  AgentCore brake_;  // safe stop: the leader law holding brake_pose_
  bool brake_assigned_ = false;
  bool has_assignment_ = false;
  std::int64_t time_origin_ns_ = 0;

  Latest own_;
  Latest leader_;
  std::int64_t own_ref_wall_ns_ = 0;     // own staleness counts from the latest of this and own_
  std::int64_t leader_ref_wall_ns_ = 0;  // likewise, reset when the leader changes
  bool leader_gone_ = false;  // a leader wait ended with a stale leader: stop waiting for it

  bool pending_ = false;  // own_ holds a new tick not answered yet
  std::int64_t pending_since_ns_ = 0;
  bool answered_any_ = false;
  std::uint64_t answered_tick_ = 0;
  bool republish_ = false;  // the answered tick was re-sent
  std::int64_t republish_wall_ns_ = 0;
  bool zero_answer_due_ = false;  // safe stop entered on a stale own pose
  domain::TorqueAnswer cached_;

  LoopStatus status_;
};

}  // namespace convoy::agents
