#pragma once
// The convoy-mocap/1 UDP datagram (docs/mocap.md): one measurement of one rigid body as one
// line of ASCII text,
//
//   convoy-mocap/1 <body> <stamp_ns> <x_m> <y_m> <z_m> <qx> <qy> <qz> <qw>[\n | \r\n]
//
// fields separated by one or more spaces; <body> 1..64 of [A-Za-z0-9_]; <stamp_ns> the
// measurement's wall-clock time in ns since the Unix epoch, 1..19 decimal digits, no sign;
// the others decimal floating-point numbers (C's strtod syntax without a leading '+': "1.5",
// "-2e-3"), finite. A datagram longer than kMaxDatagramBytes, or anything else, is refused with
// its reason. Text, so byte order does not arise. Pure: no socket.
#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "convoy/mocap/planar.hpp"

namespace convoy::mocap {

inline constexpr std::size_t kMaxDatagramBytes = 512;
inline constexpr std::string_view kDatagramMagic = "convoy-mocap/1";

enum class DatagramError {
  kNone,
  kEmpty,        // no bytes
  kTooLong,      // more than kMaxDatagramBytes (the socket reports a truncated one so too)
  kNotText,      // a byte that is not printable ASCII (apart from the final line end)
  kBadMagic,     // the first field is not "convoy-mocap/1" (another protocol or version)
  kFieldCount,   // not exactly 10 fields
  kBadBodyName,  // empty, too long, or a character outside [A-Za-z0-9_]
  kBadStamp,     // not 1..19 decimal digits, or above INT64_MAX
  kBadNumber,    // a coordinate that is not a whole decimal number
  kNotFinite,    // nan or inf
};
inline constexpr std::size_t kDatagramErrorKinds = 10;
const char* ToString(DatagramError error);

// Parses one datagram into `out` (its body name assigned, at most 64 characters). On an error
// `out` is unspecified.
DatagramError ParseDatagram(std::string_view bytes, Measurement& out);

// Refused datagrams by reason.
struct DatagramCounts {
  std::array<std::uint64_t, kDatagramErrorKinds> by_error{};  // [kNone] counts the accepted
  void Count(DatagramError error) { ++by_error[static_cast<std::size_t>(error)]; }
  std::uint64_t Accepted() const { return by_error[0]; }
  std::uint64_t Refused() const;
};

}  // namespace convoy::mocap
