#pragma once
// A whole convoy of AgentLoops on a scenario's plant, in one process and on a simulated wall
// clock, with a lossy network between them: as a real-time plant at step_s, each pose sample
// to each agent and each torque answer to the plant is dropped with probability p (seeded), the
// survivors arrive after a random 50-500 us. The plant applies the latest answer that arrived
// before its step and holds the last one otherwise (zero-order hold), and reports the torque it
// applied in the robot's next pose. No DDS.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <random>
#include <vector>

#include "convoy/agents/agent_core.hpp"
#include "convoy/agents/app/agent_loop.hpp"
#include "convoy/control/formation.hpp"
#include "convoy/control/trajectory.hpp"
#include "convoy/physics/plant.hpp"
#include "convoy/run/plant_setup.hpp"
#include "convoy/scenario/scenario.hpp"

namespace convoy::agents::testing {

struct LossOptions {
  double pose_loss = 0.0;    // probability that one pose sample to one agent is lost
  double torque_loss = 0.0;  // probability that one torque answer to the plant is lost
  double loss_from_s = 0.0;  // no loss before (the distributed scenarios' loss starts late)
  unsigned seed = 1;
  run::PlantKind plant = run::PlantKind::kModel;
  double duration_s = 0.0;  // 0: the scenario's
  bool real_time = true;    // the agents' AgentLoopConfig::real_time
  bool divergence_watchdog = true;
};

struct LossRun {
  double worst_rms_e_d_m = 0.0;  // over the last 10 s, true poses, every follower
  int worst_robot = 0;
  double max_abs_e_d_m = 0.0;           // over the whole run, every follower
  double max_saturated_fraction = 0.0;  // of a robot's answers
  int safe_stopped = 0;                 // robots in safe stop at the end
  int diverged = 0;                     // robots whose divergence watchdog tripped
  std::uint64_t predicted_ticks = 0;    // all agents
  std::uint64_t leader_late = 0;        // all agents
  // Per robot (scenario order): rms e_d over the last 10 s (0 for the root), tripped.
  std::vector<double> rms_e_d_m;
  std::vector<bool> robot_diverged;
  // Whether robot i or a robot ahead of it in its chain tripped its divergence watchdog.
  std::vector<bool> chain_diverged;
  std::vector<DivergenceTrip> trips;      // per robot (cause kNone: did not trip)
  std::vector<std::uint64_t> trip_ticks;  // the tick of the trip (0: none)
  double longest_over_1m_s = 0.0;  // the longest stretch a follower's true |e_d| stayed > 1 m
  double last_over_1m_s = 0.0;     // the last time any follower's true |e_d| was > 1 m
};

inline LossRun RunLossyConvoy(const scenario::Scenario& scenario, const LossOptions& options) {
  const std::size_t n = scenario.robots.size();
  const double dt_s = scenario.step_s;
  const auto step_ns = static_cast<std::int64_t>(std::llround(dt_s * 1e9));
  const double duration_s = options.duration_s > 0.0 ? options.duration_s : scenario.duration_s;
  const auto ticks = static_cast<std::int64_t>(std::llround(duration_s / dt_s));
  std::mt19937 rng(options.seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::uniform_int_distribution<std::int64_t> latency(50'000, 500'000);

  std::vector<std::size_t> leader_of(n, 0);
  std::vector<std::unique_ptr<AgentLoop>> loops;
  for (std::size_t i = 0; i < n; ++i) {
    const scenario::RobotConfig& robot = scenario.robots[i];
    AgentLoopConfig config;
    config.robot_id = robot.id;
    config.step_s = dt_s;
    config.real_time = options.real_time;
    config.divergence.enabled = options.divergence_watchdog;
    loops.push_back(
        std::make_unique<AgentLoop>(AgentParams{robot.id, scenario::LeaderParams(scenario, robot),
                                                scenario::FollowerParams(scenario, robot)},
                                    config));
    domain::Assignment a;
    a.epoch = 1;
    if (robot.leader_id) {
      a.role = domain::Role::kFollower;
      a.leader_id = *robot.leader_id;
      a.formation = robot.formation;
      for (std::size_t j = 0; j < n; ++j) {
        if (scenario.robots[j].id == *robot.leader_id) leader_of[i] = j;
      }
    } else {
      a.role = domain::Role::kLeader;
      a.trajectory = scenario.leader_trajectory;
    }
    loops[i]->Assign(a, 0, 0);
  }
  std::unique_ptr<physics::Plant> plant = run::MakePlant(scenario, options.plant);
  physics::PoseSensor sensor(scenario.sensor, n, dt_s);
  std::vector<control::Vec3> measured(n), tau(n, control::Vec3::Zero()), psi(n);
  std::vector<double> sum_sq(n, 0.0);
  std::vector<std::uint64_t> saturated(n, 0), answers(n, 0);
  std::int64_t window = 0;
  std::vector<std::uint64_t> trip_tick(n, 0);
  std::vector<double> over_since(n, -1.0);
  LossRun result;

  struct Delivery {
    std::int64_t at_ns;
    PoseSample sample;
  };
  std::vector<Delivery> deliveries;
  deliveries.reserve(2);
  for (std::int64_t k = 0; k < ticks; ++k) {
    const std::int64_t tick_ns = k * step_ns;
    const double t_s = static_cast<double>(k) * dt_s;
    const bool lossy = t_s >= options.loss_from_s;
    for (std::size_t i = 0; i < n; ++i) measured[i] = sensor.Measure(i, plant->state(i));
    for (std::size_t i = 0; i < n; ++i) {
      AgentLoop& loop = *loops[i];
      deliveries.clear();
      const bool follower = scenario.robots[i].leader_id.has_value();
      for (int which = 0; which < (follower ? 2 : 1); ++which) {
        const std::size_t source = which == 0 ? i : leader_of[i];
        if (unit(rng) < (lossy ? options.pose_loss : 0.0)) continue;
        PoseSample s;
        s.robot_id = scenario.robots[source].id;
        s.tick = static_cast<std::uint64_t>(k);
        s.stamp_ns = tick_ns;
        s.q = measured[source];
        if (source == i && k > 0) s.applied_tau_nm = tau[i];  // as the plant process reports it
        deliveries.push_back({tick_ns + latency(rng), s});
      }
      std::sort(deliveries.begin(), deliveries.end(),
                [](const Delivery& a, const Delivery& b) { return a.at_ns < b.at_ns; });
      const auto answer = [&](const LoopOutput& out) {
        if (!out.publish) return;
        ++answers[i];
        saturated[i] += out.torques.saturated ? 1 : 0;
        if (unit(rng) >= (lossy ? options.torque_loss : 0.0)) tau[i] = out.torques.tau_nm;
      };
      std::int64_t now = tick_ns;
      for (const Delivery& d : deliveries) {
        now = d.at_ns;
        loop.OnPose(d.sample, now);
        answer(loop.Poll(now));
      }
      // Wake-ups before the plant's next step (a follower's leader wait, the watchdog).
      for (int guard = 0; guard < 16; ++guard) {
        const std::optional<std::int64_t> wake = loop.NextWakeNs(now);
        if (!wake || *wake >= tick_ns + step_ns) break;
        now = *wake;
        answer(loop.Poll(now));
      }
    }
    for (std::size_t i = 0; i < n; ++i) {
      psi[i] = scenario.robots[i].disturbance.Evaluate(t_s);
      if (trip_tick[i] == 0 && loops[i]->status().diverged)
        trip_tick[i] = static_cast<std::uint64_t>(k);
    }
    plant->Step(tau, psi, dt_s);
    const double t_next = t_s + dt_s;
    const bool in_window = t_next > duration_s - 10.0 + 1e-9;
    window += in_window ? 1 : 0;
    for (std::size_t i = 0; i < n; ++i) {
      const scenario::RobotConfig& robot = scenario.robots[i];
      if (!robot.leader_id) continue;
      const control::Vec3 eta =
          control::FormationCoordinates(plant->state(leader_of[i]).q, plant->state(i).q);
      const double e_d = eta[0] - control::Evaluate(robot.formation, t_next)[0];
      result.max_abs_e_d_m = std::max(result.max_abs_e_d_m, std::abs(e_d));
      if (std::abs(e_d) > 1.0) {
        if (over_since[i] < 0.0) over_since[i] = t_next;
        result.longest_over_1m_s = std::max(result.longest_over_1m_s, t_next - over_since[i]);
        result.last_over_1m_s = t_next;
      } else {
        over_since[i] = -1.0;
      }
      if (in_window) sum_sq[i] += e_d * e_d;
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    const LoopStatus& s = loops[i]->status();
    result.safe_stopped += s.mode == domain::AgentMode::kSafeStop ? 1 : 0;
    result.diverged += s.diverged ? 1 : 0;
    result.predicted_ticks += s.predicted_ticks;
    result.leader_late += s.leader_late;
    if (answers[i] > 0) {
      result.max_saturated_fraction =
          std::max(result.max_saturated_fraction,
                   static_cast<double>(saturated[i]) / static_cast<double>(answers[i]));
    }
    result.robot_diverged.push_back(s.diverged);
    result.trips.push_back(s.divergence);
    result.trip_ticks.push_back(trip_tick[i]);
    const double rms =
        std::sqrt(sum_sq[i] / static_cast<double>(std::max<std::int64_t>(window, 1)));
    result.rms_e_d_m.push_back(rms);
    if (scenario.robots[i].leader_id && rms >= result.worst_rms_e_d_m) {
      result.worst_rms_e_d_m = rms;
      result.worst_robot = scenario.robots[i].id;
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    bool tripped = result.robot_diverged[i];
    for (std::size_t j = i, hops = 0; !tripped && scenario.robots[j].leader_id && hops < n;
         ++hops) {
      j = leader_of[j];
      tripped = result.robot_diverged[j];
    }
    result.chain_diverged.push_back(tripped);
  }
  return result;
}

}  // namespace convoy::agents::testing
