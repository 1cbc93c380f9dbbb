#pragma once
// The exit status of every convoy process: the `convoy` command line (sim, launch, ctl, report)
// and its children convoy-plant, convoy-agent, convoy-supervisor and convoy-record. A launcher,
// a script or a test reads a child's status with this one table.
namespace convoy::domain {

// Unscoped on purpose: main() returns int, and the plant also exits with 128 + the number of
// the signal that stopped it (143 after SIGTERM), which is not one of these. Write it qualified
// (ExitCode::kBadInput) all the same.
enum ExitCode : int {
  // Done: the run completed, the command did what it was asked, or the process was told to
  // stop (SIGINT/SIGTERM) and stopped cleanly as part of a launch's shutdown.
  kOk = 0,
  // The run failed: DDS setup, a startup timeout, output not written, a process of the launch
  // died, or an agent was lost that the scenario did not script.
  kRunFailed = 1,
  // Bad input, nothing was started: the command line, the scenario file (the message names
  // file:line:column and the field) or the output directory.
  kBadInput = 2,
  // Interrupted (128 + SIGINT): the run was cut short; what was written so far is kept.
  kInterrupted = 130,
};

}  // namespace convoy::domain
