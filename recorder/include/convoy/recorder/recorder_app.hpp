#pragma once
// convoy-record: the run recorder of `convoy launch`, a DDS participant of its own. It
// subscribes to the plant's AnswerBatch (the agents' WheelTorques as the plant received them,
// reliable and transient-local, dds::kAnswersReaderProfile: every batch, also those sent before
// it matched), to Assignment, RunEvent and PlantStatus, and writes DIR/run.record
// (convoy/record/record_io.hpp) with a Header (from the scenario file), one Tick per plant tick,
// Events as they arrive and a Footer (ticks written, gaps per robot) at the end, and then publishes
// the same account (msg::RecordSummary) for the plant's summary.json.
//
// Threads: the DDS callbacks only copy the sample into an inbox under a mutex (no allocation
// once the inbox has grown, never blocking on the file); one writer thread (Run's caller)
// assembles the ticks and writes the file.
//
// Tick assembly: the agents answer the plant's poses of tick k with WheelTorques of tick k,
// which carry everything of the step: torques, reference, estimates and the measured poses the
// step used (its own and its leader's); the plant forwards each robot's first answer to each
// tick in batches (about every 20 ms). The agents write their torques once, to the plant: the
// record costs them nothing. The Pose topic itself is not needed. Tick k is written once every
// robot that is not ROLE_OUT (per its latest assignment) has its torques of tick k, or when a later
// tick completes, or when it is 1024 ticks behind the newest sample, or at the end (what is missing
// then is a gap). Torques an agent sends again for the same tick are dropped (dedupe by
// (robot, tick)); samples of a tick already written are dropped too.
//
// A RobotTick is written for every robot whose torques of the tick arrived: the measured pose
// (the recorder cannot see the true state), reference, torques and telemetry as the agent sent
// them, and the errors the controller saw (run::RobotTickOf of the poses in the sample).
//
// Secured, a DDS Security handshake with the plant, the supervisor or an agent that stays
// pending (a Fast DDS 2.9.1 fault, dds::HandshakeStuck) would cost the record that process's
// samples and the plant its RecordSummary: the recorder then rejoins with a fresh participant
// (make before break, at most 3 times; see recorder_app.cpp), and drops what both deliver twice.
//
// Gaps: per robot, the ticks of the run (0 .. last tick seen, or the plant's tick count) for
// which no WheelTorques arrived while the robot was not ROLE_OUT (its role when the tick's first
// sample arrived): answers the plant never received (its deadline misses, in real time its
// late answers) and batches lost on the way (more than 64 behind). Close to, not the same as, the
// plant's deadline misses: a tick during which the robot was taken out counts here (convoy-10-loss,
// agent 5 killed: 5 gaps, 4 misses).
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <map>
#include <memory>
#include <string>

#include "convoy/scenario/scenario.hpp"

namespace convoy::recorder {

struct RecorderOptions {
  std::filesystem::path out_path;  // the record file (e.g. DIR/run.record)
  std::uint32_t domain_id = 0;
  std::string profiles_file;        // empty: dds::ResolveProfilesFile's default
  std::string participant_profile;  // empty: convoy_default
  std::string discovery_server;     // "host:port": a discovery-server client; empty: the profile's
  std::string keystore;  // DDS Security keystore (`convoy security init`); empty: plain DDS
  bool host_local_user_data = false;  // --host-local (dds::ParticipantConfig)
  std::string plant = "unknown";      // Header.plant: "model", "bullet" or "unknown"
  std::string mode = "launch";        // Header.mode
  // Non-empty: created (empty) once the recorder reads (its readers exist), so that a launcher
  // starts the plant only then; the plant waits for its answer writer to match this reader
  // before its first tick.
  std::filesystem::path ready_file;
  // After the plant said finished: keep collecting this long, then write the footer and stop.
  double finish_grace_s = 0.5;
  // Tests: > 0 rejoins the domain with a fresh participant once, this long after Run starts,
  // as a stuck secured handshake does (hidden --test-rejoin-after-s).
  double test_rejoin_after_s = 0.0;
};

// What one run recorded (for the caller's report and for tests).
struct RecorderResult {
  std::int64_t ticks_written = 0;
  std::int64_t events_written = 0;
  std::int64_t duplicates_dropped = 0;        // torques of a tick already held (re-sent)
  std::int64_t late_dropped = 0;              // samples of a tick already written
  std::int64_t duplicate_events_dropped = 0;  // events already written (a rejoin re-delivers)
  int rejoins = 0;  // fresh participants after a stuck secured handshake (or the test hook)
  std::int64_t inbox_dropped = 0;  // samples a callback could not queue (inbox full, or no memory)
  std::int64_t rejected = 0;       // samples that failed validation (non-finite, unknown kind/role)
  // Torques of a tick beyond the run, or more than 1024 ticks ahead of the plant's progress:
  // no agent answers a pose the plant has not published (a forged or corrupt sample).
  std::int64_t beyond_the_plant_refused = 0;
  std::int64_t answer_batches = 0;  // msg::AnswerBatch samples received from the plant
  std::map<int, std::int64_t> gaps_per_robot;
  bool plant_finished = false;
  // The plant acknowledged the msg::RecordSummary published after the footer (it waits for one
  // when started with --recorder-wait-s, as `convoy launch` does, and puts it in summary.json).
  bool summary_acknowledged = false;
};

class RecorderApp {
 public:
  // Joins the DDS domain, creates the record file and writes its Header. Throws
  // std::runtime_error if DDS cannot be set up or the file cannot be written (the message names
  // the file and the errno text, e.g. "No space left on device"; that cause is also published as
  // an io_error run event).
  RecorderApp(const scenario::Scenario& scenario, const RecorderOptions& options);
  ~RecorderApp();
  RecorderApp(const RecorderApp&) = delete;
  RecorderApp& operator=(const RecorderApp&) = delete;

  // Records until *stop is set or the plant reported the run finished (plus the grace), then
  // writes the pending ticks and the Footer and closes the file. Throws std::runtime_error on a
  // DDS setup or write error (the file then ends without a Footer). A write error (the record,
  // the ready file; flushes and the close included) names the file and the errno text and is
  // also published as an io_error run event before Run throws.
  RecorderResult Run(const std::atomic<bool>* stop);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// "gaps: robot 1: 0, robot 2: 0"
std::string FormatGaps(const std::map<int, std::int64_t>& gaps_per_robot);

}  // namespace convoy::recorder
