#pragma once
// The interface of a run's outputs besides its summary: ticks.csv (tick_csv.hpp), run.record
// (record_sink.hpp), the progress line (run_account.hpp), fed by run::RunAccount.
#include "convoy/domain/robot_tick.hpp"
#include "convoy/domain/run_event.hpp"
#include "convoy/run/run_summary.hpp"

namespace convoy::run {

// Where a run's robot-ticks and events go besides the summary. A sink that cannot write
// throws std::runtime_error naming its file.
class RunSink {
 public:
  virtual ~RunSink() = default;
  virtual void OnRobotTick(const domain::RobotTick& tick) = 0;
  virtual void OnEvent(const domain::RunEvent& event) = 0;
  // The tick ending at sim time t_end_s is complete (for progress).
  virtual void OnTickEnd(double /*t_end_s*/) {}
  // The run is over (summary without the recording): write what is pending and close.
  virtual void OnFinish(const RunSummary& /*summary*/) {}
};

}  // namespace convoy::run
