#include "convoy/control/controller.hpp"

#include <cmath>

#include "convoy/control/angles.hpp"
#include "convoy/control/formation.hpp"

namespace convoy::control {
namespace {

// Branch-free: the sign of a sliding surface flips from step to step near s = 0. NaN gives 0.
double Sign(double value) { return static_cast<double>((value > 0.0) - (value < 0.0)); }

bool StepMatches(const DiscreteGpio& observer, double dt_s) {
  return std::abs(dt_s - observer.dt_s) <= 1e-9 * observer.dt_s;
}

// The desired error acceleration v, so that e'' = v + (Psi - z_hat) after the input map.
// ADRC (Eq. 14 / Eq. 21): v = -K_p e - K_d e_hat2 - z_hat.
// Super-twisting (Section 5.1): s = e_hat2 + beta e, v = -K |s|^1/2 sign(s) + nu,
// nu' = -K_bar sign(s); z_hat is not fed forward. nu is advanced in place.
Vec3 DesiredErrorAcceleration(const ControllerParams& params, const GpioState& observer, Vec3& nu,
                              const Vec3& e, double dt_s) {
  if (params.kind == ControllerKind::kAdrc) {
    return -params.adrc.kp.cwiseProduct(e) - params.adrc.kd.cwiseProduct(observer.e_hat2) -
           observer.z_hat;
  }
  const SlidingModeGains& g = params.sliding_mode;
  Vec3 v;
  for (int i = 0; i < 3; ++i) {
    const double s = observer.e_hat2[i] + g.beta[i] * e[i];
    v[i] = -g.k[i] * std::sqrt(std::abs(s)) * Sign(s) + nu[i];
    nu[i] -= g.k_bar[i] * Sign(s) * dt_s;
  }
  return v;
}

ControlOutput Rejected(StepStatus status) {
  ControlOutput output;
  output.status = status;
  return output;
}

// Applies tau = G^-1 v, saturates, and advances the observer with the torque that was actually
// applied, u = G tau_sat (so saturation does not wind the observer up). Works on copies of the
// observer and nu and commits the step only when it succeeds.
// Map: LeaderInputMap or FollowerInputMap (input_map.hpp), built from geometry.
template <class Map>
ControlOutput Actuate(const ControllerParams& params, const Map& input_map, ControllerState& state,
                      const Vec3& e, const InputGeometry& geometry, double dt_s) {
  GpioState observer = state.observer;
  if (!observer.initialised) ResetGpio(observer, e);
  ControlOutput output;
  output.error = e;
  output.e_hat2 = observer.e_hat2;
  output.z_hat = observer.z_hat;
  Vec3 nu = state.sm_nu;
  const Vec3 v = DesiredErrorAcceleration(params, observer, nu, e, dt_s);
  output.tau_nm = input_map.Inverse(v);
  // B and A_F (d >= min_distance_m) are well conditioned: a non-finite torque means the error
  // was absurd enough for K e or |s|^1/2 to overflow.
  if (!output.tau_nm.allFinite()) return Rejected(StepStatus::kInvalidMeasurement);
  output.saturated = SaturateTorques(output.tau_nm, params.robot.params().torque_limit_nm);
  const Vec3 u_applied = input_map.Apply(output.tau_nm);  // after saturation: no wind-up
  StepGpio(params.observer, observer, e, u_applied);
  if (!(observer.e_hat1.allFinite() && observer.e_hat2.allFinite() && observer.z_hat.allFinite())) {
    return Rejected(StepStatus::kInvalidMeasurement);  // an absurd (if finite) error
  }
  state.observer = observer;
  state.sm_nu = nu;
  state.u_applied = u_applied;
  state.tau_applied_nm = output.tau_nm;
  state.input_geometry = geometry;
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

AdrcGains PaperLeaderAdrc() { return {Vec3(225, 225, 100), Vec3(90, 90, 60)}; }    // K_pL, K_dL
AdrcGains PaperFollowerAdrc() { return {Vec3(144, 100, 100), Vec3(72, 60, 60)}; }  // K_pF, K_dF
GpioPoles PaperLeaderPoles() {  // P_L = 120, Z_L = 2, W_L = 30
  return {Vec3::Constant(120.0), Vec3::Constant(2.0), Vec3::Constant(30.0)};
}
GpioPoles PaperFollowerPoles() {  // P_eta = P_L = 120, Z_eta = 3, W_eta = 60
  return {Vec3::Constant(120.0), Vec3::Constant(3.0), Vec3::Constant(60.0)};
}

ControllerParams PaperLeaderParams(const OmniParams& robot, ControllerKind kind, double dt_s) {
  ControllerParams params;
  params.robot = OmniConstants(robot);
  params.kind = kind;
  params.adrc = PaperLeaderAdrc();
  params.observer = LeaderObserver(PaperLeaderPoles(), dt_s);
  return params;
}

ControllerParams PaperFollowerParams(const OmniParams& robot, ControllerKind kind, double dt_s) {
  ControllerParams params = PaperLeaderParams(robot, kind, dt_s);
  params.adrc = PaperFollowerAdrc();
  params.observer = FollowerObserver(PaperFollowerPoles(), dt_s);
  return params;
}

void PredictStep(const ControllerParams& params, ControllerState& state, int steps) {
  for (int i = 0; i < steps; ++i) PredictGpio(params.observer, state.observer, state.u_applied);
}

void CorrectAppliedTorque(const ControllerParams& params, ControllerState& state,
                          const Vec3& tau_nm) {
  if (!state.observer.initialised || tau_nm == state.tau_applied_nm) return;
  const InputGeometry& g = state.input_geometry;
  const Vec3 u = g.follower
                     ? FollowerInputMap(params.robot, g.d_m, g.sin_angle, g.cos_angle).Apply(tau_nm)
                     : LeaderInputMap(params.robot, g.sin_angle, g.cos_angle).Apply(tau_nm);
  const Vec3 du = u - state.u_applied;
  GpioState& x = state.observer;
  for (int axis = 0; axis < 3; ++axis) {
    const Eigen::Vector3d dx = params.observer.gamma_u[axis] * du[axis];
    x.e_hat1[axis] += dx[0];
    if (params.observer.angular_axis[axis]) x.e_hat1[axis] = WrapAngle(x.e_hat1[axis]);
    x.e_hat2[axis] += dx[1];
    x.z_hat[axis] += dx[2];
  }
  state.u_applied = u;
  state.tau_applied_nm = tau_nm;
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
  const InputGeometry geometry{false, std::sin(q_measured[2]), std::cos(q_measured[2])};
  return Actuate(params, LeaderInputMap(params.robot, geometry.sin_angle, geometry.cos_angle),
                 state, e, geometry, dt_s);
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
  // e_eta'' = A_F M^-1 B tau_F + Psi_LF (Eq. 8, 16): the input map of Eq. 21 depends on d and
  // alpha alone (input_map.hpp). alpha = theta_F - beta, cos(beta) = dx / d, sin(beta) = dy / d:
  // sin(alpha), cos(alpha) by angle addition, no second atan2 or sincos.
  const double dx = q_leader_measured.x() - q_measured.x();
  const double dy = q_leader_measured.y() - q_measured.y();
  const double sin_theta = std::sin(q_measured.z()), cos_theta = std::cos(q_measured.z());
  const double inverse_d = 1.0 / eta[0];
  const InputGeometry geometry{true, (sin_theta * dx - cos_theta * dy) * inverse_d,
                               (cos_theta * dx + sin_theta * dy) * inverse_d, eta[0]};
  return Actuate(
      params, FollowerInputMap(params.robot, geometry.d_m, geometry.sin_angle, geometry.cos_angle),
      state, e, geometry, dt_s);
}

}  // namespace convoy::control
