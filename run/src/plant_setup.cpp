#include "convoy/run/plant_setup.hpp"

#include <utility>
#include <vector>

namespace convoy::run {

const char* ToString(PlantKind kind) { return kind == PlantKind::kModel ? "model" : "bullet"; }

physics::BulletConfig MakeBulletConfig(const scenario::Scenario& scenario) {
  physics::BulletConfig config;
  config.gravity_mps2 = scenario.plant.gravity_mps2;
  config.viscous_friction_n_s_per_m = scenario.plant.viscous_friction_n_s_per_m;
  config.coulomb_friction_n = scenario.plant.coulomb_friction_n;
  config.angular_viscous_friction_nm_s_per_rad =
      scenario.plant.angular_viscous_friction_nm_s_per_rad;
  config.angular_coulomb_friction_nm = scenario.plant.angular_coulomb_friction_nm;
  config.substeps = scenario.plant_substeps;
  config.robot_radius_m = scenario.plant.robot_radius_m;
  config.robot_height_m = scenario.plant.robot_height_m;
  for (const scenario::InclinedPlatform& p : scenario.platforms) {
    config.platforms.push_back(
        {p.x_min_m, p.x_max_m, p.y_min_m, p.y_max_m, p.tilt_rad, p.uphill_heading_rad});
  }
  for (const scenario::Obstacle& o : scenario.obstacles) {
    config.obstacles.push_back({o.x_m, o.y_m, o.radius_m});
  }
  return config;
}

physics::SensorConfig MakeSensorConfig(const scenario::Scenario& scenario) {
  physics::SensorConfig config;
  config.position_noise_stddev_m = scenario.sensor.position_noise_stddev_m;
  config.angle_noise_stddev_rad = scenario.sensor.angle_noise_stddev_rad;
  config.latency_s = scenario.sensor.latency_s;
  config.seed = scenario.sensor.seed;
  return config;
}

std::unique_ptr<physics::Plant> MakePlant(const scenario::Scenario& scenario, PlantKind kind) {
  std::vector<control::OmniParams> models;
  std::vector<physics::RobotState> initial;
  for (const scenario::RobotConfig& robot : scenario.robots) {
    models.push_back(robot.model);
    physics::RobotState state;
    state.q = robot.initial_pose;
    initial.push_back(state);
  }
  if (kind == PlantKind::kModel) {
    return std::make_unique<physics::ModelPlant>(std::move(models), std::move(initial),
                                                 scenario.plant_substeps);
  }
  return std::make_unique<physics::BulletPlant>(std::move(models), std::move(initial),
                                                MakeBulletConfig(scenario));
}

}  // namespace convoy::run
