#pragma once
// Internal helpers of the plant library: always-on invariant checks and load-time validation.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <stdexcept>
#include <string>

namespace convoy::physics::internal {

// Broken invariant (a programming error, e.g. wrong span size): report and abort, in every
// build type. Used in the hot loop instead of throwing.
[[noreturn]] inline void Fail(const char* where, const char* what) {
  std::fprintf(stderr, "convoy::physics: %s: %s\n", where, what);
  std::abort();
}

#define CONVOY_PLANT_CHECK(condition, where)                                               \
  do {                                                                                     \
    if (!(condition)) ::convoy::physics::internal::Fail(where, "check failed: " #condition); \
  } while (false)

// Bad input at construction: std::invalid_argument "<field>: expected <expected>, got <value>".
template <typename T>
[[noreturn]] void Reject(const std::string& field, const std::string& expected, const T& got) {
  std::ostringstream message;
  message << field << ": expected " << expected << ", got " << got;
  throw std::invalid_argument(message.str());
}

inline void RequireFinite(const std::string& field, double value) {
  if (!std::isfinite(value)) Reject(field, "a finite value", value);
}

inline void RequireNonNegative(const std::string& field, double value) {
  if (!(std::isfinite(value) && value >= 0.0)) Reject(field, "a finite value >= 0", value);
}

inline void RequirePositive(const std::string& field, double value) {
  if (!(std::isfinite(value) && value > 0.0)) Reject(field, "a finite value > 0", value);
}

}  // namespace convoy::physics::internal
