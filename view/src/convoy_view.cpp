#include "convoy/view/convoy_view.hpp"

#include <cmath>
#include <iterator>
#include <nlohmann/json.hpp>
#include <optional>

#include "convoy/control/formation.hpp"
#include "convoy/domain/enums.hpp"

namespace convoy::view {
namespace {

using Json = nlohmann::json;

constexpr std::uint32_t kRobotsChannel = 1;
constexpr std::uint32_t kSceneChannel = 2;
constexpr std::uint32_t kEventsChannel = 3;
constexpr std::uint32_t kFirstRobotChannel = 10;
constexpr std::size_t kEventHistory = 1000;  // events kept for viewers that connect later
constexpr double kRobotSize_m = 0.3;  // the box drawn for a robot (the paper's robots are ~0.3 m)

// The vector fields of a RobotTick, named as in ticks.csv and record.proto: ref1..3, error1..3,
// tau1_nm..tau3_nm, z_hat1..3, e_hat2_1..3.
constexpr const char* kVectorFields[] = {"ref", "error", "tau", "z_hat", "e_hat2_"};
std::string VectorKey(const std::string& name, int i) {
  return name + std::to_string(i + 1) + (name == "tau" ? "_nm" : "");
}

Json Number() { return {{"type", "number"}}; }
Json Integer() { return {{"type", "integer"}}; }
Json String() { return {{"type", "string"}}; }

// The flat per-robot fields (also the items of convoy.RobotStates).
Json RobotStateSchema() {
  Json properties = {{"t_s", Number()},
                     {"id", Integer()},
                     {"role", String()},
                     {"leader_id", Integer()},
                     {"x_m", Number()},
                     {"y_m", Number()},
                     {"theta_rad", Number()},
                     {"saturated", {{"type", "boolean"}}},
                     {"status", String()},
                     {"mode",
                      {{"type", "string"},
                       {"enum", {"running", "safe_stop", "diverged", "lost"}},
                       {"description", "the agent's mode as the run's events tell it"}}}};
  for (const char* name : kVectorFields) {
    for (int i = 0; i < 3; ++i) properties[VectorKey(name, i)] = Number();
  }
  return {{"type", "object"},
          {"title", "convoy.RobotState"},
          {"description",
           "One robot at one tick. A leader's ref/error are in (x_m, y_m, theta_rad), a "
           "follower's in (d_m, alpha_rad, theta_rad): error1 is its distance error e_d."},
          {"properties", properties}};
}

Json RobotStatesSchema() {
  return {{"type", "object"},
          {"title", "convoy.RobotStates"},
          {"properties",
           {{"t_s", Number()}, {"robots", {{"type", "array"}, {"items", RobotStateSchema()}}}}}};
}

Json EventSchema() {
  return {{"type", "object"},
          {"title", "convoy.RunEvent"},
          {"properties",
           {{"t_s", Number()}, {"kind", String()}, {"robot_id", Integer()}, {"detail", String()}}}};
}

// foxglove.SceneUpdate, the parts this view fills (Foxglove's schema, in JSON Schema).
Json SceneUpdateSchema() {
  const Json vec3 = {{"type", "object"},
                     {"properties", {{"x", Number()}, {"y", Number()}, {"z", Number()}}}};
  const Json quaternion = {
      {"type", "object"},
      {"properties", {{"x", Number()}, {"y", Number()}, {"z", Number()}, {"w", Number()}}}};
  const Json pose = {{"type", "object"},
                     {"properties", {{"position", vec3}, {"orientation", quaternion}}}};
  const Json color = {
      {"type", "object"},
      {"properties", {{"r", Number()}, {"g", Number()}, {"b", Number()}, {"a", Number()}}}};
  const Json time = {{"type", "object"}, {"properties", {{"sec", Integer()}, {"nsec", Integer()}}}};
  const Json primitive = {{"type", "object"},
                          {"properties", {{"pose", pose}, {"size", vec3}, {"color", color}}}};
  const Json text = {{"type", "object"},
                     {"properties",
                      {{"pose", pose},
                       {"billboard", {{"type", "boolean"}}},
                       {"font_size", Number()},
                       {"scale_invariant", {{"type", "boolean"}}},
                       {"color", color},
                       {"text", String()}}}};
  const Json array_of = {{"type", "array"}};
  Json entity = {{"type", "object"},
                 {"properties",
                  {{"timestamp", time},
                   {"frame_id", String()},
                   {"id", String()},
                   {"lifetime", time},
                   {"frame_locked", {{"type", "boolean"}}},
                   {"metadata", array_of},
                   {"arrows", array_of},
                   {"cubes", {{"type", "array"}, {"items", primitive}}},
                   {"spheres", {{"type", "array"}, {"items", primitive}}},
                   {"cylinders", array_of},
                   {"lines", array_of},
                   {"triangles", array_of},
                   {"texts", {{"type", "array"}, {"items", text}}},
                   {"models", array_of}}}};
  return {{"type", "object"},
          {"title", "foxglove.SceneUpdate"},
          {"properties",
           {{"deletions", array_of}, {"entities", {{"type", "array"}, {"items", entity}}}}}};
}

std::vector<Channel> ViewChannels(const std::vector<int>& robot_ids) {
  // A late viewer gets the latest state at once and every event so far (up to kEventHistory).
  std::vector<Channel> channels = {
      {kRobotsChannel, "/convoy/robots", "json", "convoy.RobotStates", RobotStatesSchema().dump(),
       "jsonschema", 1},
      {kSceneChannel, "/convoy/scene", "json", "foxglove.SceneUpdate", SceneUpdateSchema().dump(),
       "jsonschema", 1},
      {kEventsChannel, "/convoy/events", "json", "convoy.RunEvent", EventSchema().dump(),
       "jsonschema", kEventHistory},
  };
  for (std::size_t i = 0; i < robot_ids.size(); ++i) {
    channels.push_back({kFirstRobotChannel + static_cast<std::uint32_t>(i),
                        "/convoy/robot_" + std::to_string(robot_ids[i]), "json",
                        "convoy.RobotState", RobotStateSchema().dump(), "jsonschema", 1});
  }
  return channels;
}

std::uint64_t SimTimeNs(double t_s) {
  return std::isfinite(t_s) && t_s > 0.0 ? static_cast<std::uint64_t>(std::llround(t_s * 1e9)) : 0;
}

// JSON has no NaN: a measurement that held one is sent as null.
Json Finite(double value) { return std::isfinite(value) ? Json(value) : Json(nullptr); }

Json RobotState(const domain::RobotTick& tick, const std::string& mode) {
  Json state = {{"t_s", tick.t_s},
                {"id", tick.robot_id},
                {"role", domain::ToString(tick.role)},
                {"leader_id", tick.leader_id},
                {"x_m", Finite(tick.q.x())},
                {"y_m", Finite(tick.q.y())},
                {"theta_rad", Finite(tick.q.z())},
                {"saturated", tick.saturated},
                {"status", tick.status ? control::ToString(*tick.status) : "none"},
                {"mode", mode}};
  const control::Vec3* vectors[] = {&tick.reference, &tick.error, &tick.tau_nm, &tick.z_hat,
                                    &tick.e_hat2};
  for (std::size_t v = 0; v < std::size(vectors); ++v) {
    for (int i = 0; i < 3; ++i) state[VectorKey(kVectorFields[v], i)] = Finite((*vectors[v])(i));
  }
  return state;
}

Json Pose(const control::Vec3& q) {
  return {{"position", {{"x", Finite(q.x())}, {"y", Finite(q.y())}, {"z", 0.0}}},
          {"orientation",
           {{"x", 0.0}, {"y", 0.0}, {"z", std::sin(q.z() / 2)}, {"w", std::cos(q.z() / 2)}}}};
}

Json Color(double r, double g, double b, double a) {
  return {{"r", r}, {"g", g}, {"b", b}, {"a", a}};
}

Json Entity(const std::string& id, std::uint64_t stamp_ns) {
  return {{"timestamp", {{"sec", stamp_ns / 1'000'000'000}, {"nsec", stamp_ns % 1'000'000'000}}},
          {"frame_id", "world"},
          {"id", id},
          {"lifetime", {{"sec", 0}, {"nsec", 0}}},
          {"frame_locked", false},
          {"metadata", Json::array()},
          {"arrows", Json::array()},
          {"cubes", Json::array()},
          {"spheres", Json::array()},
          {"cylinders", Json::array()},
          {"lines", Json::array()},
          {"triangles", Json::array()},
          {"texts", Json::array()},
          {"models", Json::array()}};
}

// The JSON of one tick on every tick channel (on the server's network thread).
void PublishTickJson(FoxgloveServer& server, const std::map<int, std::uint32_t>& robot_channel,
                     const std::map<int, std::string>& mode,
                     const std::vector<domain::RobotTick>& latest) {
  const double t_s = latest.front().t_s;
  const std::uint64_t stamp_ns = SimTimeNs(t_s);
  Json robots = Json::array();
  std::map<int, control::Vec3> pose_of;
  for (const domain::RobotTick& tick : latest) pose_of[tick.robot_id] = tick.q;
  Json entities = Json::array();
  for (const domain::RobotTick& tick : latest) {
    const auto robot_mode = mode.find(tick.robot_id);
    Json state = RobotState(tick, robot_mode == mode.end() ? "running" : robot_mode->second);
    robots.push_back(state);
    const auto channel = robot_channel.find(tick.robot_id);
    if (channel != robot_channel.end()) server.Publish(channel->second, stamp_ns, state.dump());

    const bool out = tick.role == domain::Role::kOut;
    const bool leader = tick.role == domain::Role::kLeader;
    Json entity = Entity("robot_" + std::to_string(tick.robot_id), stamp_ns);
    const Json color = out      ? Color(0.5, 0.5, 0.5, 0.6)
                       : leader ? Color(0.85, 0.2, 0.2, 1)
                                : Color(0.2, 0.4, 0.85, 1);
    entity["cubes"].push_back({{"pose", Pose(tick.q)},
                               {"size", {{"x", kRobotSize_m}, {"y", kRobotSize_m}, {"z", 0.1}}},
                               {"color", color}});
    entity["texts"].push_back({{"pose", Pose(tick.q)},
                               {"billboard", true},
                               {"font_size", 14.0},
                               {"scale_invariant", true},
                               {"color", Color(1, 1, 1, 1)},
                               {"text", std::to_string(tick.robot_id)}});
    // The reference: a leader's q*, a follower's place at eta* behind its leader's pose.
    std::optional<control::Vec3> reference;
    if (leader) reference = tick.reference;
    if (tick.role == domain::Role::kFollower && pose_of.count(tick.leader_id) != 0) {
      reference = control::FollowerPoseAt(pose_of[tick.leader_id], tick.reference);
    }
    if (reference) {
      entity["spheres"].push_back({{"pose", Pose(*reference)},
                                   {"size", {{"x", 0.08}, {"y", 0.08}, {"z", 0.08}}},
                                   {"color", Color(color["r"], color["g"], color["b"], 0.5)}});
    }
    entities.push_back(std::move(entity));
  }
  server.Publish(kRobotsChannel, stamp_ns, Json{{"t_s", t_s}, {"robots", robots}}.dump());
  server.Publish(kSceneChannel, stamp_ns,
                 Json{{"deletions", Json::array()}, {"entities", entities}}.dump());
}

}  // namespace

ConvoyView::ConvoyView(const std::string& address, std::uint16_t port,
                       const std::string& scenario_name, const std::vector<int>& robot_ids)
    : server_(address, port, "convoy view: " + scenario_name, ViewChannels(robot_ids),
              BuiltInAssets()) {
  for (std::size_t i = 0; i < robot_ids.size(); ++i) {
    robot_channel_[robot_ids[i]] = kFirstRobotChannel + static_cast<std::uint32_t>(i);
  }
}

void ConvoyView::OnRobotTick(const domain::RobotTick& tick) {
  if (!tick_.empty() && tick_.front().t_s != tick.t_s) tick_.clear();
  tick_.push_back(tick);
}

void ConvoyView::OnTickEnd(double /*t_end_s*/) {
  if (tick_.empty()) return;
  latest_.swap(tick_);
  tick_.clear();
  unpublished_ = true;
  const auto now = std::chrono::steady_clock::now();
  if (now - last_publish_ >= std::chrono::duration<double>(1.0 / kViewRateHz)) {
    last_publish_ = now;
    PublishTick();
  }
}

std::string ModeAfter(const std::string& mode, domain::EventKind event) {
  switch (event) {
    case domain::EventKind::kSafeStop:
      return "safe_stop";
    case domain::EventKind::kSafeStopLeft:
    case domain::EventKind::kRobotRejoined:
      return "running";
    case domain::EventKind::kDiverged:
      return "diverged";
    case domain::EventKind::kRobotLost:
      return "lost";
    default:
      return mode;
  }
}

void ConvoyView::OnEvent(const domain::RunEvent& event) {
  if (event.robot_id != 0) {
    const auto known = mode_.find(event.robot_id);
    mode_[event.robot_id] = ModeAfter(known == mode_.end() ? "running" : known->second, event.kind);
  }
  server_.Publish(kEventsChannel, SimTimeNs(event.t_s),
                  Json{{"t_s", event.t_s},
                       {"kind", domain::ToString(event.kind)},
                       {"robot_id", event.robot_id},
                       {"detail", event.detail}}
                      .dump());
}

void ConvoyView::OnFinish(const run::RunSummary& /*summary*/) {
  if (unpublished_) PublishTick();
}

void ConvoyView::PublishTick() {
  unpublished_ = false;
  if (latest_.empty()) return;
  ++ticks_published_;
  // Only a copy on the loop's thread; the JSON is built on the network thread.
  server_.Post([server = &server_, channels = robot_channel_, modes = mode_, ticks = latest_] {
    PublishTickJson(*server, channels, modes, ticks);
  });
}

}  // namespace convoy::view
