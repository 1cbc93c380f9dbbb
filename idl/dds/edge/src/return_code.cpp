#include "convoy/dds/return_code.hpp"

#include <stdexcept>

namespace convoy::dds {

const char* ToString(const ReturnCode& code) {
  switch (code()) {
    case ReturnCode::RETCODE_OK:
      return "RETCODE_OK";
    case ReturnCode::RETCODE_ERROR:
      return "RETCODE_ERROR";
    case ReturnCode::RETCODE_UNSUPPORTED:
      return "RETCODE_UNSUPPORTED";
    case ReturnCode::RETCODE_BAD_PARAMETER:
      return "RETCODE_BAD_PARAMETER";
    case ReturnCode::RETCODE_PRECONDITION_NOT_MET:
      return "RETCODE_PRECONDITION_NOT_MET";
    case ReturnCode::RETCODE_OUT_OF_RESOURCES:
      return "RETCODE_OUT_OF_RESOURCES";
    case ReturnCode::RETCODE_NOT_ENABLED:
      return "RETCODE_NOT_ENABLED";
    case ReturnCode::RETCODE_IMMUTABLE_POLICY:
      return "RETCODE_IMMUTABLE_POLICY";
    case ReturnCode::RETCODE_INCONSISTENT_POLICY:
      return "RETCODE_INCONSISTENT_POLICY";
    case ReturnCode::RETCODE_ALREADY_DELETED:
      return "RETCODE_ALREADY_DELETED";
    case ReturnCode::RETCODE_TIMEOUT:
      return "RETCODE_TIMEOUT";
    case ReturnCode::RETCODE_NO_DATA:
      return "RETCODE_NO_DATA";
    case ReturnCode::RETCODE_ILLEGAL_OPERATION:
      return "RETCODE_ILLEGAL_OPERATION";
    case ReturnCode::RETCODE_NOT_ALLOWED_BY_SECURITY:
      return "RETCODE_NOT_ALLOWED_BY_SECURITY";
    default:
      return "RETCODE_<unknown>";
  }
}

void CheckReturnCode(const ReturnCode& code, std::string_view context) {
  if (code == ReturnCode::RETCODE_OK) return;
  throw std::runtime_error(std::string(context) + ": " + ToString(code));
}

}  // namespace convoy::dds
