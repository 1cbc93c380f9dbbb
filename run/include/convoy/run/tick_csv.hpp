#pragma once
// ticks.csv of a run (see README: one row per robot per tick).
#include <filesystem>
#include <fstream>

#include "convoy/run/run_sink.hpp"

namespace convoy::run {

// ticks.csv: long format, one row per robot per tick; the header names every column.
// A sink of the run's account (run_account.hpp).
class TickCsvWriter final : public RunSink {
 public:
  // Throws std::runtime_error naming the path when it cannot be created.
  explicit TickCsvWriter(const std::filesystem::path& path);
  void OnRobotTick(const domain::RobotTick& sample) override;
  void OnEvent(const domain::RunEvent&) override {}
  // Flushes; throws std::runtime_error naming the path on a write error.
  void OnFinish(const RunSummary&) override { Flush(); }
  void Flush();

 private:
  std::filesystem::path path_;
  std::ofstream out_;
};

}  // namespace convoy::run
