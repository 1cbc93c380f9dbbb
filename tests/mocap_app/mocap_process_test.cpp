// convoy-mocap (the process) on its own DDS domain, with this test as the ROS 2 motion-capture
// driver (a DDS writer with exactly ROS 2's topic name, type name and encoding), as a UDP
// sender, and as the robots' agents (convoy/pose readers filtered on their own robot, as
// convoy-agent reads them).
#include <arpa/inet.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>

#include "child_process.hpp"
#include "convoy/dds/edge.hpp"
#include "convoy/mocap/planar.hpp"
#include "convoy/ros2/geometry_msgsPubSubTypes.h"

namespace convoy::mocap {
namespace {

namespace fs = std::filesystem;
namespace fdds = eprosima::fastdds::dds;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;
using PoseStamped = geometry_msgs::msg::dds_::PoseStamped_;
using PoseStampedType = geometry_msgs::msg::dds_::PoseStamped_PubSubType;

std::uint32_t TestDomainId() {
  static const dds::DomainClaim claim =
      dds::DomainClaim::ClaimFree(150, 229, static_cast<std::uint32_t>(getpid()));
  return claim.domain_id();
}

std::int64_t WallNowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

std::string ReadText(const fs::path& path) {
  std::ifstream file(path);
  std::ostringstream text;
  text << file.rdbuf();
  return text.str();
}

// A UDP port that was free a moment ago on 127.0.0.1.
int FreeUdpPort() {
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in where{};
  where.sin_family = AF_INET;
  where.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  where.sin_port = 0;
  ::bind(fd, reinterpret_cast<sockaddr*>(&where), sizeof where);
  socklen_t size = sizeof where;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&where), &size);
  ::close(fd);
  return ntohs(where.sin_port);
}

void SendDatagram(int port, const std::string& text) {
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  ASSERT_GE(fd, 0) << std::strerror(errno);
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  to.sin_port = htons(static_cast<std::uint16_t>(port));
  EXPECT_EQ(::sendto(fd, text.data(), text.size(), 0, reinterpret_cast<sockaddr*>(&to), sizeof to),
            static_cast<ssize_t>(text.size()))
      << std::strerror(errno);
  ::close(fd);
}

PoseStamped RosPose(std::int64_t stamp_ns, double x, double y, double z, const Quaternion& q) {
  PoseStamped sample;
  sample.header().stamp().sec(static_cast<std::int32_t>(stamp_ns / 1'000'000'000));
  sample.header().stamp().nanosec(static_cast<std::uint32_t>(stamp_ns % 1'000'000'000));
  sample.header().frame_id("world");
  sample.pose().position().x(x);
  sample.pose().position().y(y);
  sample.pose().position().z(z);
  sample.pose().orientation().x(q.x);
  sample.pose().orientation().y(q.y);
  sample.pose().orientation().z(q.z);
  sample.pose().orientation().w(q.w);
  return sample;
}

// Every convoy pose one "agent" reader received.
class PoseLog {
 public:
  void Add(const msg::Pose& pose) {
    std::lock_guard lock(mutex_);
    if (poses_.size() < 100000) poses_.push_back(pose);
  }
  // The first pose matching `match`, waiting up to `timeout` (`poke`, the sender, sends
  // again every 20 ms meanwhile).
  std::optional<msg::Pose> WaitFor(const std::function<bool(const msg::Pose&)>& match,
                                   std::chrono::milliseconds timeout,
                                   const std::function<void()>& poke) {
    const auto deadline = Clock::now() + timeout;
    while (Clock::now() < deadline) {
      {
        std::lock_guard lock(mutex_);
        for (const msg::Pose& pose : poses_) {
          if (match(pose)) return pose;
        }
      }
      if (poke) poke();  // after the check: what it sent is checked on the next turn
      std::this_thread::sleep_for(20ms);
    }
    return std::nullopt;
  }
  std::vector<msg::Pose> All() const {
    std::lock_guard lock(mutex_);
    return poses_;
  }

 private:
  mutable std::mutex mutex_;
  std::vector<msg::Pose> poses_;
};

// A count of the child's last line, "convoy-mocap: stopping: key=value ...".
std::optional<long> StopCount(const std::string& log, const std::string& key) {
  const std::size_t line = log.rfind("convoy-mocap: stopping:");
  if (line == std::string::npos) return std::nullopt;
  const std::size_t at = log.find(" " + key + "=", line);
  if (at == std::string::npos) return std::nullopt;
  return std::stol(log.substr(at + key.size() + 2));
}

TEST(Ros2Wire, TheTypeHasRos2sNameAndPlainCdrEncoding) {
  PoseStampedType type;
  EXPECT_STREQ(type.getName(), "geometry_msgs::msg::dds_::PoseStamped_");
  EXPECT_FALSE(type.m_isGetKeyDefined);  // keyless, as ROS 2 messages are
  PoseStamped sample = RosPose(1'000'000'002, 1.5, -2.0, 0.25, Quaternion{0, 0, 0, 1});
  sample.header().frame_id("w");
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&sample)());
  ASSERT_TRUE(type.serialize(&sample, &payload));
  // XCDR1 little endian: encapsulation CDR_LE, then sec, nanosec, the string (length with its
  // NUL), padding to 8 for the doubles, then position x y z and orientation x y z w.
  std::vector<std::uint8_t> expected = {0x00, 0x01, 0x00, 0x00, 1, 0, 0,   0, 2, 0,
                                        0,    0,    2,    0,    0, 0, 'w', 0, 0, 0};
  for (const double v : {1.5, -2.0, 0.25, 0.0, 0.0, 0.0, 1.0}) {
    std::uint8_t bytes[8];
    std::memcpy(bytes, &v, 8);
    expected.insert(expected.end(), bytes, bytes + 8);
  }
  ASSERT_EQ(payload.length, expected.size());
  EXPECT_EQ(std::vector<std::uint8_t>(payload.data, payload.data + payload.length), expected);
}

class MocapProcessTest : public ::testing::Test {
 protected:
  MocapProcessTest()
      : dir_(fs::temp_directory_path() / ("convoy-mocap-" + std::to_string(getpid()))) {
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  ~MocapProcessTest() override { fs::remove_all(dir_); }

  fs::path WriteConfig(int udp_port) {
    const fs::path path = dir_ / "mocap.pbtxt";
    std::ofstream(path) << "dds { domain_id: " << TestDomainId() << " }\n"
                        << "ros2 { }\n"
                        << "udp { bind_address: \"127.0.0.1\" port: " << udp_port << " }\n"
                        << "body { name: \"robot1\" robot_id: 1 }\n"
                        << "body { name: \"robot2\" robot_id: 2 }\n"
                        << "max_tilt_rad: 0.35\nlost_after_ms: 2000\nmax_latency_ms: 2000\n";
    return path;
  }

  fs::path dir_;
};

TEST_F(MocapProcessTest, Ros2AndUdpPosesReachTheRobotsAgentsExactly) {
  const int port = FreeUdpPort();
  const fs::path log = dir_ / "mocap.log";
  convoy::testing::ChildProcess mocap(CONVOY_MOCAP_EXECUTABLE,
                                      {"--config", WriteConfig(port).string()}, log.string());
  ASSERT_GT(mocap.pid(), 0);

  dds::ParticipantConfig config;
  config.domain_id = TestDomainId();
  config.profiles_file = dds::ResolveProfilesFile();
  config.participant_profile = dds::kDefaultParticipantProfile;
  config.name = "mocap-test";
  dds::Participant participant(config);

  // The robots' agents: each reads its own pose, filtered as convoy-agent's reader is; a third
  // reader sees every robot's.
  PoseLog agent1, agent2, everyone;
  dds::Reader<msg::Pose>::Options options1, options2, options_all;
  options1.only_robot_ids = {1};
  options1.on_sample = [&](const msg::Pose& p, const dds::SampleMeta&) { agent1.Add(p); };
  options2.only_robot_ids = {2};
  options2.on_sample = [&](const msg::Pose& p, const dds::SampleMeta&) { agent2.Add(p); };
  options_all.on_sample = [&](const msg::Pose& p, const dds::SampleMeta&) { everyone.Add(p); };
  dds::Reader<msg::Pose> reader1(participant, std::move(options1));
  dds::Reader<msg::Pose> reader2(participant, std::move(options2));
  dds::Reader<msg::Pose> reader_all(participant, std::move(options_all));

  // The ROS 2 driver: vrpn_mocap's topic of body robot1, ROS 2's default QoS (reliable).
  fdds::Topic& topic =
      participant.TopicFor("rt/vrpn_mocap/robot1/pose", fdds::TypeSupport(new PoseStampedType()));
  EXPECT_EQ(topic.get_type_name(), "geometry_msgs::msg::dds_::PoseStamped_");
  fdds::DataWriter* ros_writer =
      participant.publisher().create_datawriter(&topic, fdds::DATAWRITER_QOS_DEFAULT);
  ASSERT_NE(ros_writer, nullptr);
  struct WriterGuard {
    dds::Participant& participant;
    fdds::DataWriter* writer;
    ~WriterGuard() { participant.publisher().delete_datawriter(writer); }
  } guard{participant, ros_writer};

  // 1. A flat body: x, y, theta exactly, valid, its stamp, no applied torque.
  const double x = 1.2345678901, y = -0.5432109876, yaw = 0.7;
  std::int64_t flat_stamp = 0;
  const auto flat = agent1.WaitFor(
      [&](const msg::Pose& p) { return p.valid() && p.stamp_ns() == flat_stamp; }, 30s,
      [&] {
        flat_stamp = WallNowNs();
        PoseStamped sample = RosPose(flat_stamp, x, y, 0.1, FromYawPitchRoll(yaw, 0.0, 0.0));
        ros_writer->write(&sample);
      });
  ASSERT_TRUE(flat) << ReadText(log);
  EXPECT_EQ(flat->robot_id(), 1u);
  EXPECT_NEAR(flat->x_m(), x, 1e-9);
  EXPECT_NEAR(flat->y_m(), y, 1e-9);
  EXPECT_NEAR(flat->theta_rad(), yaw, 1e-9);
  EXPECT_FALSE(flat->applied_tau_known());
  EXPECT_GE(flat->tick(), 1u);

  // The writer is the participant convoy-mocap: the name a robot file's pose_source gives.
  bool named = false;
  for (const dds::PeerState& peer : participant.Peers())
    named = named || peer.name == "convoy-mocap";
  EXPECT_TRUE(named) << participant.DiscoveryReport(dds::kPoseTopic);

  // 2. The same body tilted beyond the limit: valid false.
  std::int64_t tilted_stamp = 0;
  const auto tilted = agent1.WaitFor(
      [&](const msg::Pose& p) { return p.stamp_ns() == tilted_stamp; }, 10s,
      [&] {
        tilted_stamp = WallNowNs();
        PoseStamped sample = RosPose(tilted_stamp, x, y, 0.1, FromYawPitchRoll(yaw, 0.4, 0.0));
        ros_writer->write(&sample);
      });
  ASSERT_TRUE(tilted) << ReadText(log);
  EXPECT_FALSE(tilted->valid());
  EXPECT_GT(tilted->tick(), flat->tick());

  // 3. A convoy-mocap/1 datagram over loopback for body robot2.
  const double ux = -3.25, uy = 4.125, uyaw = -2.5;
  std::int64_t udp_stamp = 0;
  const auto from_udp = agent2.WaitFor(
      [&](const msg::Pose& p) { return p.valid() && p.stamp_ns() == udp_stamp; }, 10s,
      [&] {
        udp_stamp = WallNowNs();
        const Quaternion q = FromYawPitchRoll(uyaw, 0.01, -0.02);
        char text[256];
        std::snprintf(text, sizeof text,
                      "convoy-mocap/1 robot2 %lld %.17g %.17g 0.05 %.17g %.17g %.17g %.17g\n",
                      static_cast<long long>(udp_stamp), ux, uy, q.x, q.y, q.z, q.w);
        SendDatagram(port, text);
      });
  ASSERT_TRUE(from_udp) << ReadText(log);
  EXPECT_EQ(from_udp->robot_id(), 2u);
  EXPECT_NEAR(from_udp->x_m(), ux, 1e-9);
  EXPECT_NEAR(from_udp->y_m(), uy, 1e-9);
  EXPECT_NEAR(from_udp->theta_rad(), uyaw, 1e-9);

  // 4. An unknown body and a malformed datagram: nothing published, both counted.
  SendDatagram(port, "convoy-mocap/1 ghost " + std::to_string(WallNowNs()) + " 0 0 0 0 0 0 1");
  SendDatagram(port, "hello mocap");
  // A datagram sent after them that does arrive: they were handled before it.
  std::int64_t last_stamp = 0;
  ASSERT_TRUE(agent2.WaitFor([&](const msg::Pose& p) { return p.stamp_ns() == last_stamp; }, 10s,
                             [&] {
                               last_stamp = WallNowNs();
                               SendDatagram(port, "convoy-mocap/1 robot2 " +
                                                      std::to_string(last_stamp) +
                                                      " 0 0 0 0 0 0 1");
                             }));
  EXPECT_EQ(mocap.SignalAndWait(SIGTERM, 10s), 0) << ReadText(log);
  const std::string text = ReadText(log);
  EXPECT_EQ(StopCount(text, "unknown_body"), 1) << text;
  EXPECT_EQ(StopCount(text, "datagram_bad_magic"), 1) << text;
  EXPECT_GE(StopCount(text, "tilted").value_or(0), 1) << text;
  for (const msg::Pose& pose : everyone.All()) {
    EXPECT_TRUE(pose.robot_id() == 1 || pose.robot_id() == 2) << pose.robot_id();
  }
  for (const msg::Pose& pose : agent1.All()) EXPECT_EQ(pose.robot_id(), 1u);
  for (const msg::Pose& pose : agent2.All()) EXPECT_EQ(pose.robot_id(), 2u);
}

TEST_F(MocapProcessTest, ABadConfigExitsWithItsFileLineAndField) {
  const fs::path path = dir_ / "bad.pbtxt";
  std::ofstream(path) << "udp { port: 1 }\nbody { name: \"a-b\" robot_id: 1 }\n";
  const fs::path log = dir_ / "bad.log";
  convoy::testing::ChildProcess mocap(CONVOY_MOCAP_EXECUTABLE, {"--config", path.string()},
                                      log.string());
  EXPECT_EQ(mocap.SignalAndWait(0, 10s), 2);
  EXPECT_NE(ReadText(log).find(path.string() + ":2:8: body[0].name: expected"), std::string::npos)
      << ReadText(log);
}

TEST_F(MocapProcessTest, ABusyUdpPortIsReportedWithTheErrnoText) {
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in where{};
  where.sin_family = AF_INET;
  where.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&where), sizeof where), 0);
  socklen_t size = sizeof where;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&where), &size);
  const fs::path log = dir_ / "busy.log";
  convoy::testing::ChildProcess mocap(CONVOY_MOCAP_EXECUTABLE,
                                      {"--config", WriteConfig(ntohs(where.sin_port)).string()},
                                      log.string());
  EXPECT_EQ(mocap.SignalAndWait(0, 20s), 1);
  ::close(fd);
  EXPECT_NE(ReadText(log).find("bind: Address already in use"), std::string::npos) << ReadText(log);
}

}  // namespace
}  // namespace convoy::mocap
