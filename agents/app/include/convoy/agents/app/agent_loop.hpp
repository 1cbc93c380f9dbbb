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
// Drive fault (SetDriveFault): a robot whose motor board is gone is in safe stop like one with a
// stale pose, until the board is back.
// ROLE_OUT: zero torque, no controller step. No throw and no allocation per tick (assignments
// copy their trajectory, rarely).
//
// Under loss (docs/architecture.md, "The agent under loss"). A sample carries its tick; time is
// counted in ticks, never taken from arrival:
//   - Gap: a new own tick k after the last answered tick j with k - j > 1 means k - j control
//     steps passed with the last torque held (the plant's zero-order hold). The last step already
//     advanced the observer to j + 1; the k - j - 1 missing steps are predicted without a
//     measurement (control::PredictStep: the GPIO's model, Eq. 10-12 / 17-19 without the
//     innovation, with the applied input u = G tau_sat held), then the step of tick k corrects
//     with the new pose. More than max_gap_ticks lost: the controller restarts on the new pose.
//     Counted: gaps, predicted_ticks, observer_restarts.
//   - Late leader pose: a follower whose leader pose is of tick i < k (its own tick) after the
//     wait extrapolates it over k - i ticks at the leader's velocity from its two latest poses
//     (at most max_leader_extrapolation_ticks; older, or no velocity yet: held as it is).
//     Counted: leader_late, leader_extrapolated, leader_age_ticks. The wait itself is
//     leader_wait_ns in lockstep (the plant waits for every answer), and at most
//     real_time_leader_wait_fraction of a step in real time (a lost pose never comes, and the
//     plant does not wait): EffectiveLeaderWaitNs().
//   - Duplicated own ticks are answered from the cache (duplicates_answered) or absorbed while
//     pending (duplicates_pending); older ticks are rejected (rejected.stale). Never two steps
//     on one tick, and an old pose is never taken for a fresh one.
//   - Saturation: the observer sees the torque applied after saturation (ControllerState::
//     u_applied), so its disturbance estimate does not wind up while the wheels saturate.
//   - Lost answers: an own pose that carries the torque the plant applied over the interval
//     before it (PoseSample::applied_tau_nm) corrects the last observer update with it
//     (control::CorrectAppliedTorque) before any gap is predicted: a lost answer made the
//     board hold an older torque, a timed-out board braked. Counted: applied_corrections.
//     A non-finite reported torque, or one past the torque limit, is ignored
//     (applied_rejected).
//   - Divergence watchdog (divergence_watchdog.hpp), fed each normal step: an error past its
//     bound, or wheels saturated on most of a window while |z_hat| grows, trips it. The agent
//     then brakes with the safe-stop law at once (mode kSafeStop, status diverged and
//     divergence say why; the edge publishes a kDiverged run event). It LATCHES for the
//     assignment epoch: fresh poses do not end it; an assignment of a newer epoch clears it
//     (the controller restarts), as does nothing else.
#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

#include "convoy/agents/agent_core.hpp"
#include "convoy/agents/app/divergence_watchdog.hpp"
#include "convoy/control/types.hpp"
#include "convoy/domain/torque_answer.hpp"

namespace convoy::agents {

struct AgentLoopConfig {
  int robot_id = 0;
  double step_s = 0.01;                 // the dt every controller was discretised for
  std::int64_t stale_ns = 500'000'000;  // watchdog: a pose older than this is stale
  std::int64_t leader_wait_ns = 50'000'000;
  double max_abs_position_m = 1e4;  // |x|, |y| beyond this: out of range
  double max_abs_angle_rad = 1e4;   // |theta| beyond this: out of range
  // A pose of a tick above this is out of range: no tick of the run is (the plant's last is the
  // scenario's step count). Without the bound, one forged pose of tick 2^40 made every real
  // pose after it stale, and the robot stopped for the rest of the run.
  std::uint64_t max_tick = std::numeric_limits<std::uint64_t>::max();
  // The plant steps on the wall clock (real time), not in lockstep: a follower waits at most
  // real_time_leader_wait_fraction of a step (and at most leader_wait_ns) for its leader's pose
  // of a tick, since a lost sample never comes and the plant does not wait for the answer.
  // The real-time plant re-sends every pose a quarter of a step after it (plant_realtime.cpp):
  // a wait past that gives a lost leader pose its second chance.
  bool real_time = false;
  double real_time_leader_wait_fraction = 0.35;  // in [0, 1)
  // Gap: at most this many lost own-pose ticks are bridged by predicting the observer; a longer
  // gap restarts the controller from the new measurement (counted in observer_restarts).
  int max_gap_ticks = 50;
  // A follower extrapolates a leader pose up to this many ticks older than its own pose with
  // the leader's estimated velocity; an older one (still fresh in wall time) is held.
  int max_leader_extrapolation_ticks = 10;
  DivergenceConfig divergence;

  // Throws std::invalid_argument ("expected X, got Y").
  void Validate() const;
  // How long a follower waits for its leader's pose of a tick: leader_wait_ns in lockstep,
  // at most real_time_leader_wait_fraction of a step in real time.
  std::int64_t EffectiveLeaderWaitNs() const;
};

// A measured pose as it came off the wire.
struct PoseSample {
  int robot_id = 0;
  std::uint64_t tick = 0;
  std::int64_t stamp_ns = 0;  // sim time of the measurement
  control::Vec3 q = control::Vec3::Zero();
  bool valid = true;
  // Own poses: the torque the plant applied over the interval that ended at this tick (its
  // zero-order hold or its brake), when the pose source knows it.
  std::optional<control::Vec3> applied_tau_nm;
};

enum class PoseVerdict {
  kAccepted,
  kIgnored,     // not a robot this agent listens to
  kNan,         // rejected: a NaN coordinate
  kInf,         // rejected: an infinite coordinate
  kOutOfRange,  // rejected: beyond the limits (max_tick included), or valid = false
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
  bool own_pose_stale = false;     // safe stop cause (either or both)
  bool leader_pose_stale = false;  // safe stop cause
  bool drive_fault = false;        // safe stop cause: the motor board is not there (SetDriveFault)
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
  // Under loss (see the header comment).
  bool diverged = false;                  // the divergence watchdog tripped (latched for the epoch)
  DivergenceTrip divergence;              // why (cause kNone while not diverged)
  std::uint64_t gaps = 0;                 // new own ticks after lost ones
  std::uint64_t predicted_ticks = 0;      // observer steps predicted without a measurement
  std::uint64_t observer_restarts = 0;    // gaps longer than max_gap_ticks
  std::uint64_t applied_corrections = 0;  // steps whose assumed torque the plant contradicted
  std::uint64_t applied_rejected = 0;     // reported applied torques ignored (not finite, or
                                          // past the torque limit)
  std::uint64_t leader_late = 0;          // steps with a leader pose older than the own one
  std::uint64_t leader_extrapolated = 0;  // ... of them, extrapolated (else held)
  std::uint64_t leader_age_ticks = 0;     // sum of their ages in ticks
  std::uint64_t duplicates_pending = 0;   // re-sent own ticks while their answer was pending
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

  // The robot's motor driver (convoy-driver) says its board is gone, or is back. While it is
  // gone an assigned agent is in safe stop (cause drive_fault): its torques move nothing, and
  // the supervisor sees the robot stopped. When it is back, and no other cause holds, the
  // agent runs again with a fresh controller (the estimates describe a robot that was driven).
  void SetDriveFault(bool fault);

  // Whether OnPose would look at a pose of this robot: its own, or its leader's while it follows.
  // Any other robot's pose is kIgnored, so a caller may skip it without building the sample.
  bool WantsPoseOf(int robot_id) const {
    return robot_id == config_.robot_id ||
           (has_assignment_ && core_.assignment().role == domain::Role::kFollower &&
            robot_id == core_.assignment().leader_id);
  }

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
    std::int64_t wall_ns = 0;                     // when it arrived
    std::optional<control::Vec3> applied_tau_nm;  // own poses only
  };

  PoseVerdict Check(const PoseSample& sample) const;
  bool OwnFresh(std::int64_t now_ns) const;
  bool LeaderFresh(std::int64_t now_ns) const;
  bool Watched() const;  // an assignment that needs poses (leader or follower)
  void EnterSafeStop(bool own_stale, bool leader_stale);
  void LeaveSafeStop();
  void RestartController();  // the controller from a reset state, the watchdog too
  // The leader's pose for own tick `tick` when the latest one is older: extrapolated or held.
  control::Vec3 LeaderPoseFor(std::uint64_t tick);
  // Before the step of a new own tick: predicts the observer across the ticks lost since the
  // last answer.
  void BridgeGap();
  // Before BridgeGap: the torque the plant reports it applied since the last answered step.
  void CorrectAppliedTorque();
  LoopOutput AnswerPending(std::int64_t now_ns);
  void Record(const AgentStep& step, const LoopOutput& output);

  AgentLoopConfig config_;
  AgentCore core_;
  AgentCore brake_;                  // safe stop: the leader law holding brake_pose_
  std::int64_t leader_wait_ns_ = 0;  // config_.EffectiveLeaderWaitNs()
  DivergenceWatchdog watchdog_;
  bool brake_assigned_ = false;
  bool has_assignment_ = false;
  std::int64_t time_origin_ns_ = 0;

  Latest own_;
  Latest leader_;
  Latest leader_prev_;  // the leader pose of the tick before leader_'s (velocity estimate)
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
