// MANUAL_BY_TOPIC liveliness of AgentStatus: of two agents whose participants both stay up,
// the one that stops asserting (a hung agent) is reported lost -- that writer and its robot
// only -- while the other stays alive; its robot's status deadline is missed too; when it
// asserts again it is reported alive. (AUTOMATIC liveliness cannot tell this in Fast DDS
// 2.9.1: the participant keeps it alive.)
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <mutex>
#include <thread>
#include <vector>

#include "dds_test_support.hpp"

namespace convoy::dds {
namespace {

using namespace std::chrono_literals;
using testing::TestDomainId;
using testing::TestParticipantConfig;
using testing::TestRobotId;
using testing::WaitUntil;

// One agent's status side: asserts liveliness every 100 ms and writes a status every 300 ms
// (within the 500 ms lease and the 1 s deadline) while `alive` is set.
class FakeAgent {
 public:
  FakeAgent(uint32_t domain_id, RobotId robot_id, const char* name)
      : robot_id_(robot_id),
        participant_(TestParticipantConfig(domain_id, name)),
        writer_(participant_, ForRobots({robot_id})),
        thread_([this] { Run(); }) {}
  ~FakeAgent() {
    stop_ = true;
    thread_.join();
  }
  void SetAlive(bool alive) { alive_ = alive; }
  Writer<msg::AgentStatus>& writer() { return writer_; }

 private:
  void Run() {
    for (uint64_t tick = 0; !stop_; ++tick) {
      if (alive_) {
        EXPECT_TRUE(writer_.AssertLiveliness());
        if (tick % 3 == 0) {
          EXPECT_TRUE(writer_.Write(testing::MakeStatus(robot_id_, tick)));
        }
      }
      std::this_thread::sleep_for(100ms);
    }
  }

  RobotId robot_id_;
  Participant participant_;
  Writer<msg::AgentStatus> writer_;
  std::atomic<bool> alive_ = true;
  std::atomic<bool> stop_ = false;
  std::thread thread_;  // last: starts once everything else exists
};

TEST(DdsLiveliness, ManualByTopicReportsExactlyTheSilentWriterLost) {
  const uint32_t domain_id = TestDomainId();
  const RobotId robot_1 = TestRobotId(1);
  const RobotId robot_2 = TestRobotId(2);

  std::mutex events_mutex;
  std::vector<LivelinessChange> liveliness_events;
  std::vector<DeadlineMiss> deadline_misses;
  Reader<msg::AgentStatus>::Options options;
  options.on_liveliness_changed = [&](const LivelinessChange& change) {
    std::lock_guard lock(events_mutex);
    liveliness_events.push_back(change);
  };
  options.on_deadline_missed = [&](const DeadlineMiss& miss) {
    std::lock_guard lock(events_mutex);
    deadline_misses.push_back(miss);
  };
  Participant supervisor(TestParticipantConfig(domain_id, "liveliness_supervisor"));
  Reader<msg::AgentStatus> reader(supervisor, options);

  FakeAgent agent_1(domain_id, robot_1, "liveliness_agent_1");
  FakeAgent agent_2(domain_id, robot_2, "liveliness_agent_2");
  ASSERT_TRUE(reader.WaitForMatched(2, 15s));
  ASSERT_TRUE(WaitUntil([&] { return reader.Latest(robot_1) && reader.Latest(robot_2); }, 10s));

  auto lost_events_of = [&](const Writer<msg::AgentStatus>& writer) {
    std::lock_guard lock(events_mutex);
    std::vector<LivelinessChange> lost;
    for (const LivelinessChange& change : liveliness_events) {
      if (!change.alive && change.writer == writer.handle()) lost.push_back(change);
    }
    return lost;
  };
  auto alive_events_after = [&](const Writer<msg::AgentStatus>& writer, size_t index) {
    std::lock_guard lock(events_mutex);
    int count = 0;
    for (size_t i = index; i < liveliness_events.size(); ++i) {
      if (liveliness_events[i].alive && liveliness_events[i].writer == writer.handle()) ++count;
    }
    return count;
  };

  // Both agents healthy for 1.5 s (three leases): nobody is lost, no deadline is missed.
  std::this_thread::sleep_for(1500ms);
  EXPECT_TRUE(lost_events_of(agent_1.writer()).empty());
  EXPECT_TRUE(lost_events_of(agent_2.writer()).empty());
  {
    std::lock_guard lock(events_mutex);
    EXPECT_TRUE(deadline_misses.empty());
  }

  // Agent 2 hangs: its participant stays up, it stops asserting and writing.
  agent_2.SetAlive(false);
  const auto hang_time = std::chrono::steady_clock::now();
  ASSERT_TRUE(WaitUntil([&] { return !lost_events_of(agent_2.writer()).empty(); }, 3s))
      << "liveliness loss of agent 2 not reported";
  const auto detection_delay = std::chrono::steady_clock::now() - hang_time;
  EXPECT_LT(detection_delay, 1500ms);  // lease 500 ms + timer slack
  const std::vector<LivelinessChange> lost = lost_events_of(agent_2.writer());
  ASSERT_EQ(lost.size(), 1u);
  EXPECT_EQ(lost.front().robot_ids, std::vector<RobotId>{robot_2});
  EXPECT_EQ(lost.front().alive_writer_count, 1);
  EXPECT_EQ(lost.front().not_alive_writer_count, 1);

  // Its status deadline (1 s) passes too; agent 1 stays alive all along.
  ASSERT_TRUE(WaitUntil(
      [&] {
        std::lock_guard lock(events_mutex);
        return !deadline_misses.empty();
      },
      3s));
  std::this_thread::sleep_for(1s);
  EXPECT_TRUE(lost_events_of(agent_1.writer()).empty());
  {
    std::lock_guard lock(events_mutex);
    for (const DeadlineMiss& miss : deadline_misses) {
      ASSERT_TRUE(miss.robot_id.has_value());
      EXPECT_EQ(*miss.robot_id, robot_2);
    }
  }

  // Agent 2 recovers: reported alive again.
  size_t events_before_recovery;
  {
    std::lock_guard lock(events_mutex);
    events_before_recovery = liveliness_events.size();
  }
  agent_2.SetAlive(true);
  EXPECT_TRUE(WaitUntil(
      [&] { return alive_events_after(agent_2.writer(), events_before_recovery) > 0; }, 3s));
}

}  // namespace
}  // namespace convoy::dds
