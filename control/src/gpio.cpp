#include "convoy/control/gpio.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <unsupported/Eigen/MatrixFunctions>

#include "convoy/control/angles.hpp"

namespace convoy::control {

void GpioPoles::Validate() const {
  for (int i = 0; i < 3; ++i) {
    const double values[3] = {p[i], z[i], w[i]};
    const char* names[3] = {"p", "z", "w"};
    for (int j = 0; j < 3; ++j) {
      if (!(std::isfinite(values[j]) && values[j] > 0.0)) {
        std::ostringstream message;
        message << "observer pole " << names[j] << "[" << i
                << "]: expected a finite value > 0 (a stable observer), got " << values[j];
        throw std::invalid_argument(message.str());
      }
    }
  }
}

GpioGains GainsFromPoles(const GpioPoles& poles) {
  // (s + P)(s^2 + 2ZWs + W^2) = s^3 + (2ZW + P) s^2 + (2PZW + W^2) s + P W^2.
  GpioGains gains;
  const Vec3 two_zw = 2.0 * poles.z.cwiseProduct(poles.w);
  gains.lambda2 = two_zw + poles.p;
  gains.lambda1 = poles.p.cwiseProduct(two_zw) + poles.w.cwiseProduct(poles.w);
  gains.lambda0 = poles.p.cwiseProduct(poles.w).cwiseProduct(poles.w);
  return gains;
}

DiscreteGpio Discretise(const GpioGains& gains, double dt_s, std::array<bool, 3> angular_axis,
                        Discretisation method) {
  if (!(std::isfinite(dt_s) && dt_s > 0.0)) {
    std::ostringstream message;
    message << "observer step: expected dt_s > 0, got " << dt_s;
    throw std::invalid_argument(message.str());
  }
  DiscreteGpio gpio;
  gpio.dt_s = dt_s;
  gpio.angular_axis = angular_axis;
  for (int axis = 0; axis < 3; ++axis) {
    // Continuous error dynamics x' = A x + g_e e + g_u u for x = (e_hat1, e_hat2, z_hat).
    Eigen::Matrix3d a;
    a << -gains.lambda2[axis], 1.0, 0.0,  //
        -gains.lambda1[axis], 0.0, 1.0,   //
        -gains.lambda0[axis], 0.0, 0.0;
    const Eigen::Vector3d g_e(gains.lambda2[axis], gains.lambda1[axis], gains.lambda0[axis]);
    const Eigen::Vector3d g_u(0.0, 1.0, 0.0);
    // Without a measurement: A_0 (A with the gains set to zero), g_u as above.
    if (method == Discretisation::kForwardEuler) {
      gpio.phi_open[axis] << 1.0, dt_s, 0.0,  //
          0.0, 1.0, dt_s,                     //
          0.0, 0.0, 1.0;
      gpio.gamma_u_open[axis] = g_u * dt_s;
    } else {  // exp(A_0 dt) is a finite series: A_0 is nilpotent (A_0^3 = 0)
      gpio.phi_open[axis] << 1.0, dt_s, 0.5 * dt_s * dt_s,  //
          0.0, 1.0, dt_s,                                   //
          0.0, 0.0, 1.0;
      gpio.gamma_u_open[axis] = Eigen::Vector3d(0.5 * dt_s * dt_s, dt_s, 0.0);
    }
    if (method == Discretisation::kForwardEuler) {
      gpio.phi[axis] = Eigen::Matrix3d::Identity() + a * dt_s;
      gpio.gamma_e[axis] = g_e * dt_s;
      gpio.gamma_u[axis] = g_u * dt_s;
      continue;
    }
    // Zero-order hold: exp([[A, G], [0, 0]] dt) = [[Phi, Gamma], [0, I]].
    Eigen::Matrix<double, 5, 5> augmented = Eigen::Matrix<double, 5, 5>::Zero();
    augmented.topLeftCorner<3, 3>() = a * dt_s;
    augmented.block<3, 1>(0, 3) = g_e * dt_s;
    augmented.block<3, 1>(0, 4) = g_u * dt_s;
    const Eigen::Matrix<double, 5, 5> exponential = augmented.exp();
    gpio.phi[axis] = exponential.topLeftCorner<3, 3>();
    gpio.gamma_e[axis] = exponential.block<3, 1>(0, 3);
    gpio.gamma_u[axis] = exponential.block<3, 1>(0, 4);
  }
  return gpio;
}

void ResetGpio(GpioState& state, const Vec3& e) {
  state.e_hat1 = e;
  state.e_hat2.setZero();
  state.z_hat.setZero();
  state.initialised = true;
}

void PredictGpio(const DiscreteGpio& gpio, GpioState& state, const Vec3& u) {
  if (!state.initialised) return;
  for (int axis = 0; axis < 3; ++axis) {
    const Eigen::Vector3d x(state.e_hat1[axis], state.e_hat2[axis], state.z_hat[axis]);
    const Eigen::Vector3d next = gpio.phi_open[axis] * x + gpio.gamma_u_open[axis] * u[axis];
    state.e_hat1[axis] = gpio.angular_axis[axis] ? WrapAngle(next[0]) : next[0];
    state.e_hat2[axis] = next[1];
    state.z_hat[axis] = next[2];
  }
}

}  // namespace convoy::control
