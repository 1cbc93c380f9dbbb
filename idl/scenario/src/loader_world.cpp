// The world's blocks of a scenario, each resolved from its protobuf message and checked at its
// position in the text: the plant process, the world (physics, checked by physics's own
// Validate()), the robots' initial clearance, the sensor and DDS (the hosts and faults:
// loader_hosts.cpp).
#include <filesystem>

#include "loader_parts.hpp"

namespace convoy::scenario::loader {

// ---------------------------------------------------------------------------------------------
// Plant, world, sensor, DDS

PlantConfig ResolvePlant(const Node& root, const proto::Scenario& scenario) {
  const Node node = root.Child("plant");
  const proto::Plant& m = scenario.plant();
  PlantConfig plant;
  switch (m.mode()) {
    case proto::Plant::LOCKSTEP:
      plant.mode = PlantConfig::Mode::kLockstep;
      break;
    case proto::Plant::REAL_TIME:
      plant.mode = PlantConfig::Mode::kRealTime;
      break;
    default:
      node.Fail("mode", "expected LOCKSTEP or REAL_TIME, got " + std::to_string(m.mode()));
  }
  if (m.has_lockstep_deadline_ms()) {
    RequirePositive(node, "lockstep_deadline_ms", m.lockstep_deadline_ms(), "a deadline");
    plant.lockstep_deadline_ms = m.lockstep_deadline_ms();
  }
  if (m.has_torque_timeout_ms()) {
    RequirePositive(node, "torque_timeout_ms", m.torque_timeout_ms(), "a torque timeout");
    plant.torque_timeout_ms = m.torque_timeout_ms();
  }
  return plant;
}

// The physics of the plant block, the platforms, the obstacles and plant_substeps, checked by
// physics's own Validate() functions: their limits are the plant's.
physics::BulletConfig ResolveWorld(const Node& root, const proto::Scenario& scenario) {
  const Node plant = root.Child("plant");
  const proto::Plant& m = scenario.plant();
  physics::BulletConfig world;
  if (scenario.has_plant_substeps()) world.substeps = scenario.plant_substeps();
  world.viscous_friction_n_s_per_m = m.viscous_friction_n_s_per_m();
  world.coulomb_friction_n = m.coulomb_friction_n();
  world.angular_viscous_friction_nm_s_per_rad = m.angular_viscous_friction_nm_s_per_rad();
  world.angular_coulomb_friction_nm = m.angular_coulomb_friction_nm();
  if (m.has_gravity_mps2()) world.gravity_mps2 = m.gravity_mps2();
  if (m.has_robot_radius_m()) world.robot_radius_m = m.robot_radius_m();
  if (m.has_robot_height_m()) world.robot_height_m = m.robot_height_m();
  for (int i = 0; i < scenario.inclined_platform_size(); ++i) {
    const proto::InclinedPlatform& p = scenario.inclined_platform(i);
    const physics::BulletConfig::Platform platform{
        p.x_min_m(), p.x_max_m(), p.y_min_m(), p.y_max_m(), p.tilt_rad(), p.uphill_heading_rad()};
    ValidateWithPhysics(root.Child("inclined_platform", i), [&] { platform.Validate(); });
    world.platforms.push_back(platform);
  }
  for (int i = 0; i < scenario.obstacle_size(); ++i) {
    const proto::Obstacle& o = scenario.obstacle(i);
    const physics::BulletConfig::Obstacle obstacle{o.x_m(), o.y_m(), o.radius_m()};
    ValidateWithPhysics(root.Child("obstacle", i), [&] { obstacle.Validate(); });
    world.obstacles.push_back(obstacle);
  }
  // The parts are valid: what is left are the world's own fields, those of the plant block and
  // substeps, which the file writes at the top level as plant_substeps.
  try {
    world.Validate();
  } catch (const physics::ConfigError& error) {
    if (error.field() == "substeps") root.Fail("plant_substeps", error.problem());
    plant.Fail(error.field(), error.problem());
  }
  return world;
}

physics::SensorConfig ResolveSensor(const Node& root, const proto::Scenario& scenario) {
  const Node node = root.Child("sensor");
  const proto::Sensor& m = scenario.sensor();
  physics::SensorConfig sensor;
  sensor.position_noise_stddev_m = m.position_noise_stddev_m();
  sensor.angle_noise_stddev_rad = m.angle_noise_stddev_rad();
  sensor.latency_s = m.latency_s();
  if (m.has_seed()) sensor.seed = m.seed();
  ValidateWithPhysics(node, [&] { sensor.Validate(); });
  return sensor;
}

DdsConfig ResolveDds(const Node& node, const proto::Dds& m) {
  DdsConfig dds;
  if (m.has_domain_id()) {
    if (m.domain_id() < 0 || m.domain_id() > domain::kMaxDdsDomainId) {
      node.Fail("domain_id", "expected a DDS domain id in 0.." +
                                 std::to_string(domain::kMaxDdsDomainId) + ", got " +
                                 std::to_string(m.domain_id()));
    }
    dds.domain_id = m.domain_id();
  }
  dds.profile = m.profile();
  switch (m.discovery()) {
    case proto::Dds::AUTO:
      dds.discovery = DdsConfig::Discovery::kAuto;
      break;
    case proto::Dds::SIMPLE:
      dds.discovery = DdsConfig::Discovery::kSimple;
      break;
    case proto::Dds::SERVER:
      dds.discovery = DdsConfig::Discovery::kServer;
      break;
    default:
      node.Fail("discovery",
                "expected AUTO, SIMPLE or SERVER, got " + std::to_string(m.discovery()));
  }
  if (m.has_discovery_server()) {
    const std::string& address = m.discovery_server();
    if (!domain::ParseHostPort(address)) {
      node.Fail("discovery_server",
                "expected \"host:port\" with a port in 1..65535, got \"" + address + "\"");
    }
    dds.discovery_server = address;
    dds.discovery_server_given = true;
  }
  dds.ros2_names = m.ros2_names();
  return dds;
}

SecurityConfig ResolveSecurity(const Node& parent, bool present, const proto::Security& m,
                               std::string_view source_name) {
  SecurityConfig security;
  if (!present) return security;
  const std::string& keystore = m.keystore();
  if (keystore.empty()) {
    parent.Child("security")
        .Fail("keystore",
              "expected a keystore directory (`convoy security init DIR`), got "
              "none: remove the security block for plain DDS");
  }
  const std::filesystem::path path(keystore);
  security.keystore =
      path.is_absolute()
          ? keystore
          : (std::filesystem::path(source_name).parent_path() / path).lexically_normal().string();
  // The keystore's files are checked by whoever joins with them (convoy launch checks every
  // identity before anything starts; each participant when it is created).
  return security;
}

// Robots are cylinders of plant.robot_radius_m: none may start inside another or an obstacle.
void ValidateInitialClearance(const Node& root, const std::vector<RobotConfig>& robots,
                              const physics::BulletConfig& world) {
  const double radius_m = world.robot_radius_m;
  for (std::size_t i = 0; i < robots.size(); ++i) {
    const Eigen::Vector2d p = robots[i].initial_pose.head<2>();
    for (std::size_t j = 0; j < i; ++j) {
      const double distance_m = (p - robots[j].initial_pose.head<2>()).norm();
      if (distance_m < 2.0 * radius_m) {
        root.Child("robot", static_cast<int>(i))
            .Fail("initial_pose",
                  "expected at least 2 plant.robot_radius_m = " + Number(2.0 * radius_m) +
                      " m from robot " + std::to_string(robots[j].id) + " (no overlap), got " +
                      Number(distance_m) + " m");
      }
    }
    for (std::size_t k = 0; k < world.obstacles.size(); ++k) {
      const physics::BulletConfig::Obstacle& o = world.obstacles[k];
      const double distance_m = (p - Eigen::Vector2d(o.x_m, o.y_m)).norm();
      if (distance_m < radius_m + o.radius_m) {
        root.Child("robot", static_cast<int>(i))
            .Fail("initial_pose", "expected at least plant.robot_radius_m + radius_m = " +
                                      Number(radius_m + o.radius_m) + " m from obstacle[" +
                                      std::to_string(k) + "] (no overlap), got " +
                                      Number(distance_m) + " m");
      }
    }
  }
}

}  // namespace convoy::scenario::loader
