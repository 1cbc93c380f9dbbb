#pragma once
// ticks.csv of a run (see README: one row per robot per tick).
#include <filesystem>
#include <string>

#include "convoy/run/output_file.hpp"
#include "convoy/run/run_sink.hpp"

namespace convoy::run {

// ticks.csv: long format, one row per robot per tick; the header names every column.
// A sink of the run's account (run_account.hpp).
class TickCsvWriter final : public RunSink {
 public:
  // Throws std::runtime_error naming the path and the cause when it cannot be created.
  explicit TickCsvWriter(const std::filesystem::path& path);
  // Never throws, no allocation: a write error is kept (ok(), error()) and ends the writing.
  void OnRobotTick(const domain::RobotTick& sample) override;
  void OnEvent(const domain::RunEvent&) override {}
  // Flushes and closes; throws std::runtime_error with error() on a write error.
  void OnFinish(const RunSummary&) override;
  // Hands what is buffered to the OS; throws std::runtime_error with error() on a write error.
  void Flush();

  // False once a write failed (a loop polls it once a tick).
  bool ok() const { return file_.ok(); }
  // "cannot write PATH: <errno text>", empty while ok().
  std::string error() const { return file_.error(); }

 private:
  OutputFile file_;
};

}  // namespace convoy::run
