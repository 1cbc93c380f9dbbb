#include "convoy/control/controller.hpp"

#include <Eigen/LU>  // Matrix3d::inverse() (declared in Core, defined here)
#include <cmath>

#include "convoy/control/angles.hpp"
#include "convoy/control/formation.hpp"

namespace convoy::control {
namespace {

double Sign(double value) { return value > 0.0 ? 1.0 : (value < 0.0 ? -1.0 : 0.0); }

bool StepMatches(const DiscreteGpio& observer, double dt_s) {
  return std::abs(dt_s - observer.dt_s) <= 1e-9 * observer.dt_s;
}

// The desired error acceleration v, so that e'' = v + (Psi - z_hat) after the input map.
// ADRC (Eq. 14 / Eq. 21): v = -K_p e - K_d e_hat2 - z_hat.
// Super-twisting (Section 5.1): s = e_hat2 + beta e, v = -K |s|^1/2 sign(s) + nu,
// nu' = -K_bar sign(s); z_hat is not fed forward.
Vec3 DesiredErrorAcceleration(const ControllerParams& params, ControllerState& state,
                              const Vec3& e, double dt_s) {
  const GpioState& observer = state.observer;
  if (params.kind == ControllerKind::kAdrc) {
    return -params.adrc.kp.cwiseProduct(e) - params.adrc.kd.cwiseProduct(observer.e_hat2) -
           observer.z_hat;
  }
  const SlidingModeGains& g = params.sliding_mode;
  Vec3 v;
  for (int i = 0; i < 3; ++i) {
    const double s = observer.e_hat2[i] + g.beta[i] * e[i];
    v[i] = -g.k[i] * std::sqrt(std::abs(s)) * Sign(s) + state.sm_nu[i];
    state.sm_nu[i] -= g.k_bar[i] * Sign(s) * dt_s;
  }
  return v;
}

ControlOutput Rejected(StepStatus status) {
  ControlOutput output;
  output.status = status;
  return output;
}

// Applies tau = input_matrix^-1 v, saturates, and advances the observer with the torque that
// was actually applied, u = input_matrix tau_sat (so saturation does not wind the observer up).
// Works on a copy of the state and commits it only when the step succeeds: a rejected step
// (e.g. an error that overflows to inf) leaves the observer and nu exactly as they were.
ControlOutput Actuate(const ControllerParams& params, ControllerState& committed_state,
                      const Vec3& e, const Mat3& input_matrix, double dt_s) {
  ControllerState state = committed_state;
  if (!state.observer.initialised) ResetGpio(state.observer, e);
  ControlOutput output;
  output.error = e;
  output.e_hat2 = state.observer.e_hat2;
  output.z_hat = state.observer.z_hat;
  const Vec3 v = DesiredErrorAcceleration(params, state, e, dt_s);
  output.tau_nm = input_matrix.inverse() * v;
  // B and A_F (d >= min_distance_m) are well conditioned: a non-finite torque means the error
  // was absurd enough for K e or |s|^1/2 to overflow.
  if (!output.tau_nm.allFinite()) return Rejected(StepStatus::kInvalidMeasurement);
  output.saturated = SaturateTorques(output.tau_nm, params.robot.torque_limit_nm);
  StepGpio(params.observer, state.observer, e, input_matrix * output.tau_nm);
  const GpioState& next = state.observer;
  if (!(next.e_hat1.allFinite() && next.e_hat2.allFinite() && next.z_hat.allFinite())) {
    return Rejected(StepStatus::kInvalidMeasurement);  // an absurd (if finite) error
  }
  committed_state = state;
  return output;
}

}  // namespace

const char* ToString(ControllerKind kind) {
  return kind == ControllerKind::kAdrc ? "adrc" : "sliding_mode";
}

DiscreteGpio LeaderObserver(const GpioPoles& poles, double dt_s, Discretisation method) {
  return Discretise(GainsFromPoles(poles), dt_s, {false, false, true}, method);
}

DiscreteGpio FollowerObserver(const GpioPoles& poles, double dt_s, Discretisation method) {
  return Discretise(GainsFromPoles(poles), dt_s, {false, true, true}, method);
}

ControllerParams PaperLeaderParams(const OmniParams& robot, ControllerKind kind, double dt_s) {
  ControllerParams params;
  params.robot = robot;
  params.kind = kind;
  params.adrc.kp = Vec3(225, 225, 100);  // K_pL
  params.adrc.kd = Vec3(90, 90, 60);     // K_dL
  GpioPoles poles;                       // Z_L = 2, W_L = 30, P_L = 120
  poles.p = Vec3::Constant(120.0);
  poles.z = Vec3::Constant(2.0);
  poles.w = Vec3::Constant(30.0);
  params.observer = LeaderObserver(poles, dt_s);
  return params;
}

ControllerParams PaperFollowerParams(const OmniParams& robot, ControllerKind kind, double dt_s) {
  ControllerParams params;
  params.robot = robot;
  params.kind = kind;
  params.adrc.kp = Vec3(144, 100, 100);  // K_pF
  params.adrc.kd = Vec3(72, 60, 60);     // K_dF
  GpioPoles poles;                       // Z_eta = 3, W_eta = 60, P_eta = P_L = 120
  poles.p = Vec3::Constant(120.0);
  poles.z = Vec3::Constant(3.0);
  poles.w = Vec3::Constant(60.0);
  params.observer = FollowerObserver(poles, dt_s);
  return params;
}

ControlOutput LeaderStep(const ControllerParams& params, ControllerState& state,
                         const Vec3& q_measured, const Vec3& q_reference, double dt_s) {
  if (!StepMatches(params.observer, dt_s)) return Rejected(StepStatus::kStepMismatch);
  if (!q_measured.allFinite() || !q_reference.allFinite()) {
    return Rejected(StepStatus::kInvalidMeasurement);
  }
  Vec3 e = q_measured - q_reference;  // Eq. 9
  e[2] = WrapAngle(e[2]);
  if (!e.allFinite()) return Rejected(StepStatus::kInvalidMeasurement);  // overflowed
  // e'' = M^-1 B tau + Psi_L: the input map of Eq. 14 is M^-1 B(theta_L).
  const Mat3 input_matrix = MassDiagonal(params.robot).cwiseInverse().asDiagonal() *
                            InputMatrix(params.robot, q_measured[2]);
  return Actuate(params, state, e, input_matrix, dt_s);
}

ControlOutput FollowerStep(const ControllerParams& params, ControllerState& state,
                           const Vec3& q_leader_measured, const Vec3& q_measured,
                           const Vec3& eta_reference, double dt_s) {
  if (!StepMatches(params.observer, dt_s)) return Rejected(StepStatus::kStepMismatch);
  if (!q_leader_measured.allFinite() || !q_measured.allFinite() || !eta_reference.allFinite()) {
    return Rejected(StepStatus::kInvalidMeasurement);
  }
  const Vec3 eta = FormationCoordinates(q_leader_measured, q_measured);
  if (!(eta[0] >= params.min_distance_m)) return Rejected(StepStatus::kDegenerateGeometry);
  Vec3 e = eta - eta_reference;  // Eq. 16
  e[1] = WrapAngle(e[1]);
  e[2] = WrapAngle(e[2]);
  if (!e.allFinite()) return Rejected(StepStatus::kInvalidMeasurement);  // overflowed
  // e_eta'' = A_F M^-1 B tau_F + Psi_LF (Eq. 8, 16): the input map of Eq. 21.
  return Actuate(params, state, e, FollowerInputMatrix(params.robot, eta), dt_s);
}

}  // namespace convoy::control
