// The plant's ROS 2-visible mirrors (dds.ros2_names), seen as a ROS 2 node sees them: readers on
// the DDS topics rt/convoy/robot_<id>/pose and /reference with ROS 2's type name
// geometry_msgs::msg::dds_::PoseStamped_. Every sample received is the run's own: the true
// pose and the reference of its tick, as `convoy sim` of the same scenario computes them
// (a lockstep launch equals the sim bit for bit).
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include "convoy/control/formation.hpp"
#include "convoy/dds/endpoint.hpp"
#include "convoy/dds/return_code.hpp"
#include "convoy/dds/topics.hpp"
#include "convoy/launcher/simulation.hpp"
#include "convoy/plant_app/plant_app.hpp"
#include "convoy/ros2/geometry_msgsPubSubTypes.h"
#include "plant_test_support.hpp"

namespace convoy::plant_app {
namespace {

namespace fdds = eprosima::fastdds::dds;
using control::Vec3;
using PoseStamped = geometry_msgs::msg::dds_::PoseStamped_;

// One ROS 2 subscription: every sample of one topic.
class Subscription : public fdds::DataReaderListener {
 public:
  Subscription(dds::Participant& participant, const std::string& topic_name)
      : participant_(participant) {
    fdds::TypeSupport type(new geometry_msgs::msg::dds_::PoseStamped_PubSubType());
    type_name_ = type.get_type_name();
    fdds::Topic& topic = participant_.TopicFor(topic_name, type);
    reader_ = dds::detail::CreateDataReader(participant_, topic, dds::kControlReaderProfile, this);
  }
  ~Subscription() override { dds::detail::DeleteDataReader(participant_, reader_); }

  void on_data_available(fdds::DataReader* reader) override {
    PoseStamped sample;
    fdds::SampleInfo info;
    while (reader->take_next_sample(&sample, &info) == dds::ReturnCode::RETCODE_OK) {
      if (!info.valid_data) continue;
      std::lock_guard lock(mutex_);
      samples_.push_back(sample);
    }
  }
  std::vector<PoseStamped> samples() const {
    std::lock_guard lock(mutex_);
    return samples_;
  }
  int matched() const { return dds::detail::MatchedWriterCount(*reader_); }
  const std::string& type_name() const { return type_name_; }

 private:
  dds::Participant& participant_;
  fdds::DataReader* reader_ = nullptr;
  std::string type_name_;
  mutable std::mutex mutex_;
  std::vector<PoseStamped> samples_;
};

// Every robot tick of the in-process sim, by (robot id, tick).
class Capture : public run::RunSink {
 public:
  explicit Capture(double step_s) : step_s_(step_s) {}
  void OnRobotTick(const domain::RobotTick& tick) override {
    ticks[{tick.robot_id, std::llround(tick.t_s / step_s_)}] = tick;
  }
  void OnEvent(const domain::RunEvent&) override {}
  std::map<std::pair<int, long long>, domain::RobotTick> ticks;

 private:
  double step_s_;
};

double Yaw(const PoseStamped& sample) {
  const auto& q = sample.pose().orientation();
  return 2.0 * std::atan2(q.z(), q.w());
}

TEST(PlantRos2Mirror, ARos2NodeSeesEachRobotsTruePoseAndReferenceOfTheRun) {
  scenario::Scenario scenario = test::PaperSim(3.0);
  scenario.dds.ros2_names = true;
  const std::uint32_t domain_id = test::TestDomainId();

  dds::ParticipantConfig config;
  config.domain_id = domain_id;
  config.profiles_file = dds::ResolveProfilesFile();
  config.participant_profile = dds::kDefaultParticipantProfile;
  config.name = "ros2-viewer";
  dds::Participant viewer(config);
  viewer.AttachEndpoint();
  std::map<std::string, std::unique_ptr<Subscription>> subscriptions;
  for (const char* topic : {"rt/convoy/robot_1/pose", "rt/convoy/robot_1/reference",
                            "rt/convoy/robot_2/pose", "rt/convoy/robot_2/reference"}) {
    subscriptions[topic] = std::make_unique<Subscription>(viewer, topic);
    EXPECT_EQ(subscriptions[topic]->type_name(), "geometry_msgs::msg::dds_::PoseStamped_");
  }

  PlantAppConfig app_config;
  app_config.scenario = scenario;
  app_config.plant = run::PlantKind::kModel;
  app_config.domain_id = domain_id;
  app_config.startup_timeout_s = 20.0;
  app_config.retry_ms = 5.0;
  app_config.quiet = true;
  PlantApp app(app_config);
  int code = -1;
  std::thread runner([&] { code = app.Run(); });
  // The plant waits at tick 0 for its agents: they come once every mirror has matched its
  // viewer on both sides (volatile: what is written before the match is not replayed; in a CI
  // run under ctest -j2 the whole 3 s run went out before discovery was done, and once the
  // viewer's readers had matched while the plant's writers had not yet: 0 samples).
  const auto matched_by = std::chrono::steady_clock::now() + std::chrono::seconds(15);
  const int writers = static_cast<int>(subscriptions.size());
  bool matched = false;
  while (!matched && std::chrono::steady_clock::now() < matched_by) {
    matched = app.ros2_subscriptions_matched() >= writers;
    for (const auto& [topic, subscription] : subscriptions) matched &= subscription->matched() > 0;
    if (!matched) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  EXPECT_TRUE(matched) << "the plant's mirrors and the viewer did not match within 15 s ("
                       << app.ros2_subscriptions_matched() << " of " << writers
                       << " on the plant's side)";
  {
    test::TestAgents agents(scenario, domain_id);
    runner.join();
  }
  ASSERT_EQ(code, domain::ExitCode::kOk) << app.error();
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // the last samples' delivery

  launcher::SimulationOptions options;
  options.plant = run::PlantKind::kModel;
  Capture capture(scenario.step_s);
  options.sinks.push_back(&capture);
  launcher::RunSimulation(scenario, options);

  // 100 Hz ticks, at most 30 Hz per robot: every 4th tick.
  constexpr long long kEvery = 4;
  const long long ticks = scenario.StepCount();
  for (const auto& [topic, subscription] : subscriptions) {
    const std::vector<PoseStamped> samples = subscription->samples();
    const int robot = topic.find("robot_1") != std::string::npos ? 1 : 2;
    const bool reference = topic.find("reference") != std::string::npos;
    // Matched before tick 0: all of the run but what a best-effort reader dropped.
    EXPECT_GE(samples.size(), static_cast<std::size_t>(ticks / kEvery * 9 / 10)) << topic;
    EXPECT_LE(samples.size(), static_cast<std::size_t>(ticks / kEvery + 1)) << topic;
    for (const PoseStamped& sample : samples) {
      const long long stamp_ns =
          static_cast<long long>(sample.header().stamp().sec()) * 1'000'000'000 +
          sample.header().stamp().nanosec();
      const long long k = std::llround(static_cast<double>(stamp_ns) * 1e-9 / scenario.step_s);
      ASSERT_EQ(k % kEvery, 0) << topic << " at tick " << k;
      ASSERT_TRUE(capture.ticks.count({robot, k})) << topic << " tick " << k;
      const domain::RobotTick& tick = capture.ticks.at({robot, k});
      EXPECT_EQ(sample.header().frame_id(), "world");
      EXPECT_EQ(sample.pose().position().z(), 0.0);
      const double norm =
          std::hypot(sample.pose().orientation().z(), sample.pose().orientation().w());
      EXPECT_NEAR(norm, 1.0, 1e-15) << "a unit quaternion";
      Vec3 q(sample.pose().position().x(), sample.pose().position().y(), Yaw(sample));
      if (!reference) {
        EXPECT_LT((q - tick.q).norm(), 1e-12) << topic << " tick " << k;
      } else if (robot == 1) {
        EXPECT_LT((q - tick.reference).norm(), 1e-12) << "the leader's q* at tick " << k;
      } else {
        // The follower's place at eta* behind its leader's true pose of the same tick.
        const Vec3 leader = capture.ticks.at({1, k}).q;
        const Vec3 eta = control::FormationCoordinates(leader, q);
        EXPECT_LT((eta - tick.reference).norm(), 1e-9) << "eta* at tick " << k;
      }
    }
  }
  subscriptions.clear();
  viewer.DetachEndpoint();
}

TEST(PlantRos2Mirror, ASecuredPlantRefusesTheMirrors) {
  scenario::Scenario scenario = test::PaperSim(1.0);
  scenario.dds.ros2_names = true;
  PlantAppConfig config;
  config.scenario = scenario;
  config.keystore = "/some/keystore";
  try {
    PlantApp app(config);
    FAIL() << "a secured plant accepted ros2_names";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("dds.ros2_names"), std::string::npos) << error.what();
  }
}

}  // namespace
}  // namespace convoy::plant_app
