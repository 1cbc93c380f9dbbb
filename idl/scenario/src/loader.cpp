// Scenario text -> protobuf message -> validated plain structs.
// Every error names the file, the 1-based line:column of the offending field (from the text
// parser's ParseInfoTree) and the field path ("robot[2].model.mass_kg"). The blocks of the
// file are resolved in loader_convoy.cpp and loader_world.cpp, with loader_parts.hpp.
#include <cerrno>
#include <cstdint>
#include <cstring>

#include "loader_parts.hpp"

namespace convoy::scenario {

using namespace loader;

namespace {

// ---------------------------------------------------------------------------------------------
// Text -> message

class FirstErrorCollector : public pb::io::ErrorCollector {
 public:
  void AddError(int line, pb::io::ColumnNumber column, const std::string& message) override {
    if (has_error_) return;
    has_error_ = true;
    line_ = line;
    column_ = column;
    message_ = message;
  }
  bool has_error() const { return has_error_; }
  int line() const { return line_; }
  int column() const { return column_; }
  const std::string& message() const { return message_; }

 private:
  bool has_error_ = false;
  int line_ = 0;
  int column_ = 0;
  std::string message_;
};

// The text parser reports an unknown field or enum name, or a name given twice, at the token
// after the name; move the column back to the name itself when it is on the same line.
int ColumnOfReportedName(std::string_view text, int line, int column, const std::string& message) {
  static constexpr std::string_view kNameFirst[] = {
      "has no field named", "Unknown enumeration value", "is specified along with",
      "is specified multiple times"};
  bool names_a_token = false;
  for (std::string_view marker : kNameFirst) {
    names_a_token = names_a_token || message.find(marker) != std::string::npos;
  }
  // The name is the first quoted word, except after "Message type \"T\" has no field named".
  const std::size_t field_named = message.find("has no field named");
  const std::size_t open = message.find('"', field_named == std::string::npos ? 0 : field_named);
  const std::size_t close = open == std::string::npos ? open : message.find('"', open + 1);
  if (!names_a_token || close == std::string::npos) return column;
  const std::string name = message.substr(open + 1, close - open - 1);
  std::size_t line_start = 0;
  for (int i = 0; i < line && line_start != std::string_view::npos; ++i) {
    line_start = text.find('\n', line_start);
    if (line_start != std::string_view::npos) ++line_start;
  }
  if (line_start == std::string_view::npos) return column;
  const std::string_view before = text.substr(line_start, static_cast<std::size_t>(column));
  if (before.find('\t') != std::string_view::npos) return column;  // tabs: columns are not bytes
  const std::size_t at = before.rfind(name);
  return at == std::string_view::npos ? column : static_cast<int>(at);
}

// Parses `text` into `message` (and the fields' locations into `tree`, when given); a syntax or
// schema error becomes a ScenarioError at its line and column.
void ParseText(std::string_view text, const std::string& source, pb::Message& message,
               ParseInfoTree* tree) {
  FirstErrorCollector errors;
  pb::TextFormat::Parser parser;
  parser.RecordErrorsTo(&errors);
  if (tree != nullptr) parser.WriteLocationsTo(tree);
  if (parser.ParseFromString(std::string(text), &message)) return;
  if (errors.has_error()) {
    const int column = ColumnOfReportedName(text, errors.line(), errors.column(), errors.message());
    throw ScenarioError(
        source, errors.line() + 1, column + 1, "",
        "expected a valid scenario text (scenario.proto), got: " + errors.message());
  }
  throw ScenarioError(source, 0, 0, "", "expected a valid scenario text, got a parse failure");
}

void ClearReservedNames(pb::DescriptorProto& message) {
  message.clear_reserved_name();
  for (pb::DescriptorProto& nested : *message.mutable_nested_type()) ClearReservedNames(nested);
}

// A prototype of `message` (a message of scenario.proto) whose schema reserves no field name.
// The text parser skips a reserved name without a word (protobuf 3.21), so a file that still
// sets a deleted field (sensor.rate_hz) would load as if that line were not there. Parsed
// against this copy, the name is an unknown field, reported with its line and column like any
// other.
const pb::Message& SchemaWithoutReservedNames(const pb::Descriptor& message) {
  static pb::DescriptorPool pool;
  static pb::DynamicMessageFactory factory;
  static const bool built = [] {
    const pb::FileDescriptor& schema = *proto::Scenario::descriptor()->file();
    pb::FileDescriptorProto file;
    schema.CopyTo(&file);
    for (pb::DescriptorProto& type : *file.mutable_message_type()) ClearReservedNames(type);
    if (pool.BuildFile(file) == nullptr) {
      throw std::logic_error("scenario loader: cannot rebuild " + schema.name());
    }
    return true;
  }();
  (void)built;
  const pb::Descriptor* unreserved = pool.FindMessageTypeByName(message.full_name());
  if (unreserved == nullptr) {
    throw std::logic_error("scenario loader: " + message.full_name() + " is not in scenario.proto");
  }
  return *factory.GetPrototype(unreserved);
}

// True when `text` is well-formed UTF-8 (no overlong forms, surrogates or code points past
// U+10FFFF): the scenario's name goes into summary.json, run records and DDS strings.
bool IsUtf8(std::string_view text) {
  std::size_t i = 0;
  while (i < text.size()) {
    const auto byte = [&](std::size_t k) { return static_cast<unsigned char>(text[k]); };
    const unsigned char lead = byte(i);
    std::size_t length = 0;
    std::uint32_t code = 0;
    if (lead < 0x80) {
      ++i;
      continue;
    } else if ((lead & 0xE0) == 0xC0) {
      length = 2;
      code = lead & 0x1Fu;
    } else if ((lead & 0xF0) == 0xE0) {
      length = 3;
      code = lead & 0x0Fu;
    } else if ((lead & 0xF8) == 0xF0) {
      length = 4;
      code = lead & 0x07u;
    } else {
      return false;
    }
    if (i + length > text.size()) return false;
    for (std::size_t k = 1; k < length; ++k) {
      if ((byte(i + k) & 0xC0) != 0x80) return false;
      code = (code << 6) | (byte(i + k) & 0x3Fu);
    }
    static constexpr std::uint32_t kSmallest[] = {0, 0, 0x80, 0x800, 0x10000};
    if (code < kSmallest[length] || code > 0x10FFFF || (code >= 0xD800 && code <= 0xDFFF)) {
      return false;
    }
    i += length;
  }
  return true;
}

}  // namespace

}  // namespace convoy::scenario

namespace convoy::scenario::loader {

void ParseSchemaText(std::string_view text, const std::string& source, pb::Message& message,
                     ParseInfoTree& tree, std::string_view what) {
  if (text.size() > kMaxScenarioFileBytes) {
    throw ScenarioError(source, 0, 0, "",
                        "expected " + std::string(what) + " of at most " +
                            std::to_string(kMaxScenarioFileBytes) + " bytes, got more");
  }
  ParseText(text, source, message, &tree);
  // Once more for a field deleted from the schema, which the first parse skipped in silence.
  std::unique_ptr<pb::Message> unreserved(
      SchemaWithoutReservedNames(*message.GetDescriptor()).New());
  ParseText(text, source, *unreserved, nullptr);
}

std::string ReadSchemaFile(const std::filesystem::path& path, std::string_view what) {
  const std::string source = path.string();
  const std::string a_file = "expected " + std::string(what);
  std::error_code error;
  if (!std::filesystem::exists(path, error)) {
    throw ScenarioError(source, 0, 0, "", a_file + ", got no such file");
  }
  if (std::filesystem::is_directory(path, error)) {
    throw ScenarioError(source, 0, 0, "", a_file + ", got a directory");
  }
  std::ifstream file(path, std::ios::binary);
  if (!file) {
    throw ScenarioError(
        source, 0, 0, "",
        "expected a readable " + std::string(what.substr(2)) + ", got one that cannot be opened");
  }
  // Read at most one byte past the limit (a device such as /dev/zero never ends).
  std::string text(kMaxScenarioFileBytes + 1, '\0');
  file.read(text.data(), static_cast<std::streamsize>(text.size()));
  if (file.bad()) {
    throw ScenarioError(source, 0, 0, "",
                        "expected a readable " + std::string(what.substr(2)) +
                            ", got a read error: " + std::string(std::strerror(errno)));
  }
  text.resize(static_cast<std::size_t>(file.gcount()));
  return text;
}

double ResolveStep(const Node& root, bool present, double step_s) {
  if (!present) return Scenario{}.step_s;
  RequirePositive(root, "step_s", step_s, "a control step");
  if (step_s < kMinStepS || step_s > kMaxStepS) {
    root.Fail("step_s", "expected a control step in [" + Number(kMinStepS) + ", " +
                            Number(kMaxStepS) + "] s, got " + Number(step_s) + " s");
  }
  return step_s;
}

void ValidateDuration(const Node& root, double duration_s, double step_s) {
  RequirePositive(root, "duration_s", duration_s, "a duration");
  const double steps = duration_s / step_s;
  if (std::abs(steps - std::round(steps)) > 1e-6 * std::max(1.0, steps)) {
    root.Fail("duration_s", "expected a whole number of steps of step_s = " + Number(step_s) +
                                " s, got " + Number(duration_s) + " s (" + Number(steps) +
                                " steps)");
  }
  if (std::round(steps) < 1.0 || std::round(steps) > static_cast<double>(kMaxSteps)) {
    root.Fail("duration_s", "expected 1 to " + std::to_string(kMaxSteps) + " steps of step_s = " +
                                Number(step_s) + " s, got " + Number(std::round(steps)));
  }
}

}  // namespace convoy::scenario::loader

namespace convoy::scenario {

Scenario ParseScenario(std::string_view text, std::string_view source_name) {
  const std::string source(source_name);
  proto::Scenario message;
  ParseInfoTree tree;
  ParseSchemaText(text, source, message, tree, "a scenario");

  const Node root(message, &tree, "", Position{1, 1}, source);
  RequireFiniteNumbers(root);

  Scenario scenario;
  scenario.source_path = source;
  scenario.name =
      message.name().empty() ? std::filesystem::path(source).stem().string() : message.name();
  if (!IsUtf8(scenario.name)) {
    if (message.name().empty()) {
      throw ScenarioError(source, 0, 0, "",
                          "expected a file name of valid UTF-8 (it names the run), got other "
                          "bytes; give the scenario a name");
    }
    root.Fail("name", "expected valid UTF-8, got other bytes");
  }

  scenario.step_s = ResolveStep(root, message.has_step_s(), message.step_s());
  if (!message.has_duration_s()) {
    root.Fail("duration_s", "expected a duration > 0 s, got none");
  }
  ValidateDuration(root, message.duration_s(), scenario.step_s);
  scenario.duration_s = message.duration_s();

  scenario.leader_trajectory = ResolveTrajectory(root, message);
  const RobotDefaultsResolved defaults = ResolveRobotDefaults(root, message);
  scenario.robots = ResolveRobots(root, message, defaults);
  ValidateTopology(root, scenario.robots);
  scenario.controller = ResolveController(root.Child("controller"), message.controller());
  scenario.plant = ResolvePlant(root, message);
  for (const RobotConfig& robot : scenario.robots) {
    if (robot.driver && scenario.plant.mode != PlantConfig::Mode::kRealTime) {
      root.Child("plant").Fail("mode", "expected REAL_TIME: robot " + std::to_string(robot.id) +
                                           " has a motor driver (hardware in the loop runs on "
                                           "the wall clock), got LOCKSTEP");
    }
  }
  scenario.world = ResolveWorld(root, message);
  ValidateInitialClearance(root, scenario.robots, scenario.world);
  scenario.sensor = ResolveSensor(root, message);
  scenario.dds = ResolveDds(root.Child("dds"), message.dds());
  scenario.security =
      ResolveSecurity(root, message.has_security(), message.security(), source_name);
  if (scenario.dds.ros2_names && !scenario.security.keystore.empty()) {
    root.Child("dds").Fail("ros2_names",
                           "expected false with a security block: the ROS 2 mirrors are not "
                           "available on a secured convoy (its permissions grant no rt/ topics), "
                           "got true");
  }
  scenario.hosts = ResolveHosts(root, message, scenario.robots);
  scenario.supervisor = ResolveSupervisor(message);
  scenario.faults =
      ResolveFaults(root, message, scenario.robots, scenario.hosts, scenario.duration_s);
  return scenario;
}

Scenario LoadScenario(const std::filesystem::path& path) {
  return ParseScenario(ReadSchemaFile(path, "a scenario file"), path.string());
}

}  // namespace convoy::scenario
