#pragma once
// Leader and follower controllers: GPIO + ADRC (Eq. 14, Eq. 21) or the super-twisting
// sliding-mode baseline (Section 5.1), with torque saturation.
// A step is (params, state, measurement, dt_s) -> (state, output): no allocation, no throw.
#include "convoy/control/gpio.hpp"
#include "convoy/control/input_map.hpp"
#include "convoy/control/omni_model.hpp"
#include "convoy/control/types.hpp"

namespace convoy::control {

enum class ControllerKind { kAdrc, kSlidingMode };
const char* ToString(ControllerKind kind);

struct AdrcGains {
  Vec3 kp = Vec3::Zero();  // K_p (diagonal)
  Vec3 kd = Vec3::Zero();  // K_d (diagonal)
};

struct SlidingModeGains {
  Vec3 k = Vec3::Constant(30.0);      // K
  Vec3 k_bar = Vec3::Constant(0.01);  // K-bar
  Vec3 beta = Vec3::Constant(6.0);    // beta (surface slope)
};

// Constant parameters of one robot's controller at one step size.
struct ControllerParams {
  // The robot (robot.params()) and what a step derives from it once: OmniConstants(model).
  OmniConstants robot;
  ControllerKind kind = ControllerKind::kAdrc;
  AdrcGains adrc;
  SlidingModeGains sliding_mode;
  DiscreteGpio observer;         // Discretise(...) for this role's axes and dt
  double min_distance_m = 1e-3;  // follower only: below this A_F is treated as singular
};

// The paper's Section 5.1 gains: ADRC K_pL = (225, 225, 100), K_dL = (90, 90, 60); K_pF =
// (144, 100, 100), K_dF = (72, 60, 60); GPIO poles P = 120, Z_L = 2, W_L = 30, Z_eta = 3,
// W_eta = 60 (the scenario's defaults, too).
AdrcGains PaperLeaderAdrc();
AdrcGains PaperFollowerAdrc();
GpioPoles PaperLeaderPoles();
GpioPoles PaperFollowerPoles();
// The same, discretised at dt_s.
ControllerParams PaperLeaderParams(const OmniParams& robot, ControllerKind kind, double dt_s);
ControllerParams PaperFollowerParams(const OmniParams& robot, ControllerKind kind, double dt_s);
// Builds the observer for a role: leader axes (x, y, theta) wrap theta; follower axes
// (d, alpha, theta) wrap alpha and theta.
DiscreteGpio LeaderObserver(const GpioPoles& poles, double dt_s,
                            Discretisation method = Discretisation::kExactZeroOrderHold);
DiscreteGpio FollowerObserver(const GpioPoles& poles, double dt_s,
                              Discretisation method = Discretisation::kExactZeroOrderHold);

// What the input map of a step (u = G tau: G = M^-1 B(theta) for a leader, A_F M^-1 B(theta)
// for a follower, Eq. 9 / 16; input_map.hpp) was built from: kept so that CorrectAppliedTorque
// maps a reported torque exactly as that step did.
struct InputGeometry {
  bool follower = false;
  // The map's angle by its sine and cosine: a leader's heading theta, a follower's formation
  // angle alpha.
  double sin_angle = 0.0, cos_angle = 1.0;
  double d_m = 0.0;  // follower only: distance to its leader
};

struct ControllerState {
  GpioState observer;
  Vec3 sm_nu = Vec3::Zero();  // super-twisting integral term nu
  // The input the observer saw on the last step: u = G tau_sat (Eq. 12 / 19), the torque
  // actually applied after saturation mapped into the error dynamics. PredictStep holds it.
  Vec3 u_applied = Vec3::Zero();
  // The saturated torque behind u_applied and the geometry of its input map: what
  // CorrectAppliedTorque needs to re-map a torque the plant reports.
  Vec3 tau_applied_nm = Vec3::Zero();
  InputGeometry input_geometry;
};

struct ControlOutput {
  StepStatus status = StepStatus::kOk;
  Vec3 tau_nm = Vec3::Zero();  // saturated wheel torques to apply
  Vec3 error = Vec3::Zero();   // e (leader: q - q*) or e_eta (follower: eta - eta*), angles wrapped
  Vec3 e_hat2 = Vec3::Zero();  // observer estimate of the error rate
  Vec3 z_hat = Vec3::Zero();   // observer estimate of the total disturbance
  bool saturated = false;      // a wheel hit the torque limit this step
};

// Leader, Eq. 9-14: tracks q*(t). q_measured and q_reference are (x_m, y_m, theta_rad).
ControlOutput LeaderStep(const ControllerParams& params, ControllerState& state,
                         const Vec3& q_measured, const Vec3& q_reference, double dt_s);

// Advances the observer over `steps` control steps whose measurements were lost (the samples
// never came): PredictGpio with the last applied input u_applied held (a zero-order-hold
// actuator keeps the last torque it got). The next LeaderStep / FollowerStep then corrects it
// with the new measurement. steps <= 0 or an uninitialised observer: nothing. The controller's
// other state (sliding mode nu) is held. No allocation, no throw.
void PredictStep(const ControllerParams& params, ControllerState& state, int steps);

// The actuator reports the torque it actually applied over the interval after the last step:
// a lost answer left the board holding an older torque, a timed-out board braked. The last
// observer update (StepGpio) assumed tau_applied_nm; the observer is linear in u, so replacing
// u there is exact: x += gamma_u (G tau_nm - u_applied), per axis. u_applied then holds the
// reported torque for the predictions (PredictStep) that follow. The same torque as assumed, or
// an uninitialised observer: nothing. No allocation, no throw.
void CorrectAppliedTorque(const ControllerParams& params, ControllerState& state,
                          const Vec3& tau_nm);

// Follower, Eq. 16-21: keeps eta*(t) to its leader. Both poses are measured.
ControlOutput FollowerStep(const ControllerParams& params, ControllerState& state,
                           const Vec3& q_leader_measured, const Vec3& q_measured,
                           const Vec3& eta_reference, double dt_s);

}  // namespace convoy::control
