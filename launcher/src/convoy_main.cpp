// `convoy`: the command line of the convoy framework.
//   convoy sim SCENARIO --out DIR      run a scenario in one process (no DDS)
//   convoy launch SCENARIO --out DIR   run it as processes: plant, supervisor, one agent per robot
//   convoy ctl list|remove|reinsert|set-formation   talk to a running convoy
//   convoy report DIR [DIR2 ...] --out OUT    the paper's figures and report.md from run records
//   convoy sweep SCENARIO --set FIELD=V1,V2 --out DIR   a grid of sims, one table and plots
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>

#include <CLI/CLI.hpp>
#include <atomic>
#include <cerrno>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "convoy/dds/dds_options.hpp"
#include "convoy/dds/discovery_service.hpp"
#include "convoy/dds/stop_signals.hpp"
#include "convoy/domain/dds_address.hpp"
#include "convoy/domain/exit_code.hpp"
#include "convoy/launcher/launch.hpp"
#include "convoy/launcher/netns.hpp"
#include "convoy/launcher/simulation.hpp"
#include "convoy/launcher/sweep.hpp"
#include "convoy/record/mcap_record.hpp"
#include "convoy/record/record_io.hpp"
#include "convoy/run/record_sink.hpp"
#include "convoy/run/run_account.hpp"
#include "convoy/run/run_summary.hpp"
#include "convoy/run/tick_csv.hpp"
#include "convoy/scenario/overrides.hpp"
#include "convoy/scenario/scenario.hpp"
#include "convoy/supervisor/ctl.hpp"
#include "process_group.hpp"

namespace {

namespace fs = std::filesystem;
using convoy::run::PlantKind;

using convoy::domain::ExitCode;
// `convoy report` runs report/run_report.py with the system interpreter: it has the
// Debian packages python3-matplotlib and python3-protobuf (a pyenv/venv python3 may not).
constexpr const char* kReportPython = "/usr/bin/python3";

struct ReportCommand {
  std::vector<std::string> run_dirs;
  std::string out_dir;
  bool write_csv = false;
};

struct SimCommand {
  std::string scenario_path;
  std::vector<std::string> overrides;  // --set FIELD=VALUE
  std::string out_dir;
  PlantKind plant = PlantKind::kModel;
  bool write_csv = true;
  bool write_record = true;
  bool quiet = false;
  bool report = false;
};

void AddSimCommand(CLI::App& app, SimCommand& sim) {
  CLI::App* cmd = app.add_subcommand(
      "sim",
      "Run a scenario in one process, without DDS: every robot runs the same agent core\n"
      "(observer + controller) as its agent process would, against the model plant of the\n"
      "paper's Eq. 2 (RK4, plant_substeps per control step) or the Bullet plant. Writes\n"
      "DIR/summary.json (the indices J per robot, see README), DIR/ticks.csv (one row per\n"
      "robot per tick: true pose, reference, true error, torques, disturbance estimate) and\n"
      "DIR/run.record (the same per tick, the scenario and the events, as crash-safe framed\n"
      "protobuf records), and prints the table of figures.");
  cmd->add_option("scenario", sim.scenario_path,
                  "scenario file (protobuf text, e.g. deploy/scenarios/paper-sim.pbtxt)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--out,-o", sim.out_dir, "output directory (created if missing)")->required();
  cmd->add_option("--set", sim.overrides,
                  "FIELD=VALUE: set a field of the scenario for this run (repeatable), named by\n"
                  "its path in the schema: robot_defaults.formation.d_m=0.5, controller.type=\n"
                  "SLIDING_MODE, robot[1].initial_pose.x_m=2 (the second robot block)")
      ->expected(1)  // one FIELD=... per --set: a scenario after it stays positional
      ->take_all();
  const std::map<std::string, PlantKind> plants{{"model", PlantKind::kModel},
                                                {"bullet", PlantKind::kBullet}};
  cmd->add_option("--plant", sim.plant, "plant: model (Eq. 2) or bullet (rigid bodies)")
      ->transform(CLI::CheckedTransformer(plants, CLI::ignore_case))
      ->default_str("model");
  cmd->add_flag("!--no-csv", sim.write_csv, "do not write ticks.csv");
  cmd->add_flag("--record,!--no-record", sim.write_record,
                "write run.record (default; --no-record: do not)");
  cmd->add_flag("--quiet,-q", sim.quiet, "print no progress and no table");
  cmd->add_flag("--report", sim.report,
                "at the end, run `convoy report` on DIR into DIR/report (needs the record)");
}

void AddReportCommand(CLI::App& app, ReportCommand& report) {
  CLI::App* cmd = app.add_subcommand(
      "report",
      "The paper's figures from run records: reads DIR/run.record and DIR/summary.json of\n"
      "each run and writes into OUT trajectories.png, errors_followers.png, errors_leader.png,\n"
      "torques.png, disturbances.png, indices.png and report.md (runs, events, the indices J\n"
      "recomputed from the record next to summary.json's); for a scenario with inclined\n"
      "platforms also trajectories_3d.png (the paths lifted onto the platforms' surface).\n"
      "Two or more runs are overlaid and compared. Runs report/run_report.py with\n"
      "/usr/bin/python3 (Debian packages python3-matplotlib, python3-protobuf). Exit status:\n"
      "the script's (0 done, 2 bad input).");
  cmd->add_option("dirs", report.run_dirs,
                  "run output directories (of `convoy sim` or `convoy launch`)")
      ->required()
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--out,-o", report.out_dir, "output directory (created if missing)")->required();
  cmd->add_flag("--csv", report.write_csv,
                "also write OUT/<run>_ticks.csv (one row per robot per tick, with units)");
}

// `convoy launch`, and `convoy view` (the same with the live view on, in real time by default).
void AddLaunchCommand(CLI::App& app, convoy::launcher::LaunchOptions& launch, bool& launch_report,
                      bool view) {
  const std::string what =
      view ? "Watch a scenario live: `convoy launch --view`, in real time unless --mode lockstep.\n"
             "Open http://127.0.0.1:8765/ in a browser for the built-in view (the convoy in the\n"
             "plane, the distance errors over time, the events), or connect Foxglove or\n"
             "Lichtblick to ws://127.0.0.1:8765 (docs/view.md). The run itself is `convoy\n"
             "launch`'s:\n"
           : "";
  const std::string run =
      "Run a scenario as processes: the plant (Bullet by default), the supervisor and one agent\n"
      "per robot, each its own Fast DDS participant, on a DDS domain no other launch on this\n"
      "host is using (plus a discovery server above 16 robots). Shows progress (sim time,\n"
      "real-time factor), injects the scenario's scripted faults (kill/stop/restart an agent),\n"
      "reports a process that dies at once, and stops everything on Ctrl-C. The plant writes\n"
      "DIR/summary.json and DIR/ticks.csv (as `convoy sim`, with the run's events), the\n"
      "recorder convoy-record DIR/run.record and run.mcap (its gap count goes into\n"
      "summary.json); each process logs to DIR/logs/. Exit status: 0 done, 1 failed or a robot\n"
      "lost that the scenario did not script, 2 bad input, 130 interrupted.";
  CLI::App* cmd = app.add_subcommand(view ? "view" : "launch", what + run);
  if (!view) {
    cmd->add_flag("--view", launch.view,
                  "serve the live view while the run goes (the plant serves it: the Foxglove\n"
                  "WebSocket protocol and a built-in page on --view-address:--view-port;\n"
                  "docs/view.md)");
  }
  cmd->add_option("--view-port", launch.view_port,
                  "the live view's TCP port (Foxglove's default 8765)")
      ->check(CLI::Range(1, 65535))
      ->capture_default_str();
  cmd->add_option("--view-address", launch.view_address,
                  "the address the live view listens on (0.0.0.0: every interface; the view has\n"
                  "no authentication)")
      ->check(CLI::ValidIPV4)
      ->capture_default_str();
  cmd->add_option("--agent-wave", launch.agent_wave,
                  "start the agents N at a time, each group once the previous one's agents have\n"
                  "their assignments (default: 16 above 32 robots all on this host, else all at\n"
                  "once)")
      ->check(CLI::Range(1, 1024));
  cmd->add_option("scenario", launch.scenario_path, "scenario file (protobuf text)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--out,-o", launch.out_dir, "output directory (created if missing)")->required();
  const std::map<std::string, PlantKind> plants{{"model", PlantKind::kModel},
                                                {"bullet", PlantKind::kBullet}};
  cmd->add_option("--plant", launch.plant, "plant: bullet (rigid bodies) or model (Eq. 2)")
      ->transform(CLI::CheckedTransformer(plants, CLI::ignore_case))
      ->default_str("bullet");
  cmd->add_option("--mode", launch.mode, "lockstep or realtime (default: the scenario's)")
      ->check(CLI::IsMember({"lockstep", "realtime"}));
  cmd->add_option("--domain", launch.domain_id, "DDS domain id (default: a free one)")
      ->check(CLI::Range(0, convoy::domain::kMaxDdsDomainId));
  cmd->add_option("--profiles-file", launch.profiles_file,
                  "Fast DDS XML profiles (default: deploy/dds/convoy_profiles.xml)");
  cmd->add_option("--discovery", launch.discovery,
                  "auto (as the scenario's dds.discovery says; AUTO: a server\n"
                  "above 16 robots), simple or server. The server: the scenario's\n"
                  "dds.discovery_server if set (started here if its host is 127.0.0.1\n"
                  "or localhost, else only connected to), else one started here on\n"
                  "127.0.0.1, port 11811 + the domain. Every process's participant\n"
                  "profile: the scenario's dds.profile if set (with a server, as its\n"
                  "client), else convoy_discovery_client with a server and\n"
                  "convoy_default without")
      ->check(CLI::IsMember({"auto", "simple", "server"}))
      ->default_str("auto");
  cmd->add_option("--timeout-s", launch.timeout_s,
                  "wall-clock limit of the run (default 60 s + 1 s per robot + 20 x the duration)")
      ->check(convoy::dds::FinitePositiveNumber());
  cmd->add_flag("--quiet,-q", launch.quiet, "print no progress and no table");
  cmd->add_flag("--record,!--no-record", launch.record,
                "start the recorder convoy-record for DIR/run.record (default; --no-record: do "
                "not)");
  cmd->add_flag("--report", launch_report,
                "at the end, run `convoy report` on DIR into DIR/report (from DIR/run.record)");
  cmd->add_option("--hosts", launch.hosts,
                  "netns: run each of the scenario's hosts in its own network namespace on this\n"
                  "machine (root only): veth links into one switch, UDP only, the discovery\n"
                  "server on the base station; the network faults (partition, packet_loss,\n"
                  "host_down) need it. Removed at the end (and by `convoy clean`)")
      ->check(CLI::IsMember({"netns"}));
  cmd->add_option("--secure", launch.keystore,
                  "run the convoy secured with DDS Security (authenticated, access-controlled,\n"
                  "encrypted): every process joins with its own identity of the keystore\n"
                  "KEYSTORE (`convoy security init KEYSTORE --robots N`); without it, the\n"
                  "scenario's security.keystore, and plain DDS without either")
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--host", launch.host,
                  "run only this host's share of the scenario (a real multi-machine run: the\n"
                  "same file on every machine; the base station's address from its host block\n"
                  "or dds.discovery_server)");
}

struct SweepCommand {
  convoy::launcher::SweepOptions options;
  std::vector<std::string> axes;  // --set FIELD=V1,V2,...
  std::string collect_dir;        // --collect DIR: the table and plots only
};

CLI::App* AddSweepCommand(CLI::App& app, SweepCommand& sweep) {
  CLI::App* cmd = app.add_subcommand(
      "sweep",
      "A parameter sweep: the grid of in-process sims (`convoy sim`) over scenario fields,\n"
      "each --set FIELD=V1,V2,... one axis (the first varies slowest), --jobs at a time. Every\n"
      "point is checked before anything runs. Writes DIR/sweep.json (the runs and their values),\n"
      "DIR/runs/run-NNNN/ (each run's summary.json and sim.log), and from them DIR/sweep.csv\n"
      "(every index J of every robot of every run), DIR/sweep.md (one row per run: the largest\n"
      "of each index over the robots) and DIR/plots/ (each index against each swept field).\n"
      "Larger sweeps: --emit-jobs FILE writes one command per run for a scheduler (GNU\n"
      "parallel, a Slurm job array) and runs nothing; `convoy sweep --collect DIR` then builds\n"
      "the table and plots from the finished runs. Exit status: 0 done, 1 a run failed (the\n"
      "others are in the table), 2 bad input (nothing ran), 130 interrupted.");
  cmd->add_option("scenario", sweep.options.scenario_path, "the base scenario file")
      ->check(CLI::ExistingFile);
  cmd->add_option("--set", sweep.axes,
                  "FIELD=V1,V2,...: an axis of the grid (repeatable), the field named by its path\n"
                  "in the scenario schema, e.g. robot_defaults.formation.d_m=0.3,0.4,0.5 or\n"
                  "controller.type=ADRC,SLIDING_MODE")
      ->expected(1)  // one FIELD=... per --set: a scenario after it stays positional
      ->take_all();
  cmd->add_option("--out,-o", sweep.options.out_dir, "output directory (created if missing)");
  cmd->add_option("--jobs,-j", sweep.options.jobs, "runs at a time (default: the cores)")
      ->check(CLI::Range(1, 1024));
  const std::map<std::string, PlantKind> plants{{"model", PlantKind::kModel},
                                                {"bullet", PlantKind::kBullet}};
  cmd->add_option("--plant", sweep.options.plant, "plant: model (Eq. 2) or bullet (rigid bodies)")
      ->transform(CLI::CheckedTransformer(plants, CLI::ignore_case))
      ->default_str("model");
  cmd->add_option("--emit-jobs", sweep.options.emit_jobs,
                  "write one command line per run to this file and run nothing");
  cmd->add_flag("--keep-records", sweep.options.keep_records,
                "keep each run's run.record (for `convoy report`; off: summary.json only)");
  cmd->add_option("--collect", sweep.collect_dir,
                  "build DIR's table and plots from its finished runs (after --emit-jobs)")
      ->check(CLI::ExistingDirectory);
  cmd->add_flag("--quiet,-q", sweep.options.quiet, "print no progress");
  const unsigned cores = std::thread::hardware_concurrency();
  sweep.options.jobs = cores == 0 ? 1 : static_cast<int>(cores);
  return cmd;
}

struct ToMcapCommand {
  std::string record_path;  // DIR/run.record
  std::string mcap_path;    // default: beside it, run.mcap
  bool force = false;
};

void AddToMcapCommand(CLI::App& app, ToMcapCommand& command) {
  CLI::App* cmd = app.add_subcommand(
      "to-mcap",
      "Convert a run record of the old format (DIR/run.record, as runs before run.mcap wrote\n"
      "alone) into MCAP (DIR/run.mcap beside it, the format convoy report and Foxglove read).\n"
      "A cut-off record converts up to its last whole entry (said on stderr). Exit status: 0\n"
      "converted, 1 a damaged entry (the entries before it are converted), 2 bad input.");
  cmd->add_option("record", command.record_path, "the run record (DIR/run.record)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--out,-o", command.mcap_path, "the MCAP file (default: run.mcap beside it)");
  cmd->add_flag("--force", command.force, "replace an existing MCAP file");
}

int RunToMcap(const ToMcapCommand& command) {
  namespace record = convoy::record;
  const fs::path out = command.mcap_path.empty() ? record::McapPathFor(command.record_path)
                                                 : fs::path(command.mcap_path);
  std::error_code error;
  if (fs::exists(out, error) && !command.force) {
    std::cerr << "convoy to-mcap: " << out.string() << " exists (--force replaces it)\n";
    return ExitCode::kBadInput;
  }
  try {
    record::RecordReader reader(command.record_path);
    record::McapRecordWriter writer(out);
    record::proto::Record entry;
    record::RecordReader::Status status;
    while ((status = reader.Next(entry)) == record::RecordReader::Status::kRecord) {
      writer.Write(entry);
    }
    writer.Close();
    std::cout << "convoy to-mcap: wrote " << out.string() << " (" << reader.entries_read()
              << " entries)\n";
    if (status == record::RecordReader::Status::kEnd) return ExitCode::kOk;
    std::cerr << "convoy to-mcap: " << reader.error() << "; converted the " << reader.entries_read()
              << " whole entries before it\n";
    return status == record::RecordReader::Status::kTruncated ? ExitCode::kOk
                                                              : ExitCode::kRunFailed;
  } catch (const std::exception& failure) {
    std::cerr << "convoy to-mcap: " << failure.what() << "\n";
    return ExitCode::kRunFailed;
  }
}

void AddCleanCommand(CLI::App& app) {
  app.add_subcommand("clean",
                     "Remove what dead convoy launchers left: their network namespaces (and the\n"
                     "processes still in them; `convoy launch --hosts netns` names them\n"
                     "convoy-<launcher pid>-<host>) and Fast DDS shared-memory segments of dead\n"
                     "participants. Never touches a live launch or a namespace not convoy's.");
}

int RunClean() {
  const int removed = convoy::launcher::CleanStaleNetworks(std::cout);
  std::cout << "convoy clean: removed " << removed << " network namespace"
            << (removed == 1 ? "" : "s") << " of dead launchers\n";
  if (!convoy::launcher::CleanDdsSharedMemory()) {
    std::cerr << "convoy clean: 'fastdds shm clean' failed\n";
    return ExitCode::kRunFailed;
  }
  return ExitCode::kOk;
}

// Runs the Python script `script` of `command` ("convoy report") with `script_args` and
// returns its exit status (128 + signal if it was killed).
// A file of the source or build tree this binary was built from (`built`), else its installed
// copy at PREFIX/share/convoy/`installed` beside PREFIX/bin/convoy (the Debian package).
std::string BuiltOrInstalled(const std::string& built, const std::string& installed) {
  std::error_code error;
  if (fs::exists(built, error)) return built;
  const fs::path self = fs::read_symlink("/proc/self/exe", error);
  if (error) return built;
  const fs::path beside = self.parent_path().parent_path() / "share" / "convoy" / installed;
  return fs::exists(beside, error) ? beside.string() : built;
}

int RunPythonScript(const std::string& command, const std::string& built_script,
                    const std::vector<std::string>& script_args) {
  const std::string script =
      BuiltOrInstalled(built_script, fs::path(built_script).parent_path().filename() /
                                         fs::path(built_script).filename());
  if (access(kReportPython, X_OK) != 0) {
    std::cerr << command << ": " << kReportPython
              << " not found: install the Debian packages python3, python3-matplotlib and "
                 "python3-protobuf (apt-get install python3-matplotlib python3-protobuf)\n";
    return ExitCode::kBadInput;
  }
  if (!fs::is_regular_file(script)) {
    std::cerr << command << ": its script " << script << " does not exist\n";
    return ExitCode::kBadInput;
  }
  std::vector<std::string> args{kReportPython, script};
  args.insert(args.end(), script_args.begin(), script_args.end());
  std::vector<char*> argv;
  for (std::string& arg : args) argv.push_back(arg.data());
  argv.push_back(nullptr);
  std::cout.flush();
  const pid_t pid = fork();
  if (pid < 0) {
    std::perror((command + ": fork").c_str());
    return ExitCode::kRunFailed;
  }
  if (pid == 0) {
    convoy::dds::RestoreSignalMaskForExec();
    execv(kReportPython, argv.data());
    std::perror((command + ": exec /usr/bin/python3").c_str());
    _exit(127);
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) {
      std::perror((command + ": waitpid").c_str());
      return ExitCode::kRunFailed;
    }
  }
  if (WIFEXITED(status)) {
    const int code = WEXITSTATUS(status);
    // The script reports a missing module itself; this covers an interpreter that fails
    // before it runs.
    if (code == 127) std::cerr << command << ": could not run " << kReportPython << "\n";
    return code;
  }
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return ExitCode::kRunFailed;
}

int RunReport(const ReportCommand& report) {
  std::vector<std::string> args = report.run_dirs;
  args.insert(args.end(), {"--out", report.out_dir, "--python-dir",
                           BuiltOrInstalled(CONVOY_PYTHON_DIR, "python")});
  if (report.write_csv) args.emplace_back("--csv");
  return RunPythonScript("convoy report", CONVOY_REPORT_SCRIPT, args);
}

// `convoy security ...`: everything after "security" goes to security/convoy_security.py
// (its own --help).
CLI::App* AddSecurityCommand(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand(
      "security",
      "DDS Security keystores: `convoy security init DIR --robots N` (an identity CA, a\n"
      "separate permissions CA, signed governance, a certificate, key and signed permissions\n"
      "per participant), `add-robot DIR ID`, `status DIR`. `convoy security --help` for more.\n"
      "Runs security/convoy_security.py with /usr/bin/python3 (and the openssl command).");
  cmd->prefix_command();
  cmd->set_help_flag();
  return cmd;
}

std::atomic<bool> g_sweep_interrupted{false};

void OnSweepInterrupt(int) { g_sweep_interrupted = true; }

int CollectSweep(const std::string& dir) {
  return RunPythonScript("convoy sweep", CONVOY_SWEEP_SCRIPT, {dir});
}

int RunSweepCommand(SweepCommand& sweep) {
  if (!sweep.collect_dir.empty()) {
    if (!sweep.options.scenario_path.empty() || !sweep.axes.empty() ||
        !sweep.options.out_dir.empty() || !sweep.options.emit_jobs.empty()) {
      std::cerr << "convoy sweep: --collect DIR takes no scenario, --set, --out or --emit-jobs\n";
      return ExitCode::kBadInput;
    }
    return CollectSweep(sweep.collect_dir);
  }
  if (sweep.options.scenario_path.empty() || sweep.options.out_dir.empty()) {
    std::cerr << "convoy sweep: expected SCENARIO --set FIELD=V1,V2,... --out DIR (or --collect "
                 "DIR); see convoy sweep --help\n";
    return ExitCode::kBadInput;
  }
  try {
    for (const std::string& text : sweep.axes) {
      sweep.options.axes.push_back(convoy::launcher::ParseSweepAxis(text));
    }
  } catch (const std::exception& error) {
    std::cerr << "convoy sweep: " << error.what() << "\n";
    return ExitCode::kBadInput;
  }
  std::error_code error;
  const fs::path self = fs::read_symlink("/proc/self/exe", error);
  if (error) {
    std::cerr << "convoy sweep: cannot find this executable (/proc/self/exe): " << error.message()
              << "\n";
    return ExitCode::kRunFailed;
  }
  struct sigaction action {};
  action.sa_handler = OnSweepInterrupt;  // no SA_RESTART: the wait for a run wakes up
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
  const int code = convoy::launcher::RunSweep(sweep.options, self.string(), g_sweep_interrupted);
  if (code == ExitCode::kBadInput || code == ExitCode::kInterrupted ||
      !sweep.options.emit_jobs.empty()) {
    return code;
  }
  const int collected = CollectSweep(sweep.options.out_dir);
  return code != ExitCode::kOk ? code : collected;
}

int RunSim(const SimCommand& sim) {
  if (sim.report && !sim.write_record) {
    std::cerr << "convoy sim: --report needs the run record (drop --no-record)\n";
    return ExitCode::kBadInput;
  }
  convoy::scenario::Scenario scenario;
  try {
    std::vector<convoy::scenario::FieldOverride> overrides;
    for (const std::string& text : sim.overrides) {
      overrides.push_back(convoy::scenario::ParseFieldOverride(text));
    }
    scenario = convoy::scenario::LoadScenarioWith(sim.scenario_path, overrides);
  } catch (const std::exception& error) {
    std::cerr << "convoy sim: " << error.what() << "\n";
    return ExitCode::kBadInput;
  }
  for (const convoy::scenario::RobotConfig& robot : scenario.robots) {
    if (robot.driver && !sim.quiet) {
      std::cerr << "convoy sim: robot " << robot.id
                << " has a motor driver: the in-process sim applies its agent's torques "
                   "directly (the hardware-in-the-loop path runs in convoy launch)\n";
    }
  }
  const fs::path out_dir(sim.out_dir);
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) {
    std::cerr << "convoy sim: cannot create output directory " << out_dir << ": " << ec.message()
              << "\n";
    return ExitCode::kBadInput;
  }
  try {
    std::unique_ptr<convoy::run::TickCsvWriter> csv;
    std::unique_ptr<convoy::run::RecordSink> record;
    std::unique_ptr<convoy::run::ProgressLine> progress;
    convoy::launcher::SimulationOptions options;
    options.plant = sim.plant;
    if (sim.write_csv) {
      csv = std::make_unique<convoy::run::TickCsvWriter>(out_dir / "ticks.csv");
      options.sinks.push_back(csv.get());
    }
    if (sim.write_record) {
      record = std::make_unique<convoy::run::RecordSink>(out_dir / "run.record", scenario,
                                                         sim.plant, "sim");
      options.sinks.push_back(record.get());
    }
    if (!sim.quiet) {
      progress = std::make_unique<convoy::run::ProgressLine>("sim", scenario.duration_s);
      options.sinks.push_back(progress.get());
    }
    convoy::run::RunSummary summary = convoy::launcher::RunSimulation(scenario, options);
    if (record) summary.recording = record->Recording();
    convoy::run::WriteSummaryJson(summary, out_dir / "summary.json");
    if (!sim.quiet) {
      convoy::run::PrintSummaryTable(summary, std::cout);
      std::cout << "wrote " << (out_dir / "summary.json").string()
                << (csv ? ", " + (out_dir / "ticks.csv").string() : std::string())
                << (record ? ", " + (out_dir / "run.record").string() : std::string()) << "\n";
    }
  } catch (const std::exception& error) {
    std::cerr << "convoy sim: " << error.what() << "\n";
    return ExitCode::kRunFailed;
  }
  if (sim.report) {
    ReportCommand report;
    report.run_dirs = {out_dir.string()};
    report.out_dir = (out_dir / "report").string();
    return RunReport(report);
  }
  return ExitCode::kOk;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "convoy: leader-follower formations of omnidirectional robots (GPIO observer + ADRC,\n"
      "Ramirez-Neria et al. 2023). Run `convoy <command> --help` for each command."};
  app.require_subcommand(1);
  SimCommand sim;
  AddSimCommand(app, sim);
  convoy::launcher::LaunchOptions launch;
  bool launch_report = false;
  AddLaunchCommand(app, launch, launch_report, false);
  convoy::launcher::LaunchOptions view;
  bool view_report = false;
  AddLaunchCommand(app, view, view_report, true);
  int ctl_exit_code = 0;
  convoy::supervisor::AddCtlCommand(app, ctl_exit_code);
  ReportCommand report;
  AddReportCommand(app, report);
  AddCleanCommand(app);
  ToMcapCommand to_mcap;
  AddToMcapCommand(app, to_mcap);
  SweepCommand sweep;
  AddSweepCommand(app, sweep);
  CLI::App* security = AddSecurityCommand(app);
  int discovery_exit_code = 0;
  convoy::dds::AddDiscoveryCommand(app, discovery_exit_code);
  if (const std::optional<int> exit_code = convoy::dds::ParseCommandLine(app, argc, argv)) {
    return *exit_code;
  }
  if (app.got_subcommand("ctl")) return ctl_exit_code;
  if (app.got_subcommand("discovery")) return discovery_exit_code;
  if (app.got_subcommand("sim")) return RunSim(sim);
  if (app.got_subcommand("security")) {
    return RunPythonScript("convoy security", CONVOY_SECURITY_SCRIPT, security->remaining());
  }
  const auto run_launch = [](const char* command, convoy::launcher::LaunchOptions& options,
                             bool with_report) {
    if (with_report && !options.record) {
      std::cerr << command << ": --report needs the run record (drop --no-record)\n";
      return static_cast<int>(ExitCode::kBadInput);
    }
    const int code = convoy::launcher::RunLaunch(options);
    if (code != 0 || !with_report) return code;
    ReportCommand report;
    report.run_dirs = {options.out_dir};
    report.out_dir = (fs::path(options.out_dir) / "report").string();
    return RunReport(report);
  };
  if (app.got_subcommand("launch")) return run_launch("convoy launch", launch, launch_report);
  if (app.got_subcommand("view")) {
    view.view = true;
    if (!view.mode) view.mode = "realtime";
    return run_launch("convoy view", view, view_report);
  }
  if (app.got_subcommand("report")) return RunReport(report);
  if (app.got_subcommand("clean")) return RunClean();
  if (app.got_subcommand("to-mcap")) return RunToMcap(to_mcap);
  if (app.got_subcommand("sweep")) return RunSweepCommand(sweep);
  return ExitCode::kBadInput;
}
