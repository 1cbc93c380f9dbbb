#pragma once
// The generated TopicDataType of a convoy message, made safe for samples from anyone on the
// network. fastddsgen's deserialize() catches only fastcdr's NotEnoughMemoryException; every
// other fastcdr exception (BadParamException: a boolean byte that is neither 0 nor 1, an
// encapsulation kind fastcdr does not know) left Fast DDS's take_next_sample() and terminated
// the receiving process: one malformed packet stopped a robot (found by tests/fuzz,
// fuzz_dds_samples, regressions/). Here a sample that fastcdr cannot read is one Fast DDS
// drops, as it does a truncated one.
#include <fastcdr/exceptions/Exception.h>
#include <fastdds/rtps/common/SerializedPayload.h>

namespace convoy::dds {

template <typename Generated>
class CheckedPubSubType : public Generated {
 public:
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override {
    try {
      return Generated::deserialize(payload, data);
    } catch (const eprosima::fastcdr::exception::Exception&) {
      return false;  // not a sample of this type: dropped, as a truncated one is
    }
  }
};

}  // namespace convoy::dds
