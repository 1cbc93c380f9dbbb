#include "convoy/control/controller.hpp"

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

// The input map of the error dynamics, e'' = G tau + Psi: G = M^-1 B(theta) for a leader
// (Eq. 9), G = A_F M^-1 B(theta_F) for a follower (Eq. 16), kept factored: B(theta) = J^T and
// B^-1 = J diag(b_inverse_scale) (InputMatrixInverse) share the wheel Jacobian J(theta); A_F and
// its closed-form inverse (FollowerCoupling, FollowerCouplingInverse, det A_F = -1/d, Eq. 7) are
// applied row by row. One sincos of theta per step, no matrix inverse; every product is summed
// in the order of the matrix forms it replaces.
class InputMap {
 public:
  InputMap(const OmniConstants& k, const InputGeometry& g) : k_(k), g_(g) {
    // J(theta) as WheelJacobian builds it: wheels at delta, pi - delta, 3 pi / 2.
    const double st = std::sin(g.theta_rad), ct = std::cos(g.theta_rad);
    const double sd = k.sin_delta, cd = k.cos_delta;
    const double sin_sum = st * cd + ct * sd, cos_sum = ct * cd - st * sd;    // theta + delta
    const double sin_diff = sd * ct - cd * st, cos_diff = cd * ct + sd * st;  // delta - theta
    const double inv_r = k.inverse_radius_per_m;
    j_[0][0] = -sin_sum * inv_r;
    j_[0][1] = cos_sum * inv_r;
    j_[1][0] = -sin_diff * inv_r;
    j_[1][1] = -cos_diff * inv_r;
    j_[2][0] = ct * inv_r;
    j_[2][1] = st * inv_r;
    if (g.follower) {  // A_F's second row: (-s / d, c / d, 1)
      s_over_d_ = g.sin_beta / g.d_m;
      c_over_d_ = g.cos_beta / g.d_m;
    }
  }

  Vec3 Inverse(const Vec3& v) const {  // G^-1 v = B^-1 M (A_F^-1 v)
    Vec3 w = v;
    if (g_.follower) {  // A_F^-1 rows (-c, -d s, d s), (-s, d c, -d c), (0, 0, 1)
      const double c = g_.cos_beta, s = g_.sin_beta, d = g_.d_m;
      w[0] = -c * v[0] + -d * s * v[1] + d * s * v[2];
      w[1] = -s * v[0] + d * c * v[1] + -d * c * v[2];
    }
    const Vec3& scale = k_.b_inverse_scale;
    const double w0 = k_.mass[0] * w[0], w1 = k_.mass[1] * w[1], w2 = k_.mass[2] * w[2];
    const double b2 = k_.offset_per_radius * scale[2];  // the third column of B^-1
    // Rows 0 and 1 summed left to right, row 2 as (t0 + (t1 + t2)): the order of Eigen's
    // fixed-size 3x3 product, so that the torques are bitwise those of the matrix form.
    return Vec3(j_[0][0] * scale[0] * w0 + j_[0][1] * scale[1] * w1 + b2 * w2,
                j_[1][0] * scale[0] * w0 + j_[1][1] * scale[1] * w1 + b2 * w2,
                j_[2][0] * scale[0] * w0 + (j_[2][1] * scale[1] * w1 + b2 * w2));
  }

  Vec3 Apply(const Vec3& tau) const {  // G tau = (A_F) M^-1 B tau, B = J^T
    const double d_r = k_.offset_per_radius;
    const double a0 = (j_[0][0] * tau[0] + j_[1][0] * tau[1] + j_[2][0] * tau[2]) / k_.mass[0];
    const double a1 = (j_[0][1] * tau[0] + j_[1][1] * tau[1] + j_[2][1] * tau[2]) / k_.mass[1];
    const double a2 = (d_r * tau[0] + (d_r * tau[1] + d_r * tau[2])) / k_.mass[2];
    if (!g_.follower) return Vec3(a0, a1, a2);
    // A_F rows (-c, -s, 0), (-s / d, c / d, 1), (0, 0, 1)
    const double c = g_.cos_beta, s = g_.sin_beta;
    return Vec3(-c * a0 + -s * a1, -s_over_d_ * a0 + c_over_d_ * a1 + a2, a2);
  }

 private:
  const OmniConstants& k_;
  InputGeometry g_;
  double j_[3][2];  // the first two columns of J(theta); the third is D / r
  double s_over_d_ = 0.0, c_over_d_ = 0.0;
};

// Calls f with the step's robot constants: the params' own when they were derived from its
// robot (the usual case), else derived here.
template <class F>
auto WithRobotConstants(const ControllerParams& params, F&& f) {
  if (params.robot_constants.params == params.robot) return f(params.robot_constants);
  return f(OmniConstants(params.robot));
}

// Applies tau = G^-1 v, saturates, and advances the observer with the torque that was actually
// applied, u = G tau_sat (so saturation does not wind the observer up). Works on copies of the
// observer and nu and commits the step only when it succeeds.
ControlOutput Actuate(const ControllerParams& params, const OmniConstants& robot,
                      ControllerState& state, const Vec3& e, const InputGeometry& geometry,
                      double dt_s) {
  const InputMap input_map(robot, geometry);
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
  output.saturated = SaturateTorques(output.tau_nm, params.robot.torque_limit_nm);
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
  params.robot = robot;
  params.robot_constants = OmniConstants(robot);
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
  const Vec3 u = WithRobotConstants(params, [&](const OmniConstants& robot) {
    return InputMap(robot, state.input_geometry).Apply(tau_nm);
  });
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
  return WithRobotConstants(params, [&](const OmniConstants& robot) {
    return Actuate(params, robot, state, e, InputGeometry{q_measured[2]}, dt_s);
  });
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
  // beta = atan2(dy, dx): its cosine and sine are dx / d and dy / d, no trigonometry needed.
  const double cos_beta = (q_leader_measured.x() - q_measured.x()) / eta[0];
  const double sin_beta = (q_leader_measured.y() - q_measured.y()) / eta[0];
  const InputGeometry geometry{eta[2], true, eta[0], cos_beta, sin_beta};
  return WithRobotConstants(params, [&](const OmniConstants& robot) {
    return Actuate(params, robot, state, e, geometry, dt_s);
  });
}

}  // namespace convoy::control
