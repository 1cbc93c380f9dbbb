// The recorder (in process, its own DDS domain) against samples no plant or agent of the run
// sends: torques answering ticks the plant has not published (2^62, the run's last tick while
// the plant is at tick 200, one past the run) and a plant status far beyond the run. They are
// refused and counted, the genuine ticks are all recorded, no robot gets the forged ticks' gaps,
// and the recorder ends when the plant's status says the run is over. Before the bound, the
// answer of tick 2^62 sent the recorder on a walk over the tick gap that never ended.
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
using testing::TestDomainId;

TEST(RecordHostile, AnswersToTicksThePlantHasNotPublishedAreRefused) {
  const scenario::Scenario scenario =
      scenario::LoadScenario(fs::path(CONVOY_SCENARIO_DIR) / "paper-sim.pbtxt");
  const auto run_ticks = static_cast<std::uint64_t>(scenario.StepCount());
  const fs::path dir =
      fs::temp_directory_path() / ("convoy_record_hostile_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);

  RecorderOptions options;
  options.out_path = dir / "run.record";
  options.domain_id = TestDomainId();
  options.finish_grace_s = 0.2;
  RecorderApp recorder(scenario, options);
  std::atomic<bool> stop = false;
  std::future<RecorderResult> recording =
      std::async(std::launch::async, [&] { return recorder.Run(&stop); });

  dds::Participant participant(testing::PlantAndAgentsConfig(options.domain_id));
  dds::Writer<msg::AnswerBatch> answers(participant);
  dds::Writer<msg::PlantStatus> status(participant);
  ASSERT_TRUE(answers.WaitForMatched(1, 10s));
  ASSERT_TRUE(status.WaitForMatched(1, 10s));
  std::this_thread::sleep_for(200ms);  // the recorder's readers match it too

  constexpr std::uint64_t kTicks = 200;
  int forged = 0;
  std::uint64_t sequence = 0;
  for (std::uint64_t k = 0; k < kTicks; ++k) {
    ASSERT_TRUE(answers.Write(Batch(sequence++, {Answer(1, k), Answer(2, k)})));
    ASSERT_TRUE(status.Write(Status(k + 1, false)));
    if (k % 20 == 10) {
      for (std::uint64_t future : {std::uint64_t{1} << 62, run_ticks - 1, run_ticks + 7}) {
        ASSERT_TRUE(answers.Write(Batch(sequence++, {Answer(2, future)})));
        ++forged;
      }
      ASSERT_TRUE(status.Write(Status(std::uint64_t{1} << 40, false)));
    }
    std::this_thread::sleep_for(1ms);
  }
  const auto deadline = std::chrono::steady_clock::now() + 20s;
  while (recording.wait_for(20ms) != std::future_status::ready) {
    ASSERT_TRUE(status.Write(Status(kTicks, true)));
    if (std::chrono::steady_clock::now() > deadline) {
      stop = true;  // the ctest timeout is the hard one, should Run not return even now
      ADD_FAILURE() << "the recorder did not end within 20 s of the plant's last status";
      break;
    }
  }
  const RecorderResult result = recording.get();
  EXPECT_TRUE(result.plant_finished);
  EXPECT_EQ(result.answer_batches, static_cast<std::int64_t>(sequence));
  // The recorder reads the batches reliably: every forgery arrived and was refused, every
  // genuine tick was recorded.
  EXPECT_EQ(result.beyond_the_plant_refused, forged);
  EXPECT_GE(result.rejected, 1) << "the plant status of tick 2^40";
  EXPECT_EQ(result.ticks_written, static_cast<std::int64_t>(kTicks));
  for (const auto& [id, gaps] : result.gaps_per_robot) {
    EXPECT_EQ(gaps, 0) << "robot " << id;
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace convoy::recorder
