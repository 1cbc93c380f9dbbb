"""<run>_ticks.csv (convoy report --csv), for MATLAB users: one row per robot per tick of a
record, every RobotTick field, the columns named with their units.
"""

# CSV column names: RobotTick fields with their units (leader | follower where they differ).
CSV_COLUMNS = [
    ("t_s", None), ("tick", None), ("robot_id", "robot_id"), ("role", "role"),
    ("leader_id", "leader_id"), ("x_m", "x_m"), ("y_m", "y_m"), ("theta_rad", "theta_rad"),
    ("ref1_x_or_d_m", "ref1"), ("ref2_y_m_or_alpha_rad", "ref2"), ("ref3_theta_rad", "ref3"),
    ("error1_x_or_d_m", "error1"), ("error2_y_m_or_alpha_rad", "error2"),
    ("error3_theta_rad", "error3"), ("tau1_nm", "tau1_nm"), ("tau2_nm", "tau2_nm"),
    ("tau3_nm", "tau3_nm"), ("z_hat1_mps2", "z_hat1"), ("z_hat2_mps2_or_rad_s2", "z_hat2"),
    ("z_hat3_rad_s2", "z_hat3"), ("e_hat2_1_mps", "e_hat2_1"),
    ("e_hat2_2_mps_or_rad_s", "e_hat2_2"), ("e_hat2_3_rad_s", "e_hat2_3"),
    ("saturated", "saturated"), ("step_status", "step_status")]


def write_csv(run, pb2, path):
    """Writes run's ticks to path; returns the number of rows (robot ticks)."""
    role_name = {v: pb2.Role.Name(v).removeprefix("ROLE_").lower() for v in pb2.Role.values()}
    status_name = {v: pb2.StepStatus.Name(v).removeprefix("STEP_").lower()
                   for v in pb2.StepStatus.values()}
    rows = 0
    with open(path, "w", encoding="utf-8") as f:
        f.write(",".join(name for name, _ in CSV_COLUMNS) + "\n")
        for tick in run.ticks:
            for r in tick.robots:
                cells = []
                for name, field in CSV_COLUMNS:
                    if name == "t_s":
                        cells.append(repr(tick.t_s))
                    elif name == "tick":
                        cells.append(str(tick.tick))
                    elif field == "role":
                        cells.append(role_name.get(r.role, str(r.role)))
                    elif field == "step_status":
                        cells.append(status_name.get(r.step_status, str(r.step_status)))
                    elif field == "saturated":
                        cells.append("1" if r.saturated else "0")
                    else:
                        cells.append(repr(getattr(r, field)))
                f.write(",".join(cells) + "\n")
                rows += 1
    return rows
