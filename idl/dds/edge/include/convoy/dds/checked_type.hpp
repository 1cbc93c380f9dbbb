#pragma once
// The generated TopicDataType of a convoy message, made safe for samples from anyone on the
// network. fastddsgen's deserialize() catches only fastcdr's NotEnoughMemoryException; every
// other fastcdr exception (BadParamException: a boolean byte that is neither 0 nor 1, an
// encapsulation kind fastcdr does not know) left Fast DDS's take_next_sample() and terminated
// the receiving process: one malformed packet stopped a robot (found by tests/fuzz,
// fuzz_dds_samples, regressions/). Here such a sample is a failed deserialize, as a truncated
// one is. What Fast DDS 2.9.1 then does varies (take_next_sample() returned an error for these,
// and a half-read sample was seen delivered as valid through other calls), so the failure is
// also noted for the taking thread (detail::deserialize_refused): Reader<T> drops the sample,
// whatever take_next_sample() returned, and counts it.
#include <fastcdr/exceptions/Exception.h>
#include <fastdds/rtps/common/SerializedPayload.h>

namespace convoy::dds {

namespace detail {
// Set by a CheckedPubSubType whose deserialize() failed on this thread; the reader clears it
// before each take_next_sample() (which deserializes on the calling thread).
inline thread_local bool deserialize_refused = false;
}  // namespace detail

template <typename Generated>
class CheckedPubSubType : public Generated {
 public:
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override {
    bool read = false;
    try {
      read = Generated::deserialize(payload, data);
    } catch (const eprosima::fastcdr::exception::Exception&) {
      read = false;
    }
    if (!read) detail::deserialize_refused = true;
    return read;
  }
};

}  // namespace convoy::dds
