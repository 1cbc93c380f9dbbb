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
#include <set>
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
#include "convoy/record/record_io.hpp"
#include "convoy/run/output_file.hpp"
#include "convoy/run/record_sink.hpp"
#include "convoy/run/run_account.hpp"

namespace convoy::recorder {
namespace {

namespace pb = record::proto;
using Clock = std::chrono::steady_clock;

// A tick still incomplete this many ticks after a later one arrived is written with what it has
// (its missing torques are gaps): bounds memory, and what a killed recorder loses. Twice the
// torque writers' history: one robot's torques repaired from its writer's history (the reader
// is reliable and transient-local, kTorquesRecordReaderProfile) may arrive that far behind
// another robot's.
constexpr std::int64_t kMaxPendingTicks = 2 * dds::kTorquesHistoryDepth;
// Torques of a tick this far ahead of the plant's progress (its status, or the newest tick
// written) are refused: the plant publishes the poses of tick k before any answer to them, and
// its status at least every 100 ms (10 to 20 ticks), so no agent is that far ahead. Without the
// bound, one forged answer far in the future made the recorder write every tick up to it as
// gaps (the record lost, and at 2^62 a walk that never ended).
constexpr std::int64_t kMaxTicksAheadOfThePlant = 1024;
// Samples waiting for the writer thread at most; beyond, a sample is dropped and counted
// (inbox_dropped): bounds the memory a flood can take while the writer is behind.
constexpr std::size_t kMaxInboxItems = 16384;
// Secure runs: how long past matching every agent's torque writer the recorder waits before it
// reports ready (see Record()). Across network namespaces (UDP only) the agents' writers reached
// this reader about 570 ms after it matched them (when torques were best effort, the first
// 37-41 ticks of each robot were missing from the record in one fresh-clone CI run).
constexpr std::chrono::milliseconds kSecureMatchSettle{1500};

using Item = std::variant<msg::WheelTorques, msg::RunEvent, msg::Assignment, msg::PlantStatus>;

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
    participant =
        std::make_unique<dds::Participant>(dds::ParticipantConfigFor(options, "convoy-record"));
    event_writer = std::make_unique<dds::Writer<msg::RunEvent>>(*participant);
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
    if (!event_writer) return;
    const domain::RunEvent event{
        static_cast<double>(std::max<std::int64_t>(max_tick_seen, 0)) * scenario.step_s,
        domain::EventKind::kIoError, 0, "convoy-record: " + cause};
    // Bounded, and only on this failure path. The recorder may fail at once, before discovery
    // is done: the event is written once a reader of another participant has matched (once
    // recording, the recorder's own event reader is matched at once), and then acknowledged.
    // Written before the match, it was lost about 1 run in 8 under ctest -j2 although the
    // writer reported it acknowledged.
    const int own_readers = event_reader ? 1 : 0;
    const bool matched = event_writer->WaitForMatched(own_readers + 1, std::chrono::seconds(5));
    event_writer->Write(convert::ToMsg(event));
    if (!matched) {
      std::fprintf(stderr,
                   "convoy-record: no reader of run events matched within 5 s: the "
                   "io_error event may be lost\n");
    } else if (!event_writer->WaitForAcknowledgments(std::chrono::seconds(3))) {
      std::fprintf(stderr,
                   "convoy-record: the io_error event was not acknowledged within 3 s: "
                   "it may be lost\n");
    }
  }

  // ---- DDS threads: copy into the inbox, nothing else ----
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
    return std::make_unique<dds::Reader<T>>(*participant, dds::TopicTraits<T>::kTopic, qos_profile,
                                            std::move(reader_options));
  }

  void SetUpDds() {
    assignment_reader = MakeReader<msg::Assignment>();
    event_reader = MakeReader<msg::RunEvent>();
    status_reader = MakeReader<msg::PlantStatus>();
    // Reliable and transient-local: every torque, also those written before this reader
    // matched (the plant's torque reader is best effort).
    torque_reader = MakeReader<msg::WheelTorques>(dds::kTorquesRecordReaderProfile);
    summary_writer = std::make_unique<dds::Writer<msg::RecordSummary>>(*participant);
  }

  // No more callbacks after this: the inbox can be drained without the lock racing anyone.
  void StopReading() {
    torque_reader.reset();
    status_reader.reset();
    event_reader.reset();
    assignment_reader.reset();
  }

  void TearDownDds() {
    StopReading();
    summary_writer.reset();
    event_writer.reset();
    participant.reset();
  }

  // Tells the plant (msg::RecordSummary, for summary.json) what the record holds, once the
  // footer is on disk; waits a little for the plant to acknowledge it. False when nothing is
  // matched or it was not acknowledged (a plant that does not wait for the recorder is normal).
  bool PublishSummary() {
    if (!summary_writer) return false;
    domain::RecordingSummary recording;
    recording.record_path = options.out_path.string();
    recording.ticks_written = result.ticks_written;
    recording.gaps_per_robot = result.gaps_per_robot;
    const msg::RecordSummary message = convert::ToMsg(recording);
    if (!summary_writer->Write(message)) return false;
    return summary_writer->MatchedCount() > 0 &&
           summary_writer->WaitForAcknowledgments(std::chrono::seconds(2));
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
    SetUpDds();
    std::vector<Item> batch;
    const auto grace = std::chrono::duration_cast<Clock::duration>(
        std::chrono::duration<double>(options.finish_grace_s));
    bool ready = options.ready_file.empty();
    std::optional<Clock::time_point> matched_at;
    while (!(stop != nullptr && stop->load())) {
      if (!ready && !matched_at &&
          torque_reader->MatchedCount() >= static_cast<int>(scenario.robots.size())) {
        matched_at = Clock::now();
      }
      // With DDS Security an agent's torque writer matches this reader only once it has this
      // reader's crypto tokens, a moment after this reader matched the writer (which it can
      // see). Torques written in between reach the record from the writer's history (up to
      // kTorquesHistoryDepth per robot) once it matches; that moment is not observable here, so
      // wait kSecureMatchSettle past the match before the plant starts, which keeps it well
      // within the history (with best-effort torques and no wait, 4-71 ticks were missed).
      const Clock::duration settle =
          options.keystore.empty() ? Clock::duration::zero() : kSecureMatchSettle;
      if (!ready && matched_at && Clock::now() - *matched_at >= settle) {
        ready = true;
        IoStep([&] { run::WriteTextFile(options.ready_file, ""); });
      }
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
    result.foreign_robot_refused = torque_reader ? torque_reader->RefusedForeignRobotCount() : 0;
    StopReading();  // no more callbacks: drain what is left
    for (const Item& item : inbox) {
      std::visit([&](const auto& sample) { Handle(sample); }, item);
    }
    inbox.clear();
    result.inbox_dropped = inbox_dropped.load();
    Finish(std::chrono::duration<double>(Clock::now() - started).count());
    result.summary_acknowledged = PublishSummary();
    TearDownDds();
    return result;
  }

  const scenario::Scenario& scenario;
  RecorderOptions options;
  std::optional<record::RecordWriter> writer;
  RecorderResult result;

  std::mutex inbox_mutex;
  std::condition_variable inbox_cv;
  std::vector<Item> inbox;
  std::atomic<std::int64_t> inbox_dropped{0};

  std::unique_ptr<dds::Participant> participant;
  std::unique_ptr<dds::Reader<msg::WheelTorques>> torque_reader;
  std::unique_ptr<dds::Reader<msg::Assignment>> assignment_reader;
  std::unique_ptr<dds::Reader<msg::RunEvent>> event_reader;
  std::unique_ptr<dds::Reader<msg::PlantStatus>> status_reader;
  std::unique_ptr<dds::Writer<msg::RecordSummary>> summary_writer;
  std::unique_ptr<dds::Writer<msg::RunEvent>> event_writer;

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
