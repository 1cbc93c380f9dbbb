#include "ros2_mirror.hpp"

#include <cmath>

#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>

#include "convoy/dds/checked_type.hpp"
#include "convoy/dds/endpoint.hpp"
#include "convoy/dds/return_code.hpp"
#include "convoy/dds/topics.hpp"
#include "convoy/ros2/geometry_msgsPubSubTypes.h"

namespace convoy::plant_app {

namespace fdds = eprosima::fastdds::dds;
using PoseStamped = geometry_msgs::msg::dds_::PoseStamped_;
using PoseStampedType = dds::CheckedPubSubType<geometry_msgs::msg::dds_::PoseStamped_PubSubType>;

std::string Ros2MirrorTopic(int robot_id, const char* what) {
  return "rt/convoy/robot_" + std::to_string(robot_id) + "/" + what;
}

class Ros2Mirror::Writer {
 public:
  Writer(dds::Participant& participant, const std::string& topic_name, std::atomic<int>* matched)
      : participant_(participant), matched_listener_(matched) {
    fdds::Topic& topic =
        participant_.TopicFor(topic_name, fdds::TypeSupport(new PoseStampedType()));
    writer_ = dds::detail::CreateDataWriter(participant_, topic, dds::kRos2MirrorWriterProfile,
                                            std::nullopt, {},
                                            matched != nullptr ? &matched_listener_ : nullptr);
  }
  ~Writer() { dds::detail::DeleteDataWriter(participant_, writer_); }

  bool Write(std::int64_t stamp_ns, const control::Vec3& q) {
    sample_.header().stamp().sec(static_cast<std::int32_t>(stamp_ns / 1'000'000'000));
    sample_.header().stamp().nanosec(static_cast<std::uint32_t>(stamp_ns % 1'000'000'000));
    sample_.header().frame_id(kRos2MirrorFrame);
    sample_.pose().position().x(q.x());
    sample_.pose().position().y(q.y());
    sample_.pose().position().z(0.0);
    // The yaw theta about z as a unit quaternion (x, y, z, w) = (0, 0, sin theta/2, cos theta/2).
    sample_.pose().orientation().x(0.0);
    sample_.pose().orientation().y(0.0);
    sample_.pose().orientation().z(std::sin(0.5 * q.z()));
    sample_.pose().orientation().w(std::cos(0.5 * q.z()));
    return writer_->write(&sample_);
  }

 private:
  // Adds each change of the writer's matched subscriptions to the mirror's count.
  class MatchedListener : public fdds::DataWriterListener {
   public:
    explicit MatchedListener(std::atomic<int>* matched) : matched_(matched) {}
    void on_publication_matched(fdds::DataWriter*,
                                const fdds::PublicationMatchedStatus& status) override {
      matched_->fetch_add(status.current_count_change);
    }

   private:
    std::atomic<int>* matched_;
  };

  dds::Participant& participant_;
  MatchedListener matched_listener_;  // before writer_: outlives it
  fdds::DataWriter* writer_ = nullptr;
  PoseStamped sample_;
};

Ros2Mirror::Ros2Mirror(dds::Participant& participant, const std::vector<int>& robot_ids,
                       std::atomic<int>* matched)
    : participant_(participant) {
  participant_.AttachEndpoint();
  try {
    for (int id : robot_ids) {
      poses_.push_back(
          std::make_unique<Writer>(participant_, Ros2MirrorTopic(id, "pose"), matched));
      references_.push_back(
          std::make_unique<Writer>(participant_, Ros2MirrorTopic(id, "reference"), matched));
    }
  } catch (...) {
    references_.clear();
    poses_.clear();
    participant_.DetachEndpoint();
    throw;
  }
}

Ros2Mirror::~Ros2Mirror() {
  references_.clear();
  poses_.clear();
  participant_.DetachEndpoint();
}

void Ros2Mirror::PublishPose(std::size_t index, std::int64_t stamp_ns, const control::Vec3& q) {
  if (!poses_[index]->Write(stamp_ns, q)) ++write_failures_;
}

void Ros2Mirror::PublishReference(std::size_t index, std::int64_t stamp_ns,
                                  const control::Vec3& q) {
  if (!references_[index]->Write(stamp_ns, q)) ++write_failures_;
}

}  // namespace convoy::plant_app
