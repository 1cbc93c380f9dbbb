// PlantBase: the bookkeeping both plants share (see plant.hpp).
#include <cmath>
#include <string>
#include <utility>

#include "check.hpp"
#include "convoy/control/omni_model.hpp"
#include "convoy/physics/plant.hpp"

namespace convoy::physics {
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

PlantBase::PlantBase(const char* plant_name, std::vector<control::OmniParams> robots,
                     std::vector<RobotState> initial)
    : robots_(std::move(robots)), states_(std::move(initial)) {
  if (robots_.size() != states_.size()) {
    internal::Reject(std::string(plant_name) + " initial states",
                     "one per robot (" + std::to_string(robots_.size()) + ")", states_.size());
  }
  for (std::size_t i = 0; i < robots_.size(); ++i) {
    robots_[i].Validate();
    for (int k = 0; k < 3; ++k) {
      internal::RequireFinite("robot " + std::to_string(i) + " initial q", states_[i].q[k]);
      internal::RequireFinite("robot " + std::to_string(i) + " initial q_dot", states_[i].q_dot[k]);
    }
  }
  active_.assign(robots_.size(), 1);
}

const RobotState& PlantBase::state(std::size_t index) const {
  CONVOY_PLANT_CHECK(index < states_.size(), "Plant::state");
  return states_[index];
}

void PlantBase::SetActive(std::size_t index, bool active) {
  CONVOY_PLANT_CHECK(index < active_.size(), "Plant::SetActive");
  active_[index] = active ? 1 : 0;
}

bool PlantBase::active(std::size_t index) const {
  CONVOY_PLANT_CHECK(index < active_.size(), "Plant::active");
  return active_[index] != 0;
}

void PlantBase::HeldInputs(std::size_t i, const Vec3& tau_nm, const Vec3& psi, double dt_s,
                           Vec3& tau_held, Vec3& psi_held) {
  // Inactive (out of the convoy): its board brakes at up to full torque (Eq. 2), whatever it is
  // sent, so that it comes to rest and holds instead of drifting under psi.
  tau_held = active_[i]
                 ? tau_nm
                 : control::StoppingTorque(robots_[i], states_[i].q[2], states_[i].q_dot, dt_s);
  psi_held = psi;
  nonfinite_inputs_ += static_cast<std::uint64_t>(Sanitise(tau_held) + Sanitise(psi_held));
}

}  // namespace convoy::physics
