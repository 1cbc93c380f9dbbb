#pragma once
// `convoy sweep`: a grid of in-process sims over scenario fields. Each --set FIELD=V1,V2,... is
// an axis; the grid is their product (the first axis varies slowest). Every point is checked by
// the scenario loader before anything runs (a bad path or value stops the sweep at once, naming
// it), then each point runs as `convoy sim SCENARIO --set FIELD=V ... --out DIR/runs/run-NNNN`:
// here, --jobs at a time, or written one command per line (--emit-jobs FILE) for a scheduler
// (GNU parallel, a Slurm job array). DIR/sweep.json lists the runs and their values; the table
// and plots come from report/sweep_report.py (`convoy sweep --collect DIR`), which reads it and
// each run's summary.json.
#include <atomic>
#include <string>
#include <string_view>
#include <vector>

#include "convoy/run/plant_setup.hpp"
#include "convoy/scenario/overrides.hpp"

namespace convoy::launcher {

// At most this many runs in one sweep (a typo in a value list should not start a week of work).
inline constexpr std::size_t kMaxSweepRuns = 10000;

struct SweepAxis {
  std::string path;                 // a scenario field (scenario::CheckFieldPath)
  std::vector<std::string> values;  // at least one, no two the same
  bool operator==(const SweepAxis&) const = default;
};

// "FIELD=V1,V2,..." -> its axis. Throws std::invalid_argument naming what is wrong.
SweepAxis ParseSweepAxis(std::string_view text);

struct SweepRun {
  std::string name;  // "run-0001", ... (numbered from 1 in grid order)
  std::vector<scenario::FieldOverride> overrides;  // one per axis, in axis order
};

// The grid of `axes` (each field at most once). Throws std::invalid_argument for a repeated
// field, no axes, or more than kMaxSweepRuns runs.
std::vector<SweepRun> ExpandGrid(const std::vector<SweepAxis>& axes);

struct SweepOptions {
  std::string scenario_path;
  std::vector<SweepAxis> axes;
  std::string out_dir;
  int jobs = 1;  // runs at a time, >= 1
  run::PlantKind plant = run::PlantKind::kModel;
  std::string emit_jobs;      // non-empty: write the commands to this file instead of running them
  bool keep_records = false;  // each run's run.record (off: summary.json only)
  bool quiet = false;
};

// The command line of one run: `convoy_path sim SCENARIO --set ... --out DIR/runs/NAME ...`.
std::vector<std::string> SweepRunArgs(const std::string& convoy_path, const SweepOptions& options,
                                      const SweepRun& run);

// One command line as a POSIX shell word list (single-quoted where needed).
std::string ShellCommand(const std::vector<std::string>& args);

// Checks every point with the scenario loader, writes DIR/sweep.json, then runs the points
// (options.jobs at a time, each run's output in DIR/runs/NAME/sim.log) or writes their commands
// to options.emit_jobs. `convoy_path`: the convoy executable the runs use. Returns
// domain::ExitCode: kOk (every run finished), kBadInput (nothing started: the message is on
// stderr), kRunFailed (some run failed: named on stderr), kInterrupted (*interrupted was set:
// the running sims were stopped).
int RunSweep(const SweepOptions& options, const std::string& convoy_path,
             const std::atomic<bool>& interrupted);

}  // namespace convoy::launcher
