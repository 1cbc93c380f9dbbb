#pragma once
// Field overrides of a scenario: `convoy sim --set FIELD=VALUE` and the grid of `convoy sweep`.
// A field is named by its path in the scenario schema (idl/scenario/scenario.proto), the names
// of the text format joined by dots, with [i] for one element of a repeated block:
//   step_s, robot_defaults.formation.d_m, controller.follower_adrc.k1, controller.type,
//   robot[1].disturbance.x.amplitude (the second robot block).
// The leaf is a single number, bool, enum (by name) or string; a block that is absent from the
// text is created by setting a field in it. The result is scenario text again, which the
// loader validates as it does a file (ParseScenario), so a value the loader refuses is reported
// with the field's path, as in a file.
#include <string>
#include <string_view>
#include <vector>

#include "convoy/scenario/scenario.hpp"

namespace convoy::scenario {

struct FieldOverride {
  std::string path;   // e.g. "robot_defaults.formation.d_m"
  std::string value;  // text, parsed as the field's type: "0.5", "true", "SLIDING_MODE"
  bool operator==(const FieldOverride&) const = default;
};

// "FIELD=VALUE" -> {FIELD, VALUE}. Throws std::invalid_argument ("expected FIELD=VALUE, ...").
FieldOverride ParseFieldOverride(std::string_view text);

// Checks that `path` names a settable field of the scenario schema. Throws
// std::invalid_argument naming the path, the segment at fault and the fields it could be.
void CheckFieldPath(std::string_view path);

// `text` (a scenario, named source_name in errors) with every override set in order. Throws
// ScenarioError for text that does not parse, std::invalid_argument for a bad path or a value
// that is not of the field's type (naming both); the values' ranges are the loader's to check.
std::string ApplyOverrides(std::string_view text, std::string_view source_name,
                           const std::vector<FieldOverride>& overrides);

// "FIELD=VALUE, FIELD=VALUE" (for run names and error messages).
std::string Describe(const std::vector<FieldOverride>& overrides);

// The scenario file at `path` with the overrides set, validated. Relative paths in it resolve
// against `path` as without overrides. Throws ScenarioError: at the file's line for the file's
// own faults, and naming "FILE with FIELD=VALUE, ..." (no line: the value came from the command
// line) for a value the loader refuses; std::invalid_argument for a bad path or value type.
Scenario LoadScenarioWith(const std::string& path, const std::vector<FieldOverride>& overrides);

}  // namespace convoy::scenario
