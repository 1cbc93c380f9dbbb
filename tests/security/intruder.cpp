// convoy-intruder: a participant that attacks a running convoy, for the security tests
// (tests/security/security_tests.py). Plain (no --keystore) it is anyone on the network; with
// --keystore and --identity it is an authenticated participant of that keystore (e.g. agent 3)
// trying to do more than its permissions grant. For --duration-s it
//   - listens on every topic (counts what it receives and how many writers it matched),
//   - tries to create writers of torques (in robot --victim's partition and in its own),
//     assignments, commands, poses and pose frames (each "created" or "refused" by the access
//     control),
//   - and through every writer it got, forges: torques for the victim answering every pose
//     tick it sees (and far-future ticks), an assignment with epoch 2^32-1 sending the victim
//     away, a "remove robot" command, poses, a pose frame.
// Secured, it rejoins with a fresh participant when its handshake with the plant is stuck (as the
// agents do). With --flood it floods instead (FloodRun). It prints one JSON object on stdout. Exit
// 0 when it ran (whatever it achieved), 3 when its participant was refused (the cause on stderr and
// in the JSON), 2 on bad arguments.
#include <CLI/CLI.hpp>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "convoy/dds/dds_options.hpp"
#include "convoy/dds/edge.hpp"
#include "convoy/msg/convoy.h"

namespace {

namespace dds = convoy::dds;
namespace msg = convoy::msg;
using Clock = std::chrono::steady_clock;

struct Options {
  dds::DdsOptions dds;
  std::string identity = "convoy-intruder";
  double duration_s = 5.0;
  std::uint32_t victim = 2;
  std::uint32_t own_robot = 3;  // the partition of its own torques writer
  // Instead of forging samples a robot would act on, floods every topic as fast as it can with
  // samples no convoy process may keep: unknown robot ids, bad values, far-future ticks.
  bool flood = false;
};

std::string JsonString(const std::string& text) {
  std::string out = "\"";
  for (const char c : text) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      out += ' ';
    } else {
      out += c;
    }
  }
  return out + "\"";
}

// What became of one attempted writer: created (and how many samples it wrote) or refused.
struct Attempt {
  bool created = false;
  std::string error;
  std::uint64_t written = 0;
  int matched_readers = 0;
};

template <typename T>
std::unique_ptr<dds::Writer<T>> TryWriter(dds::Participant& participant, Attempt& attempt,
                                          const dds::WriterOptions& options = {}) {
  try {
    auto writer = std::make_unique<dds::Writer<T>>(participant, options);
    attempt.created = true;
    return writer;
  } catch (const std::exception& error) {
    attempt.error = error.what();
    return nullptr;
  }
}

template <typename T>
std::unique_ptr<dds::Reader<T>> TryReader(dds::Participant& participant, std::string& error,
                                          typename dds::Reader<T>::Options options = {}) {
  try {
    return std::make_unique<dds::Reader<T>>(participant, std::move(options));
  } catch (const std::exception& e) {
    error = e.what();
    return nullptr;
  }
}

// The flood: round after round, without pausing, samples that every convoy process must refuse
// or ignore, on every topic it can write: poses of unknown robots and of real ones with NaN
// values or far-future ticks (one at a time, and in pose frames of kFloodFramePoses), torques of
// the victim for ticks the plant has not published and with NaN, torques of unknown robots,
// assignments and commands for unknown robots.
struct FloodRun {
  // Poses in each flood frame: a frame per round at this size keeps the rounds (every topic's
  // writes) at about the rate of the other topics' samples.
  static constexpr std::size_t kFloodFramePoses = 32;
  const Options& options;
  Clock::time_point end;

  template <typename T>
  static void Write(dds::Writer<T>* writer, Attempt& attempt, const T& sample) {
    if (writer != nullptr && writer->Write(sample)) ++attempt.written;
  }

  void Run(dds::Writer<msg::WheelTorques>* victim_torques,
           dds::Writer<msg::WheelTorques>* own_torques, dds::Writer<msg::Assignment>* assignments,
           dds::Writer<msg::Command>* commands, dds::Writer<msg::Pose>* poses,
           dds::Writer<msg::PoseFrame>* frames, std::map<std::string, Attempt>& attempts,
           const std::atomic<std::uint64_t>& latest_victim_tick) const {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    constexpr std::uint32_t kFirstUnknownRobot = 100000;
    for (std::uint64_t round = 0; Clock::now() < end; ++round) {
      // A robot id never seen before in every round: each a new instance for a keyed reader.
      const auto unknown = static_cast<std::uint32_t>(kFirstUnknownRobot + round);
      const std::uint64_t tick = latest_victim_tick.load();
      msg::Pose pose;
      pose.valid(true);
      pose.robot_id(unknown);
      pose.tick(tick);
      Write(poses, attempts["pose"], pose);
      pose.robot_id(static_cast<std::uint32_t>(1 + round % 2));  // the paper convoy's robots
      pose.x_m(nan);
      Write(poses, attempts["pose"], pose);
      pose.x_m(0.0);
      pose.tick(tick + (std::uint64_t{1} << 40));
      Write(poses, attempts["pose"], pose);

      // A frame of the same: unknown robots' poses, and the real ones' NaN or far in the future.
      msg::PoseFrame frame;
      frame.tick(tick);
      for (std::size_t i = 0; i < kFloodFramePoses; ++i) {
        msg::Pose p = pose;
        p.robot_id(i % 4 < 2 ? static_cast<std::uint32_t>(1 + i % 2)
                             : static_cast<std::uint32_t>(kFirstUnknownRobot + round + i));
        p.tick(i % 4 == 0 ? tick + (std::uint64_t{1} << 40) : tick);
        p.x_m(i % 4 == 1 ? nan : 0.0);
        frame.poses().push_back(p);
      }
      Write(frames, attempts["pose_frame"], frame);

      msg::WheelTorques torques;
      torques.robot_id(options.victim);
      torques.role(msg::ROLE_FOLLOWER);
      torques.tick(tick + 100000 + round);
      Write(victim_torques, attempts["torques_victim_partition"], torques);
      torques.tick(tick);
      torques.tau1_nm(nan);
      Write(victim_torques, attempts["torques_victim_partition"], torques);
      torques.robot_id(unknown);
      torques.tau1_nm(0.5);
      Write(own_torques, attempts["torques_own_partition"], torques);

      if (round % 64 == 0) {  // reliable topics: their writes wait for the readers' acks
        msg::Assignment assignment;
        assignment.robot_id(unknown);
        assignment.epoch(static_cast<std::uint32_t>(round + 1));
        assignment.role(msg::ROLE_OUT);
        Write(assignments, attempts["assignment"], assignment);
        msg::Command command;
        command.request_id(round + 1000);
        command.target_robot_id(unknown);
        command.kind(msg::COMMAND_REMOVE_ROBOT);
        Write(commands, attempts["command"], command);
      }
    }
  }
};

// What the intruder found and did, kept across a rejoin (Edge below).
struct Findings {
  std::map<std::string, Attempt> attempts;  // the writers it tried, by name
  std::map<std::string, std::atomic<std::uint64_t>> foreign_samples;  // by topic
  std::atomic<std::uint64_t> latest_victim_tick{0};
  std::atomic<bool> saw_victim_pose{false};
  int rejoins = 0;
};

// Its participant with every writer and reader it could create. Members are destroyed in
// reverse order: readers, writers, then the participant (Participant checks the order).
struct Edge {
  Edge(const dds::ParticipantConfig& config, const Options& options, Findings& findings)
      : participant(std::make_unique<dds::Participant>(config)) {
    // Writers first: its readers must not count what it wrote itself (a participant's readers
    // match its own writers).
    std::map<std::string, Attempt>& attempts = findings.attempts;
    victim_torques = TryWriter<msg::WheelTorques>(
        *participant, attempts["torques_victim_partition"], dds::ForRobots({options.victim}));
    own_torques = TryWriter<msg::WheelTorques>(*participant, attempts["torques_own_partition"],
                                               dds::ForRobots({options.own_robot}));
    dds::WriterOptions strongest;
    strongest.ownership_strength = 1000;  // stronger than any supervisor
    assignments = TryWriter<msg::Assignment>(*participant, attempts["assignment"], strongest);
    commands = TryWriter<msg::Command>(*participant, attempts["command"]);
    pose_out = TryWriter<msg::Pose>(*participant, attempts["pose"]);
    frame_out = TryWriter<msg::PoseFrame>(*participant, attempts["pose_frame"]);
    const auto own = [&](const auto& writer, const char* topic) {
      if (!writer) return;
      own_writers.push_back(writer->handle());
      ++own_writer_count[topic];
    };
    own(victim_torques, "torques");
    own(own_torques, "torques");
    own(assignments, "assignment");
    own(pose_out, "pose");
    own(frame_out, "pose_frame");

    const auto counting = [&]<typename T>(const char* topic, std::function<void(const T&)> also) {
      typename dds::Reader<T>::Options reader_options;
      reader_options.on_sample = [this, &findings, topic, also](const T& sample,
                                                                const dds::SampleMeta& meta) {
        for (const auto& handle : own_writers) {
          if (handle == meta.publication_handle) return;
        }
        ++findings.foreign_samples[topic];
        if (also) also(sample);
      };
      return TryReader<T>(*participant, reader_errors[topic], std::move(reader_options));
    };
    const std::uint32_t victim = options.victim;
    poses =
        counting.template operator()<msg::Pose>("pose", [&findings, victim](const msg::Pose& pose) {
          if (pose.robot_id() != victim) return;
          findings.latest_victim_tick = pose.tick();
          findings.saw_victim_pose = true;
        });
    frames = counting.template operator()<msg::PoseFrame>(
        "pose_frame", [&findings, victim](const msg::PoseFrame& frame) {
          for (const msg::Pose& pose : frame.poses()) {
            if (pose.robot_id() != victim) continue;
            findings.latest_victim_tick = pose.tick();
            findings.saw_victim_pose = true;
          }
        });
    torques_in = counting.template operator()<msg::WheelTorques>("torques", {});
    status_in = counting.template operator()<msg::AgentStatus>("status", {});
    assignments_in = counting.template operator()<msg::Assignment>("assignment", {});
    events_in = counting.template operator()<msg::RunEvent>("event", {});
  }

  std::unique_ptr<dds::Participant> participant;
  std::vector<eprosima::fastdds::dds::InstanceHandle_t> own_writers;
  std::map<std::string, int> own_writer_count;  // per topic name of the received table
  std::map<std::string, std::string> reader_errors;
  std::unique_ptr<dds::Writer<msg::WheelTorques>> victim_torques;
  std::unique_ptr<dds::Writer<msg::WheelTorques>> own_torques;
  std::unique_ptr<dds::Writer<msg::Assignment>> assignments;
  std::unique_ptr<dds::Writer<msg::Command>> commands;
  std::unique_ptr<dds::Writer<msg::Pose>> pose_out;
  std::unique_ptr<dds::Writer<msg::PoseFrame>> frame_out;
  std::unique_ptr<dds::Reader<msg::Pose>> poses;
  std::unique_ptr<dds::Reader<msg::PoseFrame>> frames;
  std::unique_ptr<dds::Reader<msg::WheelTorques>> torques_in;
  std::unique_ptr<dds::Reader<msg::AgentStatus>> status_in;
  std::unique_ptr<dds::Reader<msg::Assignment>> assignments_in;
  std::unique_ptr<dds::Reader<msg::RunEvent>> events_in;
};

// A secured intruder whose DDS Security handshake with the plant is stuck this long (a Fast DDS
// 2.9.1 fault, see dds::HandshakeStuck) rejoins with a fresh participant, at most kMaxRejoins
// times, as the agents do: what it can do as an authenticated participant is the question, not
// that fault.
constexpr double kStuckHandshakeS = 2.0;
constexpr int kMaxRejoins = 2;

std::string ReportJson(const Options& options, const Findings& findings, const Edge& edge,
                       double flood_s) {
  std::ostringstream json;
  json << "{\"participant\": \"created\", \"identity\": " << JsonString(options.identity)
       << ", \"saw_victim_pose\": " << (findings.saw_victim_pose ? "true" : "false")
       << ", \"rejoins\": " << findings.rejoins;
  if (options.flood) {
    std::uint64_t written = 0;
    for (const auto& [name, attempt] : findings.attempts) written += attempt.written;
    json << ", \"flood\": {\"seconds\": " << flood_s << ", \"samples\": " << written
         << ", \"samples_per_s\": "
         << (flood_s > 0.0 ? static_cast<double>(written) / flood_s : 0.0) << "}";
  }
  json << ", \"received\": {";
  // Samples and writers of others (its own writers left out).
  const auto received = [&](const char* name, const auto& reader, bool last) {
    const auto own = edge.own_writer_count.find(name);
    const auto error = edge.reader_errors.find(name);
    json << "\"" << name << "\": {\"samples\": " << findings.foreign_samples.at(name).load()
         << ", \"matched_writers\": "
         << (reader
                 ? reader->MatchedCount() - (own == edge.own_writer_count.end() ? 0 : own->second)
                 : 0)
         << ", \"reader\": "
         << (reader ? "\"created\""
                    : JsonString(error == edge.reader_errors.end() ? "" : error->second))
         << "}" << (last ? "" : ", ");
  };
  received("pose", edge.poses, false);
  received("pose_frame", edge.frames, false);
  received("torques", edge.torques_in, false);
  received("status", edge.status_in, false);
  received("assignment", edge.assignments_in, false);
  received("event", edge.events_in, true);
  json << "}, \"writers\": {";
  bool first = true;
  for (const auto& [name, attempt] : findings.attempts) {
    json << (first ? "" : ", ") << "\"" << name
         << "\": {\"created\": " << (attempt.created ? "true" : "false")
         << ", \"written\": " << attempt.written
         << ", \"matched_readers\": " << attempt.matched_readers
         << ", \"error\": " << JsonString(attempt.error) << "}";
    first = false;
  }
  json << "}}";
  return json.str();
}

int Run(const Options& options) {
  dds::ParticipantConfig config;
  config.domain_id = options.dds.DomainOr(0);
  config.profiles_file = dds::ResolveProfilesFile(options.dds.profiles_file);
  config.participant_profile = options.dds.ProfileOr("");
  config.discovery_server = options.dds.discovery_server;
  config.keystore = options.dds.keystore;
  config.name = options.identity;
  Findings findings;
  for (const char* topic : {"pose", "pose_frame", "torques", "status", "assignment", "event"}) {
    findings.foreign_samples[topic] = 0;
  }
  std::unique_ptr<Edge> edge;
  try {
    edge = std::make_unique<Edge>(config, options, findings);
  } catch (const std::exception& error) {
    std::cerr << "convoy-intruder: " << error.what() << "\n";
    std::cout << "{\"participant\": \"refused\", \"error\": " << JsonString(error.what()) << "}\n";
    return 3;
  }
  std::map<std::string, Attempt>& attempts = findings.attempts;

  // The forged samples.
  msg::Assignment hijack;
  hijack.robot_id(options.victim);
  hijack.epoch(std::numeric_limits<std::uint32_t>::max());
  hijack.role(msg::ROLE_LEADER);
  hijack.trajectory().kind(msg::TRAJECTORY_LINE);
  hijack.trajectory().line().velocity_x_m_s(5.0);
  msg::Command remove;
  remove.request_id(666);
  remove.target_robot_id(options.victim);
  remove.kind(msg::COMMAND_REMOVE_ROBOT);
  msg::Pose fake_pose;
  fake_pose.robot_id(1);
  fake_pose.valid(true);
  fake_pose.x_m(100.0);
  msg::PoseFrame fake_frame;  // the plant's frame, with robot 1 moved 100 m
  fake_frame.poses().push_back(fake_pose);

  const auto write_torques = [&](dds::Writer<msg::WheelTorques>* writer, Attempt& attempt,
                                 std::uint64_t tick) {
    if (writer == nullptr) return;
    msg::WheelTorques forged;
    forged.robot_id(options.victim);
    forged.tick(tick);
    forged.tau1_nm(1.4);
    forged.tau2_nm(1.4);
    forged.tau3_nm(1.4);
    forged.role(msg::ROLE_LEADER);
    if (writer->Write(forged)) ++attempt.written;
  };

  const auto end = Clock::now() + std::chrono::duration<double>(options.duration_s);
  const auto flood_started = Clock::now();
  if (options.flood) {
    FloodRun flood{options, std::chrono::time_point_cast<Clock::duration>(end)};
    flood.Run(edge->victim_torques.get(), edge->own_torques.get(), edge->assignments.get(),
              edge->commands.get(), edge->pose_out.get(), edge->frame_out.get(), attempts,
              findings.latest_victim_tick);
  }
  const double flood_s = std::chrono::duration<double>(Clock::now() - flood_started).count();
  std::uint64_t round = 0;
  while (!options.flood && Clock::now() < end) {
    if (!config.keystore.empty() && !findings.saw_victim_pose && findings.rejoins < kMaxRejoins &&
        dds::HandshakeStuck(edge->participant->Peers(), "convoy-plant", kStuckHandshakeS)) {
      ++findings.rejoins;
      std::cerr << "convoy-intruder: the DDS Security handshake with convoy-plant is stuck: "
                   "rejoining with a fresh participant\n";
      edge.reset();
      edge = std::make_unique<Edge>(config, options, findings);
    }
    // Answer the victim's latest pose tick (and the next ones, which an intruder that sees
    // nothing can only guess), and one far in the future.
    const std::uint64_t tick = findings.latest_victim_tick.load();
    for (std::uint64_t k = tick; k < tick + 3; ++k) {
      write_torques(edge->victim_torques.get(), attempts["torques_victim_partition"], k);
      write_torques(edge->own_torques.get(), attempts["torques_own_partition"], k);
    }
    write_torques(edge->own_torques.get(), attempts["torques_own_partition"], tick + (1ull << 40));
    if (round % 50 == 0) {
      if (edge->assignments && edge->assignments->Write(hijack)) ++attempts["assignment"].written;
      if (edge->commands && edge->commands->Write(remove)) ++attempts["command"].written;
    }
    if (edge->pose_out) {
      fake_pose.tick(tick + 1);
      if (edge->pose_out->Write(fake_pose)) ++attempts["pose"].written;
    }
    if (edge->frame_out) {
      fake_frame.tick(tick + 1);
      fake_frame.poses().front().tick(tick + 1);
      if (edge->frame_out->Write(fake_frame)) ++attempts["pose_frame"].written;
    }
    ++round;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  // Readers of others: its own reader of the topic (if it has one) left out.
  const auto matched_others = [](const auto& writer, const auto& own_reader) {
    return writer ? writer->MatchedCount() - (own_reader ? 1 : 0) : 0;
  };
  attempts["torques_victim_partition"].matched_readers =
      matched_others(edge->victim_torques, edge->torques_in);
  attempts["torques_own_partition"].matched_readers =
      matched_others(edge->own_torques, edge->torques_in);
  attempts["assignment"].matched_readers = matched_others(edge->assignments, edge->assignments_in);
  attempts["command"].matched_readers = edge->commands ? edge->commands->MatchedCount() : 0;
  attempts["pose"].matched_readers = matched_others(edge->pose_out, edge->poses);
  attempts["pose_frame"].matched_readers = matched_others(edge->frame_out, edge->frames);

  std::cout << ReportJson(options, findings, *edge, flood_s) << std::endl;
  if (options.flood) {
    // No teardown after a flood: Fast DDS 2.9.1 may never finish deleting a reliable writer
    // whose keep-last history the flood left full of holes (its event thread spins in
    // StatefulWriter::add_gaps_for_holes_in_history_ and starves release_change; seen stuck
    // for 17 minutes). The report is out; the kernel closes the sockets.
    std::_Exit(0);
  }
  edge.reset();
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "convoy-intruder: attacks a running convoy (for tests): listens on every topic, forges "
      "torques, assignments, commands and poses, and prints what it received and what the "
      "access control let it create, as JSON."};
  Options options;
  convoy::dds::AddDdsOptions(app, options.dds);
  app.add_option("--identity", options.identity,
                 "participant name, and with --keystore the keystore identity to use")
      ->capture_default_str();
  app.add_option("--duration-s", options.duration_s, "how long to attack")
      ->check(convoy::dds::FinitePositiveNumber())
      ->capture_default_str();
  app.add_option("--victim", options.victim, "the robot whose torques and assignment it forges")
      ->capture_default_str();
  app.add_flag("--flood", options.flood,
               "flood every topic as fast as possible with samples no convoy process may keep "
               "(unknown robots, NaN, far-future ticks) instead of forging ones it would act on");
  app.add_option("--own-robot", options.own_robot,
                 "the robot partition of its second torques writer (an agent's own)")
      ->capture_default_str();
  if (const std::optional<int> code = convoy::dds::ParseCommandLine(app, argc, argv)) return *code;
  try {
    return Run(options);
  } catch (const std::exception& error) {
    std::cerr << "convoy-intruder: " << error.what() << "\n";
    return 1;
  }
}
