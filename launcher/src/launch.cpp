#include "convoy/launcher/launch.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <iostream>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "convoy/dds/edge.hpp"
#include "convoy/dds/stop_signals.hpp"
#include "convoy/scenario/scenario.hpp"

namespace convoy::launcher {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

constexpr int kExitOk = 0, kExitFailed = 1, kExitBadInput = 2, kExitInterrupted = 130;
// Above this many robots the launch uses a discovery server ("auto"): SIMPLE discovery
// matched only 2 of 100 readers within 20 s on a 2-core host (docs/architecture.md, "Measured facts").
constexpr int kDiscoveryServerAboveRobots = 16;
// After the last tick the plant waits this long for the recorder's account of run.record
// (ticks, gaps per robot) for summary.json. The recorder gives it about 0.5 s after the end.
constexpr int kRecorderSummaryWaitS = 10;

struct Child {
  enum class Kind { kDiscovery, kSupervisor, kAgent, kPlant, kRecorder };
  Kind kind;
  std::string name;  // "plant", "supervisor", "agent 5", "discovery server", "recorder"
  int robot_id = 0;
  std::vector<std::string> argv;
  fs::path log;
  pid_t pid = -1;
  bool running = false;
  bool stopped = false;          // SIGSTOP'd by a fault
  bool killed_by_fault = false;  // a scripted kill: its death is expected
  int last_status = 0;
};

std::string DescribeStatus(int status) {
  if (WIFEXITED(status)) return "exit status " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) {
    return std::string("killed by signal ") + std::to_string(WTERMSIG(status)) + " (" +
           strsignal(WTERMSIG(status)) + ")";
  }
  return "status " + std::to_string(status);
}

// fork + exec: the child gets its own process group (a terminal Ctrl-C reaches the launcher
// only, which then stops the children in order), dies with the launcher (PR_SET_PDEATHSIG),
// and writes stdout and stderr to its log. Only async-signal-safe calls between fork and exec.
bool Spawn(Child& child) {
  std::vector<char*> argv;
  for (std::string& arg : child.argv) argv.push_back(arg.data());
  argv.push_back(nullptr);
  const std::string log = child.log.string();
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid < 0) return false;
  if (pid == 0) {
    setpgid(0, 0);
    prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (getppid() != parent) _exit(127);
    const int null_fd = open("/dev/null", O_RDONLY);
    const int log_fd = open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    if (null_fd >= 0) dup2(null_fd, STDIN_FILENO);
    if (log_fd >= 0) {
      dup2(log_fd, STDOUT_FILENO);
      dup2(log_fd, STDERR_FILENO);
    }
    execv(argv[0], argv.data());
    _exit(127);
  }
  child.pid = pid;
  child.running = true;
  child.stopped = false;
  return true;
}

fs::path BinaryDir() {
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::current_path() : self.parent_path();
}

class Launch {
 public:
  Launch(const LaunchOptions& options, scenario::Scenario scenario)
      : options_(options), scenario_(std::move(scenario)) {}

  int Run();

 private:
  bool Prepare(std::string* error);
  void StartParticipant();
  void Publish(const std::string& kind, int robot_id, const std::string& detail);
  void Report(const std::string& line);
  void ReapChildren();
  void InjectFaults(double sim_time_s);
  void ShowProgress(const msg::PlantStatus& status, bool force);
  void StopAll();
  fs::path RecorderReadyFile() const;
  void WaitForRecorder();
  void StopKinds(std::initializer_list<Child::Kind> kinds);
  Child* AgentChild(int robot_id);

  LaunchOptions options_;
  scenario::Scenario scenario_;
  fs::path out_dir_, bin_dir_;
  int domain_id_ = 0;
  std::string participant_profile_ = "convoy_default";
  std::optional<dds::DomainClaim> domain_claim_;  // held for the launch's lifetime
  std::vector<Child> children_;
  std::vector<bool> fault_done_;
  struct PendingContinue {
    double at_s;
    int robot_id;
  };
  std::vector<PendingContinue> pending_continues_;
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Writer<msg::RunEvent>> events_;
  std::unique_ptr<dds::Reader<msg::PlantStatus>> plant_status_;
  std::int64_t last_stamp_ns_ = -1;
  bool tty_ = false;
  const std::atomic<bool>& interrupted_ = dds::StopOnSignals();  // SIGINT or SIGTERM came
  bool plant_finished_ = false;
  bool run_failed_ = false;
  bool recorder_lost_ = false;
  std::set<int> unexpected_losses_;
  Clock::time_point last_progress_{};
};

Child* Launch::AgentChild(int robot_id) {
  for (Child& c : children_) {
    if (c.kind == Child::Kind::kAgent && c.robot_id == robot_id) return &c;
  }
  return nullptr;
}

bool Launch::Prepare(std::string* error) {
  out_dir_ = options_.out_dir;
  std::error_code ec;
  fs::create_directories(out_dir_ / "logs", ec);
  if (ec) {
    *error = "cannot create " + (out_dir_ / "logs").string() + ": " + ec.message();
    return false;
  }
  fs::remove(RecorderReadyFile(), ec);  // from an earlier run into the same directory
  bin_dir_ = BinaryDir();
  for (const char* tool : {"convoy-plant", "convoy-agent", "convoy-supervisor", "convoy-record"}) {
    if (access((bin_dir_ / tool).c_str(), X_OK) != 0) {
      *error = "expected the executable " + (bin_dir_ / tool).string() +
               " beside convoy (build all targets: cmake --build --preset default)";
      return false;
    }
  }
  // Domain: as asked, else the scenario's if free, else the first free one.
  if (options_.domain_id) {
    domain_id_ = *options_.domain_id;
    if (domain_id_ < 0 || domain_id_ > 232) {
      *error = "--domain: expected 0..232, got " + std::to_string(domain_id_);
      return false;
    }
    domain_claim_ = dds::DomainClaim::TryClaim(static_cast<std::uint32_t>(domain_id_));
    if (!domain_claim_) {
      *error = "DDS domain " + std::to_string(domain_id_) +
               " is held by another launch or test on this host";
      return false;
    }
  } else {
    try {
      domain_claim_ =
          dds::DomainClaim::ClaimFree(0, 232, static_cast<std::uint32_t>(scenario_.dds.domain_id));
    } catch (const std::exception& e) {
      *error = e.what();
      return false;
    }
    domain_id_ = static_cast<int>(domain_claim_->domain_id());
  }
  options_.profiles_file = dds::ResolveProfilesFile(options_.profiles_file);

  const int robots = static_cast<int>(scenario_.robots.size());
  bool use_server = options_.discovery == "server";
  if (options_.discovery == "auto") {
    use_server = scenario_.dds.discovery == scenario::DdsConfig::Discovery::kServer ||
                 (scenario_.dds.discovery == scenario::DdsConfig::Discovery::kAuto &&
                  robots > kDiscoveryServerAboveRobots);
  }
  const std::string common_scenario = fs::absolute(options_.scenario_path).string();
  auto dds_args = [&](std::vector<std::string> argv) {
    for (std::string arg :
         {std::string("--domain"), std::to_string(domain_id_), std::string("--profiles-file"),
          options_.profiles_file, std::string("--participant-profile"), participant_profile_}) {
      argv.push_back(std::move(arg));
    }
    return argv;
  };
  if (use_server) {
    // One server per launch, on a port of its own; every participant (the launcher's too)
    // finds it through ROS_DISCOVERY_SERVER.
    const int port = 11811 + domain_id_;
    const std::string server = "127.0.0.1:" + std::to_string(port);
    setenv("ROS_DISCOVERY_SERVER", server.c_str(), 1);
    Child discovery{Child::Kind::kDiscovery,
                    "discovery server",
                    0,
                    {"/usr/bin/fast-discovery-server", "-i", "0", "-l", "127.0.0.1", "-p",
                     std::to_string(port)},
                    out_dir_ / "logs" / "discovery-server.log"};
    children_.push_back(std::move(discovery));
  } else {
    unsetenv("ROS_DISCOVERY_SERVER");
  }
  // Starting N processes on a small host takes time: the supervisor's grace before it declares
  // a never-seen robot lost, and the plant's wait for tick 0, grow with N.
  const std::string startup_grace_s = std::to_string(10 + robots / 2);
  // Large convoys load the host enough for status liveliness to flap: a lost robot then rejoins
  // only after one liveliness lease of life, instead of re-chaining its neighbours on every
  // flap (a wall-clock hold: in a fast lockstep run it spans several seconds of sim time).
  const std::string rejoin_hold_s =
      robots > kDiscoveryServerAboveRobots
          ? std::to_string(static_cast<double>(dds::kStatusLivelinessLeaseMs) / 1000.0)
          : std::string("0");
  const std::string startup_timeout_s = std::to_string(30 + robots);
  children_.push_back(
      {Child::Kind::kSupervisor, "supervisor", 0,
       dds_args({(bin_dir_ / "convoy-supervisor").string(), "--scenario", common_scenario,
                 "--startup-grace-s", startup_grace_s, "--rejoin-hold-s", rejoin_hold_s}),
       out_dir_ / "logs" / "supervisor.log"});
  // The recorder (DIR/run.record) starts before the plant, so that it sees tick 0, and stops
  // last (StopAll), so that it has every answer of the last tick before it writes its footer.
  if (options_.record) {
    children_.push_back(
        {Child::Kind::kRecorder, "recorder", 0,
         dds_args({(bin_dir_ / "convoy-record").string(), "--scenario", common_scenario, "--out",
                   (fs::absolute(out_dir_) / "run.record").string(), "--plant",
                   run::ToString(options_.plant), "--ready-file", RecorderReadyFile().string()}),
         out_dir_ / "logs" / "recorder.log"});
  } else if (fs::remove(out_dir_ / "run.record", ec)) {
    // An earlier run's record beside this run's summary would be taken for this run's.
    std::cerr << "convoy launch: --no-record: removed the earlier run's "
              << (out_dir_ / "run.record").string() << "\n";
  }
  for (const scenario::RobotConfig& robot : scenario_.robots) {
    children_.push_back({Child::Kind::kAgent, "agent " + std::to_string(robot.id), robot.id,
                         dds_args({(bin_dir_ / "convoy-agent").string(), "--robot-id",
                                   std::to_string(robot.id), "--scenario", common_scenario}),
                         out_dir_ / "logs" / ("agent-" + std::to_string(robot.id) + ".log")});
  }
  std::vector<std::string> plant =
      dds_args({(bin_dir_ / "convoy-plant").string(), "--scenario", common_scenario, "--plant",
                run::ToString(options_.plant), "--out", fs::absolute(out_dir_).string(),
                "--summary-mode", "launch", "--startup-timeout-s", startup_timeout_s,
                "--recorder-wait-s", std::to_string(options_.record ? kRecorderSummaryWaitS : 0)});
  if (options_.mode) {
    plant.push_back("--mode");
    plant.push_back(*options_.mode);
  }
  children_.push_back(
      {Child::Kind::kPlant, "plant", 0, std::move(plant), out_dir_ / "logs" / "plant.log"});
  fault_done_.assign(scenario_.faults.size(), false);
  return true;
}

void Launch::StartParticipant() {
  dds::ParticipantConfig config;
  config.domain_id = static_cast<std::uint32_t>(domain_id_);
  config.profiles_file = options_.profiles_file;
  config.participant_profile = participant_profile_;
  config.name = "convoy-launch";
  participant_ = std::make_unique<dds::Participant>(config);
  events_ = std::make_unique<dds::Writer<msg::RunEvent>>(*participant_);
  plant_status_ = std::make_unique<dds::Reader<msg::PlantStatus>>(*participant_);
}

void Launch::Publish(const std::string& kind, int robot_id, const std::string& detail) {
  msg::RunEvent event;
  event.stamp_ns(last_stamp_ns_);
  event.kind(kind);
  event.robot_id(static_cast<std::uint32_t>(robot_id));
  event.detail(detail);
  if (events_ && !events_->Write(event)) Report("could not publish event " + kind);
}

void Launch::Report(const std::string& line) {
  if (tty_) std::fprintf(stderr, "\r%78s\r", "");
  std::fprintf(stderr, "convoy launch: %s\n", line.c_str());
}

void Launch::ReapChildren() {
  for (Child& child : children_) {
    if (!child.running) continue;
    int status = 0;
    const pid_t done = waitpid(child.pid, &status, WNOHANG);
    if (done != child.pid) continue;
    child.running = false;
    child.last_status = status;
    const std::string how = DescribeStatus(status);
    switch (child.kind) {
      case Child::Kind::kPlant:
        if (WIFEXITED(status) && WEXITSTATUS(status) == 0) {
          plant_finished_ = true;
        } else {
          Report("the plant died (" + how + "): the run ends; see " + child.log.string());
          run_failed_ = true;
        }
        break;
      case Child::Kind::kSupervisor:
      case Child::Kind::kDiscovery:
        if (!plant_finished_) {
          Report("the " + child.name + " died (" + how + "): the run ends; see " +
                 child.log.string());
          run_failed_ = true;
        }
        break;
      case Child::Kind::kRecorder:
        // A lost recorder costs the record, not the run: reported, and the run goes on (the
        // launch's exit code does not change; run.record ends at its last whole entry). Exit 0:
        // it saw the plant finish and wrote its footer.
        if (!(WIFEXITED(status) && WEXITSTATUS(status) == 0)) {
          Report("the recorder died (" + how + "): the run goes on without a complete " +
                 (out_dir_ / "run.record").string() + "; see " + child.log.string());
          Publish(dds::kEventRecorderDied, 0, "recorder " + how);
          recorder_lost_ = true;
        }
        break;
      case Child::Kind::kAgent:
        if (child.killed_by_fault) break;  // scripted: reported when injected
        Report(child.name + " died (" + how + "): robot " + std::to_string(child.robot_id) +
               " is lost from the convoy; see " + child.log.string());
        Publish("process_died", child.robot_id, child.name + " " + how);
        unexpected_losses_.insert(child.robot_id);
        break;
    }
  }
}

void Launch::InjectFaults(double sim_time_s) {
  for (std::size_t i = 0; i < scenario_.faults.size(); ++i) {
    const scenario::Fault& fault = scenario_.faults[i];
    if (fault_done_[i] || sim_time_s < fault.at_s) continue;
    fault_done_[i] = true;
    Child* agent = AgentChild(fault.robot_id);
    if (agent == nullptr) continue;
    std::ostringstream at;
    at << "at t = " << fault.at_s << " s";
    switch (fault.kind) {
      case scenario::Fault::Kind::kKill:
        if (agent->running) {
          agent->killed_by_fault = true;
          kill(agent->pid, SIGKILL);
          Report("fault: killed " + agent->name + " " + at.str());
          Publish("fault_kill", fault.robot_id, "scripted kill " + at.str());
        }
        break;
      case scenario::Fault::Kind::kStop:
        if (agent->running && !agent->stopped) {
          kill(agent->pid, SIGSTOP);
          agent->stopped = true;
          pending_continues_.push_back({fault.at_s + fault.duration_s, fault.robot_id});
          Report("fault: stopped " + agent->name + " " + at.str() + " for " +
                 std::to_string(fault.duration_s) + " s");
          Publish("fault_stop", fault.robot_id, "scripted stop " + at.str());
        }
        break;
      case scenario::Fault::Kind::kRestart:
        if (!agent->running) {
          agent->killed_by_fault = false;
          if (Spawn(*agent)) {
            Report("fault: restarted " + agent->name + " " + at.str());
            Publish("fault_restart", fault.robot_id, "scripted restart " + at.str());
            unexpected_losses_.erase(fault.robot_id);
          } else {
            Report("could not restart " + agent->name + ": " + std::strerror(errno));
            run_failed_ = true;
          }
        }
        break;
    }
  }
  for (auto it = pending_continues_.begin(); it != pending_continues_.end();) {
    Child* agent = AgentChild(it->robot_id);
    if (sim_time_s >= it->at_s && agent != nullptr) {
      if (agent->running) kill(agent->pid, SIGCONT);
      agent->stopped = false;
      Report("fault: continued " + agent->name);
      Publish("fault_continue", it->robot_id, "scripted continue");
      it = pending_continues_.erase(it);
    } else {
      ++it;
    }
  }
}

void Launch::ShowProgress(const msg::PlantStatus& status, bool force) {
  if (options_.quiet) return;
  const auto now = Clock::now();
  const auto period = tty_ ? std::chrono::milliseconds(200) : std::chrono::milliseconds(5000);
  if (!force && now - last_progress_ < period) return;
  last_progress_ = now;
  std::fprintf(stderr, "%slaunch t = %6.1f / %.1f s  (%.1fx real time, %llu deadline misses)%s",
               tty_ ? "\r" : "", static_cast<double>(status.stamp_ns()) * 1e-9, status.duration_s(),
               status.real_time_factor(), static_cast<unsigned long long>(status.deadline_misses()),
               tty_ ? "" : "\n");
}

fs::path Launch::RecorderReadyFile() const {
  return fs::absolute(out_dir_) / "logs" / "recorder.ready";
}

// The plant starts once the recorder has matched every agent's torque writer (best-effort
// samples sent before a match never reach it). A missed SPDP/EDP exchange at startup took the
// recorder ~6 s to match an agent (5001 gaps in 6000 ticks) without this wait. Bounded: a
// recorder that is not ready in time (or died) is reported and the run goes on.
void Launch::WaitForRecorder() {
  if (!options_.record) return;
  std::error_code ec;
  const auto deadline =
      Clock::now() + std::chrono::seconds(10 + static_cast<int>(scenario_.robots.size()) / 2);
  while (!fs::exists(RecorderReadyFile(), ec)) {
    ReapChildren();
    if (recorder_lost_ || interrupted_.load()) return;
    if (Clock::now() > deadline) {
      Report("the recorder did not match every agent in time: starting the plant anyway (" +
             (out_dir_ / "run.record").string() + " may have gaps at the start)");
      return;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

void Launch::StopAll() {
  // Plant, agents and supervisor first; then the recorder (SIGTERM: it writes its footer once
  // everything it records has stopped); the discovery server last.
  StopKinds({Child::Kind::kPlant, Child::Kind::kAgent, Child::Kind::kSupervisor});
  StopKinds({Child::Kind::kRecorder});
  StopKinds({Child::Kind::kDiscovery});
}

void Launch::StopKinds(std::initializer_list<Child::Kind> kinds) {
  for (Child::Kind kind : kinds) {
    for (Child& child : children_) {
      if (child.kind != kind || !child.running) continue;
      if (child.stopped) kill(child.pid, SIGCONT);
      kill(child.pid, SIGTERM);
    }
  }
  const auto deadline = Clock::now() + std::chrono::seconds(5);
  for (Child& child : children_) {
    if (std::find(kinds.begin(), kinds.end(), child.kind) == kinds.end()) continue;
    while (child.running) {
      int status = 0;
      const pid_t done = waitpid(child.pid, &status, WNOHANG);
      if (done == child.pid || (done < 0 && errno == ECHILD)) {
        child.running = false;
        if (done == child.pid && child.kind == Child::Kind::kRecorder && !recorder_lost_ &&
            !(WIFEXITED(status) && WEXITSTATUS(status) == 0)) {
          Report("the recorder ended with " + DescribeStatus(status) + ": " +
                 (out_dir_ / "run.record").string() + " may be incomplete; see " +
                 child.log.string());
        }
        break;
      }
      if (Clock::now() > deadline) {
        kill(child.pid, SIGKILL);
        waitpid(child.pid, &status, 0);
        Report(child.name + " did not stop within 5 s of SIGTERM: killed");
        child.running = false;
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }
}

int Launch::Run() {
  tty_ = isatty(STDERR_FILENO) != 0;
  std::string error;
  if (!Prepare(&error)) {
    std::cerr << "convoy launch: " << error << "\n";
    return kExitBadInput;
  }
  if (!options_.quiet) {
    std::cerr << "convoy launch: " << scenario_.name << ", " << scenario_.robots.size()
              << " robots, DDS domain " << domain_id_
              << (std::getenv("ROS_DISCOVERY_SERVER") ? ", discovery server "
                                                      : ", SIMPLE discovery")
              << (std::getenv("ROS_DISCOVERY_SERVER") ? std::getenv("ROS_DISCOVERY_SERVER") : "")
              << "; logs in " << (out_dir_ / "logs").string() << "\n";
  }
  const double timeout_s =
      options_.timeout_s > 0.0
          ? options_.timeout_s
          : 60.0 + static_cast<double>(scenario_.robots.size()) + 20.0 * scenario_.duration_s;
  const auto started = Clock::now();
  int exit_code = kExitOk;
  try {
    for (Child& child : children_) {
      if (child.kind == Child::Kind::kDiscovery || child.kind == Child::Kind::kSupervisor ||
          child.kind == Child::Kind::kRecorder) {
        if (!Spawn(child)) throw std::runtime_error("cannot start " + child.name);
      }
    }
    if (!children_.empty() && children_.front().kind == Child::Kind::kDiscovery) {
      std::this_thread::sleep_for(std::chrono::milliseconds(300));  // let the server bind
    }
    StartParticipant();
    for (Child& child : children_) {
      if (child.kind == Child::Kind::kAgent) {
        if (!Spawn(child)) throw std::runtime_error("cannot start " + child.name);
      }
    }
    WaitForRecorder();
    for (Child& child : children_) {
      if (child.kind == Child::Kind::kPlant) {
        if (!Spawn(child)) throw std::runtime_error("cannot start " + child.name);
      }
    }
    msg::PlantStatus status;
    while (!plant_finished_ && !run_failed_) {
      if (interrupted_.load()) {
        Report("interrupted: stopping every process");
        exit_code = kExitInterrupted;
        break;
      }
      if (std::chrono::duration<double>(Clock::now() - started).count() > timeout_s) {
        Report("timed out after " + std::to_string(static_cast<int>(timeout_s)) +
               " s of wall time: stopping every process");
        run_failed_ = true;
        break;
      }
      ReapChildren();
      if (plant_status_->TryGetLatest(0, status)) {
        last_stamp_ns_ = status.stamp_ns();
        InjectFaults(static_cast<double>(status.stamp_ns()) * 1e-9);
        ShowProgress(status, false);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    if (plant_finished_ && plant_status_->TryGetLatest(0, status)) ShowProgress(status, true);
    if (tty_ && !options_.quiet) std::fprintf(stderr, "\n");
  } catch (const std::exception& e) {
    Report(e.what());
    run_failed_ = true;
  }
  plant_status_.reset();
  events_.reset();
  participant_.reset();
  StopAll();
  // Processes killed by faults (and on failures) leave shared-memory segments behind.
  if (std::system("fastdds shm clean >/dev/null 2>&1") != 0) {
    Report("warning: 'fastdds shm clean' failed; stale segments may remain in /dev/shm");
  }
  if (exit_code == kExitInterrupted) return exit_code;
  if (run_failed_ || !plant_finished_) return kExitFailed;
  std::ifstream table(out_dir_ / "summary.txt");
  if (!options_.quiet && table) std::cout << table.rdbuf();
  if (!options_.quiet) {
    std::cout << "wrote " << (out_dir_ / "summary.json").string() << " and "
              << (out_dir_ / "ticks.csv").string() << "\n";
  }
  if (!unexpected_losses_.empty()) {
    std::ostringstream lost;
    for (int id : unexpected_losses_) lost << " " << id;
    Report("robots lost that the scenario did not script:" + lost.str());
    return kExitFailed;
  }
  return kExitOk;
}

}  // namespace

int RunLaunch(const LaunchOptions& options) {
  scenario::Scenario scenario;
  try {
    scenario = scenario::LoadScenario(options.scenario_path);
  } catch (const std::exception& error) {
    std::cerr << "convoy launch: " << error.what() << "\n";
    return kExitBadInput;
  }
  if (options.mode && *options.mode != "lockstep" && *options.mode != "realtime") {
    std::cerr << "convoy launch: --mode: expected lockstep or realtime, got " << *options.mode
              << "\n";
    return kExitBadInput;
  }
  if (options.discovery != "auto" && options.discovery != "simple" &&
      options.discovery != "server") {
    std::cerr << "convoy launch: --discovery: expected auto, simple or server, got "
              << options.discovery << "\n";
    return kExitBadInput;
  }
  Launch launch(options, std::move(scenario));
  return launch.Run();
}

}  // namespace convoy::launcher
