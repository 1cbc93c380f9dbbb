#include "convoy/scenario/overrides.hpp"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <stdexcept>

#include "loader_parts.hpp"

namespace convoy::scenario {
namespace {

using loader::pb::Descriptor;
using loader::pb::FieldDescriptor;
using loader::pb::Message;
using loader::pb::Reflection;

// One segment of a field path: a name, and for a repeated block the element's index.
struct Segment {
  std::string name;
  bool indexed = false;
  int index = 0;
};

std::string FieldNames(const Descriptor& type) {
  std::string names;
  for (int i = 0; i < type.field_count(); ++i) {
    names += (i == 0 ? "" : ", ") + std::string(type.field(i)->name());
  }
  return names;
}

[[noreturn]] void Fail(std::string_view path, const std::string& problem) {
  throw std::invalid_argument("field " + std::string(path) + ": " + problem);
}

std::vector<Segment> SplitPath(std::string_view path) {
  if (path.empty()) throw std::invalid_argument("expected a field path, got ''");
  std::vector<Segment> segments;
  std::size_t start = 0;
  while (true) {
    const std::size_t dot = path.find('.', start);
    std::string_view part =
        path.substr(start, dot == std::string_view::npos ? std::string_view::npos : dot - start);
    Segment segment;
    if (const std::size_t open = part.find('['); open != std::string_view::npos) {
      const std::string_view index = part.substr(open + 1);
      int value = -1;
      const auto [end, error] = std::from_chars(index.data(), index.data() + index.size(), value);
      if (error != std::errc{} || value < 0 || end == index.data() ||
          std::string_view(end, index.data() + index.size() - end) != "]") {
        Fail(path, "expected NAME[INDEX] with an index >= 0, got '" + std::string(part) + "'");
      }
      segment.indexed = true;
      segment.index = value;
      part = part.substr(0, open);
    }
    if (part.empty()) Fail(path, "expected names joined by '.', got an empty name");
    segment.name = std::string(part);
    segments.push_back(std::move(segment));
    if (dot == std::string_view::npos) break;
    start = dot + 1;
  }
  return segments;
}

// The field of `type` a segment names, checked for what the segment does with it. `last`: the
// leaf (a single scalar); otherwise a block to descend into.
const FieldDescriptor& Resolve(std::string_view path, const Descriptor& type,
                               const Segment& segment, bool last) {
  const FieldDescriptor* field = type.FindFieldByName(segment.name);
  if (field == nullptr) {
    Fail(path, "no field '" + segment.name + "' in " + std::string(type.name()) +
                   " (its fields: " + FieldNames(type) + ")");
  }
  const bool block = field->cpp_type() == FieldDescriptor::CPPTYPE_MESSAGE;
  if (field->is_repeated() && !segment.indexed) {
    Fail(path, "'" + segment.name + "' is repeated: name one element, " + segment.name + "[0]");
  }
  if (!field->is_repeated() && segment.indexed) {
    Fail(path, "'" + segment.name + "' is not repeated: drop the [" +
                   std::to_string(segment.index) + "]");
  }
  if (field->is_repeated() && !block) {
    Fail(path, "'" + segment.name + "' is a list of values: it cannot be set as one");
  }
  if (last && block) {
    Fail(path, "'" + segment.name + "' is a block (" + std::string(field->message_type()->name()) +
                   "): name one of its fields (" + FieldNames(*field->message_type()) + ")");
  }
  if (!last && !block) {
    Fail(path, "'" + segment.name + "' is a value, not a block: nothing is inside it");
  }
  return *field;
}

double ParseDouble(std::string_view path, const std::string& value) {
  errno = 0;
  char* end = nullptr;
  const double number = std::strtod(value.c_str(), &end);
  if (value.empty() || end != value.c_str() + value.size() || errno == ERANGE ||
      !std::isfinite(number)) {
    Fail(path, "expected a finite number, got '" + value + "'");
  }
  return number;
}

template <typename Int>
Int ParseInteger(std::string_view path, const std::string& value) {
  Int number{};
  const auto [end, error] = std::from_chars(value.data(), value.data() + value.size(), number);
  if (value.empty() || error != std::errc{} || end != value.data() + value.size()) {
    Fail(path, "expected a whole number from " + std::to_string(std::numeric_limits<Int>::min()) +
                   " to " + std::to_string(std::numeric_limits<Int>::max()) + ", got '" + value +
                   "'");
  }
  return number;
}

void SetLeaf(std::string_view path, Message& message, const FieldDescriptor& field,
             const std::string& value) {
  const Reflection& reflection = *message.GetReflection();
  switch (field.cpp_type()) {
    case FieldDescriptor::CPPTYPE_DOUBLE:
      reflection.SetDouble(&message, &field, ParseDouble(path, value));
      return;
    case FieldDescriptor::CPPTYPE_FLOAT:
      reflection.SetFloat(&message, &field, static_cast<float>(ParseDouble(path, value)));
      return;
    case FieldDescriptor::CPPTYPE_INT32:
      reflection.SetInt32(&message, &field, ParseInteger<std::int32_t>(path, value));
      return;
    case FieldDescriptor::CPPTYPE_INT64:
      reflection.SetInt64(&message, &field, ParseInteger<std::int64_t>(path, value));
      return;
    case FieldDescriptor::CPPTYPE_UINT32:
      reflection.SetUInt32(&message, &field, ParseInteger<std::uint32_t>(path, value));
      return;
    case FieldDescriptor::CPPTYPE_UINT64:
      reflection.SetUInt64(&message, &field, ParseInteger<std::uint64_t>(path, value));
      return;
    case FieldDescriptor::CPPTYPE_BOOL:
      if (value != "true" && value != "false") {
        Fail(path, "expected true or false, got '" + value + "'");
      }
      reflection.SetBool(&message, &field, value == "true");
      return;
    case FieldDescriptor::CPPTYPE_ENUM: {
      const loader::pb::EnumValueDescriptor* named = field.enum_type()->FindValueByName(value);
      if (named == nullptr) {
        std::string names;
        for (int i = 0; i < field.enum_type()->value_count(); ++i) {
          names += (i == 0 ? "" : ", ") + std::string(field.enum_type()->value(i)->name());
        }
        Fail(path, "expected one of " + names + ", got '" + value + "'");
      }
      reflection.SetEnum(&message, &field, named);
      return;
    }
    case FieldDescriptor::CPPTYPE_STRING:
      reflection.SetString(&message, &field, value);
      return;
    case FieldDescriptor::CPPTYPE_MESSAGE:
      break;
  }
  Fail(path, "is not a value");
}

// Walks `path` from the scenario root; with `message`, creates what is absent and sets `value`.
void Walk(std::string_view path, Message* message, const std::string* value) {
  const std::vector<Segment> segments = SplitPath(path);
  const Descriptor* type = proto::Scenario::descriptor();
  for (std::size_t i = 0; i < segments.size(); ++i) {
    const Segment& segment = segments[i];
    const bool last = i + 1 == segments.size();
    const FieldDescriptor& field = Resolve(path, *type, segment, last);
    if (last) {
      if (message != nullptr) SetLeaf(path, *message, field, *value);
      return;
    }
    type = field.message_type();
    if (message == nullptr) continue;
    const Reflection& reflection = *message->GetReflection();
    if (segment.indexed) {
      const int size = reflection.FieldSize(*message, &field);
      if (segment.index >= size) {
        Fail(path, "'" + segment.name + "' has " + std::to_string(size) +
                       (size == 1 ? " block" : " blocks") + " in the scenario, no [" +
                       std::to_string(segment.index) + "]");
      }
      message = reflection.MutableRepeatedMessage(message, &field, segment.index);
    } else {
      message = reflection.MutableMessage(message, &field);
    }
  }
}

}  // namespace

std::string Describe(const std::vector<FieldOverride>& overrides) {
  std::string text;
  for (const FieldOverride& override : overrides) {
    text += (text.empty() ? "" : ", ") + override.path + "=" + override.value;
  }
  return text;
}

Scenario LoadScenarioWith(const std::string& path, const std::vector<FieldOverride>& overrides) {
  const std::string text = loader::ReadSchemaFile(path, "a scenario file");
  if (overrides.empty()) return ParseScenario(text, path);
  ParseScenario(text, path);  // the file's own faults, at their lines
  const std::string changed = ApplyOverrides(text, path, overrides);
  try {
    return ParseScenario(changed, path);
  } catch (const ScenarioError& error) {
    throw ScenarioError(path + " with " + Describe(overrides), 0, 0, error.field_path(),
                        error.problem());
  }
}

FieldOverride ParseFieldOverride(std::string_view text) {
  const std::size_t equals = text.find('=');
  if (equals == std::string_view::npos || equals == 0) {
    throw std::invalid_argument(
        "expected FIELD=VALUE (e.g. robot_defaults.formation.d_m=0.5), got '" + std::string(text) +
        "'");
  }
  FieldOverride override{std::string(text.substr(0, equals)), std::string(text.substr(equals + 1))};
  CheckFieldPath(override.path);
  return override;
}

void CheckFieldPath(std::string_view path) { Walk(path, nullptr, nullptr); }

std::string ApplyOverrides(std::string_view text, std::string_view source_name,
                           const std::vector<FieldOverride>& overrides) {
  proto::Scenario message;
  loader::ParseInfoTree tree;
  loader::ParseSchemaText(text, std::string(source_name), message, tree, "a scenario");
  for (const FieldOverride& override : overrides) Walk(override.path, &message, &override.value);
  loader::pb::TextFormat::Printer printer;
  std::string out;
  if (!printer.PrintToString(message, &out)) {
    throw std::runtime_error("cannot print the scenario of " + std::string(source_name) +
                             " with its overrides as text");
  }
  return out;
}

}  // namespace convoy::scenario
