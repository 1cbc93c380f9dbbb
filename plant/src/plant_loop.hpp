#pragma once
// The plant process's loop (private to plant/): its state, the mailbox the DDS callbacks fill,
// the edge, and one tick of lockstep or real time (plant_loop.cpp). PlantApp::Run
// (plant_app.cpp) sets it up, runs the ticks and writes the outputs.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "convoy/physics/plant.hpp"
#include "convoy/plant_app/miss_counter.hpp"
#include "convoy/plant_app/plant_app.hpp"
#include "convoy/plant_app/realtime_pacer.hpp"
#include "convoy/plant_app/simulated_boards.hpp"
#include "convoy/run/run_account.hpp"
#include "convoy/run/tick_csv.hpp"
#include "convoy/view/convoy_view.hpp"
#include "plant_edge.hpp"

namespace convoy::plant_app {

using Clock = std::chrono::steady_clock;

std::int64_t StampNs(double t_s);
std::string FormatSeconds(double s);
LockstepScheduler::Config SchedulerConfig(const PlantAppConfig& config);

// Everything of one run: the loop's state, the mailbox the DDS callbacks fill, and the edge
// (destroyed first, so no callback runs into a half-destroyed object).
struct PlantApp::Impl {
  explicit Impl(const PlantAppConfig& config_in)
      : config(config_in),
        scenario(config_in.scenario),
        n(scenario.robots.size()),
        realtime(config_in.mode == scenario::PlantConfig::Mode::kRealTime),
        robots(scenario),
        mailbox(n, SchedulerConfig(config_in)),
        account(scenario, config_in.summary_mode, run::ToString(config_in.plant)),
        lockstep_misses(n),
        realtime_misses(n),
        torque_timeout(std::chrono::duration_cast<Clock::duration>(
            std::chrono::duration<double, std::milli>(scenario.plant.torque_timeout_ms))),
        answer_at(n),
        answered_at_s(n, 0.0),
        unpowered(n, 0),
        unpowered_from_s(n, 0.0),
        torque_clamped(n, 0) {
    for (std::size_t i = 0; i < n; ++i) {
      if (scenario.robots[i].leader_id) {
        mailbox.retry_leader[i] = robots.Of(*scenario.robots[i].leader_id);
      }
    }
  }

  // The misses of the loop in use: the real-time loop counts its own after the startup tick
  // (tick 0 is a lockstep tick, where running out of time is a failure, not a miss).
  const MissCounter& misses() const { return realtime ? realtime_misses : lockstep_misses; }

  // Robot i's answer of the tick at t_s, for the run's figures (true poses) and ticks.csv.
  void Account(std::size_t i, double t_s, const domain::TorqueAnswer& answer);

  // Publishes and accounts for one of the plant's own events (rare: allocation is fine).
  void Event(std::int64_t stamp_ns, domain::EventKind kind, int robot_id,
             const std::string& detail);

  // Hands the other processes' events received so far to the account.
  void AccountReceivedEvents();

  void PublishStatus(std::uint64_t ticks_done, double rtf, bool finished);

  void MeasureAndPublish(std::uint64_t k, std::int64_t stamp_ns);

  void WritePoses();

  // Robot i's answered torques as its motors can apply them: each wheel clamped to the robot's
  // torque_limit_nm (an agent's controller saturates there already; a torque past it is a
  // faulty or forged answer), counted in torque_clamped.
  control::Vec3 WithinTorqueLimit(std::size_t i, control::Vec3 tau_nm);

  // Adds robot i and its leader (whose pose a follower may have lost) to retry_list, once each.
  // Called with the mailbox locked.
  void AddRetry(std::size_t i);

  enum class WaitResult { kDone, kStartupTimeout, kStopped };

  // Waits for the answers of the current tick (scheduler.BeginTick done, poses published),
  // re-publishing missing robots' poses (and their leaders') every retry period and every
  // robot's pose each kPoseKeepAlive. On kDone the tick is ended (misses counted) and the
  // answers are copied into the loop's buffers.
  WaitResult WaitForAnswers(const std::atomic<int>& stop_code);

  void ApplyActive();

  // One deadline_miss event per streak of misses.
  void MissEvents(std::uint64_t k, std::int64_t stamp_ns);

  // A lockstep tick (also the real-time startup tick): poses out, every answer in (or the
  // deadline), step. Returns kDone when the plant stepped.
  WaitResult LockstepTick(std::uint64_t k, double t_s, std::int64_t stamp_ns,
                          const std::atomic<int>& stop_code);

  // Real time (plant_realtime.cpp). After the startup tick: pose 1 goes out at `origin`, and
  // tick k + 1 is due k periods after it (when the answers to pose k are applied).
  void StartRealtime(Clock::time_point origin);
  // Measures and publishes pose k (the world is at t_k).
  void PublishRealtimePoses(std::uint64_t k, std::int64_t stamp_ns);
  // Until tick k is due: at each of kRealtimeResends evenly spaced instants of the period
  // after pose k - 1 went out, re-publishes the poses of the robots whose answer to it has
  // not come (and their leaders'), as lockstep's retries do: on a lossy link a lost pose or a
  // lost answer (the agent answers a re-sent pose from its cache) is recovered within the
  // tick instead of costing it.
  void ResendPosesWithinTheTick(std::uint64_t k);
  // Sleeps until tick k is due (absolute clock) and returns when it began. A wake-up later than
  // the pacer's stall threshold is a stall of the plant's own: one plant_stall event, the
  // schedule restarts from now (no fast-forward) and the torque ages do not count the stall.
  Clock::time_point AwaitRealtimeTick(std::uint64_t k, std::int64_t stamp_ns);
  // The step of real-time tick k at `now` (tick k + 1 due): the latest torques (zero-order
  // hold); a robot whose latest answer is not the one to pose k (or that never answered)
  // missed the tick. A robot whose latest answer arrived longer than plant.torque_timeout_ms
  // ago has its wheels braked (its motor board timed out: control::StoppingTorque) until a new
  // one arrives: one torque_timeout event per episode, at its end.
  void RealtimeTick(std::uint64_t k, double t_s, std::int64_t stamp_ns, Clock::time_point now);
  // Whether robot i's board has timed out at tick time t_s (`timed_out`: its latest answer is
  // older than plant.torque_timeout_ms, on the wall clock in real time and in sim time in
  // lockstep; a robot driven by a real board keeps that board's own timeout): starts or ends
  // its episode (a line on stderr at the start, a torque_timeout event at the end), and returns
  // whether its wheels are braked this tick.
  bool TorqueTimedOut(std::size_t i, bool timed_out, double t_s, std::int64_t stamp_ns);
  // What robot i's timed-out board applies: its wheels braked at up to full torque.
  control::Vec3 StoppingTorque(std::size_t i) const;
  // The run ends: the torque timeouts still in force are reported.
  void EndTorqueTimeouts(std::int64_t stamp_ns);

  // A run output could not be written: the cause as an io_error event (the first cause is kept
  // in io_error: PlantApp::error(), which convoy-plant prints on stderr).
  void IoError(std::int64_t stamp_ns, const std::string& cause);

  // After tick 0 (config.admission_wait_s > 0): holds the convoy as AwaitRecording does until
  // the supervisor's convoy_admitted event arrives, at most config.admission_wait_s (then it
  // says so on stderr and goes on) or until stopped. Sim time does not run before the
  // supervisor judges robots by their liveliness: a lockstep run at 9 times real time was at
  // t = 28 s when a loaded host's supervisor admitted the convoy, and a scripted kill at t = 20 s
  // was declared 8 s late.
  void AwaitAdmission(const std::atomic<int>& stop_code);
  // Lockstep, after the step to t = reached_ns that first reaches a scripted fault's time
  // (config.fault_hold_s): holds the convoy the same way until the launcher's faults_applied
  // event says it has applied every fault due by then, at most kFaultHoldTimeoutS (then it says
  // so on stderr and goes on) or until stopped. Polled 20 ms late, a kill at t = 20 s of a run
  // at 9 times real time landed at t = 27.2 s on a loaded host.
  void AwaitFaultsApplied(std::uint64_t ticks_done, std::int64_t reached_ns,
                          const std::atomic<int>& stop_code);
  // Scenario dds.ros2_names, every ceil(1 / (kRos2MirrorRateHz * step_s)) ticks: each robot's
  // true pose at t_k and, if it answered tick k, its reference pose (a leader's q*, a
  // follower's place at eta* from its leader's true pose, control::FollowerPoseAt).
  void MirrorRos2(std::uint64_t k, std::int64_t stamp_ns);
  // Sleeps about 50 ms, keeping simulated motor boards answering meanwhile.
  void HoldBoards();

  // After the last tick: says "finished" (the recorder then writes its footer) until the
  // recorder's RecordSummary arrives, at most config.recorder_wait_s or until stopped.
  // Meanwhile the convoy is held, not dropped: the last tick's poses are re-sent, which the
  // agents answer from their cache, so that their pose feed does not go stale (they would brake
  // into safe stop, and say so in events, merely because the plant is winding down).
  std::optional<domain::RecordingSummary> AwaitRecording(std::uint64_t ticks_done, double rtf,
                                                         std::int64_t stamp_ns,
                                                         const std::atomic<int>& stop_code);

  // The loop's figures at the end, for the stats event and the log.
  std::string Stats(std::uint64_t ticks_done, double wall_s, double rtf,
                    Clock::time_point run_start, Clock::time_point wall_origin);

  const PlantAppConfig& config;
  const scenario::Scenario& scenario;
  const std::size_t n;
  const bool realtime;
  RobotIndex robots;
  Mailbox mailbox;

  // The loop's own state (no lock).
  std::unique_ptr<physics::Plant> world;
  std::optional<physics::PoseSensor> sensor;
  run::RunAccount account;
  std::unique_ptr<run::TickCsvWriter> csv;
  std::unique_ptr<view::ConvoyView> view;  // config.view_port > 0
  std::unique_ptr<run::ProgressLine> progress;
  MissCounter lockstep_misses, realtime_misses;
  std::vector<msg::Pose> poses;
  std::vector<domain::TorqueAnswer> answers;  // of the tick being stepped
  std::vector<control::Vec3> tau, psi, held_tau;
  std::vector<char> answered, out;
  std::vector<std::size_t> retry_list, missing_at_startup;
  std::vector<domain::RunEvent> received_events;
  std::vector<double> periods_ms;      // real time: wall time between consecutive tick starts
  std::vector<double> round_trips_us;  // lockstep: poses written -> every answer, tick 0 excluded
  std::uint64_t unknown_leader_ticks = 0;

  // Real time: the wall-clock schedule. Both loops: the board-side torque timeout and its
  // episodes (real time on the wall clock, lockstep on sim time).
  std::optional<RealtimePacer> pacer;
  const Clock::duration torque_timeout;
  std::vector<Clock::time_point> answer_at;   // when answers[i] arrived (mailbox.latest_at)
  std::vector<double> answered_at_s;          // lockstep: the tick time of i's latest answer
  std::vector<char> unpowered;                // robot i's torque timeout is in force
  std::vector<double> unpowered_from_s;       // since this tick time
  std::uint64_t torque_timeouts = 0;          // episodes
  std::uint64_t pose_resends = 0;             // real time: poses re-published within a tick
  std::vector<std::uint64_t> torque_clamped;  // answers past the torque limit, per robot

  // Hardware in the loop (SimulatedBoards): the boards of the robots with a driver, null when
  // none has one. A driven robot's torque is what its board delivers, not its agent's answer
  // (which the account still takes); the board's own timeout replaces the plant's.
  std::unique_ptr<SimulatedBoards> boards;
  Clock::time_point boards_origin;  // the boards' millisecond clock starts here
  double BoardsNowMs(Clock::time_point now) const {
    return std::chrono::duration<double, std::milli>(now - boards_origin).count();
  }
  // Reads the drivers' commands, and sets tau[i] of every driven robot to its board's torque.
  void ApplyBoardTorques(Clock::time_point now);
  // Every driven robot's board answers with the wheel speeds of the robot after the step.
  void SendBoardFeedback(Clock::time_point now);

  std::string io_error;                // the first I/O failure's cause; empty: none
  std::vector<std::string> io_errors;  // every cause reported (each once)

  std::unique_ptr<PlantEdge> edge;  // last: destroyed first
};

}  // namespace convoy::plant_app
