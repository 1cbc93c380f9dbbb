// ModelPlant: Eq. 2 of Ramirez-Neria et al. 2023 integrated with classical RK4.
#include <cmath>
#include <string>
#include <utility>

#include "check.hpp"
#include "convoy/plant/plant.hpp"

namespace convoy::plant {
namespace {

using control::Vec3;

// Replaces a non-finite input by zero; returns the number of entries replaced.
int Sanitise(Vec3& v) {
  int replaced = 0;
  for (int k = 0; k < 3; ++k) {
    if (!std::isfinite(v[k])) {
      v[k] = 0.0;
      ++replaced;
    }
  }
  return replaced;
}

}  // namespace

ModelPlant::ModelPlant(std::vector<control::OmniParams> robots, std::vector<RobotState> initial,
                       int substeps)
    : robots_(std::move(robots)), states_(std::move(initial)), substeps_(substeps) {
  if (robots_.size() != states_.size()) {
    internal::Reject("ModelPlant initial states",
                     "one per robot (" + std::to_string(robots_.size()) + ")", states_.size());
  }
  if (substeps_ < 1) internal::Reject("ModelPlant substeps", "an integer >= 1", substeps_);
  for (std::size_t i = 0; i < robots_.size(); ++i) {
    robots_[i].Validate();
    for (int k = 0; k < 3; ++k) {
      internal::RequireFinite("robot " + std::to_string(i) + " initial q", states_[i].q[k]);
      internal::RequireFinite("robot " + std::to_string(i) + " initial q_dot", states_[i].q_dot[k]);
    }
  }
  active_.assign(robots_.size(), 1);
}

const RobotState& ModelPlant::state(std::size_t index) const {
  CONVOY_PLANT_CHECK(index < states_.size(), "ModelPlant::state");
  return states_[index];
}

const control::OmniParams& ModelPlant::params(std::size_t index) const {
  CONVOY_PLANT_CHECK(index < robots_.size(), "ModelPlant::params");
  return robots_[index];
}

void ModelPlant::SetActive(std::size_t index, bool active) {
  CONVOY_PLANT_CHECK(index < active_.size(), "ModelPlant::SetActive");
  active_[index] = active ? 1 : 0;
}

bool ModelPlant::active(std::size_t index) const {
  CONVOY_PLANT_CHECK(index < active_.size(), "ModelPlant::active");
  return active_[index] != 0;
}

void ModelPlant::Step(std::span<const Vec3> tau_nm, std::span<const Vec3> psi, double dt_s) {
  CONVOY_PLANT_CHECK(tau_nm.size() == states_.size(), "ModelPlant::Step");
  CONVOY_PLANT_CHECK(psi.size() == states_.size(), "ModelPlant::Step");
  CONVOY_PLANT_CHECK(std::isfinite(dt_s) && dt_s > 0.0, "ModelPlant::Step");
  const double h = dt_s / substeps_;
  for (std::size_t i = 0; i < states_.size(); ++i) {
    Vec3 tau = active_[i] ? tau_nm[i] : Vec3::Zero();
    Vec3 disturbance = psi[i];
    nonfinite_inputs_ += Sanitise(tau) + Sanitise(disturbance);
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

}  // namespace convoy::plant
