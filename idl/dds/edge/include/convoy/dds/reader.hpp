#pragma once
// Typed DataReader of one convoy message type T on a Participant, with a named QoS profile.
// Samples are taken on Fast DDS's thread and handed over two ways:
//   - a latest-sample-per-key mailbox (TryGetLatest): a mutex held only for a copy, so the
//     control loop never waits on DDS;
//   - optional callbacks (Options), run on Fast DDS's thread: keep them short, never block.
// Liveliness and deadline events are reported per writer and per robot: the reader remembers
// which writer and which instance each robot's latest sample came from.
// Per-robot streams (TopicTraits<T>::kRobotPartitioned: torques, status) accept a robot's
// samples only from its partition "robot_<id>" (topics.hpp): with Options::robot_ids, one
// DataReader per robot in that robot's partition, which takes only that robot's samples (a
// writer in another robot's partition never shares its history, so it cannot flood a robot's
// samples out of it); without, one DataReader on every robot's partition that checks each
// sample's writer's partition (monitoring tools that do not know the robots).
// Bounded against floods of made-up robot ids: the keyed readers' DDS history holds at most
// 1024 instances (max_instances, deploy/dds/convoy_profiles.xml; Fast DDS 2.9.1 reclaims an
// instance only once its writers are gone, so a flooding writer that filled them keeps a robot
// new to the reader out until it leaves), Options::accept_robot_ids refuses every other robot
// before the mailbox, and the mailbox holds at most kMaxMailboxRobots robots.
// Construction throws std::runtime_error with context.
#include <algorithm>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include <fastdds/dds/common/InstanceHandle.hpp>
#include <fastdds/dds/core/status/DeadlineMissedStatus.hpp>
#include <fastdds/dds/core/status/LivelinessChangedStatus.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include "convoy/dds/endpoint.hpp"
#include "convoy/dds/participant.hpp"
#include "convoy/dds/return_code.hpp"
#include "convoy/dds/robot_id_filter.hpp"
#include "convoy/dds/traits.hpp"
#include "convoy/dds/wait.hpp"

namespace convoy::dds {

// The most robots a reader's mailbox holds: the wire's MAX_RECORDED_ROBOTS, and the scenario's
// robot limit.
inline constexpr std::size_t kMaxMailboxRobots = 1024;

// What came with a sample.
struct SampleMeta {
  int64_t source_timestamp_ns = 0;                              // writer's wall clock at write()
  int64_t reception_timestamp_ns = 0;                           // reader's wall clock at reception
  eprosima::fastdds::dds::InstanceHandle_t publication_handle;  // the writer (Writer::handle)
  eprosima::fastdds::dds::InstanceHandle_t instance_handle;     // the instance (key)
  uint64_t key_sample_count = 0;  // samples received for this key so far (1 = the first)
};

// A writer's liveliness changed (on_liveliness_changed).
struct LivelinessChange {
  eprosima::fastdds::dds::InstanceHandle_t writer;  // the writer it concerns
  bool alive = false;                               // true: (again) alive; false: lost or gone
  std::vector<RobotId> robot_ids;  // robots whose latest sample came from that writer
  int alive_writer_count = 0;      // writers currently alive on this reader
  int not_alive_writer_count = 0;  // matched writers currently not alive
};

// No sample of one instance within the deadline period (on_requested_deadline_missed).
struct DeadlineMiss {
  std::optional<RobotId> robot_id;  // empty if no sample of that instance was ever received
  eprosima::fastdds::dds::InstanceHandle_t instance_handle;
  uint32_t total_count = 0;  // deadline misses of this reader so far, all instances
};

template <typename T>
class Reader {
 public:
  using Traits = TopicTraits<T>;

  struct Options {
    // Every valid sample, after it is in the mailbox. Fast DDS thread.
    std::function<void(const T& sample, const SampleMeta& meta)> on_sample;
    std::function<void(const LivelinessChange& change)> on_liveliness_changed;
    std::function<void(const DeadlineMiss& miss)> on_deadline_missed;
    // Non-empty: deliver only these robots' samples (e.g. an agent's own pose and its
    // leader's), filtered by the writer where it can (robot_id_filter.hpp). Keyed types only,
    // not per-robot streams (use robot_ids).
    std::vector<RobotId> only_robot_ids;
    // Per-robot streams: the robots to read, one DataReader each in its partition (see the
    // top of this file). Empty: every robot, through one DataReader on kAnyRobotPartition.
    std::vector<RobotId> robot_ids;
    // Keyed types: non-empty, samples of any other robot are refused (RefusedUnknownRobotCount)
    // before the mailbox and on_sample. Unlike only_robot_ids, no DDS content filter: they are
    // still delivered (and cost that), which also works secured.
    std::vector<RobotId> accept_robot_ids;
  };

  // The topic and profile of TopicTraits<T> (e.g. "convoy/pose", "convoy_control_reader").
  explicit Reader(Participant& participant, Options options = {})
      : Reader(participant, Traits::kTopic, Traits::kReaderProfile, std::move(options)) {}

  Reader(Participant& participant, const std::string& topic_name, const std::string& qos_profile,
         Options options = {})
      : participant_(participant),
        topic_name_(topic_name),
        qos_profile_(qos_profile),
        options_(std::move(options)) {
    eprosima::fastdds::dds::Topic& topic = participant_.TopicFor(
        topic_name_, eprosima::fastdds::dds::TypeSupport(new typename Traits::PubSubType()));
    const std::string context = "reader for topic '" + topic_name_ + "'";
    if (!options_.only_robot_ids.empty() && (!Traits::kKeyed || Traits::kRobotPartitioned)) {
      throw std::runtime_error(context +
                               ": only_robot_ids needs a type keyed on robot_id that is not a "
                               "per-robot stream (those take robot_ids)");
    }
    if (!options_.accept_robot_ids.empty() && !Traits::kKeyed) {
      throw std::runtime_error(context + ": accept_robot_ids needs a type keyed on robot_id");
    }
    if (!options_.robot_ids.empty() && !Traits::kRobotPartitioned) {
      throw std::runtime_error(context + ": robot_ids apply only to per-robot streams");
    }
    filtered_topic_ =
        detail::CreateRobotIdFilteredTopic(participant_, topic, options_.only_robot_ids);
    eprosima::fastdds::dds::TopicDescription& description =
        filtered_topic_ != nullptr
            ? static_cast<eprosima::fastdds::dds::TopicDescription&>(*filtered_topic_)
            : static_cast<eprosima::fastdds::dds::TopicDescription&>(topic);
    try {
      if (!Traits::kRobotPartitioned) {
        AddDataReader(description, {}, std::nullopt);
      } else if (options_.robot_ids.empty()) {
        AddDataReader(description, {kAnyRobotPartition}, std::nullopt);
      } else {
        for (const RobotId id : options_.robot_ids) {
          AddDataReader(description, {RobotPartition(id)}, id);
        }
      }
    } catch (...) {
      DeleteDataReaders();
      detail::DeleteFilteredTopic(participant_, filtered_topic_);
      throw;
    }
    participant_.AttachEndpoint();
  }

  ~Reader() {
    DeleteDataReaders();
    detail::DeleteFilteredTopic(participant_, filtered_topic_);
    participant_.DetachEndpoint();
  }

  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;
  Reader(Reader&&) = delete;
  Reader& operator=(Reader&&) = delete;

  // Copies the latest sample of robot `key` (and its meta) out of the mailbox. False if none
  // has arrived yet. Never waits on DDS (the lock is held only for the copy).
  bool TryGetLatest(RobotId key, T& sample, SampleMeta* meta = nullptr) const {
    std::lock_guard lock(mailbox_mutex_);
    const auto it = mailbox_.find(key);
    if (it == mailbox_.end()) return false;
    sample = it->second.sample;
    if (meta != nullptr) *meta = it->second.meta;
    return true;
  }
  std::optional<T> Latest(RobotId key) const {
    T sample;
    if (!TryGetLatest(key, sample)) return std::nullopt;
    return sample;
  }
  // Robots with a sample in the mailbox.
  std::vector<RobotId> Keys() const {
    std::lock_guard lock(mailbox_mutex_);
    std::vector<RobotId> keys;
    keys.reserve(mailbox_.size());
    for (const auto& [key, slot] : mailbox_) keys.push_back(key);
    return keys;
  }
  // Valid samples received so far, all keys.
  uint64_t ReceivedCount() const {
    std::lock_guard lock(mailbox_mutex_);
    return received_count_;
  }
  // Per-robot streams: samples refused because their writer is not in their robot's partition
  // (another robot's agent writing for this one, or a writer not discovered yet). Never in the
  // mailbox, never passed to on_sample.
  uint64_t RefusedForeignRobotCount() const {
    std::lock_guard lock(mailbox_mutex_);
    return refused_foreign_robot_count_;
  }
  // Samples that could not be deserialized (malformed or truncated): never delivered.
  uint64_t RefusedMalformedCount() const {
    std::lock_guard lock(mailbox_mutex_);
    return refused_malformed_count_;
  }
  // Samples of robots not in Options::accept_robot_ids.
  uint64_t RefusedUnknownRobotCount() const {
    std::lock_guard lock(mailbox_mutex_);
    return refused_unknown_robot_count_;
  }
  // Samples of a robot new to the mailbox when it already held kMaxMailboxRobots.
  uint64_t RefusedMailboxFullCount() const {
    std::lock_guard lock(mailbox_mutex_);
    return refused_mailbox_full_count_;
  }

  // A new robot set for the filter of Options::only_robot_ids, e.g. after a re-chain changed
  // this robot's leader (the mailbox keeps what it already has). False if the reader was made
  // without a filter, `robot_ids` is empty or Fast DDS refused. Not for the control loop.
  bool SetOnlyRobotIds(const std::vector<RobotId>& robot_ids) {
    if (filtered_topic_ == nullptr || robot_ids.empty()) return false;
    return filtered_topic_->set_expression_parameters(RobotIdFilterParameters(robot_ids)) ==
           ReturnCode::RETCODE_OK;
  }

  // Writers matched, over every DataReader; -1 if Fast DDS refuses to tell.
  int MatchedCount() const {
    int total = 0;
    for (const auto& part : parts_) {
      const int count = detail::MatchedWriterCount(*part->reader);
      if (count < 0) return -1;
      total += count;
    }
    return total;
  }
  bool WaitForMatched(int writer_count, std::chrono::milliseconds timeout) const {
    return dds::WaitForMatched(*this, writer_count, timeout);
  }

  const std::string& topic_name() const { return topic_name_; }
  const std::string& qos_profile() const { return qos_profile_; }
  // The (first) DataReader.
  eprosima::fastdds::dds::DataReader& native() { return *parts_.front()->reader; }

 private:
  struct Slot {
    T sample;
    SampleMeta meta;
  };

  // One DataReader and its listener. `robot`: the one robot its partition carries; empty: it
  // reads every robot's (or the type is not a per-robot stream).
  struct Part;
  class Listener : public eprosima::fastdds::dds::DataReaderListener {
   public:
    Listener(Reader& owner, Part& part) : owner_(owner), part_(part) {}
    void on_data_available(eprosima::fastdds::dds::DataReader* reader) override {
      owner_.TakeAvailable(*reader, part_.robot);
    }
    void on_liveliness_changed(
        eprosima::fastdds::dds::DataReader* /*reader*/,
        const eprosima::fastdds::dds::LivelinessChangedStatus& status) override {
      owner_.ReportLiveliness(part_, status);
    }
    void on_requested_deadline_missed(
        eprosima::fastdds::dds::DataReader* /*reader*/,
        const eprosima::fastdds::dds::RequestedDeadlineMissedStatus& status) override {
      owner_.ReportDeadlineMiss(status);
    }

   private:
    Reader& owner_;
    Part& part_;
  };
  struct Part {
    Part(Reader& owner, std::optional<RobotId> robot_id)
        : robot(robot_id), listener(owner, *this) {}
    std::optional<RobotId> robot;
    Listener listener;
    eprosima::fastdds::dds::DataReader* reader = nullptr;
    // This DataReader's last liveliness counts (guarded by mailbox_mutex_), summed over the
    // parts into LivelinessChange.
    int alive_count = 0;
    int not_alive_count = 0;
  };

  void AddDataReader(eprosima::fastdds::dds::TopicDescription& description,
                     const std::vector<std::string>& partitions, std::optional<RobotId> robot) {
    auto part = std::make_unique<Part>(*this, robot);
    part->reader = detail::CreateDataReader(participant_, description, qos_profile_,
                                            &part->listener, partitions);
    // The earlier parts' callbacks may already run (ReportLiveliness walks parts_).
    std::lock_guard lock(mailbox_mutex_);
    parts_.push_back(std::move(part));
  }

  void DeleteDataReaders() {
    // Deleting a DataReader first stops the callbacks into this object.
    for (auto& part : parts_) detail::DeleteDataReader(participant_, part->reader);
    std::lock_guard lock(mailbox_mutex_);
    parts_.clear();
  }

  void TakeAvailable(eprosima::fastdds::dds::DataReader& reader, std::optional<RobotId> robot) {
    while (true) {
      // A fresh sample each time: a half-read one must not keep the previous sample's fields.
      T sample;
      eprosima::fastdds::dds::SampleInfo info;
      detail::deserialize_refused = false;
      const ReturnCode taken = reader.take_next_sample(&sample, &info);
      if (detail::deserialize_refused) {  // malformed (checked_type.hpp): taken, never delivered
        std::lock_guard lock(mailbox_mutex_);
        ++refused_malformed_count_;
        continue;
      }
      if (taken != ReturnCode::RETCODE_OK) break;
      if (!info.valid_data) continue;  // instance state change only (disposed, no writers)
      if constexpr (Traits::kRobotPartitioned) {
        // A robot's DataReader takes only its robot's samples; the all-robots one checks the
        // writer's partition.
        const bool own_partition =
            robot ? Traits::KeyOf(sample) == *robot
                  : participant_.WriterInPartition(info.publication_handle,
                                                   RobotPartition(Traits::KeyOf(sample)));
        if (!own_partition) {
          std::lock_guard lock(mailbox_mutex_);
          ++refused_foreign_robot_count_;
          continue;
        }
      }
      if (!options_.accept_robot_ids.empty() &&
          std::find(options_.accept_robot_ids.begin(), options_.accept_robot_ids.end(),
                    Traits::KeyOf(sample)) == options_.accept_robot_ids.end()) {
        std::lock_guard lock(mailbox_mutex_);
        ++refused_unknown_robot_count_;
        continue;
      }
      SampleMeta meta;
      meta.source_timestamp_ns = info.source_timestamp.to_ns();
      meta.reception_timestamp_ns = info.reception_timestamp.to_ns();
      meta.publication_handle = info.publication_handle;
      meta.instance_handle = info.instance_handle;
      {
        std::lock_guard lock(mailbox_mutex_);
        auto slot = mailbox_.find(Traits::KeyOf(sample));
        if (slot == mailbox_.end()) {
          if (mailbox_.size() >= kMaxMailboxRobots) {
            ++refused_mailbox_full_count_;
            continue;
          }
          slot = mailbox_.emplace(Traits::KeyOf(sample), Slot{}).first;
        }
        meta.key_sample_count = slot->second.meta.key_sample_count + 1;
        slot->second.sample = sample;
        slot->second.meta = meta;
        ++received_count_;
      }
      if (options_.on_sample) options_.on_sample(sample, meta);
    }
  }

  void ReportLiveliness(Part& part, const eprosima::fastdds::dds::LivelinessChangedStatus& status) {
    if (!options_.on_liveliness_changed) return;
    LivelinessChange change;
    change.writer = status.last_publication_handle;
    change.alive = status.alive_count_change > 0;
    {
      std::lock_guard lock(mailbox_mutex_);
      part.alive_count = status.alive_count;
      part.not_alive_count = status.not_alive_count;
      for (const auto& each : parts_) {
        change.alive_writer_count += each->alive_count;
        change.not_alive_writer_count += each->not_alive_count;
      }
      for (const auto& [key, slot] : mailbox_) {
        if (slot.meta.publication_handle == change.writer) change.robot_ids.push_back(key);
      }
    }
    options_.on_liveliness_changed(change);
  }

  void ReportDeadlineMiss(const eprosima::fastdds::dds::RequestedDeadlineMissedStatus& status) {
    if (!options_.on_deadline_missed) return;
    DeadlineMiss miss;
    miss.instance_handle = status.last_instance_handle;
    miss.total_count = status.total_count;
    {
      std::lock_guard lock(mailbox_mutex_);
      for (const auto& [key, slot] : mailbox_) {
        if (slot.meta.instance_handle == miss.instance_handle) {
          miss.robot_id = key;
          break;
        }
      }
    }
    options_.on_deadline_missed(miss);
  }

  Participant& participant_;
  std::string topic_name_;
  std::string qos_profile_;
  Options options_;
  eprosima::fastdds::dds::ContentFilteredTopic* filtered_topic_ = nullptr;
  std::vector<std::unique_ptr<Part>> parts_;  // the DataReaders (one unless per robot)

  mutable std::mutex mailbox_mutex_;
  std::unordered_map<RobotId, Slot> mailbox_;
  uint64_t received_count_ = 0;
  uint64_t refused_foreign_robot_count_ = 0;
  uint64_t refused_unknown_robot_count_ = 0;
  uint64_t refused_malformed_count_ = 0;
  uint64_t refused_mailbox_full_count_ = 0;
};

}  // namespace convoy::dds
