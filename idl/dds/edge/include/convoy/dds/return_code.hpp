#pragma once
// Fast DDS return codes as text, and the setup-time check that turns a failure into an
// exception with context ("creating writer for topic X with profile Y: ...").
#include <fastrtps/types/TypesBase.h>

#include <string>
#include <string_view>

namespace convoy::dds {

using ReturnCode = eprosima::fastrtps::types::ReturnCode_t;

// "RETCODE_OK", "RETCODE_BAD_PARAMETER", ... ("RETCODE_<unknown>" otherwise).
const char* ToString(const ReturnCode& code);

// Throws std::runtime_error("<context>: <code>") unless code is RETCODE_OK. Setup only.
void CheckReturnCode(const ReturnCode& code, std::string_view context);

}  // namespace convoy::dds
