#include "convoy/dds/robot_id_filter.hpp"

#include <algorithm>
#include <charconv>
#include <cstdint>
#include <cstring>
#include <memory>

#include <fastdds/rtps/common/SerializedPayload.h>
#include <fastdds/dds/topic/IContentFilter.hpp>
#include <fastdds/dds/topic/IContentFilterFactory.hpp>

#include "convoy/dds/return_code.hpp"

namespace convoy::dds {

namespace fdds = eprosima::fastdds::dds;

namespace {

// CDR encapsulation: 2 bytes representation id (0x0000 CDR_BE, 0x0001 CDR_LE, ...), 2 bytes
// options; then the first member, robot_id, 4-aligned at offset 4.
constexpr uint32_t kEncapsulationBytes = 4;

class RobotIdFilter final : public fdds::IContentFilter {
 public:
  std::vector<RobotId> robot_ids;  // sorted

  bool evaluate(const SerializedPayload& payload, const FilterSampleInfo& /*sample_info*/,
                const GUID_t& /*reader_guid*/) const override {
    if (payload.data == nullptr || payload.length < kEncapsulationBytes + sizeof(RobotId)) {
      return true;  // not ours to judge: let the reader see (and reject) it
    }
    const bool little_endian = (payload.data[1] & 0x01) != 0;
    const uint8_t* bytes = payload.data + kEncapsulationBytes;
    const RobotId robot_id =
        little_endian
            ? static_cast<RobotId>(bytes[0]) | static_cast<RobotId>(bytes[1]) << 8 |
                  static_cast<RobotId>(bytes[2]) << 16 | static_cast<RobotId>(bytes[3]) << 24
            : static_cast<RobotId>(bytes[3]) | static_cast<RobotId>(bytes[2]) << 8 |
                  static_cast<RobotId>(bytes[1]) << 16 | static_cast<RobotId>(bytes[0]) << 24;
    return std::binary_search(robot_ids.begin(), robot_ids.end(), robot_id);
  }
};

class RobotIdFilterFactory final : public fdds::IContentFilterFactory {
 public:
  ReturnCode_t create_content_filter(const char* /*filter_class_name*/, const char* /*type_name*/,
                                     const fdds::TopicDataType* /*data_type*/,
                                     const char* /*filter_expression*/,
                                     const ParameterSeq& filter_parameters,
                                     fdds::IContentFilter*& filter_instance) override {
    std::vector<RobotId> robot_ids;
    robot_ids.reserve(filter_parameters.length());
    for (fdds::LoanableCollection::size_type i = 0; i < filter_parameters.length(); ++i) {
      const char* text = filter_parameters[i];
      if (text == nullptr) return ReturnCode::RETCODE_BAD_PARAMETER;
      const char* end = text + std::strlen(text);
      RobotId robot_id = 0;
      const auto [stop, error] = std::from_chars(text, end, robot_id);
      if (error != std::errc() || stop != end) return ReturnCode::RETCODE_BAD_PARAMETER;
      robot_ids.push_back(robot_id);
    }
    std::sort(robot_ids.begin(), robot_ids.end());
    auto* filter = filter_instance == nullptr ? new RobotIdFilter()
                                              : static_cast<RobotIdFilter*>(filter_instance);
    filter->robot_ids = std::move(robot_ids);
    filter_instance = filter;
    return ReturnCode::RETCODE_OK;
  }

  ReturnCode_t delete_content_filter(const char* /*filter_class_name*/,
                                     fdds::IContentFilter* filter_instance) override {
    delete static_cast<RobotIdFilter*>(filter_instance);
    return ReturnCode::RETCODE_OK;
  }
};

}  // namespace

void RegisterRobotIdFilter(fdds::DomainParticipant& participant) {
  // Outlives every participant (Fast DDS keeps the pointer).
  static RobotIdFilterFactory factory;
  CheckReturnCode(participant.register_content_filter_factory(kRobotIdFilterClass, &factory),
                  "registering the robot-id content filter");
}

std::string RobotIdFilterExpression(size_t robot_count) {
  std::string expression = "robot_id IN (";
  for (size_t i = 0; i < robot_count; ++i) {
    if (i > 0) expression += ", ";
    expression += '%';
    expression += std::to_string(i);
  }
  return expression + ")";
}

std::vector<std::string> RobotIdFilterParameters(const std::vector<RobotId>& robot_ids) {
  std::vector<std::string> parameters;
  parameters.reserve(robot_ids.size());
  for (RobotId robot_id : robot_ids) parameters.push_back(std::to_string(robot_id));
  return parameters;
}

}  // namespace convoy::dds
