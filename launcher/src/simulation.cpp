#include "convoy/launcher/simulation.hpp"

#include <chrono>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <unordered_map>

#include "convoy/agents/agent_core.hpp"
#include "convoy/launcher/fault_schedule.hpp"
#include "convoy/run/plant_setup.hpp"
#include "convoy/supervisor/formation_plan.hpp"

namespace convoy::launcher {
namespace {

using control::Vec3;

supervisor::FormationPlan PlanOf(const scenario::Scenario& scenario) {
  std::vector<supervisor::ConfiguredRobot> robots;
  for (int id : scenario.TopologicalOrder()) {
    const scenario::RobotConfig& robot = scenario.Robot(id);
    robots.push_back({robot.id, robot.leader_id, robot.formation});
  }
  return supervisor::FormationPlan(std::move(robots), scenario.leader_trajectory);
}

}  // namespace

run::RunSummary RunSimulation(const scenario::Scenario& scenario, const SimulationOptions& options) {
  const auto wall_start = std::chrono::steady_clock::now();
  const std::size_t n = scenario.robots.size();
  const double dt_s = scenario.step_s;
  const auto ticks = static_cast<std::int64_t>(std::llround(scenario.duration_s / dt_s));
  const double window_start_s = std::max(0.0, scenario.duration_s - 10.0);

  std::unordered_map<int, std::size_t> index_of;
  for (std::size_t i = 0; i < n; ++i) index_of[scenario.robots[i].id] = i;

  // The supervisor's formation plan, so scripted faults re-chain the convoy as they would in a
  // launch. Here a killed or stopped agent is lost at once (a launch notices it one liveliness
  // lease later) and a restarted one rejoins at once.
  supervisor::FormationPlan plan = PlanOf(scenario);
  std::vector<agents::AgentCore> agents;
  std::vector<run::RobotMetrics> metrics;
  std::vector<std::size_t> leader_index(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const scenario::RobotConfig& robot = scenario.robots[i];
    agents::AgentParams params{robot.id, scenario::LeaderParams(scenario, robot),
                               scenario::FollowerParams(scenario, robot)};
    agents.emplace_back(std::move(params));
    metrics.emplace_back(robot.id, window_start_s);
  }
  std::unique_ptr<physics::Plant> world = run::MakePlant(scenario, options.plant);
  run::RunSummary summary;
  // Gives every robot its current assignment (and its plant body its activity).
  auto assign_all = [&]() {
    for (std::size_t i = 0; i < n; ++i) {
      const domain::Assignment assignment = plan.AssignmentOf(scenario.robots[i].id);
      agents[i].Assign(assignment);
      if (assignment.role == domain::Role::kFollower) {
        leader_index[i] = index_of.at(assignment.leader_id);
      }
      world->SetActive(i, assignment.role != domain::Role::kOut);
    }
  };
  auto record_changes = [&](double t_s, const std::vector<supervisor::AssignmentChange>& changes) {
    for (const supervisor::AssignmentChange& change : changes) {
      const char* kind = change.new_role == domain::Role::kOut   ? "robot_lost"
                         : change.old_role == domain::Role::kOut ? "robot_rejoined"
                                                                 : "rechained";
      summary.events.push_back({t_s, kind, change.robot_id, change.Describe()});
    }
    if (!changes.empty()) assign_all();
  };
  assign_all();
  FaultSchedule faults(scenario.faults);
  physics::PoseSensor sensor(run::MakeSensorConfig(scenario), n, dt_s);
  std::vector<Vec3> measured(n), tau(n), psi(n);

  auto last_progress = wall_start;
  for (std::int64_t k = 0; k < ticks; ++k) {
    const double t_s = static_cast<double>(k) * dt_s;
    for (const FaultAction& fault : faults.Due(t_s)) {
      const bool lost = fault.TakesRobotOut();
      summary.events.push_back({t_s, lost ? "fault_lost" : "fault_rejoin", fault.robot_id,
                                lost ? "scripted kill or stop" : "scripted restart or continue"});
      record_changes(t_s, lost ? plan.MarkLost(fault.robot_id) : plan.MarkPresent(fault.robot_id));
    }
    for (std::size_t i = 0; i < n; ++i) measured[i] = sensor.Measure(i, world->state(i));
    for (std::size_t i = 0; i < n; ++i) {
      const scenario::RobotConfig& robot = scenario.robots[i];
      const agents::AgentStep step =
          agents[i].Step(t_s, measured[i], measured[leader_index[i]], dt_s);
      tau[i] = step.control.tau_nm;
      psi[i] = robot.disturbance.Evaluate(t_s);
      // Figures come from the true poses, not the measured ones.
      const Vec3& q = world->state(i).q;
      const Vec3 error = step.role == domain::Role::kFollower
                             ? run::FollowerError(world->state(leader_index[i]).q, q, step.reference)
                             : run::LeaderError(q, step.reference);
      const std::optional<int> leader = step.role == domain::Role::kFollower
                                            ? std::optional<int>(agents[i].assignment().leader_id)
                                            : std::nullopt;
      if (step.role != domain::Role::kOut) {
        metrics[i].Add(t_s, dt_s, step.role, leader, error, tau[i], step.control.z_hat,
                       step.control.saturated);
      }
      if (options.on_sample) {
        run::TickSample sample;
        sample.t_s = t_s;
        sample.robot_id = robot.id;
        sample.role = step.role;
        sample.leader_id = leader.value_or(0);
        sample.q = q;
        sample.reference = step.reference;
        sample.error = error;
        sample.tau_nm = tau[i];
        sample.z_hat = step.control.z_hat;
        sample.e_hat2 = step.control.e_hat2;
        sample.saturated = step.control.saturated;
        sample.status = step.control.status;
        options.on_sample(sample);
      }
    }
    world->Step(tau, psi, dt_s);
    if (options.on_progress) {
      const auto now = std::chrono::steady_clock::now();
      if (now - last_progress >= std::chrono::seconds(1)) {
        last_progress = now;
        options.on_progress(t_s + dt_s, std::chrono::duration<double>(now - wall_start).count());
      }
    }
  }

  summary.scenario = scenario.name;
  summary.mode = "sim";
  summary.plant = run::ToString(options.plant);
  summary.controller = control::ToString(scenario.controller.kind);
  summary.robots = static_cast<int>(n);
  summary.duration_s = scenario.duration_s;
  summary.ticks = ticks;
  for (const run::RobotMetrics& m : metrics) summary.per_robot.push_back(m.Summary());
  summary.wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  return summary;
}

}  // namespace convoy::launcher
