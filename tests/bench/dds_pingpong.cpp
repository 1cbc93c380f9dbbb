// Raw Fast DDS round-trip baseline with the real convoy types: ping publishes a Pose (tick k),
// pong answers a WheelTorques for tick k from its reader callback, best effort (the convoy
// control profiles). Prints median / p90 / p99 round trip. Not a ctest test.
//
//   convoy_dds_pingpong                       # forks a pong process, runs ping (default)
//   convoy_dds_pingpong --role pong &  convoy_dds_pingpong --role ping
//   options: --round-trips 5000 --warmup 500 --profile convoy_udp_only --wait spin --domain 42
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>
#include <thread>
#include <vector>

#include "convoy/dds/edge.hpp"
#include "convoy/msg/convoy.h"
#include "dds_roundtrip.hpp"

namespace {

using convoy::bench::RoundTripConfig;
using convoy::bench::RoundTripStats;
using convoy::bench::TickAnswers;
using convoy::bench::WaitMode;
using convoy::dds::Participant;
using convoy::dds::ParticipantConfig;
using convoy::dds::Reader;
using convoy::dds::Writer;
namespace msg = convoy::msg;

constexpr convoy::dds::RobotId kRobotId = 1;
constexpr auto kMatchTimeout = std::chrono::seconds(20);

struct Options {
  std::string role = "both";
  uint32_t domain_id = 0;  // 0: 150 + pid % 80 (both), else required equal on both sides
  std::string profiles_file;
  std::string participant_profile = convoy::dds::kDefaultParticipantProfile;
  std::string wait = "block";
  bool host_local = false;  // --host-local: user data by shared memory only, as `convoy launch`
  RoundTripConfig round_trip;
};

ParticipantConfig MakeParticipantConfig(const Options& options, const char* name) {
  ParticipantConfig config;
  config.domain_id = options.domain_id;
  config.profiles_file = convoy::dds::ResolveProfilesFile(options.profiles_file);
  config.participant_profile = options.participant_profile;
  config.name = name;
  config.host_local_user_data = options.host_local;
  return config;
}

// The pong side: answers every Pose with WheelTorques of the same robot and tick, from the
// reader callback (what an agent does, minus the control law). Runs until SIGINT/SIGTERM.
int RunPong(const Options& options) {
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  // Blocked before DDS starts its threads (they inherit the mask): only sigwait sees them.
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);

  Participant participant(MakeParticipantConfig(options, "pingpong_pong"));
  Writer<msg::WheelTorques> torques_writer(participant, convoy::dds::ForRobots({kRobotId}));
  msg::WheelTorques answer;
  Reader<msg::Pose>::Options reader_options;
  reader_options.on_sample = [&](const msg::Pose& pose, const convoy::dds::SampleMeta&) {
    answer.robot_id(pose.robot_id());
    answer.tick(pose.tick());
    answer.tau1_nm(0.1);
    answer.tau2_nm(-0.2);
    answer.tau3_nm(0.3);
    torques_writer.Write(answer);
  };
  Reader<msg::Pose> pose_reader(participant, reader_options);
  std::fprintf(stderr, "pong: ready on domain %u (%s)\n", options.domain_id,
               options.participant_profile.c_str());
  int signal_number = 0;
  sigwait(&stop_signals, &signal_number);
  return 0;
}

int RunPing(const Options& options) {
  Participant participant(MakeParticipantConfig(options, "pingpong_ping"));
  TickAnswers answers(1, options.wait == "spin" ? WaitMode::kSpin : WaitMode::kBlock);
  Reader<msg::WheelTorques>::Options reader_options;
  reader_options.on_sample = [&](const msg::WheelTorques& torques, const convoy::dds::SampleMeta&) {
    answers.Notify(torques.tick());
  };
  Reader<msg::WheelTorques> torques_reader(participant, reader_options);
  Writer<msg::Pose> pose_writer(participant);
  if (!pose_writer.WaitForMatched(1, kMatchTimeout) ||
      !torques_reader.WaitForMatched(1, kMatchTimeout)) {
    std::fprintf(stderr, "ping: no pong matched within %lld s (domain %u)\n",
                 static_cast<long long>(kMatchTimeout.count()), options.domain_id);
    return 1;
  }
  // Discovery is asymmetric for a moment: give the pong side time to match us too.
  std::this_thread::sleep_for(std::chrono::milliseconds(200));

  msg::Pose pose;
  pose.robot_id(kRobotId);
  pose.x_m(1.0);
  pose.y_m(2.0);
  pose.theta_rad(0.5);
  pose.valid(true);
  const RoundTripStats stats = convoy::bench::MeasureRoundTrips(
      options.round_trip, [&](uint64_t tick) { answers.Begin(tick); },
      [&](uint64_t tick) {
        pose.tick(tick);
        pose.stamp_ns(static_cast<int64_t>(tick) * 10'000'000);
        pose_writer.Write(pose);
      },
      [&](uint64_t tick, std::chrono::milliseconds timeout) {
        return answers.WaitFor(tick, timeout);
      });
  std::printf("dds_pingpong Pose->WheelTorques, best effort, profile %s, wait %s, warm-up %d\n",
              options.participant_profile.c_str(), options.wait.c_str(),
              options.round_trip.warmup_round_trips);
  std::printf("%s\n", convoy::bench::FormatStats(stats).c_str());
  return stats.count > 0 ? 0 : 1;
}

// Forks a pong process (this executable, --role pong), runs ping, then stops the pong.
int RunBoth(const Options& options, const char* self) {
  const std::string domain = std::to_string(options.domain_id);
  std::vector<std::string> args = {
      self, "--role", "pong", "--domain", domain, "--profile", options.participant_profile};
  if (!options.profiles_file.empty()) {
    args.push_back("--profiles-file");
    args.push_back(options.profiles_file);
  }
  if (options.host_local) args.push_back("--host-local");
  const pid_t pong_pid = fork();
  if (pong_pid < 0) {
    std::perror("fork");
    return 1;
  }
  if (pong_pid == 0) {
    std::vector<char*> argv;
    for (std::string& arg : args) argv.push_back(arg.data());
    argv.push_back(nullptr);
    execv("/proc/self/exe", argv.data());
    std::perror("execv");
    _exit(127);
  }
  int result = 1;
  try {
    result = RunPing(options);
  } catch (const std::exception& error) {
    std::fprintf(stderr, "ping: %s\n", error.what());
  }
  kill(pong_pid, SIGTERM);
  int status = 0;
  waitpid(pong_pid, &status, 0);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::fprintf(stderr, "pong exited abnormally (status %d)\n", status);
  }
  return result;
}

}  // namespace

int main(int argc, char** argv) {
  Options options;
  CLI::App app{"Raw Fast DDS Pose -> WheelTorques round trip (best effort)"};
  app.add_option("--role", options.role, "both (fork a pong), ping or pong")
      ->check(CLI::IsMember({"both", "ping", "pong"}));
  app.add_option("--domain", options.domain_id, "DDS domain id (default: 150 + pid % 80)")
      ->check(CLI::Range(0, 232));
  app.add_option("--profiles-file", options.profiles_file,
                 "XML QoS profiles (default: deploy/dds/convoy_profiles.xml)");
  app.add_option("--profile", options.participant_profile, "participant profile");
  app.add_flag("--host-local", options.host_local,
               "user data by shared memory only (what `convoy launch` gives its processes on one "
               "host)");
  app.add_option("--round-trips", options.round_trip.round_trips, "measured round trips")
      ->check(CLI::PositiveNumber);
  app.add_option("--warmup", options.round_trip.warmup_round_trips, "unmeasured round trips first")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--wait", options.wait, "how ping waits for the answer: block or spin")
      ->check(CLI::IsMember({"block", "spin"}));
  CLI11_PARSE(app, argc, argv);
  if (options.domain_id == 0) {
    if (options.role != "both") {
      std::fprintf(stderr, "--domain is required with --role ping/pong (same on both sides)\n");
      return 2;
    }
    options.domain_id = 150 + static_cast<uint32_t>(getpid() % 80);
  }
  try {
    if (options.role == "pong") return RunPong(options);
    if (options.role == "ping") return RunPing(options);
    return RunBoth(options, argv[0]);
  } catch (const std::exception& error) {
    std::fprintf(stderr, "%s: %s\n", options.role.c_str(), error.what());
    return 1;
  }
}
