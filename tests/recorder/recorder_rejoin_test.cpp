// The recorder (in process, its own DDS domain) rejoining the domain mid-run with a fresh
// participant, as it does when a secured handshake is stuck (forced here by the test hook
// RecorderOptions::test_rejoin_after_s): the old participant keeps reading until the new one has
// taken over, the torques written in between reach the new one from the writers' history, and
// what both deliver is recorded once: every tick without a gap, every event once.
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <future>
#include <thread>

#include "convoy/dds/edge.hpp"
#include "convoy/recorder/recorder_app.hpp"
#include "convoy/scenario/scenario.hpp"
#include "recorder_test_support.hpp"

namespace convoy::recorder {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using testing::Answer;
using testing::Batch;
using testing::Status;

msg::RunEvent Event(std::int64_t stamp_ns) {
  msg::RunEvent event;
  event.stamp_ns(stamp_ns);
  event.kind("rechained");
  event.robot_id(2);
  event.detail("follower of 1 -> leader");
  return event;
}

TEST(RecordRejoin, AFreshParticipantTakesOverWithoutLosingATickOrRepeatingAnEvent) {
  const scenario::Scenario scenario =
      scenario::LoadScenario(fs::path(CONVOY_SCENARIO_DIR) / "paper-sim.pbtxt");
  const fs::path dir =
      fs::temp_directory_path() / ("convoy_record_rejoin_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);

  RecorderOptions options;
  options.out_path = dir / "run.record";
  options.domain_id = testing::TestDomainId();
  options.finish_grace_s = 0.3;
  options.test_rejoin_after_s = 1.0;
  RecorderApp recorder(scenario, options);
  std::atomic<bool> stop = false;
  const auto started = std::chrono::steady_clock::now();
  std::future<RecorderResult> recording =
      std::async(std::launch::async, [&] { return recorder.Run(&stop); });

  dds::Participant participant(testing::PlantAndAgentsConfig(options.domain_id));
  dds::Writer<msg::AnswerBatch> answers(participant);
  dds::Writer<msg::PlantStatus> status(participant);
  dds::Writer<msg::RunEvent> events(participant);
  ASSERT_TRUE(answers.WaitForMatched(1, 10s));
  ASSERT_TRUE(status.WaitForMatched(1, 10s));
  ASSERT_TRUE(events.WaitForMatched(1, 10s));
  // Three events before the rejoin: the fresh event reader gets them again (transient-local).
  constexpr int kEvents = 3;
  for (int i = 0; i < kEvents; ++i) ASSERT_TRUE(events.Write(Event(1'000'000 * (i + 1))));
  ASSERT_LT(std::chrono::steady_clock::now() - started, 900ms) << "set up after the rejoin";

  // Ticks before the rejoin (1 s), until the fresh participant's answer reader has matched (the
  // plant's writer then has two readers: discovering a fresh participant took from 60 ms to more
  // than 1.5 s here), and kTicksAfterTakeOver more: past the replaced participant's retirement,
  // 300 ms after the take-over.
  constexpr std::int64_t kTicksAfterTakeOver = 500;
  std::int64_t ticks = 0;
  std::int64_t last_tick = -1;  // set once the fresh reader matched
  const auto match_deadline = started + 20s;
  for (std::int64_t k = 0; last_tick < 0 || k <= last_tick; ++k) {
    ASSERT_TRUE(answers.Write(Batch(k, {Answer(1, k), Answer(2, k)})));
    ASSERT_TRUE(status.Write(Status(k + 1, false)));
    ticks = k + 1;
    if (last_tick < 0 && std::chrono::steady_clock::now() - started > 1s &&
        answers.MatchedCount() >= 2) {
      last_tick = k + kTicksAfterTakeOver;
    }
    ASSERT_LT(std::chrono::steady_clock::now(), match_deadline)
        << "the recorder's fresh participant did not match the answer writer within 20 s";
    std::this_thread::sleep_for(2ms);
  }
  const auto deadline = std::chrono::steady_clock::now() + 20s;
  while (recording.wait_for(20ms) != std::future_status::ready) {
    ASSERT_TRUE(status.Write(Status(ticks, true)));
    if (std::chrono::steady_clock::now() > deadline) {
      stop = true;
      ADD_FAILURE() << "the recorder did not end within 20 s of the plant's last status";
      break;
    }
  }
  const RecorderResult result = recording.get();
  EXPECT_EQ(result.rejoins, 1);
  EXPECT_TRUE(result.plant_finished);
  EXPECT_EQ(result.ticks_written, ticks);
  for (const auto& [id, gaps] : result.gaps_per_robot) EXPECT_EQ(gaps, 0) << "robot " << id;
  EXPECT_EQ(result.events_written, kEvents);
  EXPECT_EQ(result.duplicate_events_dropped, kEvents) << "the fresh reader's re-delivery";
  // The fresh answer reader got the writer's history: the ticks both participants delivered.
  EXPECT_GT(result.duplicates_dropped + result.late_dropped, 0);
  std::printf(
      "rejoin: %lld ticks, %lld events (%lld repeated dropped), %lld duplicate and %lld "
      "late torques dropped\n",
      static_cast<long long>(result.ticks_written), static_cast<long long>(result.events_written),
      static_cast<long long>(result.duplicate_events_dropped),
      static_cast<long long>(result.duplicates_dropped),
      static_cast<long long>(result.late_dropped));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace convoy::recorder
