#include "convoy/recorder/recorder_app.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <limits>
#include <mutex>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <utility>
#include <variant>
#include <vector>

#include "convoy/control/controller.hpp"
#include "convoy/control/types.hpp"
#include "convoy/convert/record.hpp"
#include "convoy/convert/wire.hpp"
#include "convoy/dds/edge.hpp"
#include "convoy/domain/event_repeats.hpp"
#include "convoy/record/mcap_record.hpp"
#include "convoy/record/record_io.hpp"
#include "convoy/run/output_file.hpp"
#include "convoy/run/record_sink.hpp"
#include "convoy/run/run_account.hpp"

namespace convoy::recorder {
namespace {

namespace pb = record::proto;
using Clock = std::chrono::steady_clock;

// A tick still incomplete this many ticks after a later one arrived is written with what it has
// (its missing torques are gaps): bounds memory, and what a killed recorder loses. The plant
// forwards each robot's answers in order of arrival, so a robot's answer comes behind another's
// only by what arrived late at the plant (in real time, a few ticks).
constexpr std::int64_t kMaxPendingTicks = 1024;
// Torques of a tick this far ahead of the plant's progress (its status, or the newest tick
// written) are refused: the plant publishes the poses of tick k before any answer to them, and
// its status at least every 100 ms (10 to 20 ticks), so no agent is that far ahead. Without the
// bound, one forged answer far in the future made the recorder write every tick up to it as
// gaps (the record lost, and at 2^62 a walk that never ended).
constexpr std::int64_t kMaxTicksAheadOfThePlant = 1024;
// Samples waiting for the writer thread at most; beyond, a sample is dropped and counted
// (inbox_dropped): bounds the memory a flood can take while the writer is behind.
constexpr std::size_t kMaxInboxItems = 16384;
// Secured: a handshake with a participant of the run (the plant, the supervisor, an agent)
// still pending after this long is stuck (dds::HandshakeStuck, a Fast DDS 2.9.1 fault): the
// recorder rejoins with a fresh participant, at most kMaxRejoins times. The old one keeps reading
// until the new one has taken over (make before break): kRetireAfter past the moment the fresh
// readers have each matched as many writers as the old ones, or kRetireAtLatest past the rejoin
// if they never do. What both deliver is deduplicated (torques by robot and tick, events by
// content), and the batches the plant wrote meanwhile come to the fresh reader from its writer's
// history. (A fixed 300 ms retirement lost the rest of the run whenever discovering the fresh
// participant took longer: 10 of 23 runs of the RecordRejoin test here, 9 of 15 on a loaded host.)
constexpr double kStuckHandshakeS = 3.0;
constexpr int kMaxRejoins = 3;
constexpr std::chrono::milliseconds kRetireAfter{300};
constexpr std::chrono::seconds kRetireAtLatest{10};
constexpr std::chrono::milliseconds kPeerCheckPeriod{500};

using Item = std::variant<msg::WheelTorques, msg::RunEvent, msg::Assignment, msg::PlantStatus>;

// The recorder's DDS entities, one participant's worth. Members are destroyed in reverse order:
// readers, writers, then the participant (Participant checks the order).
struct RecorderEdge {
  std::unique_ptr<dds::Participant> participant;
  std::unique_ptr<dds::Writer<msg::RunEvent>> event_writer;
  std::unique_ptr<dds::Writer<msg::RecordSummary>> summary_writer;
  std::unique_ptr<dds::Reader<msg::AnswerBatch>> answer_reader;
  std::unique_ptr<dds::Reader<msg::Assignment>> assignment_reader;
  std::unique_ptr<dds::Reader<msg::RunEvent>> event_reader;
  std::unique_ptr<dds::Reader<msg::PlantStatus>> status_reader;

  // Whether each of this edge's readers has matched as many writers as `replaced`'s has.
  bool MatchesAsManyWritersAs(const RecorderEdge& replaced) const {
    const auto count = [](const auto& reader) { return reader ? reader->MatchedCount() : 0; };
    return count(answer_reader) >= count(replaced.answer_reader) &&
           count(status_reader) >= count(replaced.status_reader) &&
           count(event_reader) >= count(replaced.event_reader) &&
           count(assignment_reader) >= count(replaced.assignment_reader);
  }

  // No more callbacks from this edge after this.
  void StopReading() {
    answer_reader.reset();
    status_reader.reset();
    event_reader.reset();
    assignment_reader.reset();
  }
};

// A run output the recorder could not write (the record, the ready file): the message names the
// file and the errno text.
class IoFailure : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// What arrived of one tick.
struct PendingTick {
  // Robot id -> ROLE_OUT when the tick's first sample arrived: a robot is expected (and its
  // missing torques are a gap) if it was assigned then, even if it is taken out meanwhile.
  std::map<int, bool> out;
  std::map<int, domain::TorqueAnswer> torques;
};

}  // namespace

struct RecorderApp::Impl {
  // The participant and the event writer first: a record that cannot be created is also an
  // io_error event.
  Impl(const scenario::Scenario& sc, const RecorderOptions& opts) : scenario(sc), options(opts) {
    for (const scenario::RobotConfig& robot : scenario.robots) {
      out[robot.id] = false;
      result.gaps_per_robot[robot.id] = 0;
    }
    expected_peers = {"convoy-plant", "convoy-supervisor"};
    for (const scenario::RobotConfig& robot : scenario.robots) {
      expected_peers.push_back("convoy-agent-" + std::to_string(robot.id));
    }
    edge = JoinDomain();
    try {
      IoStep([&] { writer.emplace(options.out_path); });
      pb::Record record;
      *record.mutable_header() = run::MakeHeader(scenario, options.plant, options.mode, "measured");
      Write(record);
    } catch (const IoFailure& failure) {
      ReportIoFailure(failure.what());
      throw;
    }
  }

  // Runs `step`, an operation on a run output; its std::runtime_error becomes an IoFailure.
  template <typename Step>
  static void IoStep(Step&& step) {
    try {
      step();
    } catch (const IoFailure&) {
      throw;
    } catch (const std::runtime_error& e) {
      throw IoFailure(e.what());
    }
  }

  void Write(const pb::Record& record) {
    IoStep([&] { writer->Write(record); });
  }

  // The cause as an io_error event (the launcher, the plant's summary.json and `convoy ctl` see
  // it), given a moment to reach its readers before the process exits.
  void ReportIoFailure(const std::string& cause) {
    if (!edge || !edge->event_writer) return;
    dds::Writer<msg::RunEvent>& event_writer = *edge->event_writer;
    const domain::RunEvent event{
        static_cast<double>(std::max<std::int64_t>(max_tick_seen, 0)) * scenario.step_s,
        domain::EventKind::kIoError, 0, "convoy-record: " + cause};
    // Bounded, and only on this failure path. The recorder may fail at once, before discovery
    // is done: the event is written once a reader of another participant has matched (once
    // recording, the recorder's own event reader is matched at once), and then acknowledged.
    // Written before the match, it was lost about 1 run in 8 under ctest -j2 although the
    // writer reported it acknowledged.
    const int own_readers = edge->event_reader ? 1 : 0;
    const bool matched = event_writer.WaitForMatched(own_readers + 1, std::chrono::seconds(5));
    event_writer.Write(convert::ToMsg(event));
    if (!matched) {
      std::fprintf(stderr,
                   "convoy-record: no reader of run events matched within 5 s: the "
                   "io_error event may be lost\n");
    } else if (!event_writer.WaitForAcknowledgments(std::chrono::seconds(3))) {
      std::fprintf(stderr,
                   "convoy-record: the io_error event was not acknowledged within 3 s: "
                   "it may be lost\n");
    }
  }

  // ---- DDS threads: copy into the inbox, nothing else ----
  // A batch's answers go in one by one (the inbox bounds answers, not batches), or not at all.
  // One of more than MAX_BATCH_ANSWERS is refused whole: the generated type support does not
  // enforce the IDL bound on a received sequence (found by fuzz_dds_samples), and no plant
  // writes one.
  void Enqueue(const msg::AnswerBatch& batch) noexcept {
    const std::vector<msg::WheelTorques>& answers = batch.answers();
    if (answers.size() > msg::MAX_BATCH_ANSWERS) {
      oversized_batches.fetch_add(1, std::memory_order_relaxed);
      return;
    }
    try {
      {
        std::lock_guard lock(inbox_mutex);
        answer_batches.fetch_add(1, std::memory_order_relaxed);
        if (inbox.size() + answers.size() > kMaxInboxItems) {
          inbox_dropped.fetch_add(static_cast<std::int64_t>(answers.size()),
                                  std::memory_order_relaxed);
          return;
        }
        for (const msg::WheelTorques& answer : answers) inbox.emplace_back(answer);
      }
      inbox_cv.notify_one();
    } catch (...) {
      inbox_dropped.fetch_add(static_cast<std::int64_t>(answers.size()), std::memory_order_relaxed);
    }
  }

  template <typename T>
  void Enqueue(const T& sample) noexcept {
    try {
      {
        std::lock_guard lock(inbox_mutex);
        if (inbox.size() >= kMaxInboxItems) {
          inbox_dropped.fetch_add(1, std::memory_order_relaxed);
          return;
        }
        inbox.emplace_back(sample);
      }
      inbox_cv.notify_one();
    } catch (...) {
      inbox_dropped.fetch_add(1, std::memory_order_relaxed);
    }
  }

  template <typename T>
  std::unique_ptr<dds::Reader<T>> MakeReader(
      dds::Participant& participant,
      const char* qos_profile = dds::TopicTraits<T>::kReaderProfile) {
    typename dds::Reader<T>::Options reader_options;
    reader_options.on_sample = [this](const T& sample, const dds::SampleMeta&) { Enqueue(sample); };
    if constexpr (dds::TopicTraits<T>::kRobotPartitioned) {
      // Each robot's samples from its partition only.
      for (const scenario::RobotConfig& robot : scenario.robots) {
        reader_options.robot_ids.push_back(static_cast<dds::RobotId>(robot.id));
      }
    } else if constexpr (dds::TopicTraits<T>::kKeyed) {
      // The scenario's robots only (no made-up robots' samples queued).
      for (const scenario::RobotConfig& robot : scenario.robots) {
        reader_options.accept_robot_ids.push_back(static_cast<dds::RobotId>(robot.id));
      }
    }
    return std::make_unique<dds::Reader<T>>(participant, dds::TopicTraits<T>::kTopic, qos_profile,
                                            std::move(reader_options));
  }

  // A participant and its event writer (what the constructor needs to report a failure).
  std::unique_ptr<RecorderEdge> JoinDomain() {
    auto joined = std::make_unique<RecorderEdge>();
    joined->participant =
        std::make_unique<dds::Participant>(dds::ParticipantConfigFor(options, "convoy-record"));
    joined->event_writer = std::make_unique<dds::Writer<msg::RunEvent>>(*joined->participant);
    return joined;
  }

  void Subscribe(RecorderEdge& to) {
    to.assignment_reader = MakeReader<msg::Assignment>(*to.participant);
    to.event_reader = MakeReader<msg::RunEvent>(*to.participant);
    to.status_reader = MakeReader<msg::PlantStatus>(*to.participant);
    // Reliable and transient-local: every batch, also those written before this reader matched.
    to.answer_reader = MakeReader<msg::AnswerBatch>(*to.participant);
    to.summary_writer = std::make_unique<dds::Writer<msg::RecordSummary>>(*to.participant);
  }

  // A fresh participant with every reader and writer takes over; the current one keeps
  // reading until the fresh one has (RetireWhenTakenOver).
  void Rejoin(const std::string& why) {
    ++result.rejoins;
    std::fprintf(stderr,
                 "convoy-record: rejoining the domain with a fresh participant (%d of at most "
                 "%d): %s\n",
                 result.rejoins, kMaxRejoins, why.c_str());
    std::unique_ptr<RecorderEdge> fresh = JoinDomain();
    Subscribe(*fresh);
    Retire();  // an earlier one still retiring goes now
    retiring = std::move(edge);
    rejoined_at = Clock::now();
    taken_over_at.reset();
    edge = std::move(fresh);
  }

  // Retires the replaced participant kRetireAfter after each fresh reader matched as many
  // writers as its counterpart (kRetireAtLatest after the rejoin if they never do).
  void RetireWhenTakenOver() {
    if (!retiring) return;
    const Clock::time_point now = Clock::now();
    if (!taken_over_at && edge->MatchesAsManyWritersAs(*retiring)) {
      taken_over_at = now;
    }
    if ((taken_over_at && now - *taken_over_at >= kRetireAfter) ||
        now - rejoined_at >= kRetireAtLatest) {
      if (!taken_over_at) {
        std::fprintf(stderr,
                     "convoy-record: %lld s after the rejoin the fresh participant's readers have "
                     "not matched every writer the replaced one's had; retiring it anyway\n",
                     static_cast<long long>(kRetireAtLatest.count()));
      }
      Retire();
    }
  }

  void Retire() {
    if (!retiring) return;
    retiring->StopReading();
    retiring.reset();
  }

  // Secured: why the recorder should rejoin now (empty: it should not).
  std::string RejoinCause(Clock::time_point started) {
    if (options.test_rejoin_after_s > 0.0 && !test_rejoin_done &&
        Clock::now() - started >= std::chrono::duration<double>(options.test_rejoin_after_s)) {
      test_rejoin_done = true;
      return "--test-rejoin-after-s";
    }
    if (options.keystore.empty() || result.rejoins >= kMaxRejoins || result.plant_finished ||
        Clock::now() < next_peer_check) {
      return "";
    }
    next_peer_check = Clock::now() + kPeerCheckPeriod;
    const std::vector<dds::PeerState> peers = edge->participant->Peers();
    for (const std::string& name : expected_peers) {
      if (dds::HandshakeStuck(peers, name, kStuckHandshakeS)) {
        return "the DDS Security handshake with '" + name + "' is stuck";
      }
    }
    return "";
  }

  // No more callbacks after this: the inbox can be drained without the lock racing anyone.
  void StopReading() {
    Retire();
    if (edge) edge->StopReading();
  }

  void TearDownDds() {
    StopReading();
    edge.reset();
  }

  // Tells the plant (msg::RecordSummary, for summary.json) what the record holds, once the
  // footer is on disk; waits a little for the plant to acknowledge it. False when nothing is
  // matched or it was not acknowledged (a plant that does not wait for the recorder is normal).
  bool PublishSummary() {
    if (!edge || !edge->summary_writer) return false;
    dds::Writer<msg::RecordSummary>& summary_writer = *edge->summary_writer;
    domain::RecordingSummary recording;
    recording.record_path = options.out_path.string();
    recording.ticks_written = result.ticks_written;
    recording.gaps_per_robot = result.gaps_per_robot;
    const msg::RecordSummary message = convert::ToMsg(recording);
    if (!summary_writer.Write(message)) return false;
    return summary_writer.MatchedCount() > 0 &&
           summary_writer.WaitForAcknowledgments(std::chrono::seconds(2));
  }

  // ---- writer thread ----
  bool Known(int robot_id) const { return out.count(robot_id) != 0; }

  void Handle(const msg::WheelTorques& sample) {
    std::string why;
    const std::optional<domain::TorqueAnswer> torques = convert::FromMsg(sample, &why);
    if (!torques) {
      ++result.rejected;
      return;
    }
    const int id = torques->robot_id;
    if (!Known(id)) return;
    if (torques->tick >= static_cast<std::uint64_t>(run_ticks) ||
        static_cast<std::int64_t>(torques->tick) >
            std::max(plant_ticks, next_tick) + kMaxTicksAheadOfThePlant) {
      ++result.beyond_the_plant_refused;  // a tick the plant has not published (or never will)
      return;
    }
    const auto k = static_cast<std::int64_t>(torques->tick);
    max_tick_seen = std::max(max_tick_seen, k);
    if (k < next_tick) {
      ++result.late_dropped;
      return;
    }
    PendingTick& tick = Pending(k);
    if (!tick.torques.emplace(id, *torques).second) ++result.duplicates_dropped;
    TryComplete(k);
    if (k - next_tick > kMaxPendingTicks) WriteThrough(k - kMaxPendingTicks);
  }

  void Handle(const msg::Assignment& assignment) {
    const int id = static_cast<int>(assignment.robot_id());
    if (!Known(id)) return;
    const auto epoch = static_cast<std::int64_t>(assignment.epoch());
    auto [it, inserted] = epochs.emplace(id, epoch);
    if (!inserted) {
      if (epoch < it->second) return;  // older than the one in force
      it->second = epoch;
    }
    out[id] = assignment.role() == msg::ROLE_OUT;
  }

  void Handle(const msg::RunEvent& sample) {
    std::string why;
    const std::optional<domain::RunEvent> event = convert::FromMsg(sample, &why);
    if (!event) {
      ++result.rejected;
      return;
    }
    if (!event_repeats.FirstTime(sample.stamp_ns(), sample.kind().to_string(), sample.robot_id(),
                                 sample.detail().to_string())) {
      ++result.duplicate_events_dropped;
      return;
    }
    pb::Record record;
    convert::ToProto(*event, record.mutable_event());
    Write(record);
    ++result.events_written;
  }

  void Handle(const msg::PlantStatus& status) {
    if (status.tick() > static_cast<std::uint64_t>(run_ticks)) {  // no plant of this run's
      ++result.rejected;
      return;
    }
    plant_ticks = std::max(plant_ticks, static_cast<std::int64_t>(status.tick()));
    if (status.finished() && !result.plant_finished) {
      result.plant_finished = true;
      finished_at = Clock::now();
    }
  }

  // Tick k is complete when every robot not out has its pose and torques; then it and every
  // earlier pending tick are written.
  PendingTick& Pending(std::int64_t k) {
    auto [it, inserted] = pending.try_emplace(k);
    if (inserted) it->second.out = out;
    return it->second;
  }

  void TryComplete(std::int64_t k) {
    const PendingTick& tick = pending.at(k);
    for (const auto& [id, is_out] : tick.out) {
      if (is_out) continue;
      if (tick.torques.count(id) == 0) return;
    }
    WriteThrough(k);
  }

  // Writes the pending ticks up to and including `last` (ticks with nothing at all are gaps).
  void WriteThrough(std::int64_t last) {
    while (next_tick <= last) {
      const auto it = pending.find(next_tick);
      if (it == pending.end()) {
        CountGaps(nullptr);
      } else {
        WriteTick(next_tick, it->second);
        pending.erase(it);
      }
      ++next_tick;
    }
  }

  void CountGaps(const PendingTick* tick) {
    for (const auto& [id, is_out] : tick != nullptr ? tick->out : out) {
      if (is_out) continue;
      if (tick == nullptr || tick->torques.count(id) == 0) ++result.gaps_per_robot[id];
    }
  }

  void WriteTick(std::int64_t k, const PendingTick& tick) {
    CountGaps(&tick);
    if (tick.torques.empty()) return;  // nothing to record: all gaps
    pb::Record record;
    pb::Tick* out_tick = record.mutable_tick();
    out_tick->set_tick(k);
    // The plant's tick k is at sim time k step_s (Pose.stamp_ns, in lockstep and real time).
    const double t_s = static_cast<double>(k) * scenario.step_s;
    out_tick->set_t_s(t_s);
    for (const auto& [id, answer] : tick.torques) {
      // The measured poses the step used, as the agent sent them: errors as its controller
      // saw them.
      convert::ToProto(run::RobotTickOf(t_s, answer, answer.pose, answer.leader_pose),
                       out_tick->add_robots());
    }
    Write(record);
    ++result.ticks_written;
  }

  void Finish(double wall_s) {
    // Every tick of the run: those seen and those the plant says it completed.
    WriteThrough(std::max(max_tick_seen, plant_ticks - 1));
    pb::Record record;
    pb::Footer* footer = record.mutable_footer();
    footer->set_ticks(result.ticks_written);
    footer->set_wall_s(wall_s);
    for (const auto& [id, gaps] : result.gaps_per_robot) {
      pb::RobotGaps* g = footer->add_gaps_per_robot();
      g->set_robot_id(id);
      g->set_gaps(gaps);
    }
    Write(record);
    IoStep([&] { writer->Close(); });
  }

  // Run(): records until *stop or the plant's end, then the footer. Throws IoFailure when a
  // run output cannot be written, std::runtime_error on a DDS failure.
  RecorderResult Record(const std::atomic<bool>* stop) {
    const auto started = Clock::now();
    Subscribe(*edge);
    std::vector<Item> batch;
    const auto grace = std::chrono::duration_cast<Clock::duration>(
        std::chrono::duration<double>(options.finish_grace_s));
    // Ready once reading: the plant waits for its answer writer to match this reader.
    if (!options.ready_file.empty()) {
      IoStep([&] { run::WriteTextFile(options.ready_file, ""); });
    }
    while (!(stop != nullptr && stop->load())) {
      if (const std::string why = RejoinCause(started); !why.empty()) Rejoin(why);
      RetireWhenTakenOver();
      if (result.plant_finished && Clock::now() - finished_at >= grace) break;
      {
        std::unique_lock lock(inbox_mutex);
        inbox_cv.wait_for(lock, std::chrono::milliseconds(50), [&] { return !inbox.empty(); });
        batch.swap(inbox);
      }
      for (const Item& item : batch) {
        std::visit([&](const auto& sample) { Handle(sample); }, item);
      }
      batch.clear();
    }
    Retire();
    StopReading();  // no more callbacks: drain what is left
    for (const Item& item : inbox) {
      std::visit([&](const auto& sample) { Handle(sample); }, item);
    }
    inbox.clear();
    result.inbox_dropped = inbox_dropped.load();
    result.answer_batches = answer_batches.load();
    result.rejected += oversized_batches.load();
    Finish(std::chrono::duration<double>(Clock::now() - started).count());
    result.summary_acknowledged = PublishSummary();
    TearDownDds();
    return result;
  }

  const scenario::Scenario& scenario;
  RecorderOptions options;
  std::optional<record::RunRecordWriter> writer;  // run.record and run.mcap
  RecorderResult result;

  std::mutex inbox_mutex;
  std::condition_variable inbox_cv;
  std::vector<Item> inbox;
  std::atomic<std::int64_t> inbox_dropped{0};
  std::atomic<std::int64_t> answer_batches{0};
  std::atomic<std::int64_t> oversized_batches{0};  // refused: more than MAX_BATCH_ANSWERS

  std::vector<std::string> expected_peers;  // participant names of the run, for RejoinCause
  std::unique_ptr<RecorderEdge> edge;
  // The one a rejoin replaced, until the fresh one took over.
  std::unique_ptr<RecorderEdge> retiring;
  Clock::time_point rejoined_at{};
  std::optional<Clock::time_point> taken_over_at;  // when the fresh readers matched
  Clock::time_point next_peer_check{};
  bool test_rejoin_done = false;
  domain::EventRepeats event_repeats;  // events already written (a rejoin's re-delivery)

  std::map<int, bool> out;  // robot id -> ROLE_OUT per its latest assignment
  std::map<int, std::int64_t> epochs;
  std::map<std::int64_t, PendingTick> pending;
  std::int64_t next_tick = 0;  // the next tick to write
  std::int64_t max_tick_seen = -1;
  std::int64_t plant_ticks = 0;  // ticks the plant completed (PlantStatus.tick)
  const std::int64_t run_ticks = scenario.StepCount();  // the plant's ticks are 0 .. run_ticks - 1
  Clock::time_point finished_at{};
};

RecorderApp::RecorderApp(const scenario::Scenario& scenario, const RecorderOptions& options)
    : impl_(std::make_unique<Impl>(scenario, options)) {}

RecorderApp::~RecorderApp() {
  if (impl_) impl_->TearDownDds();
}

RecorderResult RecorderApp::Run(const std::atomic<bool>* stop) {
  Impl& s = *impl_;
  try {
    return s.Record(stop);
  } catch (const IoFailure& failure) {
    s.ReportIoFailure(failure.what());
    s.TearDownDds();
    throw;
  }
}

std::string FormatGaps(const std::map<int, std::int64_t>& gaps_per_robot) {
  std::ostringstream text;
  text << "gaps:";
  bool first = true;
  for (const auto& [id, gaps] : gaps_per_robot) {
    text << (first ? " " : ", ") << "robot " << id << ": " << gaps;
    first = false;
  }
  return text.str();
}

}  // namespace convoy::recorder
