#include "convoy/mocap/udp_datagram.hpp"

#include <charconv>
#include <cmath>
#include <limits>
#include <numeric>
#include <system_error>

namespace convoy::mocap {

namespace {

constexpr std::size_t kFields = 10;
constexpr std::size_t kMaxBodyChars = 64;

bool IsBodyChar(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
}

DatagramError ParseNumber(std::string_view field, double& out) {
  if (field.empty() || field.front() == '+') return DatagramError::kBadNumber;
  const char* end = field.data() + field.size();
  const auto [at, error] = std::from_chars(field.data(), end, out);
  if (error == std::errc::result_out_of_range) return DatagramError::kNotFinite;  // overflows
  if (error != std::errc() || at != end) return DatagramError::kBadNumber;
  if (!std::isfinite(out)) return DatagramError::kNotFinite;  // "nan", "inf"
  return DatagramError::kNone;
}

DatagramError ParseStamp(std::string_view field, std::int64_t& out) {
  if (field.empty() || field.size() > 19) return DatagramError::kBadStamp;
  for (const char c : field) {
    if (c < '0' || c > '9') return DatagramError::kBadStamp;
  }
  const auto [at, error] = std::from_chars(field.data(), field.data() + field.size(), out);
  if (error != std::errc() || at != field.data() + field.size()) return DatagramError::kBadStamp;
  return DatagramError::kNone;
}

}  // namespace

const char* ToString(DatagramError error) {
  switch (error) {
    case DatagramError::kNone:
      return "ok";
    case DatagramError::kEmpty:
      return "empty";
    case DatagramError::kTooLong:
      return "too_long";
    case DatagramError::kNotText:
      return "not_text";
    case DatagramError::kBadMagic:
      return "bad_magic";
    case DatagramError::kFieldCount:
      return "field_count";
    case DatagramError::kBadBodyName:
      return "bad_body_name";
    case DatagramError::kBadStamp:
      return "bad_stamp";
    case DatagramError::kBadNumber:
      return "bad_number";
    case DatagramError::kNotFinite:
      return "not_finite";
  }
  return "unknown";
}

std::uint64_t DatagramCounts::Refused() const {
  return std::accumulate(by_error.begin() + 1, by_error.end(), std::uint64_t{0});
}

DatagramError ParseDatagram(std::string_view bytes, Measurement& out) {
  if (bytes.empty()) return DatagramError::kEmpty;
  if (bytes.size() > kMaxDatagramBytes) return DatagramError::kTooLong;
  if (bytes.back() == '\n') bytes.remove_suffix(1);
  if (!bytes.empty() && bytes.back() == '\r') bytes.remove_suffix(1);
  for (const char c : bytes) {
    if (c < ' ' || c > '~') return DatagramError::kNotText;
  }
  std::string_view fields[kFields];
  std::size_t count = 0;
  std::size_t i = 0;
  while (i < bytes.size()) {
    while (i < bytes.size() && bytes[i] == ' ') ++i;
    if (i == bytes.size()) break;
    const std::size_t start = i;
    while (i < bytes.size() && bytes[i] != ' ') ++i;
    if (count == 0 && bytes.substr(start, i - start) != kDatagramMagic) {
      return DatagramError::kBadMagic;
    }
    if (count == kFields) return DatagramError::kFieldCount;
    fields[count++] = bytes.substr(start, i - start);
  }
  if (count == 0) return DatagramError::kBadMagic;
  if (count != kFields) return DatagramError::kFieldCount;

  const std::string_view body = fields[1];
  if (body.empty() || body.size() > kMaxBodyChars) return DatagramError::kBadBodyName;
  for (const char c : body) {
    if (!IsBodyChar(c)) return DatagramError::kBadBodyName;
  }
  if (const DatagramError e = ParseStamp(fields[2], out.stamp_ns); e != DatagramError::kNone) {
    return e;
  }
  double* const numbers[] = {&out.x_m, &out.y_m, &out.z_m, &out.q.x, &out.q.y, &out.q.z, &out.q.w};
  for (std::size_t n = 0; n < 7; ++n) {
    if (const DatagramError e = ParseNumber(fields[3 + n], *numbers[n]);
        e != DatagramError::kNone) {
      return e;
    }
  }
  out.body.assign(body);
  return DatagramError::kNone;
}

}  // namespace convoy::mocap
