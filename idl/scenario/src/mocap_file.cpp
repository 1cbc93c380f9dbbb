// Mocap config file text -> MocapFile (mocap_file.hpp), with the scenario loader's parts: the
// same parser, positions and checks, and the same dds and security blocks.
#include "convoy/scenario/mocap_file.hpp"

#include <arpa/inet.h>

#include <cctype>
#include <set>

#include "loader_parts.hpp"

namespace convoy::scenario {

using namespace loader;

namespace {

constexpr std::size_t kMaxRos2TopicChars = 200;
constexpr char kDefaultTopicPrefix[] = "/vrpn_mocap/";
constexpr char kDefaultTopicSuffix[] = "/pose";

bool IsBodyName(const std::string& name) {
  if (name.empty() || name.size() > kMaxMocapBodyNameChars) return false;
  for (const char c : name) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_')) return false;
  }
  return true;
}

void RequireWithin(const Node& node, std::string_view field, double value, double low, double high,
                   std::string_view what) {
  if (!(value >= low && value <= high)) {
    node.Fail(field, "expected " + std::string(what) + " in [" + Number(low) + ", " + Number(high) +
                         "], got " + Number(value));
  }
}

MocapUdpConfig ResolveUdp(const Node& node, const proto::MocapUdp& m) {
  MocapUdpConfig udp;
  if (m.has_bind_address()) {
    in_addr address{};
    if (inet_pton(AF_INET, m.bind_address().c_str(), &address) != 1) {
      node.Fail("bind_address",
                "expected a dotted IPv4 address (e.g. 0.0.0.0), got \"" + m.bind_address() + "\"");
    }
    udp.bind_address = m.bind_address();
  }
  if (m.port() < 1 || m.port() > 65535) {
    node.Fail("port", "expected a UDP port in 1..65535, got " + std::to_string(m.port()));
  }
  udp.port = m.port();
  return udp;
}

}  // namespace

std::string Ros2DdsTopic(std::string_view ros2_name) {
  std::string_view name = ros2_name;
  if (!name.empty() && name.front() == '/') name.remove_prefix(1);
  if (name.empty() || name.size() > kMaxRos2TopicChars) return {};
  bool token_start = true;
  char previous = '/';
  for (const char c : name) {
    if (c == '/') {
      if (token_start) return {};  // an empty token
      token_start = true;
    } else {
      const bool word = std::isalnum(static_cast<unsigned char>(c)) || c == '_';
      if (!word) return {};
      if (token_start && std::isdigit(static_cast<unsigned char>(c))) return {};
      if (c == '_' && previous == '_') return {};
      token_start = false;
    }
    previous = c;
  }
  if (token_start) return {};  // a trailing '/'
  return kRos2TopicPrefix + std::string(name);
}

MocapFile ParseMocapFile(std::string_view text, std::string_view source_name) {
  const std::string source(source_name);
  proto::MocapFile message;
  ParseInfoTree tree;
  ParseSchemaText(text, source, message, tree, "a mocap config");
  const Node root(message, &tree, "", Position{1, 1}, source);
  RequireFiniteNumbers(root);

  MocapFile mocap;
  mocap.source_path = source;
  mocap.dds = ResolveDds(root.Child("dds"), message.dds());
  mocap.security = ResolveSecurity(root, message.has_security(), message.security(), source_name);
  if (!message.has_ros2() && !message.has_udp()) {
    root.FailHere("expected an input: a ros2 block, a udp block or both, got neither");
  }
  std::string prefix = kDefaultTopicPrefix, suffix = kDefaultTopicSuffix;
  if (message.has_ros2()) {
    const Node ros2 = root.Child("ros2");
    const proto::MocapRos2& m = message.ros2();
    MocapRos2Config config;
    if (m.has_domain_id()) {
      if (m.domain_id() < 0 || m.domain_id() > domain::kMaxDdsDomainId) {
        ros2.Fail("domain_id", "expected a DDS domain id in 0.." +
                                   std::to_string(domain::kMaxDdsDomainId) + ", got " +
                                   std::to_string(m.domain_id()));
      }
      config.domain_id = m.domain_id();
    }
    if (m.has_topic_prefix()) prefix = m.topic_prefix();
    if (m.has_topic_suffix()) suffix = m.topic_suffix();
    mocap.ros2 = config;
  }
  if (message.has_udp()) mocap.udp = ResolveUdp(root.Child("udp"), message.udp());

  if (message.body_size() == 0) {
    root.Fail("body", "expected at least one body { name robot_id }, got none");
  }
  if (message.body_size() > kMaxRobots) {
    root.Fail("body",
              "expected at most " + std::to_string(kMaxRobots) + " bodies, got " +
                  std::to_string(message.body_size()),
              kMaxRobots);
  }
  std::set<std::string> names, topics;
  std::set<int> robots;
  for (int i = 0; i < message.body_size(); ++i) {
    const Node node = root.Child("body", i);
    const proto::MocapBody& m = message.body(i);
    MocapBodyConfig body;
    if (!IsBodyName(m.name())) {
      node.Fail("name", "expected 1.." + std::to_string(kMaxMocapBodyNameChars) +
                            " characters of [A-Za-z0-9_], got \"" + m.name() + "\"");
    }
    if (!names.insert(m.name()).second) {
      node.Fail("name", "expected a name no other body has, got \"" + m.name() + "\" again");
    }
    body.name = m.name();
    if (m.robot_id() <= 0) {
      node.Fail("robot_id", "expected a robot id > 0, got " + std::to_string(m.robot_id()));
    }
    if (!robots.insert(m.robot_id()).second) {
      node.Fail("robot_id", "expected a robot no other body is, got " +
                                std::to_string(m.robot_id()) + " again");
    }
    body.robot_id = m.robot_id();
    if (!m.ros2_topic().empty() && !mocap.ros2) {
      node.Fail("ros2_topic",
                "expected no ROS 2 topic without a ros2 block, got \"" + m.ros2_topic() + "\"");
    }
    if (mocap.ros2) {
      const bool own = !m.ros2_topic().empty();
      const std::string ros2_name = own ? m.ros2_topic() : prefix + m.name() + suffix;
      body.dds_topic = Ros2DdsTopic(ros2_name);
      if (body.dds_topic.empty()) {
        const std::string problem =
            "expected a ROS 2 topic name (tokens of [A-Za-z0-9_] not starting with a digit, "
            "separated by '/'), got \"" +
            ros2_name + "\"";
        if (own) node.Fail("ros2_topic", problem);
        // The prefix or suffix made it: the error points at the ros2 block's culprit.
        const Node ros2 = root.Child("ros2");
        ros2.Fail(message.ros2().has_topic_prefix() ? "topic_prefix" : "topic_suffix",
                  problem + " (body \"" + m.name() + "\")");
      }
      if (!topics.insert(body.dds_topic).second) {
        node.Fail("ros2_topic",
                  "expected a topic no other body has, got \"" + ros2_name + "\" again");
      }
    }
    mocap.bodies.push_back(std::move(body));
  }

  if (message.has_max_tilt_rad()) {
    if (!(message.max_tilt_rad() > 0.0 && message.max_tilt_rad() < kPi / 2)) {
      root.Fail("max_tilt_rad",
                "expected a tilt in (0, pi/2) rad, got " + Number(message.max_tilt_rad()));
    }
    mocap.max_tilt_rad = message.max_tilt_rad();
  }
  if (message.has_lost_after_ms()) {
    RequireWithin(root, "lost_after_ms", message.lost_after_ms(), 1.0, 10000.0, "a time (ms)");
    mocap.lost_after_ms = message.lost_after_ms();
  }
  if (message.has_max_latency_ms()) {
    RequireWithin(root, "max_latency_ms", message.max_latency_ms(), 1.0, 60000.0, "a time (ms)");
    mocap.max_latency_ms = message.max_latency_ms();
  }
  if (message.has_frame()) {
    const Node frame = root.Child("frame");
    RequireWithin(frame, "yaw_rad", message.frame().yaw_rad(), -kPi, kPi, "an angle (rad)");
    mocap.frame = {message.frame().x_m(), message.frame().y_m(), message.frame().yaw_rad()};
  }
  return mocap;
}

MocapFile LoadMocapFile(const std::filesystem::path& path) {
  return ParseMocapFile(ReadSchemaFile(path, "a mocap config file"), path.string());
}

}  // namespace convoy::scenario
