#pragma once
// `convoy launch`: a scenario as processes. One plant, one supervisor and one agent per robot
// (each its own DDS participant), plus a discovery server for large convoys (SIMPLE discovery
// fails near 100 participants per host, docs/architecture.md), and the recorder convoy-record.
// The plant writes the run's summary.json and ticks.csv, the recorder run.record; the launcher
// shows progress, injects the scenario's scripted faults, reports any process that dies, and
// stops everything cleanly (also on Ctrl-C), leaving no stray process and no stale
// shared-memory segment. What starts, with which command line: convoy/launcher/launch_plan.hpp.
#include <optional>
#include <string>

#include "convoy/run/plant_setup.hpp"

namespace convoy::launcher {

// A convoy this large on one host starts its agents in waves (LaunchOptions::agent_wave):
// 100 agents started at once on 2 cores starved discovery for minutes (agents found the
// supervisor 30 s late, their endpoints later still, and the agents' repairs made it worse).
inline constexpr int kPacedStartRobots = 32;
inline constexpr int kDefaultAgentWave = 16;
inline constexpr double kAgentWaveTimeoutS = 30.0;

struct LaunchOptions {
  std::string scenario_path;
  std::string out_dir;
  run::PlantKind plant = run::PlantKind::kBullet;
  std::optional<std::string> mode;  // "lockstep" | "realtime"; default: the scenario's
  std::optional<int> domain_id;     // default: a domain no other launch on the host holds
  std::string profiles_file;        // default: convoy::dds::ResolveProfilesFile()
  std::string discovery = "auto";   // "auto" | "simple" | "server"
  double timeout_s = 0.0;           // wall-clock limit; 0: 60 s + 1 s per robot + 20 x the duration
  bool quiet = false;
  bool record = true;  // start convoy-record (DIR/run.record); false: no record
  // Where the scenario's hosts run. "": everything on this host, as one (the hosts are only
  // names). "netns": each host in its own network namespace on this machine (root only).
  std::string hosts;
  // Run only this host's share of the scenario (a real multi-machine run: the same file on
  // every machine). Empty: every host's.
  std::string host;
  // A DDS Security keystore (`convoy security init`): every process of the launch joins secured
  // with its own identity of it. Empty: the scenario's security.keystore, else plain DDS.
  std::string keystore;
  // Serve the live view (the plant's convoy::view::ConvoyView) on view_address:view_port.
  bool view = false;
  int view_port = 8765;
  std::string view_address = "127.0.0.1";
  // Agents started at a time, each group once the previous group's agents have their
  // assignments (their statuses say so; at most kAgentWaveTimeoutS). Empty: kDefaultAgentWave when
  // every process runs on this host and there are more than kPacedStartRobots robots, else all at
  // once.
  std::optional<int> agent_wave;

  // Throws std::invalid_argument ("--mode: expected lockstep or realtime, got x").
  void Validate() const;
};

// Exit codes (convoy::domain::ExitCode): 0 the run completed (no robot lost that the scenario
// did not script), 1 the run failed or an agent died unexpectedly, 2 bad input, 130
// interrupted.
int RunLaunch(const LaunchOptions& options);

}  // namespace convoy::launcher
