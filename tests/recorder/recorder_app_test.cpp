// convoy-record as a child of `convoy launch` (processes, real DDS).
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "convoy/record/record_io.hpp"
#include "convoy/recorder/recorder_app.hpp"
#include "convoy/run/metrics.hpp"

namespace convoy::recorder {
namespace {

namespace fs = std::filesystem;
namespace pb = record::proto;
using Clock = std::chrono::steady_clock;

const fs::path kBin = CONVOY_BIN_DIR;
const fs::path kScenarios = CONVOY_SCENARIO_DIR;

std::string ReadText(const fs::path& path) {
  std::ifstream file(path);
  std::ostringstream text;
  text << file.rdbuf();
  return text.str();
}

fs::path MakeTempDir(const std::string& prefix) {
  std::string pattern = (fs::temp_directory_path() / (prefix + "XXXXXX")).string();
  const char* dir = mkdtemp(pattern.data());
  if (dir == nullptr) throw std::runtime_error("mkdtemp failed");
  return dir;
}

// Starts `convoy launch SCENARIO --out OUT --quiet --plant model` with stdout/stderr in OUT.
pid_t StartLaunch(const fs::path& scenario, const fs::path& out) {
  std::vector<std::string> args = {(kBin / "convoy").string(),
                                   "launch",
                                   scenario.string(),
                                   "--out",
                                   out.string(),
                                   "--quiet",
                                   "--plant",
                                   "model"};
  const std::string log = (out / "launch.stderr").string();
  const pid_t pid = fork();
  if (pid == 0) {
    std::vector<char*> argv;
    for (std::string& arg : args) argv.push_back(arg.data());
    argv.push_back(nullptr);
    std::FILE* f = std::freopen(log.c_str(), "w", stderr);
    (void)f;
    std::freopen("/dev/null", "w", stdout);
    execv(argv[0], argv.data());
    _exit(127);
  }
  return pid;
}

// Waits for `pid` up to `timeout`; -1 on timeout (the process is then killed).
int WaitExit(pid_t pid, std::chrono::seconds timeout) {
  const auto deadline = Clock::now() + timeout;
  while (Clock::now() < deadline) {
    int status = 0;
    if (waitpid(pid, &status, WNOHANG) == pid) {
      return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  kill(pid, SIGINT);
  int status = 0;
  waitpid(pid, &status, 0);
  return -1;
}

// The recorder child of the launch `launch_pid`, 0 if none (yet).
pid_t FindRecorder(pid_t launch_pid) {
  const std::string command =
      "pgrep -P " + std::to_string(launch_pid) + " -f convoy-record 2>/dev/null";
  std::FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return 0;
  long pid = 0;
  if (std::fscanf(pipe, "%ld", &pid) != 1) pid = 0;
  pclose(pipe);
  return static_cast<pid_t>(pid);
}

// summary.json: "ticks" and each robot's J_tau.
struct Summary {
  long ticks = -1;
  std::map<int, double> j_tau;
};

Summary ReadSummary(const fs::path& path) {
  const std::string text = ReadText(path);
  Summary summary;
  std::smatch m;
  if (std::regex_search(text, m, std::regex("\"ticks\": ([0-9]+)"))) {
    summary.ticks = std::stol(m[1]);
  }
  const std::regex robot("\\{\"id\": ([0-9]+),[^}]*\"J_tau\": ([-0-9.eE+]+)");
  for (auto it = std::sregex_iterator(text.begin(), text.end(), robot);
       it != std::sregex_iterator(); ++it) {
    summary.j_tau[std::stoi((*it)[1])] = std::stod((*it)[2]);
  }
  return summary;
}

domain::Role RoleOf(pb::Role role) {
  switch (role) {
    case pb::ROLE_LEADER:
      return domain::Role::kLeader;
    case pb::ROLE_FOLLOWER:
      return domain::Role::kFollower;
    default:
      return domain::Role::kOut;
  }
}

TEST(RecordApp, LaunchRecordsEveryTickOfThePaperRun) {
  const fs::path out = MakeTempDir("convoy-recapp-");
  const pid_t launch = StartLaunch(kScenarios / "paper-sim.pbtxt", out);
  ASSERT_GT(launch, 0);
  const int exit_code = WaitExit(launch, std::chrono::seconds(170));
  ASSERT_EQ(exit_code, 0) << ReadText(out / "launch.stderr") << ReadText(out / "logs/recorder.log");
  const std::string recorder_log = ReadText(out / "logs" / "recorder.log");
  std::printf("recorder: %s", recorder_log.c_str());
  EXPECT_NE(recorder_log.find("gaps: robot 1: 0, robot 2: 0"), std::string::npos) << recorder_log;

  const Summary summary = ReadSummary(out / "summary.json");
  ASSERT_EQ(summary.ticks, 6000);
  ASSERT_EQ(summary.j_tau.size(), 2u);
  // The recorder's account reached the plant's summary.json: every tick, no gap.
  const std::string summary_text = ReadText(out / "summary.json");
  EXPECT_NE(
      summary_text.find("\"recording\": {\"recorder\": \"convoy-record\", \"record_path\": \"" +
                        (out / "run.record").string() +
                        "\", \"ticks_written\": 6000, \"total_gaps\": 0, "
                        "\"gaps_per_robot\": [{\"id\": 1, \"gaps\": 0}, "
                        "{\"id\": 2, \"gaps\": 0}]}"),
      std::string::npos)
      << summary_text;
  EXPECT_NE(recorder_log.find("the plant acknowledged the record summary"), std::string::npos)
      << recorder_log;

  record::RecordReader reader(out / "run.record");
  pb::Record r;
  ASSERT_EQ(reader.Next(r), record::RecordReader::Status::kRecord);
  ASSERT_TRUE(r.has_header());
  EXPECT_EQ(r.header().scenario_name(), "paper-sim");
  EXPECT_EQ(r.header().mode(), "launch");
  EXPECT_EQ(r.header().plant(), "model");
  EXPECT_EQ(r.header().pose_source(), "measured");  // the recorder sees the Pose topic only
  EXPECT_FALSE(r.header().scenario_text().empty());
  const double dt_s = r.header().step_s();
  std::map<int, run::RobotMetrics> metrics;
  for (const pb::RobotInfo& robot : r.header().robots())
    metrics.emplace(robot.id(), run::RobotMetrics(robot.id(), 0.0));
  ASSERT_EQ(metrics.size(), 2u);

  long ticks = 0, ticks_without_pose = 0;
  bool footer = false;
  record::RecordReader::Status status;
  while ((status = reader.Next(r)) == record::RecordReader::Status::kRecord) {
    ASSERT_FALSE(footer) << "entries after the footer";
    if (r.has_tick()) {
      EXPECT_EQ(r.tick().tick(), ticks);
      ASSERT_EQ(r.tick().robots_size(), 2) << "tick " << r.tick().tick();
      for (const pb::RobotTick& rt : r.tick().robots()) {
        const control::Vec3 tau{rt.tau1_nm(), rt.tau2_nm(), rt.tau3_nm()};
        const control::Vec3 error{rt.error1(), rt.error2(), rt.error3()};
        const control::Vec3 z_hat{rt.z_hat1(), rt.z_hat2(), rt.z_hat3()};
        if (!std::isfinite(rt.x_m())) ++ticks_without_pose;
        metrics.at(rt.robot_id())
            .Add(r.tick().t_s(), dt_s, RoleOf(rt.role()),
                 rt.leader_id() ? std::optional<int>(rt.leader_id()) : std::nullopt, error, tau,
                 z_hat, rt.saturated());
      }
      ++ticks;
    } else if (r.has_footer()) {
      footer = true;
      EXPECT_EQ(r.footer().ticks(), summary.ticks);
      ASSERT_EQ(r.footer().gaps_per_robot_size(), 2);
      for (const pb::RobotGaps& g : r.footer().gaps_per_robot()) {
        EXPECT_EQ(g.gaps(), 0) << "robot " << g.robot_id();
      }
    }
  }
  EXPECT_EQ(status, record::RecordReader::Status::kEnd) << reader.error();
  EXPECT_TRUE(footer);
  EXPECT_EQ(ticks, summary.ticks);
  // Every robot-tick has the measured pose its step used (it comes with the torques).
  EXPECT_EQ(ticks_without_pose, 0);

  for (const auto& [id, m] : metrics) {
    const double expected = summary.j_tau.at(id);
    EXPECT_NEAR(m.Summary().j_tau, expected, 1e-9 * std::abs(expected)) << "robot " << id;
  }
  fs::remove_all(out);
}

TEST(RecordApp, KilledRecorderIsReportedAndTheLaunchStillFinishes) {
  const fs::path out = MakeTempDir("convoy-recapp-kill-");
  const pid_t launch = StartLaunch(kScenarios / "paper-sim.pbtxt", out);
  ASSERT_GT(launch, 0);
  const fs::path record_path = out / "run.record";
  pid_t recorder = 0;
  const auto deadline = Clock::now() + std::chrono::seconds(60);
  // Mid-run: the recorder exists and has flushed some ticks (RecordWriter: once a second).
  while (Clock::now() < deadline) {
    if (recorder == 0) recorder = FindRecorder(launch);
    std::error_code ec;
    if (recorder != 0 && fs::file_size(record_path, ec) > 100'000 && !ec) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ASSERT_NE(recorder, 0) << "no convoy-record child of the launch";
  ASSERT_EQ(kill(recorder, SIGKILL), 0);
  // A lost recorder does not fail the run: exit 0, but reported on stderr.
  const int exit_code = WaitExit(launch, std::chrono::seconds(150));
  const std::string stderr_text = ReadText(out / "launch.stderr");
  EXPECT_EQ(exit_code, 0) << stderr_text;
  EXPECT_NE(stderr_text.find("the recorder died (killed by signal 9"), std::string::npos)
      << stderr_text;
  EXPECT_EQ(ReadSummary(out / "summary.json").ticks, 6000);
  // The plant waited for the recorder's account in vain, and says so.
  const std::string summary_text = ReadText(out / "summary.json");
  EXPECT_NE(summary_text.find("\"recording\": null"), std::string::npos) << summary_text;
  EXPECT_NE(summary_text.find("\"kind\": \"recording_unreported\""), std::string::npos)
      << summary_text;
  // The launcher told the plant, which did not wait its full recorder wait in vain.
  EXPECT_NE(summary_text.find("\"kind\": \"recorder_died\""), std::string::npos) << summary_text;
  EXPECT_NE(summary_text.find("the recorder died: summary.json has no recording section"),
            std::string::npos)
      << summary_text;

  record::RecordReader reader(record_path);
  pb::Record r;
  long ticks = 0;
  bool header = false, footer = false;
  record::RecordReader::Status status;
  while ((status = reader.Next(r)) == record::RecordReader::Status::kRecord) {
    header = header || r.has_header();
    footer = footer || r.has_footer();
    if (r.has_tick()) ++ticks;
  }
  EXPECT_TRUE(status == record::RecordReader::Status::kEnd ||
              status == record::RecordReader::Status::kTruncated)
      << record::ToString(status) << ": " << reader.error();
  EXPECT_TRUE(header);
  EXPECT_FALSE(footer);
  EXPECT_GT(ticks, 0);
  EXPECT_LT(ticks, 6000);
  std::printf("partial record: %ld ticks, %s\n", ticks, record::ToString(status));
  fs::remove_all(out);
}

}  // namespace
}  // namespace convoy::recorder
