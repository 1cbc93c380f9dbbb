#pragma once
// Internal helpers of the plant library: always-on invariant checks and load-time validation.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iomanip>
#include <sstream>
#include <stdexcept>
#include <string>

#include "convoy/physics/plant.hpp"

namespace convoy::physics::internal {

// Broken invariant (a programming error, e.g. wrong span size): report and abort, in every
// build type. Used in the hot loop instead of throwing.
[[noreturn]] inline void Fail(const char* where, const char* what) {
  std::fprintf(stderr, "convoy::physics: %s: %s\n", where, what);
  std::abort();
}

#define CONVOY_PLANT_CHECK(condition, where)                                                 \
  do {                                                                                       \
    if (!(condition)) ::convoy::physics::internal::Fail(where, "check failed: " #condition); \
  } while (false)

// A value as error messages show it: 12 significant digits.
template <typename T>
std::string Text(const T& value) {
  std::ostringstream text;
  text << std::setprecision(12) << value;
  return text.str();
}

// Bad input at construction: std::invalid_argument "<what>: expected <expected>, got <value>".
template <typename T>
[[noreturn]] void Reject(const std::string& what, const std::string& expected, const T& got) {
  throw std::invalid_argument(what + ": expected " + expected + ", got " + Text(got));
}

inline void RequireFinite(const std::string& what, double value) {
  if (!std::isfinite(value)) Reject(what, "a finite value", value);
}

inline void RequirePositive(const std::string& what, double value) {
  if (!(std::isfinite(value) && value > 0.0)) Reject(what, "a finite value > 0", value);
}

// A config field outside its limits: ConfigError "<config>.<field>: expected <expected>, got
// <got>". The scenario loader shows the problem to the user at the field's place in the file,
// hence the wording: `expected` says what the value is ("a friction force >= 0").
template <typename T>
[[noreturn]] void RejectField(const char* config, const std::string& field,
                              const std::string& expected, const T& got) {
  throw ConfigError(config, field, "expected " + expected + ", got " + Text(got));
}

inline void RequireFiniteField(const char* config, const char* field, double value) {
  if (!std::isfinite(value)) RejectField(config, field, "a finite number", value);
}

inline void RequireNonNegativeField(const char* config, const char* field, double value,
                                    const char* what) {
  RequireFiniteField(config, field, value);
  if (!(value >= 0.0)) RejectField(config, field, std::string(what) + " >= 0", value);
}

inline void RequirePositiveField(const char* config, const char* field, double value,
                                 const char* what) {
  RequireFiniteField(config, field, value);
  if (!(value > 0.0)) RejectField(config, field, std::string(what) + " > 0", value);
}

}  // namespace convoy::physics::internal
