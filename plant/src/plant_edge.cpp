#include "plant_edge.hpp"

#include <algorithm>
#include <cstddef>
#include <string>
#include <utility>

#include "convoy/convert/wire.hpp"

namespace convoy::plant_app {

RobotIndex::RobotIndex(const scenario::Scenario& scenario) {
  for (std::size_t i = 0; i < scenario.robots.size(); ++i) {
    index_of_[static_cast<std::uint32_t>(scenario.robots[i].id)] = i;
    ids_.push_back(static_cast<dds::RobotId>(scenario.robots[i].id));
  }
}

std::size_t RobotIndex::Of(long long id) const {
  if (id < 0 || id > std::numeric_limits<std::uint32_t>::max()) return kNoRobot;
  const auto it = index_of_.find(static_cast<std::uint32_t>(id));
  return it == index_of_.end() ? kNoRobot : it->second;
}

Mailbox::Mailbox(std::size_t robots, LockstepScheduler::Config scheduler_config)
    : scheduler(scheduler_config),
      answer(robots),
      latest(robots),
      has_latest(robots, 0),
      latest_at(robots),
      assigned_epoch(robots, -1),
      retry_leader(robots, kNoRobot),
      forward_next_tick(robots, 0) {}

PlantEdge::PlantEdge(const PlantAppConfig& config, const RobotIndex& robots, Mailbox& mailbox,
                     std::atomic<int>* ros2_matched)
    : robots_(robots), mailbox_(mailbox) {
  participant_ = std::make_unique<dds::Participant>(
      dds::ParticipantConfigFor(config, config.participant_name));
  pose_writer_ = std::make_unique<dds::Writer<msg::PoseFrame>>(*participant_);
  frame_.poses().reserve(std::min<std::size_t>(robots_.ids().size(), msg::MAX_FRAME_POSES));
  event_writer_ = std::make_unique<dds::Writer<msg::RunEvent>>(*participant_);
  status_writer_ = std::make_unique<dds::Writer<msg::PlantStatus>>(*participant_);
  own_event_writer_ = event_writer_->handle();
  if (config.recorder_wait_s > 0.0) {
    answers_writer_ = std::make_unique<dds::Writer<msg::AnswerBatch>>(*participant_);
    mailbox_.forward.reserve(msg::MAX_BATCH_ANSWERS);
    forwarding_.reserve(msg::MAX_BATCH_ANSWERS);
  }

  dds::Reader<msg::WheelTorques>::Options torque_options;
  torque_options.on_sample = [this](const msg::WheelTorques& s, const dds::SampleMeta&) {
    OnTorques(s);
  };
  torque_options.robot_ids = robots_.ids();  // each robot's torques from its partition only
  torque_reader_ =
      std::make_unique<dds::Reader<msg::WheelTorques>>(*participant_, std::move(torque_options));
  dds::Reader<msg::Assignment>::Options assignment_options;
  assignment_options.on_sample = [this](const msg::Assignment& s, const dds::SampleMeta&) {
    OnAssignment(s);
  };
  assignment_reader_ =
      std::make_unique<dds::Reader<msg::Assignment>>(*participant_, std::move(assignment_options));
  dds::Reader<msg::RunEvent>::Options event_options;
  event_options.on_sample = [this](const msg::RunEvent& s, const dds::SampleMeta& meta) {
    OnEvent(s, meta);
  };
  event_reader_ =
      std::make_unique<dds::Reader<msg::RunEvent>>(*participant_, std::move(event_options));
  if (config.recorder_wait_s > 0.0) {
    record_summary_reader_ = std::make_unique<dds::Reader<msg::RecordSummary>>(*participant_);
  }
  if (config.scenario.dds.ros2_names) {
    std::vector<int> ids;
    for (const scenario::RobotConfig& robot : config.scenario.robots) ids.push_back(robot.id);
    ros2_mirror_ = std::make_unique<Ros2Mirror>(*participant_, ids, ros2_matched);
  }
}

PlantEdge::~PlantEdge() {
  ros2_mirror_.reset();
  record_summary_reader_.reset();
  event_reader_.reset();
  assignment_reader_.reset();
  torque_reader_.reset();
}

void PlantEdge::OnTorques(const msg::WheelTorques& sample) {
  const std::size_t i = robots_.Of(sample.robot_id());
  if (i == kNoRobot) {
    mailbox_.unknown_samples.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  std::string why;
  const std::optional<domain::TorqueAnswer> answer = convert::FromMsg(sample, &why);
  if (!answer) {
    mailbox_.rejected_samples.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  if (answer->tick > mailbox_.published_tick.load(std::memory_order_acquire)) {
    mailbox_.future_answers.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  bool complete = false;
  {
    std::lock_guard lock(mailbox_.mutex);
    // The newest tick's answer is the one in force (a reordered older one does not replace it).
    if (mailbox_.has_latest[i] == 0 || answer->tick >= mailbox_.latest[i].tick) {
      mailbox_.latest[i] = *answer;
      mailbox_.has_latest[i] = 1;
      mailbox_.latest_at[i] = std::chrono::steady_clock::now();
    }
    if (mailbox_.scheduler.OnAnswer(i, answer->tick)) {
      mailbox_.answer[i] = *answer;
      complete = mailbox_.scheduler.Complete();
    }
    // For the record: each robot's first answer to each tick (a repeat from an agent's cache,
    // or a reordered older one, is not sent again).
    if (answers_writer_ && answer->tick >= mailbox_.forward_next_tick[i]) {
      mailbox_.forward_next_tick[i] = answer->tick + 1;
      if (mailbox_.forward.size() < kMaxForwardPending) {
        mailbox_.forward.push_back(sample);
      } else {
        ++mailbox_.forward_dropped;
      }
    }
  }
  if (complete) mailbox_.cv.notify_one();
}

void PlantEdge::OnAssignment(const msg::Assignment& sample) {
  const std::size_t i = robots_.Of(sample.robot_id());
  if (i == kNoRobot) return;
  {
    std::lock_guard lock(mailbox_.mutex);
    const auto epoch = static_cast<std::int64_t>(sample.epoch());
    if (epoch < mailbox_.assigned_epoch[i]) return;  // older than the one in force
    mailbox_.assigned_epoch[i] = epoch;
    // Takes effect at once (also while waiting): an out robot is not waited for.
    mailbox_.scheduler.SetOut(i, sample.role() == msg::ROLE_OUT);
    mailbox_.retry_leader[i] =
        sample.role() == msg::ROLE_FOLLOWER ? robots_.Of(sample.leader_id()) : kNoRobot;
  }
  mailbox_.cv.notify_one();
}

void PlantEdge::OnEvent(const msg::RunEvent& sample, const dds::SampleMeta& meta) {
  if (meta.publication_handle == own_event_writer_) return;  // ours: already accounted for
  std::string why;
  std::optional<domain::RunEvent> event = convert::FromMsg(sample, &why);
  if (!event) {
    mailbox_.rejected_events.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  std::lock_guard lock(mailbox_.mutex);
  // A repeat (a rejoined supervisor's fresh event writer writes its history again) counts once.
  if (!event_repeats_.FirstTime(sample.stamp_ns(), sample.kind().to_string(), sample.robot_id(),
                                sample.detail().to_string())) {
    return;
  }
  // What the plant acts on, even past the limit below (a flag or a newest time each).
  if (event->kind == domain::EventKind::kRecorderDied) mailbox_.recorder_died.store(true);
  if (event->kind == domain::EventKind::kConvoyAdmitted) mailbox_.convoy_admitted.store(true);
  if (event->kind == domain::EventKind::kFaultsApplied) {
    const std::int64_t applied_ns = sample.stamp_ns();
    std::int64_t known_ns = mailbox_.faults_applied_ns.load();
    while (applied_ns > known_ns &&
           !mailbox_.faults_applied_ns.compare_exchange_weak(known_ns, applied_ns)) {
    }
  }
  if (mailbox_.events_received >= kMaxReceivedEvents) {
    mailbox_.events_over_limit.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  ++mailbox_.events_received;
  mailbox_.events.push_back(std::move(*event));
}

void PlantEdge::WritePoses(const std::vector<msg::Pose>& poses) {
  for (const msg::Pose& pose : poses) AddToFrame(pose);
  FlushFrame();
}

void PlantEdge::WritePoses(const std::vector<msg::Pose>& poses,
                           const std::vector<std::size_t>& which) {
  for (const std::size_t i : which) AddToFrame(poses[i]);
  FlushFrame();
}

void PlantEdge::AddToFrame(const msg::Pose& pose) {
  frame_.poses().push_back(pose);
  if (frame_.poses().size() == msg::MAX_FRAME_POSES) FlushFrame();
}

void PlantEdge::FlushFrame() {
  std::vector<msg::Pose>& poses = frame_.poses();
  if (poses.empty()) return;
  frame_.tick(poses.front().tick());
  if (!pose_writer_->Write(frame_)) pose_write_failures_ += poses.size();
  poses.clear();
}

void PlantEdge::WriteEvent(const domain::RunEvent& event) {
  if (!event_writer_->Write(convert::ToMsg(event))) ++event_write_failures_;
}

void PlantEdge::WriteStatus(const msg::PlantStatus& status) {
  status_writer_->Write(status);  // best effort: the next one supersedes a refused one
}

void PlantEdge::DeliverEvents(std::chrono::milliseconds timeout) {
  event_writer_->WaitForMatched(1, timeout);
  event_writer_->WaitForAcknowledgments(timeout);
}

void PlantEdge::ForwardAnswers(Clock::time_point now, bool all) {
  if (!answers_writer_) return;
  {
    std::lock_guard lock(mailbox_.mutex);
    const std::size_t pending = mailbox_.forward.size();
    if (pending == 0) return;
    if (!all && pending < msg::MAX_BATCH_ANSWERS && now - last_batch_at_ < kAnswerBatchPeriod) {
      return;
    }
    forwarding_.swap(mailbox_.forward);  // the callbacks go on filling the other vector
  }
  last_batch_at_ = now;
  std::vector<msg::WheelTorques>& answers = batch_.answers();
  for (std::size_t first = 0; first < forwarding_.size(); first += msg::MAX_BATCH_ANSWERS) {
    const std::size_t last = std::min(forwarding_.size(), first + msg::MAX_BATCH_ANSWERS);
    answers.assign(forwarding_.begin() + static_cast<std::ptrdiff_t>(first),
                   forwarding_.begin() + static_cast<std::ptrdiff_t>(last));
    batch_.sequence_number(answer_sequence_++);
    // Keep-last: a refusal is a lost batch, which the recorder counts as gaps.
    if (!answers_writer_->Write(batch_)) ++answer_write_failures_;
  }
  forwarding_.clear();
}

bool PlantEdge::WaitForRecorder(std::chrono::milliseconds timeout) {
  return answers_writer_ == nullptr || answers_writer_->WaitForMatched(1, timeout);
}

bool PlantEdge::TakeRecordSummary(msg::RecordSummary& out) {
  return record_summary_reader_ != nullptr && record_summary_reader_->TryGetLatest(0, out);
}

}  // namespace convoy::plant_app
