"""The performance indices of a run recomputed from its record (numpy only): the cumulative
J = sum of (.)^2 dt over the ticks, per robot, as deploy/src/metrics.cpp accumulates them for
summary.json.
"""
import numpy as np

# (key in summary.json, column title, unit)
INDICES = [("J_e_d", "J(e_d)", "m²·s"), ("J_e_alpha_theta", "J(e_α,e_θ)", "rad²·s"),
           ("J_e_q", "J(e_q)", "m²·s"), ("J_tau", "J(τ)", "N²·m²·s"),
           ("J_z_hat", "J(ẑ)", "ẑ²·s")]


def cumulative_indices(run, pb2):
    """Per robot id: dict index key -> cumulative array over the ticks (None where the index
    does not apply). The sums follow deploy/src/metrics.cpp: ticks with role OUT do not count;
    J(e_d), J(e_alpha,e_theta) over follower ticks, J(e_q) over leader ticks."""
    dt = run.header.step_s
    out = {}
    for robot_id, s in run.robots.items():
        v = s.values
        follower = s.role == pb2.ROLE_FOLLOWER
        leader = s.role == pb2.ROLE_LEADER
        active = follower | leader

        def cum(terms, mask):
            terms = np.where(mask, terms, 0.0)
            return np.cumsum(terms * dt)

        tau2 = v["tau1_nm"] ** 2 + v["tau2_nm"] ** 2 + v["tau3_nm"] ** 2
        z2 = v["z_hat1"] ** 2 + v["z_hat2"] ** 2 + v["z_hat3"] ** 2
        out[robot_id] = {
            "J_e_d": cum(v["error1"] ** 2, follower) if follower.any() else None,
            "J_e_alpha_theta": (cum(v["error2"] ** 2 + v["error3"] ** 2, follower)
                                if follower.any() else None),
            "J_e_q": cum(v["error1"] ** 2 + v["error2"] ** 2, leader) if leader.any() else None,
            "J_tau": cum(tau2, active),
            "J_z_hat": cum(z2, active),
        }
    return out
