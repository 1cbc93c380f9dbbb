"""The performance indices of a run recomputed from its record (numpy only, no matplotlib), with
the definitions of the C++ RobotMetrics (metrics.cpp) that fill summary.json's per_robot:

  J(e_d) = sum e_d^2 dt and J(e_alpha,e_theta) = sum (e_alpha^2 + e_theta^2) dt over the
  robot's follower ticks, J(e_q) = sum (e_x^2 + e_y^2) dt over its leader ticks,
  J(tau) = sum (tau1^2 + tau2^2 + tau3^2) dt and J(z_hat) = sum (z_hat1^2 + z_hat2^2 +
  z_hat3^2) dt over its ticks in the convoy (leader or follower; a robot that is out does not
  count), dt = the header's step_s;
  over the last 10 s (ticks with t_s >= duration_s - 10): rms_e_d_last10s_m and
  max_abs_e_alpha_last10s_rad over follower ticks, rms_e_q_last10s_m = sqrt(mean(e_x^2 +
  e_y^2)) over leader ticks, max_abs_e_theta_last10s_rad over both (0 without any);
  saturated_fraction = saturated ticks / ticks in the convoy (0 without any).

A figure that does not apply (a robot never follower, never leader, none of its ticks in the
window) is None, summary.json's null.
"""
import math

import numpy as np

STEADY_STATE_WINDOW_S = 10.0
# (key in summary.json, column title, unit)
INDICES = [("J_e_d", "J(e_d)", "m²·s"), ("J_e_alpha_theta", "J(e_α,e_θ)", "rad²·s"),
           ("J_e_q", "J(e_q)", "m²·s"), ("J_tau", "J(τ)", "N²·m²·s"),
           ("J_z_hat", "J(ẑ)", "ẑ²·s")]


def robot_cumulative(values, leading, following, dt_s):
    """Index key -> the cumulative J over the ticks (None where the index does not apply).
    values: RobotTick field -> array (records.FIELDS); leading, following: boolean arrays of
    the ticks where the robot is the leader, a follower."""
    def cum(terms, mask):
        terms = np.where(mask, terms, 0.0)
        return np.cumsum(terms * dt_s)

    active = leading | following
    v = values
    tau2 = v["tau1_nm"] ** 2 + v["tau2_nm"] ** 2 + v["tau3_nm"] ** 2
    z2 = v["z_hat1"] ** 2 + v["z_hat2"] ** 2 + v["z_hat3"] ** 2
    return {
        "J_e_d": cum(v["error1"] ** 2, following) if following.any() else None,
        "J_e_alpha_theta": (cum(v["error2"] ** 2 + v["error3"] ** 2, following)
                            if following.any() else None),
        "J_e_q": cum(v["error1"] ** 2 + v["error2"] ** 2, leading) if leading.any() else None,
        "J_tau": cum(tau2, active),
        "J_z_hat": cum(z2, active),
    }


def robot_summary(t_s, values, leading, following, saturated, dt_s, duration_s):
    """summary.json's per-robot figures (key -> float or None) of one robot; t_s: the ticks'
    times, saturated: boolean array, the rest as in robot_cumulative()."""
    figures = {key: None if series is None else float(series[-1])
               for key, series in robot_cumulative(values, leading, following, dt_s).items()}
    window = t_s >= max(0.0, duration_s - STEADY_STATE_WINDOW_S)
    e1, e2, e3 = values["error1"], values["error2"], values["error3"]
    following_late = following & window
    leading_late = leading & window

    def rms(squares):
        return math.sqrt(float(np.mean(squares))) if squares.size else None

    def max_abs(errors):
        return float(np.max(np.abs(errors))) if errors.size else None

    figures["rms_e_d_last10s_m"] = rms(e1[following_late] ** 2)
    figures["max_abs_e_alpha_last10s_rad"] = max_abs(e2[following_late])
    theta_late = e3[following_late | leading_late]
    figures["max_abs_e_theta_last10s_rad"] = max_abs(theta_late) if theta_late.size else 0.0
    figures["rms_e_q_last10s_m"] = rms(e1[leading_late] ** 2 + e2[leading_late] ** 2)
    active = leading | following
    figures["saturated_fraction"] = (float(np.count_nonzero(saturated & active))
                                     / np.count_nonzero(active) if active.any() else 0.0)
    return figures


def role_masks(series, pb2):
    """(leading, following): the ticks where series' robot is the leader, a follower."""
    return series.role == pb2.ROLE_LEADER, series.role == pb2.ROLE_FOLLOWER


def cumulative_indices(run, pb2):
    """Per robot id of run: robot_cumulative()."""
    return {robot_id: robot_cumulative(s.values, *role_masks(s, pb2), run.header.step_s)
            for robot_id, s in run.robots.items()}


def summary_figures(run, pb2):
    """Per robot id of run: robot_summary(), the figures summary.json's per_robot holds."""
    return {robot_id: robot_summary(run.t, s.values, *role_masks(s, pb2), s.saturated,
                                    run.header.step_s, run.header.duration_s)
            for robot_id, s in run.robots.items()}
