#pragma once
// A stand-in robot for the agent tests: the planar model of Eq. 2 stepped with semi-implicit
// Euler substeps, driven by the torques an agent answers.
#include "convoy/control/omni_model.hpp"
#include "convoy/control/types.hpp"

namespace convoy::agents::testing {

struct ModelRobot {
  control::OmniParams params;
  control::Vec3 q = control::Vec3::Zero();
  control::Vec3 qd = control::Vec3::Zero();
  void Step(const control::Vec3& tau_nm, double dt_s) {
    constexpr int kSubsteps = 10;
    const double h = dt_s / kSubsteps;
    for (int i = 0; i < kSubsteps; ++i) {
      qd += h * control::Acceleration(params, q.z(), tau_nm, control::Vec3::Zero());
      q += h * qd;
    }
  }
  double Speed() const { return qd.head<2>().norm(); }
};

}  // namespace convoy::agents::testing
