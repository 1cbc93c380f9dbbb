#include "convoy/mocap_app/mocap_app.hpp"

#include <cstdio>
#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "convoy/dds/edge.hpp"
#include "convoy/dds/service_notify.hpp"
#include "convoy/mocap/udp_datagram.hpp"
#include "ros2_input.hpp"
#include "udp_socket.hpp"

namespace convoy::mocap_app {
namespace {

constexpr std::size_t kMaxInbox = 4096;    // ROS 2 samples waiting for the loop
constexpr int kMaxDatagramsPerPass = 256;  // then the loop serves the rest
constexpr int kIdleWaitMs = 2;

// The ROS 2 samples from Fast DDS's threads, bounded: beyond kMaxInbox they are dropped and
// counted (the loop takes them every few ms; a flood cannot grow it).
struct Inbox {
  std::mutex mutex;
  std::vector<Received> items;
  std::uint64_t dropped = 0;
};

}  // namespace

void MocapAppConfig::Validate() const {
  if (!mocap.ros2 && !mocap.udp && !udp_port) {
    throw std::invalid_argument(mocap.source_path + ": no input (neither ros2 nor udp)");
  }
  if (udp_port && (*udp_port < 1 || *udp_port > 65535)) {
    throw std::invalid_argument("--udp-port: expected 1..65535, got " + std::to_string(*udp_port));
  }
  if (udp_port && !mocap.udp) {
    throw std::invalid_argument("--udp-port: " + mocap.source_path +
                                " has no udp block (the input to move to that port)");
  }
  if (stats_period_ms <= 0) {
    throw std::invalid_argument("--stats-period-ms: expected > 0, got " +
                                std::to_string(stats_period_ms));
  }
  CoreConfigOf(mocap).Validate();
}

mocap::CoreConfig CoreConfigOf(const scenario::MocapFile& file) {
  mocap::CoreConfig core;
  for (const scenario::MocapBodyConfig& body : file.bodies) {
    core.bodies.emplace_back(body.name, body.robot_id);
  }
  core.max_tilt_rad = file.max_tilt_rad;
  core.lost_after_ms = file.lost_after_ms;
  core.max_latency_ms = file.max_latency_ms;
  core.frame = {file.frame.x_m, file.frame.y_m, file.frame.yaw_rad};
  return core;
}

MocapApp::MocapApp(MocapAppConfig config) : config_(std::move(config)) { config_.Validate(); }

int MocapApp::Run(const std::atomic<bool>& stop) {
  const char* const who = scenario::kMocapPoseSource;
  const scenario::MocapFile& file = config_.mocap;
  mocap::MocapCore core(CoreConfigOf(file));
  std::map<int, std::string> body_of;
  for (const auto& body : file.bodies) body_of[body.robot_id] = body.name;

  Inbox inbox;
  std::unique_ptr<dds::Participant> participant, ros2_participant;
  std::unique_ptr<dds::Writer<msg::Pose>> poses;
  std::unique_ptr<Ros2Input> ros2;
  std::unique_ptr<UdpSocket> udp;
  const auto teardown = [&] {
    ros2.reset();
    poses.reset();
    ros2_participant.reset();
  };
  int ros2_domain = static_cast<int>(config_.domain_id);
  try {
    participant = std::make_unique<dds::Participant>(dds::ParticipantConfigFor(config_, who));
    poses = std::make_unique<dds::Writer<msg::Pose>>(*participant);
    if (file.ros2) {
      dds::Participant* ros2_side = participant.get();
      ros2_domain = file.ros2->domain_id.value_or(ros2_domain);
      if (ros2_domain != static_cast<int>(config_.domain_id)) {
        // The ROS 2 driver's domain: a plain participant of its own there (the ROS 2 side is
        // not part of the convoy's keystore).
        MocapAppConfig ros2_config = config_;
        ros2_config.domain_id = static_cast<std::uint32_t>(ros2_domain);
        ros2_config.keystore.clear();
        ros2_participant =
            std::make_unique<dds::Participant>(dds::ParticipantConfigFor(ros2_config, who));
        ros2_side = ros2_participant.get();
      }
      ros2 = std::make_unique<Ros2Input>(*ros2_side, file.bodies, [&inbox](Received&& r) {
        std::lock_guard lock(inbox.mutex);
        if (inbox.items.size() >= kMaxInbox) {
          ++inbox.dropped;
          return;
        }
        inbox.items.push_back(std::move(r));
      });
    }
  } catch (const std::exception& error) {
    std::fprintf(stderr, "%s: DDS setup failed: %s\n", who, error.what());
    teardown();
    return 1;
  }
  if (file.udp) {
    try {
      udp = std::make_unique<UdpSocket>(file.udp->bind_address,
                                        config_.udp_port.value_or(file.udp->port));
    } catch (const std::exception& error) {
      std::fprintf(stderr, "%s: UDP input: %s\n", who, error.what());
      teardown();
      return 1;
    }
  }
  std::fprintf(stderr, "%s: %s, publishing convoy/pose on domain %u for %zu bodies:", who,
               file.source_path.c_str(), config_.domain_id, file.bodies.size());
  for (const auto& body : file.bodies) {
    std::fprintf(stderr, " %s->robot %d%s%s", body.name.c_str(), body.robot_id,
                 body.dds_topic.empty() ? "" : " ", body.dds_topic.c_str());
  }
  std::fprintf(stderr,
               "; inputs:%s%s (ROS 2 domain %d); max tilt %.3f rad, lost after %.0f ms, "
               "max latency %.0f ms\n",
               ros2 ? " ROS 2" : "", udp ? (" " + udp->name()).c_str() : "", ros2_domain,
               file.max_tilt_rad, file.lost_after_ms, file.max_latency_ms);

  msg::Pose sample;
  sample.applied_tau_known(false);  // a bridge does not know the torques the wheels applied
  std::map<int, mocap::Verdict> last_verdict;
  std::uint64_t write_failures = 0;
  const auto publish = [&](const mocap::PoseOut& pose) {
    sample.robot_id(static_cast<std::uint32_t>(pose.robot_id));
    sample.tick(pose.tick);
    sample.stamp_ns(pose.stamp_ns);
    sample.x_m(pose.x_m);
    sample.y_m(pose.y_m);
    sample.theta_rad(pose.theta_rad);
    sample.valid(pose.valid);
    if (!poses->Write(sample)) ++write_failures;
    const auto it = last_verdict.find(pose.robot_id);
    if (it == last_verdict.end() || it->second != pose.verdict) {
      std::fprintf(stderr, "%s: robot %d (body %s): %s (tilt limit %.3f rad, latency %.2f ms)\n",
                   who, pose.robot_id, body_of[pose.robot_id].c_str(), ToString(pose.verdict),
                   file.max_tilt_rad, pose.latency_ms);
      last_verdict[pose.robot_id] = pose.verdict;
    }
  };

  mocap::DatagramCounts datagrams;
  mocap::Measurement parsed;
  std::vector<Received> taken;
  std::vector<mocap::PoseOut> lost;
  char buffer[mocap::kMaxDatagramBytes + 1];
  const std::int64_t stats_period_ns = static_cast<std::int64_t>(config_.stats_period_ms) * 1000000;
  std::int64_t next_stats_ns = SteadyNowNs() + stats_period_ns;
  std::uint64_t published = 0;
  // systemd (deploy/systemd/convoy-mocap.service, Type=notify): ready once DDS is matched, i.e.
  // a pose reader (an agent) takes its poses; the loop's progress feeds the watchdog. No-ops
  // outside systemd.
  dds::ServiceNotifier service;
  service.Status("waiting for an agent to read the poses");
  while (!stop.load()) {
    if (!service.ready() && poses->MatchedCount() > 0) {
      service.Ready();
      service.Status("matched with an agent");
    }
    service.Watchdog();
    if (udp) {
      if (udp->Wait(kIdleWaitMs)) {
        for (int n = 0; n < kMaxDatagramsPerPass; ++n) {
          const long length = udp->Receive(buffer, sizeof buffer);
          if (length < 0) break;
          const std::int64_t wall_ns = WallNowNs(), steady_ns = SteadyNowNs();
          const mocap::DatagramError error =
              length > static_cast<long>(mocap::kMaxDatagramBytes)
                  ? mocap::DatagramError::kTooLong
                  : mocap::ParseDatagram(std::string_view(buffer, static_cast<std::size_t>(length)),
                                         parsed);
          datagrams.Count(error);
          if (error != mocap::DatagramError::kNone) continue;
          if (auto pose = core.OnMeasurement(parsed, wall_ns, steady_ns)) {
            publish(*pose);
            ++published;
          }
        }
      }
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(kIdleWaitMs));
    }
    {
      std::lock_guard lock(inbox.mutex);
      taken.swap(inbox.items);
    }
    for (const Received& r : taken) {
      if (auto pose = core.OnMeasurement(r.measurement, r.wall_ns, r.steady_ns)) {
        publish(*pose);
        ++published;
      }
    }
    taken.clear();
    const std::int64_t now_ns = SteadyNowNs();
    lost.clear();
    core.CheckLost(now_ns, lost);
    for (const mocap::PoseOut& pose : lost) {
      publish(pose);
      ++published;
    }
    if (now_ns >= next_stats_ns) {
      const mocap::LatencyStats latency = core.TakeLatency();
      std::fprintf(stderr,
                   "%s: %.1f s: %llu measurements, latency mean %.2f ms, min %.2f, max %.2f; "
                   "%llu poses so far, %llu valid\n",
                   who, config_.stats_period_ms * 1e-3,
                   static_cast<unsigned long long>(latency.count), latency.MeanMs(), latency.min_ms,
                   latency.max_ms, static_cast<unsigned long long>(published),
                   static_cast<unsigned long long>(core.counts().valid));
      next_stats_ns = now_ns + stats_period_ns;
    }
  }

  service.Stopping();
  const mocap::CoreCounts& c = core.counts();
  std::uint64_t inbox_dropped = 0;
  {
    std::lock_guard lock(inbox.mutex);
    inbox_dropped = inbox.dropped;
  }
  std::string refused;
  for (std::size_t e = 1; e < mocap::kDatagramErrorKinds; ++e) {
    refused += std::string(" datagram_") + mocap::ToString(static_cast<mocap::DatagramError>(e)) +
               "=" + std::to_string(datagrams.by_error[e]);
  }
  const auto u = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
  std::fprintf(stderr,
               "%s: stopping: published=%llu measurements=%llu valid=%llu tilted=%llu "
               "bad_quaternion=%llu not_finite=%llu late=%llu ahead=%llu lost=%llu "
               "unknown_body=%llu not_newer=%llu ros2_malformed=%llu inbox_dropped=%llu "
               "write_failures=%llu datagrams_accepted=%llu datagrams_refused=%llu%s\n",
               who, u(published), u(c.measurements), u(c.valid), u(c.tilted), u(c.bad_quaternion),
               u(c.not_finite), u(c.late), u(c.ahead), u(c.lost), u(c.unknown_body), u(c.not_newer),
               u(ros2 ? ros2->malformed() : 0), u(inbox_dropped), u(write_failures),
               u(datagrams.Accepted()), u(datagrams.Refused()), refused.c_str());
  teardown();
  return 0;
}

}  // namespace convoy::mocap_app
