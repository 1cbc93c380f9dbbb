#include "ros2_input.hpp"

#include <algorithm>
#include <chrono>
#include <string>

#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include "convoy/dds/checked_type.hpp"
#include "convoy/dds/endpoint.hpp"
#include "convoy/dds/return_code.hpp"
#include "convoy/dds/topics.hpp"
#include "convoy/ros2/geometry_msgsPubSubTypes.h"

namespace convoy::mocap_app {

namespace fdds = eprosima::fastdds::dds;
using PoseStamped = geometry_msgs::msg::dds_::PoseStamped_;
using PoseStampedType = dds::CheckedPubSubType<geometry_msgs::msg::dds_::PoseStamped_PubSubType>;

std::int64_t WallNowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

std::int64_t SteadyNowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

class Ros2Input::BodyReader : public fdds::DataReaderListener {
 public:
  BodyReader(Ros2Input& owner, const scenario::MocapBodyConfig& body)
      : owner_(owner), body_(body.name) {
    fdds::Topic& topic =
        owner_.participant_.TopicFor(body.dds_topic, fdds::TypeSupport(new PoseStampedType()));
    reader_ =
        dds::detail::CreateDataReader(owner_.participant_, topic, dds::kControlReaderProfile, this);
  }
  ~BodyReader() override { dds::detail::DeleteDataReader(owner_.participant_, reader_); }

  void on_data_available(fdds::DataReader* reader) override {
    while (true) {
      PoseStamped sample;
      fdds::SampleInfo info;
      dds::detail::deserialize_refused = false;
      const dds::ReturnCode taken = reader->take_next_sample(&sample, &info);
      if (dds::detail::deserialize_refused) {
        ++owner_.malformed_;
        continue;
      }
      if (taken != dds::ReturnCode::RETCODE_OK) break;
      if (!info.valid_data) continue;
      Received received;
      received.wall_ns = WallNowNs();
      received.steady_ns = SteadyNowNs();
      mocap::Measurement& m = received.measurement;
      m.body = body_;
      m.stamp_ns = static_cast<std::int64_t>(sample.header().stamp().sec()) * 1'000'000'000 +
                   static_cast<std::int64_t>(sample.header().stamp().nanosec());
      m.x_m = sample.pose().position().x();
      m.y_m = sample.pose().position().y();
      m.z_m = sample.pose().position().z();
      m.q = {sample.pose().orientation().x(), sample.pose().orientation().y(),
             sample.pose().orientation().z(), sample.pose().orientation().w()};
      owner_.sink_(std::move(received));
    }
  }

  int MatchedCount() const { return dds::detail::MatchedWriterCount(*reader_); }

 private:
  Ros2Input& owner_;
  std::string body_;
  fdds::DataReader* reader_ = nullptr;
};

Ros2Input::Ros2Input(dds::Participant& participant,
                     const std::vector<scenario::MocapBodyConfig>& bodies, Sink sink)
    : participant_(participant), sink_(std::move(sink)) {
  participant_.AttachEndpoint();
  try {
    for (const scenario::MocapBodyConfig& body : bodies) {
      readers_.push_back(std::make_unique<BodyReader>(*this, body));
    }
  } catch (...) {
    readers_.clear();
    participant_.DetachEndpoint();
    throw;
  }
}

Ros2Input::~Ros2Input() {
  readers_.clear();  // deleting the DataReaders stops the callbacks
  participant_.DetachEndpoint();
}

int Ros2Input::MatchedCount() const {
  int total = 0;
  for (const auto& reader : readers_) total += std::max(0, reader->MatchedCount());
  return total;
}

}  // namespace convoy::mocap_app
