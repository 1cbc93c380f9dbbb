#pragma once
// The result of a run (`convoy sim` or `convoy launch`): summary.json, the printed table and the
// per-tick CSV share these types so both paths write the same files.
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iosfwd>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "convoy/control/types.hpp"
#include "convoy/run/metrics.hpp"

namespace convoy::run {

struct RunEvent {
  double t_s = 0.0;
  std::string kind;  // e.g. "robot_lost", "rechained", "deadline_miss"
  int robot_id = 0;
  std::string detail;
};

// What the run's recorder wrote: `convoy sim`'s in-process sink, or convoy-record as it reported
// over DDS (msg::RecordSummary). A gap is a tick of a robot in the convoy of which the record
// has no sample; on a lockstep run there must be none.
struct RecordingSummary {
  std::string recorder;     // "convoy sim" or "convoy-record"
  std::string record_path;  // as the recorder named it
  std::int64_t ticks_written = 0;
  std::map<int, std::int64_t> gaps_per_robot;  // every robot of the scenario

  std::int64_t total_gaps() const;
};

struct RunSummary {
  std::string scenario;
  std::string mode;        // "sim" (one process) or "launch" (processes)
  std::string plant;       // "model" or "bullet"
  std::string controller;  // "adrc" or "sliding_mode"
  int robots = 0;
  double duration_s = 0.0;
  std::int64_t ticks = 0;
  double wall_s = 0.0;
  std::vector<RobotSummary> per_robot;
  std::vector<RunEvent> events;
  // Empty when the run was not recorded, or its recorder did not report (an event says so).
  std::optional<RecordingSummary> recording;
};

// Writes summary.json (numbers with 17 significant digits, null where a figure does not apply).
// Throws std::runtime_error naming the path when it cannot be written.
void WriteSummaryJson(const RunSummary& summary, const std::filesystem::path& path);
std::string SummaryJson(const RunSummary& summary);
void PrintSummaryTable(const RunSummary& summary, std::ostream& out);

// One robot at one tick, for ticks.csv.
struct TickSample {
  double t_s = 0.0;
  int robot_id = 0;
  domain::Role role = domain::Role::kOut;
  int leader_id = 0;                                // 0 when none
  control::Vec3 q = control::Vec3::Zero();          // true pose (x_m, y_m, theta_rad)
  control::Vec3 reference = control::Vec3::Zero();  // q* (leader) or eta* (follower)
  control::Vec3 error = control::Vec3::Zero();      // true error, angles wrapped
  control::Vec3 tau_nm = control::Vec3::Zero();
  control::Vec3 z_hat = control::Vec3::Zero();   // disturbance estimate
  control::Vec3 e_hat2 = control::Vec3::Zero();  // error-rate estimate
  bool saturated = false;
  control::StepStatus status = control::StepStatus::kOk;
};

// Long-format CSV, one row per robot per tick; the header names every column with its unit.
class TickCsvWriter {
 public:
  explicit TickCsvWriter(const std::filesystem::path& path);
  void Write(const TickSample& sample);
  void Flush();

 private:
  std::filesystem::path path_;
  std::ofstream out_;
};

}  // namespace convoy::run
