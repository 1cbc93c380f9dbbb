#include "convoy/launcher/simulation.hpp"

#include <chrono>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <unordered_map>

#include "convoy/agents/agent_core.hpp"
#include "convoy/launcher/fault_schedule.hpp"
#include "convoy/run/plant_setup.hpp"
#include "convoy/run/run_account.hpp"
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

run::RunSummary RunSimulation(const scenario::Scenario& scenario,
                              const SimulationOptions& options) {
  const auto wall_start = std::chrono::steady_clock::now();
  const std::size_t n = scenario.robots.size();
  const double dt_s = scenario.step_s;
  const auto ticks = static_cast<std::int64_t>(std::llround(scenario.duration_s / dt_s));

  std::unordered_map<int, std::size_t> index_of;
  for (std::size_t i = 0; i < n; ++i) index_of[scenario.robots[i].id] = i;

  // The supervisor's formation plan, so scripted faults re-chain the convoy as they would in a
  // launch. Here a killed or stopped agent is lost at once (a launch notices it one liveliness
  // lease later) and a restarted one rejoins at once.
  supervisor::FormationPlan plan = PlanOf(scenario);
  std::vector<agents::AgentCore> agents;
  std::vector<std::size_t> leader_index(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const scenario::RobotConfig& robot = scenario.robots[i];
    agents::AgentParams params{robot.id, scenario::LeaderParams(scenario, robot),
                               scenario::FollowerParams(scenario, robot)};
    agents.emplace_back(std::move(params));
  }
  std::unique_ptr<physics::Plant> world = run::MakePlant(scenario, options.plant);
  run::RunAccount account(scenario, "sim", run::ToString(options.plant));
  for (run::RunSink* sink : options.sinks) account.AddSink(*sink);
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
      const domain::EventKind kind =
          change.new_role == domain::Role::kOut   ? domain::EventKind::kRobotLost
          : change.old_role == domain::Role::kOut ? domain::EventKind::kRobotRejoined
                                                  : domain::EventKind::kRechained;
      account.AddEvent({t_s, kind, change.robot_id, change.Describe()});
    }
    if (!changes.empty()) assign_all();
  };
  assign_all();
  FaultSchedule faults(scenario.faults);
  physics::PoseSensor sensor(scenario.sensor, n, dt_s);
  std::vector<Vec3> measured(n), tau(n), psi(n);

  for (std::int64_t k = 0; k < ticks; ++k) {
    const double t_s = static_cast<double>(k) * dt_s;
    // In one process there is no network and no supervisor process: a partitioned or downed
    // host's robots are taken out of the convoy (as its supervisor would once it noticed), and
    // packet loss and supervisor faults are recorded as not simulated. Network faults are timed
    // on the wall clock since tick 0, which is sim time here.
    for (const FaultAction& fault : faults.Due(t_s, t_s)) {
      if (fault.IsAgentAction()) {
        const bool lost = fault.TakesRobotOut();
        account.AddEvent(
            {t_s, lost ? domain::EventKind::kFaultLost : domain::EventKind::kFaultRejoin,
             fault.robot_id, lost ? "scripted kill or stop" : "scripted restart or continue"});
        record_changes(t_s,
                       lost ? plan.MarkLost(fault.robot_id) : plan.MarkPresent(fault.robot_id));
        continue;
      }
      const bool out =
          fault.kind == FaultAction::Kind::kPartition || fault.kind == FaultAction::Kind::kHostDown;
      const bool back =
          fault.kind == FaultAction::Kind::kHeal || fault.kind == FaultAction::Kind::kHostUp;
      if (!out && !back) {
        account.AddEvent({t_s, domain::EventKind::kFaultLoss, 0,
                          "not simulated by convoy sim (packet loss and supervisor faults need "
                          "convoy launch)"});
        continue;
      }
      for (const std::string& host_name : fault.hosts) {
        for (const scenario::HostConfig& host : scenario.hosts) {
          if (host.name != host_name) continue;
          for (int robot_id : host.robot_ids) {
            account.AddEvent(
                {t_s, out ? domain::EventKind::kFaultLost : domain::EventKind::kFaultRejoin,
                 robot_id, "host " + host_name + (out ? " cut off or down" : " back")});
            record_changes(t_s, out ? plan.MarkLost(robot_id) : plan.MarkPresent(robot_id));
          }
        }
      }
    }
    for (std::size_t i = 0; i < n; ++i) measured[i] = sensor.Measure(i, world->state(i));
    for (std::size_t i = 0; i < n; ++i) {
      const agents::AgentStep step =
          agents[i].Step(t_s, measured[i], measured[leader_index[i]], dt_s);
      domain::TorqueAnswer answer = agents[i].Answer(static_cast<std::uint64_t>(k), &step);
      answer.pose = measured[i];
      answer.leader_pose = measured[leader_index[i]];
      tau[i] = answer.tau_nm;
      psi[i] = scenario.robots[i].disturbance.Evaluate(t_s);
      // Figures come from the true poses, not the measured ones.
      account.AddStep(t_s, dt_s, i, answer, world->state(i).q, world->state(leader_index[i]).q);
    }
    world->Step(tau, psi, dt_s);
    account.EndTick(t_s + dt_s);
  }
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  return account.Finish(ticks, wall_s, std::nullopt);
}

}  // namespace convoy::launcher
