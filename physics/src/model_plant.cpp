// ModelPlant: Eq. 2 of Ramirez-Neria et al. 2023 integrated with classical RK4.
#include <cmath>
#include <string>
#include <utility>

#include "check.hpp"
#include "convoy/physics/plant.hpp"

namespace convoy::physics {
using control::Vec3;

ModelPlant::ModelPlant(std::vector<control::OmniParams> robots, std::vector<RobotState> initial,
                       int substeps)
    : PlantBase("ModelPlant", std::move(robots), std::move(initial)), substeps_(substeps) {
  if (substeps_ < 1 || substeps_ > kMaxSubsteps) {
    internal::Reject("ModelPlant substeps", "1 to " + std::to_string(kMaxSubsteps), substeps_);
  }
}

void ModelPlant::Step(std::span<const Vec3> tau_nm, std::span<const Vec3> psi, double dt_s) {
  CONVOY_PLANT_CHECK(tau_nm.size() == states_.size(), "ModelPlant::Step");
  CONVOY_PLANT_CHECK(psi.size() == states_.size(), "ModelPlant::Step");
  CONVOY_PLANT_CHECK(std::isfinite(dt_s) && dt_s > 0.0, "ModelPlant::Step");
  const double h = dt_s / substeps_;
  for (std::size_t i = 0; i < states_.size(); ++i) {
    Vec3 tau, disturbance;
    HeldInputs(i, tau_nm[i], psi[i], dt_s, tau, disturbance);
    const control::OmniParams& p = robots_[i];
    // Eq. 2: q'' = M^-1 B(theta) tau + psi depends on q only through theta.
    const auto accel = [&](const Vec3& q) {
      return control::Acceleration(p, q[2], tau, disturbance);
    };
    Vec3 q = states_[i].q;
    Vec3 v = states_[i].q_dot;
    for (int s = 0; s < substeps_; ++s) {
      // Classical RK4 on (q, q'), torques and psi held over the substep.
      const Vec3 a1 = accel(q);
      const Vec3 v2 = v + 0.5 * h * a1;
      const Vec3 a2 = accel(q + 0.5 * h * v);
      const Vec3 v3 = v + 0.5 * h * a2;
      const Vec3 a3 = accel(q + 0.5 * h * v2);
      const Vec3 v4 = v + h * a3;
      const Vec3 a4 = accel(q + h * v3);
      q += (h / 6.0) * (v + 2.0 * v2 + 2.0 * v3 + v4);
      v += (h / 6.0) * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
    }
    states_[i].q = q;
    states_[i].q_dot = v;
  }
  time_s_ += dt_s;
}

}  // namespace convoy::physics
