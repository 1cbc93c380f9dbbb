// BulletConfig's limits. Apart from bullet_plant.cpp so that validating a config (the scenario
// loader does, in every process) does not pull Bullet in.
#include <cmath>
#include <string>
#include <vector>

#include "check.hpp"
#include "convoy/physics/plant.hpp"

namespace convoy::physics {
namespace {

// Validates each part; a part's error is rethrown with the field path "<list>[i].<field>".
template <typename Part>
void ValidateEach(const char* list, const std::vector<Part>& parts) {
  for (std::size_t i = 0; i < parts.size(); ++i) {
    try {
      parts[i].Validate();
    } catch (const ConfigError& error) {
      throw ConfigError("BulletConfig",
                        std::string(list) + "[" + std::to_string(i) + "]." + error.field(),
                        error.problem());
    }
  }
}

}  // namespace

void BulletConfig::Platform::Validate() const {
  constexpr const char* kConfig = "BulletConfig::Platform";
  internal::RequireFiniteField(kConfig, "x_min_m", x_min_m);
  internal::RequireFiniteField(kConfig, "y_min_m", y_min_m);
  internal::RequireFiniteField(kConfig, "uphill_heading_rad", uphill_heading_rad);
  internal::RequireFiniteField(kConfig, "x_max_m", x_max_m);
  if (!(x_max_m > x_min_m)) {
    internal::RejectField(kConfig, "x_max_m",
                          "x_max_m > x_min_m = " + internal::Text(x_min_m) + " m",
                          internal::Text(x_max_m) + " m");
  }
  internal::RequireFiniteField(kConfig, "y_max_m", y_max_m);
  if (!(y_max_m > y_min_m)) {
    internal::RejectField(kConfig, "y_max_m",
                          "y_max_m > y_min_m = " + internal::Text(y_min_m) + " m",
                          internal::Text(y_max_m) + " m");
  }
  internal::RequireFiniteField(kConfig, "tilt_rad", tilt_rad);
  if (!(std::abs(tilt_rad) < kMaxAbsTiltRad)) {
    internal::RejectField(kConfig, "tilt_rad", "|tilt_rad| < pi/4 (45 deg)",
                          internal::Text(tilt_rad) + " rad (" +
                              internal::Text(tilt_rad * 180.0 / control::kPi) + " deg)");
  }
}

void BulletConfig::Obstacle::Validate() const {
  constexpr const char* kConfig = "BulletConfig::Obstacle";
  internal::RequireFiniteField(kConfig, "x_m", x_m);
  internal::RequireFiniteField(kConfig, "y_m", y_m);
  internal::RequirePositiveField(kConfig, "radius_m", radius_m, "a radius");
}

void BulletConfig::Validate() const {
  constexpr const char* kConfig = "BulletConfig";
  internal::RequireNonNegativeField(kConfig, "gravity_mps2", gravity_mps2, "a gravity magnitude");
  internal::RequireNonNegativeField(kConfig, "viscous_friction_n_s_per_m",
                                    viscous_friction_n_s_per_m, "a friction coefficient");
  internal::RequireNonNegativeField(kConfig, "coulomb_friction_n", coulomb_friction_n,
                                    "a friction force");
  internal::RequireNonNegativeField(kConfig, "angular_viscous_friction_nm_s_per_rad",
                                    angular_viscous_friction_nm_s_per_rad,
                                    "a friction coefficient");
  internal::RequireNonNegativeField(kConfig, "angular_coulomb_friction_nm",
                                    angular_coulomb_friction_nm, "a friction torque");
  if (substeps < 1 || substeps > kMaxSubsteps) {
    internal::RejectField(kConfig, "substeps",
                          "1 to " + std::to_string(kMaxSubsteps) + " substeps per step", substeps);
  }
  internal::RequirePositiveField(kConfig, "robot_radius_m", robot_radius_m, "a radius");
  internal::RequirePositiveField(kConfig, "robot_height_m", robot_height_m, "a height");
  ValidateEach("platforms", platforms);
  ValidateEach("obstacles", obstacles);
}

}  // namespace convoy::physics
