#pragma once
// The supervisor's health bookkeeping around a FormationPlan, without DDS and without a clock:
// per robot whether it is awaited (never seen), alive or lost, and whether an operator removed
// it; the startup grace; and, for every input, what the process must publish (the changed
// robots' assignments) and which run events happened. The DDS edge (SupervisorApp) feeds it
// liveliness, deadline and command inputs with a monotonic time in seconds.
//
// A robot is present in the formation while it is not lost and not removed. All robots start
// present (awaited): the scenario's formation is assigned at once, and a robot that shows no
// sign of life within the startup grace is marked lost.
//
// Startup admission: until the convoy is admitted, nobody is declared lost by liveliness or
// deadline: a robot that loses them goes back to awaited (a startup flap, counted, no event, no
// re-chain) and is alive again at its next sign of life. The convoy is admitted once every robot
// not removed has been alive (matched) and, with admit_after_run_start, the run has started
// (OnRunStarted: the plant's tick 0 was answered by every agent, i.e. every agent is matched
// with the plant); from then on the rules below apply, and a robot in a flap at that moment
// must show a sign of life within recovered_grace_s. At the end of the startup grace the
// convoy is admitted anyway: a robot not alive then is lost (one re-chain per robot). On a
// loaded host (N = 32 to 100 on 2 cores) starting processes starve the ones already running
// past the 500 ms liveliness lease, which re-chained the convoy on every flap.
//
// A lost robot rejoins once it has been
// alive for the rejoin hold without being lost again: a robot whose liveliness flaps (an
// overloaded host) stays out rather than re-chaining its neighbours on every flap.
//
// A stall of the supervisor's own loop (OnLoopWake: woke more than stall_threshold_s after the
// previous wake, e.g. SIGSTOP) suspends the judgement for one lease: the liveliness-lost and
// deadline notifications Fast DDS delivers right after the resume are suspect (its timers were
// stopped too), so a robot reported lost then is lost only if it shows no sign of life before
// the lease is over. A supervisor that restarts or takes over continues from the formation
// found on the bus (Recover): its robots are judged with recovered_grace_s, not the startup
// grace.
//
// The end of a run (OnRunFinished: the plant's latest status says finished) suspends every
// verdict until a plant runs again (OnRunResumed): the agents stop as a launch ends, and their
// silence then is not a loss to re-chain around. A long-lived supervisor (a service) judges
// again from the first status of a later run.
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "convoy/control/trajectory.hpp"
#include "convoy/domain/enums.hpp"
#include "convoy/supervisor/formation_plan.hpp"

namespace convoy::supervisor {

enum class RobotHealth { kAwaited, kAlive, kLost };
const char* ToString(RobotHealth health);

struct SupervisorEvent {
  domain::EventKind kind = domain::EventKind::kRobotLost;
  int robot_id = 0;  // 0: none
  std::string detail;
};

// What one input changed.
struct HealthOutcome {
  std::vector<int> publish;             // robots whose assignment must be re-published (plan order)
  std::vector<SupervisorEvent> events;  // in the order they happened
  std::vector<AssignmentChange> changes;
  bool empty() const { return publish.empty() && events.empty(); }
};

// The detail of a "command" / "command_rejected" event reads
//   "request=<id> <what>[: epoch=<E> changed=<N>]"   (accepted)
//   "request=<id> <what> rejected: <reason>"         (rejected)
// `convoy ctl` finds its answer by the request id and waits for epoch E when N > 0.
std::string CommandAcceptedDetail(std::uint64_t request_id, std::string_view what,
                                  std::uint32_t epoch, std::size_t changed);
std::string CommandRejectedDetail(std::uint64_t request_id, std::string_view what,
                                  std::string_view reason);
// The value of "<key>=<digits>" in a detail; empty if absent.
std::optional<std::uint64_t> DetailValue(std::string_view detail, std::string_view key);

// Validates a follower reference for a runtime command: finite, d_m offset > |amplitude|.
// Returns the reason it is invalid, or empty.
std::optional<std::string> FormationProblem(const control::FormationReference& reference);

struct HealthConfig {
  double startup_grace_s = 10.0;   // a robot silent this long after start is lost
  double rejoin_hold_s = 0.0;      // a lost robot rejoins once alive this long (0: at once)
  double lease_s = 0.5;            // the status liveliness lease (kStatusLivelinessLeaseMs)
  double stall_threshold_s = 1.0;  // a loop wake this much later than the previous: a stall
  double recovered_grace_s = 1.0;  // after Recover or admission: a robot silent this long is lost
  // Admission (see above) also waits for OnRunStarted; false: every robot alive is enough.
  bool admit_after_run_start = false;
  // Throws std::invalid_argument ("health: <field>: expected ..., got ...").
  void Validate() const;
};

class HealthMonitor {
 public:
  // `start_s`: the monotonic time (seconds) the grace starts from; `config` validated here.
  HealthMonitor(FormationPlan plan, const HealthConfig& config, double start_s);
  HealthMonitor(FormationPlan plan, double startup_grace_s, double start_s,
                double rejoin_hold_s = 0.0);

  // The loop woke at `now_s`, before it hands over what arrived. After a stall it returns a
  // supervisor_stall event (detail: the stall length) and suspends the judgement for a lease.
  HealthOutcome OnLoopWake(double now_s);
  // Continues from the formation found on the bus (see FormationPlan::Adopt) at `now_s`, at
  // an epoch above every known one: publish lists every robot. The startup grace ends; every
  // present robot not alive yet must show a sign of life within recovered_grace_s; robots out
  // in that formation, and robots not in `known` at all (robot_lost events), are lost: they
  // rejoin when alive. With no known epoch above 0 (nothing on the bus) it changes nothing and
  // returns empty.
  HealthOutcome Recover(const std::vector<KnownAssignment>& known, double now_s);
  // True while the judgement is suspended after a stall of the loop.
  bool judgement_suspended() const { return suspended_until_s_.has_value(); }

  // A sign of life of a robot: a status sample, or its status writer's liveliness regained.
  // A lost robot rejoins (unless removed by an operator) once alive for the rejoin hold: at
  // once when the hold is 0, else from a later OnAlive or Tick.
  HealthOutcome OnAlive(int robot_id, double now_s);
  // Its status writer's liveliness was lost, or its status deadline missed. `why` goes into the
  // robot_lost event. A lost robot within its rejoin hold starts the hold over.
  HealthOutcome OnLost(int robot_id, double now_s, std::string_view why);
  // The run has started (the plant stepped tick 0): with admit_after_run_start, the convoy can
  // be admitted from now on (at once if every robot is alive).
  HealthOutcome OnRunStarted(double now_s);
  // The plant finished the run: no robot is declared lost (OnLost and Tick change nothing)
  // until OnRunResumed. Signs of life are still taken. Both are idempotent.
  HealthOutcome OnRunFinished(double now_s);
  // A plant runs again (its status says not finished): verdicts resume.
  HealthOutcome OnRunResumed(double now_s);
  bool run_finished() const { return run_finished_; }
  // Ends the startup grace once it is over (robots still awaited are marked lost), and lets
  // lost robots that have been alive for the rejoin hold rejoin. Call it periodically.
  HealthOutcome Tick(double now_s);

  // Operator commands (request_id echoed in the event detail). Unknown robots and invalid
  // formations are rejected with a "command_rejected" event.
  HealthOutcome Remove(int robot_id, std::uint64_t request_id);
  HealthOutcome Reinsert(int robot_id, std::uint64_t request_id);
  HealthOutcome SetFormation(int robot_id, const control::FormationReference& reference,
                             std::uint64_t request_id);

  const FormationPlan& plan() const { return plan_; }
  // Unknown robots: kLost / false.
  RobotHealth health(int robot_id) const;
  bool removed(int robot_id) const;
  bool startup_grace_over() const { return grace_over_; }
  // Startup admission (see above): whether the convoy is admitted, when (monotonic s), and how
  // many liveliness or deadline losses it absorbed before.
  bool admitted() const { return admitted_s_.has_value(); }
  std::optional<double> admitted_s() const { return admitted_s_; }
  std::uint64_t startup_flaps() const { return startup_flaps_; }
  double start_s() const { return start_s_; }

 private:
  struct Robot {
    int id = 0;
    RobotHealth health = RobotHealth::kAwaited;
    bool removed = false;
    std::optional<double> alive_since_s;  // lost, but alive since then (the rejoin hold)
    std::optional<double> await_until_s;  // awaited after Recover: lost if silent until then
    std::optional<std::string> suspect;   // reported lost while the judgement was suspended
    std::uint64_t flaps = 0;              // losses absorbed before the convoy was admitted
    bool seen = false;                    // any sign of life since start
  };
  // Admits the convoy if every robot not removed is alive (and the run started, if asked).
  void MaybeAdmit(double now_s);
  HealthOutcome MarkLost(Robot& robot, std::string_view why);
  // Ends the suspension once the lease after a stall is over: suspects are lost.
  void EndSuspension(double now_s, HealthOutcome& outcome);
  Robot* Find(int robot_id);
  const Robot* Find(int robot_id) const;
  // Brings the plan's presence of `robot` in line with its health and removal, appending the
  // re-chaining to `outcome`.
  void Sync(const Robot& robot, HealthOutcome& outcome);
  // A lost robot alive for the hold: alive again, and back in the formation (unless removed).
  void Rejoin(Robot& robot, double alive_for_s, HealthOutcome& outcome);
  void AddChanges(std::vector<AssignmentChange> changes, HealthOutcome& outcome);
  HealthOutcome Rejected(int robot_id, std::uint64_t request_id, std::string_view what,
                         std::string_view reason) const;
  void Accepted(int robot_id, std::uint64_t request_id, std::string_view what,
                HealthOutcome& outcome) const;

  FormationPlan plan_;
  std::vector<Robot> robots_;  // plan order
  HealthConfig config_;
  double start_s_;
  bool grace_over_ = false;
  std::optional<double> last_wake_s_;
  std::optional<double> suspended_until_s_;
  bool run_started_ = false;
  bool run_finished_ = false;  // between OnRunFinished and OnRunResumed
  std::optional<double> admitted_s_;
  std::uint64_t startup_flaps_ = 0;
};

}  // namespace convoy::supervisor
