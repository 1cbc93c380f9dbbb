#pragma once
// The live view of a run (`convoy launch --view`, `convoy view`): a run sink that serves the
// convoy over the Foxglove WebSocket protocol (foxglove_server.hpp) and the built-in page
// (view/web) on the same port. Channels, all JSON with a JSON Schema:
//
//   /convoy/robots        convoy.RobotStates    every robot of the latest tick (the page's feed),
//                                               with its mode (ModeAfter)
//   /convoy/scene         foxglove.SceneUpdate  per robot a box at its pose and a text label,
//                                               and a sphere at its reference pose (a leader's
//                                               q*, a follower's place at eta* behind its
//                                               leader, control::FollowerPoseAt): 2D/3D panels
//   /convoy/robot_<id>    convoy.RobotState     one robot, flat fields: Plot panel paths such
//                                               as /convoy/robot_2.error1 (e_d of a follower)
//   /convoy/events        convoy.RunEvent       every run event, as it happens
//
// A viewer that connects late gets the latest tick at once and the run's events so far (the
// last 1000). Ticks go out at most kViewRateHz per second of wall time (the latest tick then;
// every event at once), and the last tick of the run always, so that viewing costs the loop
// one JSON serialisation per 33 ms. Message timestamps are sim time in ns.
#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "convoy/domain/enums.hpp"
#include "convoy/domain/robot_tick.hpp"
#include "convoy/run/run_sink.hpp"
#include "convoy/view/foxglove_server.hpp"

namespace convoy::view {

inline constexpr double kViewRateHz = 30.0;
inline constexpr std::uint16_t kDefaultViewPort = 8765;  // Foxglove's default
inline constexpr char kDefaultViewAddress[] = "127.0.0.1";

// The built-in files (view/web, embedded at build time) by path: "/index.html", "/view.js".
std::map<std::string, Asset> BuiltInAssets();

// A robot's agent mode as the run's events tell it (the plant does not see the agents' status):
// "running" until one of these events about it: safe_stop -> "safe_stop" (it brakes: a stale
// pose), safe_stop_left or robot_rejoined -> "running", diverged -> "diverged" (it brakes: its
// loop cannot hold), robot_lost -> "lost". Other events leave it as it was.
std::string ModeAfter(const std::string& mode, domain::EventKind event);

class ConvoyView final : public run::RunSink {
 public:
  // Starts serving on address:port (throws std::runtime_error naming them if it cannot).
  // robot_ids: the scenario's robots, each getting its /convoy/robot_<id> channel.
  ConvoyView(const std::string& address, std::uint16_t port, const std::string& scenario_name,
             const std::vector<int>& robot_ids);

  void OnRobotTick(const domain::RobotTick& tick) override;
  void OnEvent(const domain::RunEvent& event) override;
  void OnTickEnd(double t_end_s) override;
  void OnFinish(const run::RunSummary& summary) override;

  std::uint16_t port() const { return server_.port(); }
  ServerStats stats() const { return server_.stats(); }
  std::uint64_t ticks_published() const { return ticks_published_; }

 private:
  void PublishTick();

  FoxgloveServer server_;
  std::map<int, std::uint32_t> robot_channel_;  // robot id -> channel id
  std::map<int, std::string> mode_;             // robot id -> ModeAfter its events so far
  std::vector<domain::RobotTick> tick_;         // the samples of the tick being gathered
  std::vector<domain::RobotTick> latest_;       // the latest complete tick
  std::chrono::steady_clock::time_point last_publish_{};
  bool unpublished_ = false;
  std::uint64_t ticks_published_ = 0;
};

}  // namespace convoy::view
