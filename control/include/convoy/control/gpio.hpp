#pragma once
// Generalised proportional-integral observer (GPIO), Eq. 10-12 (leader) and Eq. 17-19
// (follower), one independent third-order observer per axis:
//   e_hat1' = e_hat2 + Lambda2 (e - e_hat1)
//   e_hat2' = u + z_hat + Lambda1 (e - e_hat1)        (u = M^-1 B tau, or A_F M^-1 B tau)
//   z_hat'  = Lambda0 (e - e_hat1)
// Discretised once (DiscreteGpio) for a fixed dt, holding e and u constant over a step.
// Exact zero-order hold is the default: forward Euler is unstable at 100 Hz for the paper's
// follower gains (pole near -350 rad/s gives |1 + p dt| > 1) and is kept only as a contrast.
#include <Eigen/Core>
#include <array>

#include "convoy/control/angles.hpp"
#include "convoy/control/types.hpp"

namespace convoy::control {

// Per-axis pole placement s^3 + L2 s^2 + L1 s + L0 = (s + P)(s^2 + 2 Z W s + W^2).
struct GpioPoles {
  Vec3 p = Vec3::Constant(120.0);  // P, rad/s
  Vec3 z = Vec3::Constant(2.0);    // Z (damping)
  Vec3 w = Vec3::Constant(30.0);   // W, rad/s
  void Validate() const;
};

struct GpioGains {
  Vec3 lambda0, lambda1, lambda2;  // Lambda_0, Lambda_1, Lambda_2 (diagonals)
};
GpioGains GainsFromPoles(const GpioPoles& poles);

enum class Discretisation { kExactZeroOrderHold, kForwardEuler };

// Constant, derived parameters of the observer at one step size. Build once, share.
struct DiscreteGpio {
  double dt_s = 0.0;
  std::array<bool, 3> angular_axis{};  // innovation e - e_hat1 is wrapped on these axes
  // Per axis: x_{k+1} = phi x_k + gamma_e e_k + gamma_u u_k, x = (e_hat1, e_hat2, z_hat).
  std::array<Eigen::Matrix3d, 3> phi;
  std::array<Eigen::Vector3d, 3> gamma_e;
  std::array<Eigen::Vector3d, 3> gamma_u;
  // Per axis, without a measurement (the innovation terms of Eq. 10-12 / 17-19 dropped: the
  // observer's own model e_hat1' = e_hat2, e_hat2' = u + z_hat, z_hat' = 0 over one step):
  // x_{k+1} = phi_open x_k + gamma_u_open u_k. Exact: phi_open = [[1, dt, dt^2/2], [0, 1, dt],
  // [0, 0, 1]], gamma_u_open = (dt^2/2, dt, 0); forward Euler: I + A_0 dt and (0, dt, 0).
  std::array<Eigen::Matrix3d, 3> phi_open;
  std::array<Eigen::Vector3d, 3> gamma_u_open;
};
DiscreteGpio Discretise(const GpioGains& gains, double dt_s, std::array<bool, 3> angular_axis,
                        Discretisation method = Discretisation::kExactZeroOrderHold);

struct GpioState {
  Vec3 e_hat1 = Vec3::Zero();
  Vec3 e_hat2 = Vec3::Zero();  // estimate of e'
  Vec3 z_hat = Vec3::Zero();   // estimate of the total disturbance Psi
  bool initialised = false;
};

// Starts the observer on the first measurement: e_hat1 = e, e_hat2 = z_hat = 0.
void ResetGpio(GpioState& state, const Vec3& e);

// One step from k to k+1 with the error e_k and the known input u_k held over the step.
// Inline: it is the inner loop of every control step.
inline void StepGpio(const DiscreteGpio& gpio, GpioState& state, const Vec3& e, const Vec3& u) {
  for (int axis = 0; axis < 3; ++axis) {
    double innovation = e[axis] - state.e_hat1[axis];
    // An angle error jumps by 2 pi when it wraps; the observer must see the short way round.
    if (gpio.angular_axis[axis]) innovation = WrapAngle(innovation);
    const double e_held = state.e_hat1[axis] + innovation;
    const Eigen::Vector3d x(state.e_hat1[axis], state.e_hat2[axis], state.z_hat[axis]);
    const Eigen::Vector3d next =
        gpio.phi[axis] * x + gpio.gamma_e[axis] * e_held + gpio.gamma_u[axis] * u[axis];
    state.e_hat1[axis] = gpio.angular_axis[axis] ? WrapAngle(next[0]) : next[0];
    state.e_hat2[axis] = next[1];
    state.z_hat[axis] = next[2];
  }
}

// One step from k to k+1 WITHOUT a measurement (the sample of tick k was lost): the observer's
// model alone, with the known input u_k held over the step. e_hat1 advances by e_hat2 (and
// u + z_hat), z_hat is held. A state that was never initialised is left as it is (there is
// nothing to propagate). No allocation, no throw.
void PredictGpio(const DiscreteGpio& gpio, GpioState& state, const Vec3& u);

}  // namespace convoy::control
