#pragma once
// The run record (DIR/run.record, see idl/record/include/convoy/record/record_io.hpp) of a run:
// the Header at construction, one Tick record per control step from the robot-ticks (which come
// one per robot per tick, in tick order), Event records, and the Footer at Finish().
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "convoy/record/mcap_record.hpp"
#include "convoy/record/record_io.hpp"
#include "convoy/run/plant_setup.hpp"
#include "convoy/run/run_sink.hpp"
#include "convoy/run/run_summary.hpp"
#include "convoy/scenario/scenario.hpp"

namespace convoy::run {

// The Header of a run of `scenario` (with the scenario file's text, read from
// scenario.source_path when it is a readable file, the scenario's inclined platforms, and the
// wall-clock start time now), for `convoy sim` and `convoy-record` alike. plant: "model",
// "bullet" or "unknown"; mode: "sim", "lockstep" or "realtime"; pose_source: "true" (the
// ticks' poses and errors are the plant's true state) or "measured" (from the Pose topic).
record::proto::Header MakeHeader(const scenario::Scenario& scenario, const std::string& plant,
                                 const std::string& mode, const std::string& pose_source);

// The run record as a sink of the run's account: robot-ticks of one t_s form one Tick record.
class RecordSink final : public RunSink {
 public:
  // Creates the file and writes the Header (MakeHeader, pose_source "true": the samples hold the
  // plant's true poses). mode: "sim", "lockstep" or "realtime".
  // Throws std::runtime_error naming the path when the file cannot be written.
  RecordSink(const std::filesystem::path& path, const scenario::Scenario& scenario, PlantKind plant,
             const std::string& mode);

  // Adds one robot's sample. Samples with the same t_s form one Tick record, written when a
  // sample of a later tick arrives (or at the end). Throws std::runtime_error on a write error.
  void OnRobotTick(const domain::RobotTick& sample) override;
  // Writes an Event record (after the pending tick, so the file stays in time order).
  void OnEvent(const domain::RunEvent& event) override;
  // Writes the pending tick and the Footer (with the summary's wall_s), and closes the file.
  void OnFinish(const RunSummary& summary) override { Finish(summary.wall_s); }
  void Finish(double wall_s);

  std::int64_t ticks_written() const { return ticks_; }
  // For summary.json (after Finish): the ticks written and, per robot, the ticks without its
  // sample (none, as long as the simulation hands over every robot at every tick).
  domain::RecordingSummary Recording() const;
  const std::filesystem::path& path() const { return writer_.path(); }

 private:
  void FlushTick();

  record::RunRecordWriter writer_;  // run.record and run.mcap
  record::proto::Record pending_;   // body: the tick being gathered
  bool has_pending_ = false;
  std::int64_t ticks_ = 0;
  std::map<int, std::int64_t> samples_per_robot_;  // every configured robot, from the start
};

}  // namespace convoy::run
