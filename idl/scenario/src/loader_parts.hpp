#pragma once
// The scenario loader's parts (private to idl/scenario/src): where things are in the text
// (Node: a message with its path and position, and the errors it raises) and the checks every
// part of the loader uses. loader_convoy.cpp and loader_world.cpp resolve the blocks of the file;
// loader.cpp parses the text and puts the scenario together.
#include <google/protobuf/descriptor.h>
#include <google/protobuf/descriptor.pb.h>
#include <google/protobuf/dynamic_message.h>
#include <google/protobuf/io/tokenizer.h>
#include <google/protobuf/message.h>
#include <google/protobuf/text_format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "convoy/control/angles.hpp"
#include "convoy/domain/dds_address.hpp"
#include "convoy/physics/plant.hpp"
#include "convoy/scenario/scenario.hpp"
#include "scenario/scenario.pb.h"

namespace convoy::scenario::loader {

namespace pb = google::protobuf;
using ParseInfoTree = pb::TextFormat::ParseInfoTree;
using control::kPi;
using control::Vec3;

// ---------------------------------------------------------------------------------------------
// Where things are in the text

struct Position {
  int line = 0;  // 1-based; 0: unknown
  int column = 0;
};

inline std::string Number(double value) {
  std::ostringstream text;
  text << std::setprecision(12) << value;
  return text.str();
}

// One message of the parsed text: its path, its position, and its parse-info subtree (null
// when the message was not written in the text, e.g. an absent block).
class Node {
 public:
  Node(const pb::Message& message, const ParseInfoTree* tree, std::string path, Position position,
       const std::string& source)
      : message_(message),
        tree_(tree),
        path_(std::move(path)),
        position_(position),
        source_(source) {}

  const std::string& path() const { return path_; }
  Position position() const { return position_; }

  const pb::FieldDescriptor& Field(std::string_view name) const {
    const pb::FieldDescriptor* field = message_.GetDescriptor()->FindFieldByName(std::string(name));
    if (field == nullptr) {
      throw std::logic_error("scenario loader: " + message_.GetDescriptor()->full_name() +
                             " has no field " + std::string(name));
    }
    return *field;
  }

  // Where the field (its index-th element if repeated) was written; this message's position
  // when it was not written.
  Position FieldPosition(const pb::FieldDescriptor& field, int index = -1) const {
    // A repeated field as a whole (index -1) has no single location: use this message's.
    if (tree_ != nullptr && (!field.is_repeated() || index >= 0)) {
      const pb::TextFormat::ParseLocation location =
          tree_->GetLocation(&field, field.is_repeated() ? index : -1);
      if (location.line >= 0) return Position{location.line + 1, location.column + 1};
    }
    return position_;
  }

  std::string FieldPath(const pb::FieldDescriptor& field, int index = -1) const {
    std::string path = path_.empty() ? field.name() : path_ + "." + field.name();
    if (field.is_repeated() && index >= 0) {
      path += '[';
      path += std::to_string(index);
      path += ']';
    }
    return path;
  }

  Node Child(const pb::FieldDescriptor& field, int index = -1) const {
    const pb::Reflection& reflection = *message_.GetReflection();
    const pb::Message& child = field.is_repeated()
                                   ? reflection.GetRepeatedMessage(message_, &field, index)
                                   : reflection.GetMessage(message_, &field);
    const ParseInfoTree* child_tree =
        tree_ == nullptr ? nullptr
                         : tree_->GetTreeForNested(&field, field.is_repeated() ? index : -1);
    return Node(child, child_tree, FieldPath(field, index), FieldPosition(field, index), source_);
  }
  Node Child(std::string_view name, int index = -1) const { return Child(Field(name), index); }

  [[noreturn]] void Fail(std::string_view name, const std::string& problem, int index = -1) const {
    const pb::FieldDescriptor& field = Field(name);
    const Position at = FieldPosition(field, index);
    throw ScenarioError(source_, at.line, at.column, FieldPath(field, index), problem);
  }
  [[noreturn]] void FailHere(const std::string& problem) const {
    throw ScenarioError(source_, position_.line, position_.column, path_, problem);
  }

  const pb::Message& message() const { return message_; }

 private:
  const pb::Message& message_;
  const ParseInfoTree* tree_;
  std::string path_;
  Position position_;
  const std::string& source_;
};

// ---------------------------------------------------------------------------------------------
// Generic checks

// Every double anywhere in the message tree must be finite (text format accepts nan and inf).
inline void RequireFiniteNumbers(const Node& node) {
  const pb::Message& message = node.message();
  const pb::Reflection& reflection = *message.GetReflection();
  std::vector<const pb::FieldDescriptor*> fields;
  reflection.ListFields(message, &fields);
  for (const pb::FieldDescriptor* field : fields) {
    const bool is_message = field->cpp_type() == pb::FieldDescriptor::CPPTYPE_MESSAGE;
    const bool is_double = field->cpp_type() == pb::FieldDescriptor::CPPTYPE_DOUBLE;
    if (field->is_repeated()) {
      for (int i = 0; i < reflection.FieldSize(message, field); ++i) {
        if (is_message) RequireFiniteNumbers(node.Child(*field, i));
        if (is_double && !std::isfinite(reflection.GetRepeatedDouble(message, field, i))) {
          node.Fail(field->name(),
                    "expected a finite number, got " +
                        Number(reflection.GetRepeatedDouble(message, field, i)),
                    i);
        }
      }
    } else {
      if (is_message) RequireFiniteNumbers(node.Child(*field));
      if (is_double && !std::isfinite(reflection.GetDouble(message, field))) {
        node.Fail(field->name(),
                  "expected a finite number, got " + Number(reflection.GetDouble(message, field)));
      }
    }
  }
}

inline void RequirePositive(const Node& node, std::string_view field, double value,
                            std::string_view what = "a value") {
  if (!(std::isfinite(value) && value > 0.0)) {
    node.Fail(field, "expected " + std::string(what) + " > 0, got " + Number(value));
  }
}

inline void RequireNonNegative(const Node& node, std::string_view field, double value,
                               std::string_view what = "a value") {
  if (!(std::isfinite(value) && value >= 0.0)) {
    node.Fail(field, "expected " + std::string(what) + " >= 0, got " + Number(value));
  }
}

// Runs one of control's Validate() functions; its std::invalid_argument becomes a ScenarioError
// at `node`.
template <class ValidateFunction>
void ValidateWithControl(const Node& node, ValidateFunction&& validate) {
  try {
    validate();
  } catch (const std::invalid_argument& error) {
    node.FailHere(error.what());
  }
}

// Runs one of physics's Validate() functions on a config filled from `node`'s message, whose
// fields have the config's names; its ConfigError becomes a ScenarioError at that field.
template <class ValidateFunction>
void ValidateWithPhysics(const Node& node, ValidateFunction&& validate) {
  try {
    validate();
  } catch (const physics::ConfigError& error) {
    node.Fail(error.field(), error.problem());
  }
}

// ---------------------------------------------------------------------------------------------
// The blocks of the file, resolved and checked (loader_convoy.cpp, loader_world.cpp)

// robot_defaults over the paper's Section 5.1 values: what a robot block does not set.
struct RobotDefaultsResolved {
  control::OmniParams model;
  control::FormationReference formation;
  Disturbance disturbance;
  std::optional<MotorDriverConfig> driver;
};
// A driver block (robot_file.cpp). A robot file names its serial devices (one per board); a
// scenario names none (the launch connects each driver to the plant's simulated boards).
enum class DriverDevices { kRequired, kConnectedByTheLaunch };
MotorDriverConfig ResolveDriver(const Node& node, const proto::MotorDriver& driver,
                                DriverDevices devices);
RobotDefaultsResolved ResolveRobotDefaults(const Node& root, const proto::Scenario& scenario);
std::vector<RobotConfig> ResolveRobots(const Node& root, const proto::Scenario& scenario,
                                       const RobotDefaultsResolved& defaults);
// Each leader_id names another robot; exactly one root; no cycles (so one tree).
void ValidateTopology(const Node& root, const std::vector<RobotConfig>& robots);
control::Trajectory ResolveTrajectory(const Node& root, const proto::Scenario& scenario);
// Parses `text` (at most kMaxScenarioFileBytes) into `message`, a message of scenario.proto,
// with the fields' locations in `tree`; a syntax or schema error, or a field deleted from the
// schema, is a ScenarioError at its line and column. `what` ("a scenario") names the text.
void ParseSchemaText(std::string_view text, const std::string& source, pb::Message& message,
                     ParseInfoTree& tree, std::string_view what);
// The text of `path` (at most kMaxScenarioFileBytes); `what` ("a scenario file") names it in
// the errors (no such file, a directory, unreadable: with the errno text).
std::string ReadSchemaFile(const std::filesystem::path& path, std::string_view what);
// A written step_s checked (in [kMinStepS, kMaxStepS]); absent: the default 0.01 s.
double ResolveStep(const Node& root, bool present, double step_s);
// duration_s > 0 and a whole number (1..kMaxSteps) of steps of step_s.
void ValidateDuration(const Node& root, double duration_s, double step_s);
control::OmniParams ResolveModel(const Node& node, const proto::RobotModel& model,
                                 control::OmniParams base);

// `node`: the controller block (absent blocks resolve to the defaults).
ControllerConfig ResolveController(const Node& node, const proto::Controller& controller);
PlantConfig ResolvePlant(const Node& root, const proto::Scenario& scenario);
physics::BulletConfig ResolveWorld(const Node& root, const proto::Scenario& scenario);
// Robots are cylinders of world.robot_radius_m: none may start inside another or an obstacle.
void ValidateInitialClearance(const Node& root, const std::vector<RobotConfig>& robots,
                              const physics::BulletConfig& world);
physics::SensorConfig ResolveSensor(const Node& root, const proto::Scenario& scenario);
DdsConfig ResolveDds(const Node& node, const proto::Dds& dds);
// The keystore resolved against the folder of `source_name` (the scenario file).
// `parent`: the message holding the security block (`present`: it was written); a relative
// keystore is resolved against the folder of `source_name`.
SecurityConfig ResolveSecurity(const Node& parent, bool present, const proto::Security& security,
                               std::string_view source_name);
// loader_hosts.cpp
std::vector<HostConfig> ResolveHosts(const Node& root, const proto::Scenario& scenario,
                                     const std::vector<RobotConfig>& robots);
SupervisorConfig ResolveSupervisor(const proto::Scenario& scenario);
std::vector<Fault> ResolveFaults(const Node& root, const proto::Scenario& scenario,
                                 const std::vector<RobotConfig>& robots,
                                 const std::vector<HostConfig>& hosts, double duration_s);

}  // namespace convoy::scenario::loader
