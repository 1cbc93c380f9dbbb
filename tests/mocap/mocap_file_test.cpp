// Mocap config files (MocapFile, mocap_file.hpp): the shipped example loads with what it says;
// ROS 2 topic names map to their DDS topics; every kind of bad input is rejected at load with
// the file, the line:column of the offending field ('@' in each case's text) and its path.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "convoy/scenario/mocap_file.hpp"
#include "rejection_table.hpp"

namespace convoy::scenario {
namespace {

using test_support::ExpectRejected;
using test_support::RejectionCase;

TEST(MocapFile, TheShippedExampleLoadsWithWhatItSays) {
  const MocapFile mocap = LoadMocapFile(std::filesystem::path(CONVOY_ROBOTS_DIR) / "mocap.pbtxt");
  EXPECT_EQ(mocap.dds.discovery, DdsConfig::Discovery::kServer);
  ASSERT_TRUE(mocap.ros2.has_value());
  EXPECT_FALSE(mocap.ros2->domain_id.has_value());
  ASSERT_TRUE(mocap.udp.has_value());
  EXPECT_EQ(mocap.udp->bind_address, "0.0.0.0");
  EXPECT_EQ(mocap.udp->port, 5005);
  ASSERT_EQ(mocap.bodies.size(), 2u);
  EXPECT_EQ(mocap.bodies[0].name, "robot1");
  EXPECT_EQ(mocap.bodies[0].robot_id, 1);
  EXPECT_EQ(mocap.bodies[0].dds_topic, "rt/vrpn_mocap/robot1/pose");
  EXPECT_EQ(mocap.bodies[1].dds_topic, "rt/vrpn_mocap/robot2/pose");
  EXPECT_DOUBLE_EQ(mocap.max_tilt_rad, 0.35);
  EXPECT_DOUBLE_EQ(mocap.lost_after_ms, 100.0);
  EXPECT_DOUBLE_EQ(mocap.max_latency_ms, 100.0);
}

TEST(MocapFile, AMinimalFileTakesTheDefaults) {
  const MocapFile mocap =
      ParseMocapFile("udp { port: 7000 }\nbody { name: \"a\" robot_id: 4 }\n", "minimal.pbtxt");
  EXPECT_FALSE(mocap.ros2.has_value());
  EXPECT_EQ(mocap.bodies[0].dds_topic, "");
  EXPECT_EQ(mocap.udp->bind_address, "0.0.0.0");
  EXPECT_DOUBLE_EQ(mocap.max_tilt_rad, 0.35);
  EXPECT_EQ(mocap.frame.yaw_rad, 0.0);
  const MocapFile ros = ParseMocapFile(
      "ros2 { domain_id: 7 }\nbody { name: \"a\" robot_id: 4 ros2_topic: \"/mocap/a\" }\n"
      "body { name: \"b\" robot_id: 5 }\n",
      "ros.pbtxt");
  EXPECT_EQ(ros.ros2->domain_id, 7);
  EXPECT_EQ(ros.bodies[0].dds_topic, "rt/mocap/a");
  EXPECT_EQ(ros.bodies[1].dds_topic, "rt/vrpn_mocap/b/pose");
}

TEST(MocapFile, Ros2TopicNamesMapToRtTopics) {
  EXPECT_EQ(Ros2DdsTopic("/vrpn_mocap/robot1/pose"), "rt/vrpn_mocap/robot1/pose");
  EXPECT_EQ(Ros2DdsTopic("relative/name"), "rt/relative/name");
  for (const char* bad :
       {"", "/", "//a", "/a/", "/a//b", "/1a", "/a/2b", "/a b", "/a-b", "/a__b", "~/a"}) {
    EXPECT_EQ(Ros2DdsTopic(bad), "") << bad;
  }
  EXPECT_EQ(Ros2DdsTopic("/" + std::string(201, 'a')), "");
}

const std::vector<RejectionCase>& Cases() {
  static const std::vector<RejectionCase> cases = {
      {"no_input", "@body { name: \"a\" robot_id: 1 }\n", "", "expected an input"},
      {"no_body", "@udp { port: 1 }\n", "body", "expected at least one body"},
      {"bad_port", "udp { @port: 70000 }\nbody { name: \"a\" robot_id: 1 }\n", "udp.port",
       "expected a UDP port in 1..65535, got 70000"},
      {"no_port", "@udp { }\nbody { name: \"a\" robot_id: 1 }\n", "udp.port",
       "expected a UDP port in 1..65535, got 0"},
      {"bad_address",
       "udp { @bind_address: \"localhost\" port: 1 }\nbody { name: \"a\" robot_id: 1 }\n",
       "udp.bind_address", "expected a dotted IPv4 address"},
      {"bad_name", "udp { port: 1 }\nbody { @name: \"a-b\" robot_id: 1 }\n", "body[0].name",
       "expected 1..64 characters of [A-Za-z0-9_], got \"a-b\""},
      {"empty_name", "udp { port: 1 }\n@body { robot_id: 1 }\n", "body[0].name",
       "expected 1..64 characters"},
      {"same_name",
       "udp { port: 1 }\nbody { name: \"a\" robot_id: 1 }\nbody { @name: \"a\" robot_id: 2 }\n",
       "body[1].name", "expected a name no other body has, got \"a\" again"},
      {"bad_robot", "udp { port: 1 }\nbody { name: \"a\" @robot_id: 0 }\n", "body[0].robot_id",
       "expected a robot id > 0, got 0"},
      {"same_robot",
       "udp { port: 1 }\nbody { name: \"a\" robot_id: 1 }\nbody { name: \"b\" @robot_id: 1 }\n",
       "body[1].robot_id", "expected a robot no other body is, got 1 again"},
      {"topic_without_ros2",
       "udp { port: 1 }\nbody { name: \"a\" robot_id: 1 @ros2_topic: \"/a\" }\n",
       "body[0].ros2_topic", "expected no ROS 2 topic without a ros2 block"},
      {"bad_topic", "ros2 { }\nbody { name: \"a\" robot_id: 1 @ros2_topic: \"/a//b\" }\n",
       "body[0].ros2_topic", "expected a ROS 2 topic name"},
      {"bad_prefix", "ros2 { @topic_prefix: \"/9mocap/\" }\nbody { name: \"a\" robot_id: 1 }\n",
       "ros2.topic_prefix", "got \"/9mocap/a/pose\" (body \"a\")"},
      {"same_topic",
       "ros2 { }\nbody { name: \"a\" robot_id: 1 ros2_topic: \"/t\" }\n"
       "body { name: \"b\" robot_id: 2 @ros2_topic: \"t\" }\n",
       "body[1].ros2_topic", "expected a topic no other body has"},
      {"ros2_domain", "ros2 { @domain_id: 300 }\nbody { name: \"a\" robot_id: 1 }\n",
       "ros2.domain_id", "expected a DDS domain id in 0..232, got 300"},
      {"dds_domain", "dds { @domain_id: -1 }\nudp { port: 1 }\nbody { name: \"a\" robot_id: 1 }\n",
       "dds.domain_id", "expected a DDS domain id in 0..232, got -1"},
      {"tilt", "udp { port: 1 }\nbody { name: \"a\" robot_id: 1 }\n@max_tilt_rad: 1.6\n",
       "max_tilt_rad", "expected a tilt in (0, pi/2) rad, got 1.6"},
      {"tilt_zero", "udp { port: 1 }\nbody { name: \"a\" robot_id: 1 }\n@max_tilt_rad: 0\n",
       "max_tilt_rad", "expected a tilt in (0, pi/2) rad, got 0"},
      {"lost", "udp { port: 1 }\nbody { name: \"a\" robot_id: 1 }\n@lost_after_ms: 0.5\n",
       "lost_after_ms", "expected a time (ms) in [1, 10000], got 0.5"},
      {"latency", "udp { port: 1 }\nbody { name: \"a\" robot_id: 1 }\n@max_latency_ms: 1e6\n",
       "max_latency_ms", "expected a time (ms) in [1, 60000], got 1000000"},
      {"nan", "udp { port: 1 }\nbody { name: \"a\" robot_id: 1 }\n@max_latency_ms: nan\n",
       "max_latency_ms", "expected a finite number, got nan"},
      {"frame_yaw", "udp { port: 1 }\nbody { name: \"a\" robot_id: 1 }\nframe { @yaw_rad: 4 }\n",
       "frame.yaw_rad", "expected an angle (rad) in [-3.14159265359, 3.14159265359], got 4"},
      {"unknown_field", "udp { port: 1 }\nbody { name: \"a\" robot_id: 1 }\n@id: 3\n", "",
       "no field named \"id\""},
  };
  return cases;
}

class MocapFileRejection : public ::testing::TestWithParam<RejectionCase> {};

TEST_P(MocapFileRejection, NamesFileLineColumnAndField) {
  ExpectRejected(GetParam(), [](const std::string& text, const std::string& source) {
    ParseMocapFile(text, source);
  });
}

INSTANTIATE_TEST_SUITE_P(Cases, MocapFileRejection, ::testing::ValuesIn(Cases()),
                         [](const auto& info) { return info.param.name; });

TEST(MocapFile, AMissingFileNamesItsPath) {
  try {
    LoadMocapFile("/nonexistent/mocap.pbtxt");
    FAIL() << "accepted a missing file";
  } catch (const ScenarioError& error) {
    EXPECT_THAT(error.what(), ::testing::HasSubstr("/nonexistent/mocap.pbtxt"));
  }
}

}  // namespace
}  // namespace convoy::scenario
