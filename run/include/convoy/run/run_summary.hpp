#pragma once
// The result of a run (`convoy sim` or `convoy launch`): summary.json, the printed table and the
// per-tick CSV share these types so both paths write the same files.
#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "convoy/control/types.hpp"
#include "convoy/domain/recording.hpp"
#include "convoy/domain/robot_tick.hpp"
#include "convoy/domain/run_event.hpp"
#include "convoy/run/metrics.hpp"

namespace convoy::run {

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
  std::vector<domain::RunEvent> events;
  // Empty when the run was not recorded, or its recorder did not report (an event says so).
  std::optional<domain::RecordingSummary> recording;
};

// Writes summary.json (numbers with 17 significant digits, null where a figure does not apply).
// Throws std::runtime_error naming the path and the cause (errno text) when it cannot be written.
void WriteSummaryJson(const RunSummary& summary, const std::filesystem::path& path);
// `text` as a JSON string: quoted, with quotes, backslashes and control characters escaped.
std::string JsonString(std::string_view text);
std::string SummaryJson(const RunSummary& summary);
void PrintSummaryTable(const RunSummary& summary, std::ostream& out);
// PrintSummaryTable into `path` (summary.txt); throws as WriteSummaryJson.
void WriteSummaryTable(const RunSummary& summary, const std::filesystem::path& path);

}  // namespace convoy::run
