#pragma once
// One accounting of a run, for `convoy sim`, convoy-plant and (for its errors) convoy-record:
// fed tick by tick with each robot's step (the agent's answer and the poses the figures use),
// it keeps the indices (run::RobotMetrics) and the events, hands every robot-tick and event to
// its sinks (ticks.csv, run.record, the progress line), and at the end gives the RunSummary
// that summary.json and the printed table are written from. Nothing else computes an index.
//
// Order: per tick, AddStep for the robots of the tick (any order), then EndTick; AddEvent at
// any time (events reach the sinks in the order they are added). Not thread-safe: call it from
// the loop that steps the plant.
#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "convoy/control/types.hpp"
#include "convoy/domain/recording.hpp"
#include "convoy/domain/robot_tick.hpp"
#include "convoy/domain/run_event.hpp"
#include "convoy/domain/torque_answer.hpp"
#include "convoy/run/metrics.hpp"
#include "convoy/run/run_sink.hpp"
#include "convoy/run/run_summary.hpp"
#include "convoy/scenario/scenario.hpp"

namespace convoy::run {

// The robot-tick of one step: `answer` as the agent answered (role, reference, torques,
// estimates, status), its error against the reference from the poses q (the robot's) and
// q_leader (its leader's; unused unless a follower), e.g. the true poses (convoy sim,
// convoy-plant) or the measured ones the step used (convoy-record).
domain::RobotTick RobotTickOf(double t_s, const domain::TorqueAnswer& answer,
                              const control::Vec3& q, const control::Vec3& q_leader);

class RunAccount {
 public:
  // mode: "sim", "launch"; plant: "model", "bullet". The steady-state window is the last 10 s.
  RunAccount(const scenario::Scenario& scenario, std::string mode, std::string plant);

  // Not owned: each must outlive the account's last call.
  void AddSink(RunSink& sink) { sinks_.push_back(&sink); }

  // Robot `index` (scenario order) stepped at tick time t_s for dt_s. A robot out of the convoy
  // is written to the sinks but not counted in the indices.
  void AddStep(double t_s, double dt_s, std::size_t index, const domain::TorqueAnswer& answer,
               const control::Vec3& q, const control::Vec3& q_leader);
  void AddEvent(domain::RunEvent event);
  void EndTick(double t_end_s);

  // Finishes the sinks and returns the summary (recording as given: the caller knows who
  // recorded the run). Call once. A sink that cannot write what it holds throws
  // std::runtime_error, which Finish lets through; with `sink_errors`, each such message is
  // appended there instead, every sink is finished and the summary is still returned.
  RunSummary Finish(std::int64_t ticks, double wall_s,
                    std::optional<domain::RecordingSummary> recording,
                    std::vector<std::string>* sink_errors = nullptr);

 private:
  const scenario::Scenario& scenario_;
  std::string mode_, plant_;
  std::vector<RobotMetrics> metrics_;  // scenario order
  std::vector<domain::RunEvent> events_;
  std::vector<RunSink*> sinks_;
};

// The progress line "<prefix> t = 12.0 / 60.0 s  (18.1x real time[, 3 misses])" on stderr, at
// most once a second of wall time (on a terminal rewritten in place, and erased at the end).
// `misses`, when given, is called at each line (the plant's deadline misses so far).
class ProgressLine final : public RunSink {
 public:
  ProgressLine(std::string prefix, double duration_s,
               std::function<std::uint64_t()> misses = nullptr);
  void OnRobotTick(const domain::RobotTick&) override {}
  void OnEvent(const domain::RunEvent&) override {}
  void OnTickEnd(double t_end_s) override;
  void OnFinish(const RunSummary&) override;

 private:
  std::string prefix_;
  double duration_s_;
  std::function<std::uint64_t()> misses_;
  bool tty_;
  std::int64_t start_ns_, last_ns_;
};

}  // namespace convoy::run
