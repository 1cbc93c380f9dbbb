#pragma once
// The plant process's DDS edge (private to plant/): the participant, its writers (poses, run
// events, plant status) and readers (wheel torques, assignments, run events, the recorder's
// summary). The readers' callbacks run on Fast DDS threads and only validate the sample
// (convoy::convert) and copy it into the Mailbox under its mutex; the loop (plant_app.cpp)
// reads the Mailbox and never waits on DDS.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <mutex>
#include <unordered_map>
#include <vector>

#include "convoy/dds/edge.hpp"
#include "convoy/domain/event_repeats.hpp"
#include "convoy/domain/run_event.hpp"
#include "convoy/domain/torque_answer.hpp"
#include "convoy/msg/convoy.h"
#include "convoy/plant_app/lockstep_scheduler.hpp"
#include "convoy/plant_app/plant_app.hpp"
#include "ros2_mirror.hpp"

namespace convoy::plant_app {

using Clock = std::chrono::steady_clock;

inline constexpr std::size_t kNoRobot = std::numeric_limits<std::size_t>::max();
// Answers for the record wait at most this long in the plant (ForwardAnswers), and at most
// kMaxForwardPending of them.
inline constexpr auto kAnswerBatchPeriod = std::chrono::milliseconds(20);
inline constexpr std::size_t kMaxForwardPending = 64 * msg::MAX_BATCH_ANSWERS;

// Robot id -> index in scenario order.
class RobotIndex {
 public:
  explicit RobotIndex(const scenario::Scenario& scenario);
  // kNoRobot for an id the scenario does not have (or outside 0..2^32-1).
  std::size_t Of(long long id) const;
  // The scenario's robot ids, in its order.
  const std::vector<dds::RobotId>& ids() const { return ids_; }

 private:
  std::unordered_map<std::uint32_t, std::size_t> index_of_;
  std::vector<dds::RobotId> ids_;
};

// What the DDS callbacks hand to the loop. Everything but the atomics is guarded by `mutex`.
struct Mailbox {
  Mailbox(std::size_t robots, LockstepScheduler::Config scheduler_config);

  std::mutex mutex;
  std::condition_variable cv;  // notified when a tick completes or an assignment changes
  LockstepScheduler scheduler;
  std::vector<domain::TorqueAnswer> answer;  // answers of the current lockstep tick
  std::vector<domain::TorqueAnswer> latest;  // latest valid answer, newest tick (real time)
  std::vector<char> has_latest;
  // When `latest` arrived (real time: the board-side torque timeout).
  std::vector<std::chrono::steady_clock::time_point> latest_at;
  std::vector<std::int64_t> assigned_epoch;  // -1: none yet
  std::vector<std::size_t> retry_leader;     // whose pose to re-publish with robot i's
  std::vector<domain::RunEvent> events;      // other processes' events, not yet accounted for
  std::size_t events_received = 0;           // other processes' events accepted so far
  std::atomic<std::uint64_t> rejected_samples{0}, unknown_samples{0}, rejected_events{0};
  std::atomic<std::uint64_t> events_over_limit{0};  // refused: kMaxReceivedEvents reached
  // The newest tick whose poses went out: an answer to a later one answers no pose of this
  // plant (forged, or from another run) and is refused, counted in future_answers; kept, it
  // would stay the newest answer and be applied in real time in place of every real one.
  std::atomic<std::uint64_t> published_tick{0}, future_answers{0};
  std::atomic<bool> recorder_died{false};    // the launcher said so (EventKind::kRecorderDied)
  std::atomic<bool> convoy_admitted{false};  // the supervisor said so (kConvoyAdmitted)
  // The newest sim time by which the launcher has applied every scripted fault due
  // (kFaultsApplied), ns; -1: none yet.
  std::atomic<std::int64_t> faults_applied_ns{-1};
  // For the run record (only while a recorder runs, PlantEdge::forwards_answers()): each robot's
  // first answer to each tick, in order of arrival, until PlantEdge::ForwardAnswers sends them
  // to the recorder. Bounded: beyond kMaxForwardPending an answer is dropped and counted (the
  // recorder counts its tick as a gap).
  std::vector<msg::WheelTorques> forward;
  std::vector<std::uint64_t> forward_next_tick;  // per robot: forward answers of ticks >= this
  std::uint64_t forward_dropped = 0;
};

class PlantEdge {
 public:
  // Creates the participant and every endpoint (the record-summary reader only when
  // config.recorder_wait_s > 0). Throws std::runtime_error on a DDS failure. `ros2_matched`
  // (optional) counts the ROS 2 mirrors' matched subscriptions (Ros2Mirror).
  PlantEdge(const PlantAppConfig& config, const RobotIndex& robots, Mailbox& mailbox,
            std::atomic<int>* ros2_matched = nullptr);
  ~PlantEdge();  // readers first: no callback runs into a half-destroyed edge
  PlantEdge(const PlantEdge&) = delete;
  PlantEdge& operator=(const PlantEdge&) = delete;

  // The poses of one tick, in PoseFrames of at most MAX_FRAME_POSES: all of them, or those of
  // the robots `which` (indices into `poses`: a retry). Best effort: the poses of a refused
  // frame are counted (pose_write_failures()).
  void WritePoses(const std::vector<msg::Pose>& poses);
  void WritePoses(const std::vector<msg::Pose>& poses, const std::vector<std::size_t>& which);
  void WriteEvent(const domain::RunEvent& event);
  void WriteStatus(const msg::PlantStatus& status);
  // Before exiting on a failure: gives the events written so far a chance to reach their
  // readers (waits up to `timeout` for a matched reader, then as long for acknowledgments).
  void DeliverEvents(std::chrono::milliseconds timeout);
  // Sends the answers received since the last call to the recorder (msg::AnswerBatch, at most
  // MAX_BATCH_ANSWERS per batch): at once when `all` (the end of the run) or a batch is full,
  // otherwise once kAnswerBatchPeriod has passed since the last batch. Never blocks (keep-last).
  void ForwardAnswers(Clock::time_point now, bool all);
  // Whether answers are forwarded (a recorder runs: config.recorder_wait_s > 0).
  bool forwards_answers() const { return answers_writer_ != nullptr; }
  // Waits up to `timeout` for the recorder's answer reader; false if it did not match.
  bool WaitForRecorder(std::chrono::milliseconds timeout);
  std::uint64_t answer_batches() const { return answer_sequence_; }
  std::uint64_t answer_write_failures() const { return answer_write_failures_; }
  // The recorder's summary, once it arrived.
  bool TakeRecordSummary(msg::RecordSummary& out);
  // Torques refused because their writer is not in their robot's partition (another robot's
  // agent writing for this one: dds::Reader::RefusedForeignRobotCount).
  std::uint64_t RefusedForeignTorques() const { return torque_reader_->RefusedForeignRobotCount(); }

  std::uint64_t pose_write_failures() const { return pose_write_failures_; }
  std::uint64_t event_write_failures() const { return event_write_failures_; }
  // The ROS 2-visible mirrors (scenario dds.ros2_names), else nullptr.
  Ros2Mirror* ros2_mirror() { return ros2_mirror_.get(); }

 private:
  void OnTorques(const msg::WheelTorques& sample);
  void OnAssignment(const msg::Assignment& sample);
  void OnEvent(const msg::RunEvent& sample, const dds::SampleMeta& meta);
  // frame_ collects one tick's poses: AddToFrame writes it when it is full, FlushFrame writes
  // what it holds (if anything) and empties it.
  void AddToFrame(const msg::Pose& pose);
  void FlushFrame();

  const RobotIndex& robots_;
  Mailbox& mailbox_;
  std::uint64_t pose_write_failures_ = 0, event_write_failures_ = 0;
  std::vector<msg::WheelTorques> forwarding_;  // taken from the mailbox by ForwardAnswers
  msg::AnswerBatch batch_;
  std::uint64_t answer_sequence_ = 0, answer_write_failures_ = 0;
  Clock::time_point last_batch_at_{};
  std::unique_ptr<dds::Participant> participant_;
  msg::PoseFrame frame_;  // reused by WritePoses
  std::unique_ptr<dds::Writer<msg::PoseFrame>> pose_writer_;
  std::unique_ptr<dds::Writer<msg::RunEvent>> event_writer_;
  std::unique_ptr<dds::Writer<msg::PlantStatus>> status_writer_;
  std::unique_ptr<dds::Writer<msg::AnswerBatch>> answers_writer_;  // with a recorder only
  std::unique_ptr<Ros2Mirror> ros2_mirror_;                        // dds.ros2_names only
  eprosima::fastdds::dds::InstanceHandle_t own_event_writer_;
  domain::EventRepeats event_repeats_;  // other processes' events seen (under mailbox_.mutex)
  std::unique_ptr<dds::Reader<msg::WheelTorques>> torque_reader_;
  std::unique_ptr<dds::Reader<msg::Assignment>> assignment_reader_;
  std::unique_ptr<dds::Reader<msg::RunEvent>> event_reader_;
  std::unique_ptr<dds::Reader<msg::RecordSummary>> record_summary_reader_;
};

}  // namespace convoy::plant_app
