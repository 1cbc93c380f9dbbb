#!/usr/bin/env python3
"""convoy report: the paper's figures (Ramirez-Neria et al. 2023) and a Markdown report from
convoy run records.

    convoy_report.py DIR [DIR2 ...] --out OUT [--csv] [--python-dir BUILD/python]

Each DIR is the output folder of a run (`convoy sim` or `convoy launch`): DIR/run.record
(required; see idl/record/record.proto) and DIR/summary.json (optional; its indices are shown
next to the ones recomputed from the record). Writes into OUT:

  trajectories.png     every robot's path in the plane, the leader's reference q* dashed
  trajectories_3d.png  only when a run's scenario has inclined platforms (Fig. 15): the paths
                       lifted onto the ground surface, z = the platform's height under (x, y)
                       (the plant itself is planar), the platforms drawn as tilted surfaces
  errors_followers.png e_d [m], e_alpha [rad], e_theta [rad] per follower (Fig. 3/11/16)
  errors_leader.png    the leader's tracking errors e_x, e_y [m], e_theta [rad]
  torques.png          wheel torques tau1..tau3 [N m] with the saturation limits (Fig. 4/5/12/17)
  disturbances.png     the GPIO disturbance estimates z_hat1..z_hat3 (Fig. 14/19)
  indices.png          the cumulative indices J over time per robot (Fig. 6/7/20/21)
  report.md            runs (with the pose source and the footer's gaps), events, the J tables
                       (record vs summary.json), links to the figures
  <run>_ticks.csv      with --csv: one row per robot per tick, every RobotTick field

With two or more runs every figure overlays them (one colour and line style per run) and
report.md compares the indices per robot per run. Poses and errors are the true ones for a
`convoy sim` record and the measured ones for a `convoy-record` record (Header.pose_source);
the titles say which.

Exit status: 0 done (a cut-off or damaged record tail is a warning: the entries before it are
used), 2 bad input (no record, no ticks, no record_pb2, no matplotlib).
"""
import argparse
import importlib.util
import json
import math
import os
import re
import sys

SCRIPT_DIR = os.path.dirname(os.path.abspath(__file__))
READ_RECORD_PATH = os.path.join(os.path.dirname(SCRIPT_DIR), os.pardir, "idl", "record",
                                "read_record.py")
DEFAULT_TORQUE_LIMIT_NM = 1.4
MAX_SUBPLOT_ROBOTS = 6  # beyond this, robots are overlaid with a colour map
RUN_STYLES = ["-", "--", "-.", ":"]
RUN_COLOURS = ["tab:blue", "tab:red", "tab:green", "tab:purple", "tab:orange", "tab:brown"]
PLATFORM_COLOURS = ["tan", "lightsteelblue", "palegreen", "plum"]
# trajectories_3d.png: the heights (~0.1 m over ~1 m of travel) are stretched so that the box's z
# side is about this fraction of its longer x-y side, by a factor in [1, MAX_Z_EXAGGERATION]
# taken from NICE_Z_EXAGGERATIONS (so the note can state it); x and y keep a common scale.
Z_BOX_FRACTION = 0.3
NICE_Z_EXAGGERATIONS = [1, 1.5, 2, 2.5, 3, 4, 5]
MAX_Z_EXAGGERATION = 5
WHEEL_COLOURS = ["tab:blue", "tab:orange", "tab:green"]
FIELDS = ["x_m", "y_m", "theta_rad", "ref1", "ref2", "ref3", "error1", "error2", "error3",
          "tau1_nm", "tau2_nm", "tau3_nm", "z_hat1", "z_hat2", "z_hat3", "e_hat2_1", "e_hat2_2",
          "e_hat2_3"]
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
# (key in summary.json, column title, unit)
INDICES = [("J_e_d", "J(e_d)", "m²·s"), ("J_e_alpha_theta", "J(e_α,e_θ)", "rad²·s"),
           ("J_e_q", "J(e_q)", "m²·s"), ("J_tau", "J(τ)", "N²·m²·s"),
           ("J_z_hat", "J(ẑ)", "ẑ²·s")]
FIGURES = [("trajectories.png", "Trajectories in the plane"),
           ("trajectories_3d.png", "Trajectories on the inclined platform(s), in 3D (Fig. 15)"),
           ("errors_followers.png", "Formation errors per follower (e_d, e_α, e_θ)"),
           ("errors_leader.png", "Leader tracking errors (e_x, e_y, e_θ)"),
           ("torques.png", "Wheel torques with the saturation limits"),
           ("disturbances.png", "GPIO disturbance estimates ẑ"),
           ("indices.png", "Cumulative performance indices J over time")]


class ReportError(Exception):
    """Bad input: the message is printed and the exit status is 2."""


def warn(message):
    print(f"convoy report: warning: {message}", file=sys.stderr)


def load_module(name, path):
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or spec.loader is None:
        raise ReportError(f"cannot load {path}")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


# ------------------------------------------------------------------------------------------
# Reading a run


def parse_text_format(text):
    """A minimal protobuf text-format parser: a dict of field -> list of values (dicts for
    messages, strings for scalars). Enough to find torque limits in a scenario."""
    text = re.sub(r"#[^\n]*", "", text)
    tokens = re.findall(r'"(?:[^"\\]|\\.)*"|[{}:]|[^\s{}:"]+', text)
    root, stack, key = {}, [], None
    current = root
    i = 0
    while i < len(tokens):
        token = tokens[i]
        if token == "}":
            current = stack.pop() if stack else root
        elif token == ":":
            pass
        elif token == "{":
            child = {}
            current.setdefault(key, []).append(child)
            stack.append(current)
            current = child
        elif i + 1 < len(tokens) and tokens[i + 1] in ("{", ":"):
            key = token
            if tokens[i + 1] == ":" and i + 2 < len(tokens) and tokens[i + 2] != "{":
                current.setdefault(key, []).append(tokens[i + 2].strip('"'))
                i += 3
                continue
        i += 1
    return root


def torque_limits(scenario_text):
    """Per-wheel torque limit per robot id (robot.model, robot_defaults.model, else 1.4)."""
    try:
        tree = parse_text_format(scenario_text)
    except (IndexError, KeyError, ValueError):
        return {}, DEFAULT_TORQUE_LIMIT_NM

    def limit_of(block):
        for model in block.get("model", []):
            for value in model.get("torque_limit_nm", []):
                try:
                    return float(value)
                except ValueError:
                    return None
        return None

    default = DEFAULT_TORQUE_LIMIT_NM
    for defaults in tree.get("robot_defaults", []):
        default = limit_of(defaults) or default
    per_robot = {}
    for robot in tree.get("robot", []):
        try:
            robot_id = int(robot.get("id", ["0"])[0])
        except ValueError:
            continue
        per_robot[robot_id] = limit_of(robot) or default
    return per_robot, default


class RobotSeries:
    """One robot's ticks as numpy arrays (NaN where the robot has no sample)."""

    def __init__(self, np, robot_id, n):
        self.id = robot_id
        self.role = np.zeros(n, dtype=int)  # record Role; 0 where absent
        self.leader = np.zeros(n, dtype=int)
        self.saturated = np.zeros(n, dtype=bool)
        self.status = np.zeros(n, dtype=int)
        self.values = {f: np.full(n, np.nan) for f in FIELDS}


class Run:
    """A run directory: header, events, per-robot series, summary.json."""

    def __init__(self, directory, label):
        self.dir = directory
        self.label = label
        self.header = None
        self.events = []
        self.footer = None
        self.t = None
        self.ticks = []  # the Tick messages, for --csv
        self.robots = {}  # id -> RobotSeries
        self.summary = None
        self.read_status = "end"
        self.torque_limit = {}
        self.default_torque_limit = DEFAULT_TORQUE_LIMIT_NM

    @property
    def controller(self):
        return self.header.controller if self.header else "?"

    @property
    def scenario(self):
        return self.header.scenario_name if self.header else "?"

    @property
    def legend(self):
        return f"{self.label} ({self.controller})"

    @property
    def pose_source(self):
        """"true" or "measured"; records from before Header.pose_source were all `convoy sim`'s,
        i.e. true poses."""
        return (self.header.pose_source if self.header else "") or "true"

    @property
    def total_gaps(self):
        """The footer's gaps summed over the robots; None without a footer (a killed run)."""
        if self.footer is None:
            return None
        return sum(g.gaps for g in self.footer.gaps_per_robot)

    def ids_with_role(self, role):
        return [i for i, r in sorted(self.robots.items()) if (r.role == role).any()]


def read_run(directory, label, reader, pb2, np):
    path = os.path.join(directory, "run.record")
    if not os.path.isfile(path):
        raise ReportError(f"no run record: {path} does not exist (run `convoy sim` with a "
                          "record, i.e. without --no-record)")
    try:
        result = reader.read_records(path, pb2)
    except OSError as error:
        raise ReportError(f"cannot read {path}: {error.strerror}") from error
    run = Run(directory, label)
    run.read_status = result.status
    if result.status != "end":
        warn(f"{result.error}; using the {len(result.records)} whole entries before it")
    for record in result.records:
        body = record.WhichOneof("body")
        if body == "header":
            run.header = record.header
        elif body == "tick":
            run.ticks.append(record.tick)
        elif body == "event":
            run.events.append(record.event)
        elif body == "footer":
            run.footer = record.footer
    if run.header is None:
        raise ReportError(f"{path}: the record has no header")
    if not run.ticks:
        raise ReportError(f"{path}: the record has no ticks")
    n = len(run.ticks)
    run.t = np.array([tick.t_s for tick in run.ticks])
    for info in run.header.robots:
        run.robots[info.id] = RobotSeries(np, info.id, n)
    for k, tick in enumerate(run.ticks):
        for r in tick.robots:
            series = run.robots.get(r.robot_id)
            if series is None:
                series = run.robots[r.robot_id] = RobotSeries(np, r.robot_id, n)
            series.role[k] = r.role
            series.leader[k] = r.leader_id
            series.saturated[k] = r.saturated
            series.status[k] = r.step_status
            for f in FIELDS:
                series.values[f][k] = getattr(r, f)
    run.torque_limit, run.default_torque_limit = torque_limits(run.header.scenario_text)
    summary_path = os.path.join(directory, "summary.json")
    if os.path.isfile(summary_path):
        try:
            with open(summary_path, encoding="utf-8") as f:
                run.summary = json.load(f)
        except (OSError, ValueError) as error:
            warn(f"cannot read {summary_path}: {error}")
    else:
        warn(f"no {summary_path}: the report shows the record's indices only")
    return run


# ------------------------------------------------------------------------------------------
# Indices


def cumulative_indices(run, np, pb2):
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


def summary_robot(run, robot_id):
    if not run.summary:
        return None
    for r in run.summary.get("per_robot", []):
        if r.get("id") == robot_id:
            return r
    return None


def fmt(value):
    if value is None:
        return "–"
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    return f"{value:.10g}"


def rel_diff(a, b):
    if a is None or b is None:
        return None
    scale = max(abs(a), abs(b))
    return 0.0 if scale == 0 else abs(a - b) / scale


# ------------------------------------------------------------------------------------------
# Figures


class Style:
    """Colours and line styles: per run when there are several, per robot within a run (tab10
    up to MAX_SUBPLOT_ROBOTS robots, else the viridis colour map, the same in every figure)."""

    def __init__(self, plt, runs, robot_ids):
        self.multi = len(runs) > 1
        self.robot_ids = robot_ids
        self.colour_map = len(robot_ids) > MAX_SUBPLOT_ROBOTS
        if self.colour_map:
            cmap = plt.get_cmap("viridis")
            n = len(robot_ids)
            self.robot_colour = {rid: cmap(0.92 * i / (n - 1)) for i, rid in enumerate(robot_ids)}
        else:
            cmap = plt.get_cmap("tab10")
            self.robot_colour = {rid: cmap(i % 10) for i, rid in enumerate(robot_ids)}

    def run_line(self, index):
        return {"color": RUN_COLOURS[index % len(RUN_COLOURS)],
                "linestyle": RUN_STYLES[index % len(RUN_STYLES)]}

    def line(self, run_index, robot_id, overlay_robots):
        """A line of robot_id in run run_index; overlay_robots: robots share the subplot."""
        if overlay_robots:
            return {"color": self.robot_colour[robot_id],
                    "linestyle": RUN_STYLES[run_index % len(RUN_STYLES)]}
        return self.run_line(run_index)


def title_of(runs):
    scenarios = sorted({r.scenario for r in runs})
    controllers = [r.controller for r in runs]
    return f"{', '.join(scenarios)} — controller: {' vs '.join(controllers)}"


def poses_phrase(runs):
    """"true poses" / "measured poses", or per run when the runs differ."""
    sources = {run.pose_source for run in runs}
    if len(sources) == 1:
        return f"{sources.pop()} poses"
    return "poses: " + ", ".join(f"{run.label} {run.pose_source}" for run in runs)


def masked(values, mask, np):
    return np.where(mask, values, np.nan)


def add_colourbar(fig, plt, axes, style, ids):
    """A discrete colour bar of the robots' colours, labelled with their ids."""
    if not style.colour_map or not ids:
        return
    from matplotlib.colors import BoundaryNorm, ListedColormap
    cmap = ListedColormap([style.robot_colour[i] for i in ids])
    norm = BoundaryNorm([k - 0.5 for k in range(len(ids) + 1)], len(ids))
    bar = fig.colorbar(plt.cm.ScalarMappable(norm=norm, cmap=cmap), ax=axes, shrink=0.8,
                       pad=0.02)
    step = max(1, len(ids) // 16)
    bar.set_ticks(list(range(0, len(ids), step)))
    bar.set_ticklabels([str(ids[k]) for k in range(0, len(ids), step)])
    bar.set_label("robot id")


def legend_for_runs(ax, runs, style, overlay_robots, ids):
    """A legend that explains run line styles (and robot colours when few)."""
    from matplotlib.lines import Line2D
    handles = []
    if overlay_robots:
        if not style.colour_map:  # else the colour bar names the robots
            handles += [Line2D([], [], color=style.robot_colour[i], label=f"robot {i}")
                        for i in ids]
        if style.multi:
            handles += [Line2D([], [], color="gray", linestyle=RUN_STYLES[k % len(RUN_STYLES)],
                               label=run.legend) for k, run in enumerate(runs)]
    else:
        handles += [Line2D([], [], label=run.legend, **style.run_line(k))
                    for k, run in enumerate(runs)]
    if handles:
        ax.legend(handles=handles, fontsize="small", loc="best")


def plot_trajectories(plt, np, pb2, runs, style, path):
    fig, ax = plt.subplots(figsize=(8, 7.5), layout="constrained")
    reference_done = []
    many = len(style.robot_ids) > 10
    for k, run in enumerate(runs):
        for robot_id, s in sorted(run.robots.items()):
            x, y = s.values["x_m"], s.values["y_m"]
            present = ~np.isnan(x)
            if not present.any():
                continue
            if style.multi:
                colour = RUN_COLOURS[k % len(RUN_COLOURS)]
                label = f"{run.label}: robot {robot_id}" if len(run.robots) <= 4 else None
            else:
                colour = style.robot_colour[robot_id]
                role = "leader" if (s.role == pb2.ROLE_LEADER).any() else "follower"
                label = None if many else f"robot {robot_id} ({role})"
            is_leader = (s.role == pb2.ROLE_LEADER).any()
            ax.plot(x, y, color=colour, linestyle=RUN_STYLES[k % len(RUN_STYLES)] if style.multi
                    else "-", linewidth=2.0 if style.multi and is_leader else 1.3, label=label)
            first = np.flatnonzero(present)[0]
            last = np.flatnonzero(present)[-1]
            ax.plot(x[first], y[first], "o", color=colour, markersize=7, markerfacecolor="none")
            ax.plot(x[last], y[last], "x", color=colour, markersize=8, markeredgewidth=2)
            if style.multi or many:
                for at in (first, last):
                    ax.annotate(f"R{robot_id}", (x[at], y[at]), textcoords="offset points",
                                xytext=(4, 4), fontsize=7, color=colour)
        # The leader's reference q*: every tick where a robot is the leader (its ref is q*).
        for robot_id in run.ids_with_role(pb2.ROLE_LEADER):
            s = run.robots[robot_id]
            leading = s.role == pb2.ROLE_LEADER
            rx = masked(s.values["ref1"], leading, np)
            ry = masked(s.values["ref2"], leading, np)
            same = any(r.shape == rx.shape and np.allclose(r, rx, equal_nan=True)
                       for r in reference_done)
            if same:
                continue
            reference_done.append(rx)
            ax.plot(rx, ry, linestyle="--", color="black", linewidth=1.0, alpha=0.8,
                    label=f"leader reference q* (robot {robot_id}"
                          f"{', ' + run.label if style.multi else ''})")
    ax.plot([], [], "o", color="gray", markerfacecolor="none", label="start")
    ax.plot([], [], "x", color="gray", markeredgewidth=2, label="end")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, alpha=0.3)
    ax.set_title(f"Trajectories in the plane ({poses_phrase(runs)})\n{title_of(runs)}")
    ax.legend(fontsize="small", loc="best", ncol=2 if many or style.multi else 1)
    fig.savefig(path, dpi=110)
    plt.close(fig)


# ------------------------------------------------------------------------------------------
# The ground surface (trajectories_3d.png)
#
# A platform is a Header Platform (or anything with its fields): the rectangle [x_min_m,
# x_max_m] x [y_min_m, y_max_m] seen from above (edges included, as in the plant), the ground
# rising by tilt_rad in the direction uphill_heading_rad. The plant is planar (it only applies
# the slope's gravity pull, plant/include/convoy/plant/plant.hpp); the heights only place the
# paths on the surface they crossed.


def platform_owner(platforms, x, y):
    """Index of the platform under each (x, y) (numpy arrays, broadcast), -1 off every
    platform or where x or y is NaN. Where platforms overlap the first one listed wins, as in
    the plant."""
    import numpy as np
    x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
    owner = np.full(x.shape, -1, dtype=int)
    for i, p in enumerate(platforms):
        inside = ((owner < 0) & (x >= p.x_min_m) & (x <= p.x_max_m) & (y >= p.y_min_m)
                  & (y <= p.y_max_m))
        owner[inside] = i
    return owner


def platform_plane(p, x, y):
    """Height [m] of platform p's plane at (x, y): tan(tilt_rad) times the distance along the
    uphill direction from the platform's low edge (the corner lowest on the plane), so the
    platform rises from the flat ground at z = 0. For tilt_rad >= 0 the low edge is where the
    projection on the uphill direction is smallest; a negative tilt falls along
    uphill_heading_rad, so its low edge is on the other side (heights stay >= 0)."""
    import numpy as np
    ux, uy = math.cos(p.uphill_heading_rad), math.sin(p.uphill_heading_rad)
    slope = math.tan(p.tilt_rad)
    low = min(slope * (cx * ux + cy * uy) for cx in (p.x_min_m, p.x_max_m)
              for cy in (p.y_min_m, p.y_max_m))
    return slope * (np.asarray(x, dtype=float) * ux + np.asarray(y, dtype=float) * uy) - low


def surface_height(platforms, x, y):
    """Height [m] of the ground surface at (x, y) (numpy arrays, broadcast): the plane of the
    platform under the point (the first listed where they overlap), 0 off every platform, NaN
    where x or y is NaN (a robot without a sample)."""
    import numpy as np
    x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
    owner = platform_owner(platforms, x, y)
    z = np.where(np.isnan(x) | np.isnan(y), np.nan, 0.0)
    for i, p in enumerate(platforms):
        on = owner == i
        z[on] = platform_plane(p, x[on], y[on])
    return z


def rect_minus(rect, other):
    """rect minus other, for axis-aligned rectangles (x0, x1, y0, y1): up to four pieces."""
    x0, x1, y0, y1 = rect
    ox0, ox1 = max(x0, other[0]), min(x1, other[1])
    oy0, oy1 = max(y0, other[2]), min(y1, other[3])
    if ox0 >= ox1 or oy0 >= oy1:
        return [rect]
    parts = [(x0, ox0, y0, y1), (ox1, x1, y0, y1), (ox0, ox1, y0, oy0), (ox0, ox1, oy1, y1)]
    return [r for r in parts if r[1] > r[0] and r[3] > r[2]]


def visible_rects(platforms, bounds):
    """Per platform, the rectangles where it is the surface (earlier platforms cut out, as
    they win), clipped to bounds (x0, x1, y0, y1)."""
    out = []
    for i, p in enumerate(platforms):
        rects = [(max(p.x_min_m, bounds[0]), min(p.x_max_m, bounds[1]),
                  max(p.y_min_m, bounds[2]), min(p.y_max_m, bounds[3]))]
        rects = [r for r in rects if r[1] > r[0] and r[3] > r[2]]
        for earlier in platforms[:i]:
            cut = (earlier.x_min_m, earlier.x_max_m, earlier.y_min_m, earlier.y_max_m)
            rects = [piece for r in rects for piece in rect_minus(r, cut)]
        out.append(rects)
    return out


def platform_key(p):
    return (p.x_min_m, p.x_max_m, p.y_min_m, p.y_max_m, p.tilt_rad, p.uphill_heading_rad)


def z_exaggeration(z_span_m, xy_span_m):
    """The factor applied to z in the 3D box (see Z_BOX_FRACTION)."""
    if z_span_m <= 0 or xy_span_m <= 0:
        return 1
    wanted = Z_BOX_FRACTION * xy_span_m / z_span_m
    nice = [k for k in NICE_Z_EXAGGERATIONS if k <= min(wanted, MAX_Z_EXAGGERATION)]
    return nice[-1] if nice else 1


def heading_name(heading_rad):
    """"+x", "+y", "−x", "−y" for the axis directions, else the angle from +x in degrees."""
    degrees = math.degrees(heading_rad) % 360.0
    for axis_deg, name in ((0.0, "+x"), (90.0, "+y"), (180.0, "−x"), (270.0, "−y"),
                           (360.0, "+x")):
        if abs(degrees - axis_deg) < 1e-6:
            return name
    return f"{degrees:.3g}° from +x"


def view_azimuth_deg(uphill_heading_rad):
    """The 3D view's azimuth: across the slope (perpendicular to the uphill direction, so the
    rise is seen in profile), from the side nearer matplotlib's default -60° (from -y, which
    looks like the plan view of trajectories.png tilted back), turned up to 25° towards -60° so
    that the other axis keeps some depth."""
    def wrap(a):
        return (a + 180.0) % 360.0 - 180.0
    candidates = [wrap(math.degrees(uphill_heading_rad) + side) for side in (90.0, -90.0)]
    best = min(candidates, key=lambda a: abs(wrap(a + 60.0)))
    return best + max(-25.0, min(25.0, wrap(-60.0 - best)))


def plot_trajectories_3d(plt, np, pb2, runs, style, path):
    """Every run's paths on its own ground surface (a run without platforms stays at z = 0),
    the platforms of all runs drawn translucent over the paths' extent."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection
    platforms_of = [list(run.header.platforms) for run in runs]
    # The paths and references, lifted: (run index, robot id or None for q*, x, y, z).
    lines = []
    reference_done = []
    for k, run in enumerate(runs):
        for robot_id, s in sorted(run.robots.items()):
            x, y = s.values["x_m"], s.values["y_m"]
            if np.isnan(x).all():
                continue
            lines.append((k, robot_id, x, y, surface_height(platforms_of[k], x, y)))
        for robot_id in run.ids_with_role(pb2.ROLE_LEADER):
            s = run.robots[robot_id]
            leading = s.role == pb2.ROLE_LEADER
            rx = masked(s.values["ref1"], leading, np)
            ry = masked(s.values["ref2"], leading, np)
            if any(r.shape == rx.shape and np.allclose(r, rx, equal_nan=True)
                   for r in reference_done):
                continue
            reference_done.append(rx)
            lines.append((k, None, rx, ry, surface_height(platforms_of[k], rx, ry)))
    xs = np.concatenate([line[2] for line in lines])
    ys = np.concatenate([line[3] for line in lines])
    # The view: the paths' extent plus a margin; a platform (exp2's spans 4 m x 4 m) is drawn
    # only there, so that it does not dwarf the paths.
    x0, x1, y0, y1 = np.nanmin(xs), np.nanmax(xs), np.nanmin(ys), np.nanmax(ys)
    margin = max(0.1, 0.1 * max(x1 - x0, y1 - y0))
    bounds = (x0 - margin, x1 + margin, y0 - margin, y1 + margin)

    fig = plt.figure(figsize=(10, 6.8), layout="constrained")
    ax = fig.add_subplot(projection="3d")
    handles = []
    z_values = [0.0]
    drawn = set()  # a platform shared by several runs (ADRC vs sliding mode) is drawn once
    # Runs on different grounds (flat vs incline): name the run of each platform.
    grounds_differ = len({tuple(map(platform_key, ps)) for ps in platforms_of}) > 1
    for k, platforms in enumerate(platforms_of):
        for i, rects in enumerate(visible_rects(platforms, bounds)):
            key = platform_key(platforms[i])
            if key in drawn or not rects:
                continue
            drawn.add(key)
            colour = PLATFORM_COLOURS[(len(drawn) - 1) % len(PLATFORM_COLOURS)]
            quads = []
            for rx0, rx1, ry0, ry1 in rects:
                cx = np.array([rx0, rx1, rx1, rx0])
                cy = np.array([ry0, ry0, ry1, ry1])
                cz = platform_plane(platforms[i], cx, cy)
                z_values += list(cz)
                quads.append(list(zip(cx, cy, cz)))
            ax.add_collection3d(Poly3DCollection(quads, facecolor=colour, edgecolor="dimgray",
                                                 linewidth=0.6, alpha=0.35))
            p = platforms[i]
            label = (f"platform {abs(math.degrees(p.tilt_rad)):.3g}° "
                     f"{'rising' if p.tilt_rad >= 0 else 'falling'} towards "
                     f"{heading_name(p.uphill_heading_rad)}")
            if grounds_differ:
                label += f" ({runs[k].label})"
            handles.append(Patch(facecolor=colour, edgecolor="dimgray", alpha=0.5,
                                 label=label))
    many = len(style.robot_ids) > 10
    for k, robot_id, x, y, z in lines:
        z_values += [float(np.nanmin(z)), float(np.nanmax(z))]
        run = runs[k]
        linestyle = RUN_STYLES[k % len(RUN_STYLES)] if style.multi else "-"
        if robot_id is None:
            ax.plot(x, y, z, linestyle="--", color="black", linewidth=1.0, alpha=0.8)
            handles.append(Line2D([], [], linestyle="--", color="black",
                                  label="leader reference q*"
                                        + (f" ({run.label})" if style.multi else "")))
            continue
        s = run.robots[robot_id]
        is_leader = (s.role == pb2.ROLE_LEADER).any()
        if style.multi:
            colour = RUN_COLOURS[k % len(RUN_COLOURS)]
            label = f"{run.label}: robot {robot_id}" if len(run.robots) <= 4 else None
        else:
            colour = style.robot_colour[robot_id]
            label = None if many else f"robot {robot_id} ({'leader' if is_leader else 'follower'})"
        ax.plot(x, y, z, color=colour, linestyle=linestyle,
                linewidth=2.0 if style.multi and is_leader else 1.4)
        # The path's shadow on z = 0: shows how far the surface lifts it.
        ax.plot(x, y, np.zeros_like(z), color=colour, linestyle=linestyle, linewidth=0.6,
                alpha=0.3)
        if label:
            handles.append(Line2D([], [], color=colour, linestyle=linestyle, label=label))
        present = np.flatnonzero(~np.isnan(x))
        first, last = present[0], present[-1]
        ax.plot([x[first]], [y[first]], [z[first]], "o", color=colour, markersize=7,
                markerfacecolor="none")
        ax.plot([x[last]], [y[last]], [z[last]], "x", color=colour, markersize=8,
                markeredgewidth=2)
    # Dedupe the q* entries (one per run at most) and add the markers' meaning.
    seen = set()
    handles = [h for h in handles if not (h.get_label() in seen or seen.add(h.get_label()))]
    handles += [Line2D([], [], marker="o", color="gray", markerfacecolor="none", linestyle="",
                       label="start"),
                Line2D([], [], marker="x", color="gray", markeredgewidth=2, linestyle="",
                       label="end")]
    z_low, z_high = min(z_values), max(z_values)
    xy_span = max(bounds[1] - bounds[0], bounds[3] - bounds[2])
    if z_high - z_low <= 0:
        z_high = z_low + 0.05 * xy_span  # all flat: a thin box, not a degenerate one
    stretch = z_exaggeration(z_high - z_low, xy_span)
    ax.set_xlim(bounds[0], bounds[1])
    ax.set_ylim(bounds[2], bounds[3])
    ax.set_zlim(z_low, z_high)
    ax.set_box_aspect((bounds[1] - bounds[0], bounds[3] - bounds[2], stretch * (z_high - z_low)),
                      zoom=1.2)  # the flat box leaves the default frame half empty
    heading = next((ps[0].uphill_heading_rad for ps in platforms_of if ps), 0.0)
    ax.view_init(elev=25, azim=view_azimuth_deg(heading))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.legend(handles=handles, fontsize="small", loc="upper left",
              ncol=2 if many or style.multi else 1)
    ax.set_title(f"Trajectories on the ground surface ({poses_phrase(runs)})\n{title_of(runs)}")
    stretched = f"z drawn {stretch:g}× the x-y scale" if stretch != 1 else "z to the x-y scale"
    fig.text(0.5, 0.01, "The plant is planar (it applies the slope's gravity pull only): z is "
             "the height of the platform surface under (x, y), 0 off the platforms. "
             f"{stretched}; platforms drawn over the paths' extent only.",
             ha="center", va="bottom", fontsize=8, wrap=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def time_grid(plt, np, pb2, runs, style, path, ids, panels, suptitle, role_of_ids,
              decorate=None):
    """Generic time-series figure. panels: list of (title, unit, value(run, series) -> array or
    None); decorate(ax, robot_id, or None when overlaid) adds to each subplot. Up to
    MAX_SUBPLOT_ROBOTS robots: one row per robot, one column per panel; more: one row per panel,
    robots overlaid with a colour map."""
    overlay = len(ids) > MAX_SUBPLOT_ROBOTS
    if overlay:
        fig, axes = plt.subplots(len(panels), 1, figsize=(11, 2.8 * len(panels)), sharex=True,
                                 layout="constrained", squeeze=False)
        grid = [[axes[p][0] for p in range(len(panels))]] * len(ids)
    else:
        cols = len(panels)
        fig, axes = plt.subplots(max(len(ids), 1), cols,
                                 figsize=(4.3 * cols + 1, 2.6 * max(len(ids), 1) + 0.8),
                                 sharex=True, layout="constrained", squeeze=False)
        grid = [list(axes[i]) for i in range(len(ids))]
    for row, robot_id in enumerate(ids):
        for p, (title, unit, value) in enumerate(panels):
            ax = grid[row][p]
            # A title or unit may depend on the robot's role (a dict keyed by role_of_ids).
            role = None if overlay else role_of_ids.get(robot_id, "")
            if isinstance(title, dict):
                title = title.get(role, title[None])
            if isinstance(unit, dict):
                unit = unit.get(role, unit[None])
            for k, run in enumerate(runs):
                s = run.robots.get(robot_id)
                if s is None:
                    continue
                y = value(run, s)
                if y is None:
                    continue
                ax.plot(run.t, y, linewidth=1.1, **style.line(k, robot_id, overlay))
            if overlay:
                ax.set_title(title)
            else:
                ax.set_title(f"robot {robot_id}{role_of_ids.get(robot_id, '')}: {title}",
                             fontsize="medium")
            ax.set_ylabel(f"{title.split(' ')[0]} [{unit}]")
            ax.grid(True, alpha=0.3)
            if decorate is not None and (not overlay or row == 0):
                decorate(ax, None if overlay else robot_id)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    legend_for_runs(grid[0][0], runs, style, overlay, ids)
    if overlay:
        add_colourbar(fig, plt, axes[:, 0].tolist(), style, ids)
    fig.suptitle(f"{suptitle}\n{title_of(runs)}")
    fig.savefig(path, dpi=100)
    plt.close(fig)


def all_ids_with_role(runs, role):
    return sorted({i for run in runs for i in run.ids_with_role(role)})


def plot_follower_errors(plt, np, pb2, runs, style, path):
    ids = all_ids_with_role(runs, pb2.ROLE_FOLLOWER)

    def component(field):
        return lambda run, s: masked(s.values[field], s.role == pb2.ROLE_FOLLOWER, np)

    panels = [("e_d distance error", "m", component("error1")),
              ("e_α formation-angle error", "rad", component("error2")),
              ("e_θ orientation error", "rad", component("error3"))]
    roles = {i: " (follower)" for i in ids}
    if not ids:
        return False
    time_grid(plt, np, pb2, runs, style, path, ids, panels,
              f"Formation errors per follower ({poses_phrase(runs)})", roles)
    return True


def plot_leader_errors(plt, np, pb2, runs, style, path):
    ids = all_ids_with_role(runs, pb2.ROLE_LEADER)
    if not ids:
        return False

    def component(field):
        return lambda run, s: masked(s.values[field], s.role == pb2.ROLE_LEADER, np)

    panels = [("e_x tracking error", "m", component("error1")),
              ("e_y tracking error", "m", component("error2")),
              ("e_θ orientation error", "rad", component("error3"))]
    time_grid(plt, np, pb2, runs, style, path, ids, panels,
              f"Leader tracking errors q − q* ({poses_phrase(runs)})",
              {i: " (leader)" for i in ids})
    return True


def robot_roles(runs, pb2):
    roles = {}
    for run in runs:
        for robot_id, s in run.robots.items():
            if (s.role == pb2.ROLE_LEADER).any():
                roles[robot_id] = " (leader)"
            else:
                roles.setdefault(robot_id, " (follower)")
    return roles


def plot_torques(plt, np, pb2, runs, style, path):
    ids = sorted({i for run in runs for i in run.robots})
    limits = {}
    for run in runs:
        for i in run.robots:
            limits.setdefault(i, set()).add(run.torque_limit.get(i, run.default_torque_limit))

    def panel(w):
        field = f"tau{w}_nm"
        return (f"τ{w} (wheel {w})", "N·m", lambda run, s: s.values[field])

    panels = [panel(w) for w in (1, 2, 3)]
    all_limits = set().union(*limits.values()) if limits else {DEFAULT_TORQUE_LIMIT_NM}

    def decorate(ax, robot_id):
        robot_limits = sorted(all_limits if robot_id is None else limits.get(robot_id, set()))
        for limit in robot_limits:
            for sign in (1, -1):
                ax.axhline(sign * limit, color="crimson", linestyle=":", linewidth=1.2)
        if robot_limits:
            top = max(max(robot_limits), max(abs(v) for v in ax.dataLim.intervaly))
            ax.set_ylim(-1.22 * top, 1.22 * top)
        ax.text(0.995, 0.985, "saturation ±" + ", ±".join(f"{v:g}" for v in robot_limits)
                + " N·m", transform=ax.transAxes, ha="right", va="top", fontsize=7,
                color="crimson")

    time_grid(plt, np, pb2, runs, style, path, ids, panels,
              "Wheel torques (saturation limits dotted)", robot_roles(runs, pb2),
              decorate=decorate)


def plot_disturbances(plt, np, pb2, runs, style, path):
    ids = sorted({i for run in runs for i in run.robots})
    roles = robot_roles(runs, pb2)
    only_leaders = all(roles.get(i) == " (leader)" for i in ids)
    only_followers = all(roles.get(i) != " (leader)" for i in ids)
    unit2 = "m/s²" if only_leaders else ("rad/s²" if only_followers else "m/s² | rad/s²")

    def active(s):
        return (s.role == pb2.ROLE_LEADER) | (s.role == pb2.ROLE_FOLLOWER)

    def component(field):
        return lambda run, s: masked(s.values[field], active(s), np)

    leader, follower = " (leader)", " (follower)"
    panels = [({None: "ẑ1 linear (x | d)", leader: "ẑ1 linear (x)", follower: "ẑ1 linear (d)"},
               "m/s²", component("z_hat1")),
              ({None: "ẑ2 linear (y | α)", leader: "ẑ2 linear (y)", follower: "ẑ2 (α)"},
               {None: unit2, leader: "m/s²", follower: "rad/s²"}, component("z_hat2")),
              ("ẑ3 angular (θ)", "rad/s²", component("z_hat3"))]
    time_grid(plt, np, pb2, runs, style, path, ids, panels,
              "GPIO disturbance estimates ẑ (leader axes x, y, θ; follower axes d, α, θ)",
              roles)


def plot_indices(plt, np, pb2, runs, style, path, cumulative):
    ids = sorted({i for run in runs for i in run.robots})
    fig, axes = plt.subplots(2, 3, figsize=(15, 8.5), layout="constrained")
    axes = axes.ravel()
    for p, (key, title, unit) in enumerate(INDICES):
        ax = axes[p]
        for k, run in enumerate(runs):
            for robot_id in sorted(run.robots):
                series = cumulative[k][robot_id][key]
                if series is None:
                    continue
                ax.plot(run.t, series, linewidth=1.2, label=None,
                        **style.line(k, robot_id, True))
        ax.set_title(title)
        ax.set_xlabel("t [s]")
        ax.set_ylabel(f"{title} [{unit}]")
        ax.grid(True, alpha=0.3)
        if key == "J_z_hat":
            ax.set_yscale("symlog", linthresh=1.0)
    legend_for_runs(axes[0], runs, style, True, ids)
    # The last cell: the final values as bars (robot x run).
    ax = axes[5]
    width = 0.8 / max(len(runs), 1)
    for k, run in enumerate(runs):
        finals = []
        for robot_id in ids:
            c = cumulative[k].get(robot_id)
            finals.append(c["J_tau"][-1] if c else np.nan)
        ax.bar(np.arange(len(ids)) + (k - (len(runs) - 1) / 2) * width, finals, width,
               color=RUN_COLOURS[k % len(RUN_COLOURS)], label=run.legend)
    ax.set_xticks(np.arange(len(ids)), [str(i) for i in ids])
    ax.set_xlabel("robot id")
    ax.set_ylabel("J(τ) [N²·m²·s]")
    ax.set_title("J(τ) at the end of the run")
    ax.legend(fontsize="small")
    ax.grid(True, axis="y", alpha=0.3)
    add_colourbar(fig, plt, axes[:5].tolist(), style, ids)
    fig.suptitle(f"Cumulative performance indices J = Σ (·)² dt\n{title_of(runs)}")
    fig.savefig(path, dpi=100)
    plt.close(fig)


# ------------------------------------------------------------------------------------------
# Report and CSV


def write_csv(run, pb2, path):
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


def j_table(run, cumulative, pb2):
    lines = []
    head = ["robot", "role", "leader"]
    for _, title, unit in INDICES:
        head += [f"{title} [{unit}]", f"{title} summary.json"]
    head.append("max rel. diff")
    lines.append("| " + " | ".join(head) + " |")
    lines.append("|" + "---|" * len(head))
    for robot_id in sorted(run.robots):
        s = run.robots[robot_id]
        role = ("leader" if (s.role == pb2.ROLE_LEADER).any() else
                "follower" if (s.role == pb2.ROLE_FOLLOWER).any() else "out")
        leaders = sorted({int(v) for v in s.leader if v})
        cells = [str(robot_id), role, ",".join(map(str, leaders)) or "–"]
        summary = summary_robot(run, robot_id)
        worst = None
        for key, _, _ in INDICES:
            series = cumulative[robot_id][key]
            mine = float(series[-1]) if series is not None else None
            theirs = summary.get(key) if summary else None
            cells += [fmt(mine), fmt(theirs) if summary else "–"]
            d = rel_diff(mine, theirs)
            if d is not None:
                worst = d if worst is None else max(worst, d)
        cells.append("–" if worst is None else f"{worst:.1e}")
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def over_time_table(run, cumulative):
    """The cumulative indices at quarters of the run."""
    n = len(run.t)
    marks = sorted({max(0, min(n - 1, round(n * q) - 1)) for q in (0.25, 0.5, 0.75, 1.0)})
    head = ["robot", "index"] + [f"t = {run.t[m] + run.header.step_s:g} s" for m in marks]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for robot_id in sorted(run.robots):
        for key, title, unit in INDICES:
            series = cumulative[robot_id][key]
            if series is None:
                continue
            lines.append("| " + " | ".join([str(robot_id), f"{title} [{unit}]"] +
                                           [fmt(float(series[m])) for m in marks]) + " |")
    return lines


def comparison_table(runs, cumulatives):
    ids = sorted({i for run in runs for i in run.robots})
    head = ["robot", "index"] + [run.legend for run in runs]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for robot_id in ids:
        for key, title, unit in INDICES:
            cells = []
            for k, _ in enumerate(runs):
                c = cumulatives[k].get(robot_id)
                series = c[key] if c else None
                cells.append(fmt(float(series[-1])) if series is not None else "–")
            if all(c == "–" for c in cells):
                continue
            lines.append("| " + " | ".join([str(robot_id), f"{title} [{unit}]"] + cells) + " |")
    return lines


def write_report(path, runs, cumulatives, figures, csv_files, pb2):
    lines = [f"# convoy report: {title_of(runs)}", ""]
    lines += ["## Runs", "",
              "| run | scenario | controller | plant | mode | pose source | duration [s] | "
              "step [s] | ticks | gaps | record |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for run in runs:
        h = run.header
        status = "clean" if run.read_status == "end" else f"**{run.read_status} tail**"
        if run.footer is None:
            status += ", no footer (the run did not finish)"
        gaps = "–" if run.total_gaps is None else str(run.total_gaps)
        lines.append(f"| `{run.dir}` | {h.scenario_name} | {h.controller} | {h.plant} | "
                     f"{h.mode} | {run.pose_source} | {h.duration_s:g} | {h.step_s:g} | "
                     f"{len(run.ticks)} | {gaps} | {status} |")
    lines += ["", "Pose source: `true` (the plant's true state: `convoy sim`) or `measured` (the "
              "poses the agents' steps used, with the sensor's noise and latency: `convoy-record`); the figures and "
              "the indices recomputed from the record use those poses, while a launch's "
              "summary.json is the plant's, from the true ones, so the error indices of a "
              "measured record differ from it by the sensor noise. Gaps: ticks without a robot's "
              "sample, summed over the robots (the record's footer; – without one)."]
    lines += ["", "## Events", ""]
    for run in runs:
        lines.append(f"**{run.label}**: " + ("none" if not run.events else ""))
        lines += [f"- t = {e.t_s:.3f} s: {e.kind}, robot {e.robot_id}"
                  + (f" ({e.detail})" if e.detail else "") for e in run.events]
        lines.append("")
    lines += ["## Indices", "",
              "Computed from the record with dt = the header's step_s: J(e_d) = Σ e_d² dt and "
              "J(e_α,e_θ) = Σ (e_α² + e_θ²) dt over follower ticks, J(e_q) = Σ (e_x² + e_y²) dt "
              "over leader ticks, J(τ) = Σ Σᵢ τᵢ² dt, J(ẑ) = Σ Σ ẑ² dt (ticks where the robot is "
              "out do not count), next to the values in summary.json.", ""]
    for k, run in enumerate(runs):
        lines += [f"### {run.legend}", ""] + j_table(run, cumulatives[k], pb2) + [""]
        lines += [f"Over time ({run.label}):", ""] + over_time_table(run, cumulatives[k]) + [""]
    if len(runs) > 1:
        lines += ["## Comparison", "", "Final indices per robot per run.", ""]
        lines += comparison_table(runs, cumulatives) + [""]
    lines += ["## Figures", ""]
    for name, title in figures:
        lines += [f"- [{title}]({name})", "", f"  ![{title}]({name})", ""]
    if csv_files:
        lines += ["## CSV", ""] + [f"- [{name}]({name})" for name in csv_files] + [""]
    with open(path, "w", encoding="utf-8") as f:
        f.write("\n".join(lines))


# ------------------------------------------------------------------------------------------


def run_labels(directories):
    names = [os.path.basename(os.path.normpath(d)) or d for d in directories]
    labels = []
    for i, name in enumerate(names):
        label = re.sub(r"[^A-Za-z0-9._-]+", "_", name)
        if names.count(name) > 1:
            label = f"{label}-{i + 1}"
        labels.append(label)
    return labels


def main(argv=None):
    parser = argparse.ArgumentParser(
        description="The paper's figures and a Markdown report from convoy run records "
                    "(DIR/run.record + DIR/summary.json). Two or more runs are overlaid and "
                    "compared.")
    parser.add_argument("dirs", nargs="+", metavar="DIR", help="run output directory")
    parser.add_argument("--out", "-o", required=True, help="output directory (created)")
    parser.add_argument("--csv", action="store_true",
                        help="also write OUT/<run>_ticks.csv (one row per robot per tick)")
    parser.add_argument("--python-dir", help="folder of the generated record_pb2.py "
                                             "(BUILD/python)")
    args = parser.parse_args(argv)
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        import numpy as np
    except ImportError as error:
        print(f"convoy report: {error} for {sys.executable}: install the Debian package "
              "python3-matplotlib and run with /usr/bin/python3", file=sys.stderr)
        return 2
    try:
        reader = load_module("convoy_read_record", os.path.normpath(READ_RECORD_PATH))
        try:
            pb2 = reader.load_pb2(args.python_dir)
        except ImportError as error:
            raise ReportError(str(error)) from error
        labels = run_labels(args.dirs)
        runs = [read_run(d, label, reader, pb2, np) for d, label in zip(args.dirs, labels)]
    except ReportError as error:
        print(f"convoy report: {error}", file=sys.stderr)
        return 2
    os.makedirs(args.out, exist_ok=True)
    plt.rcParams.update({"font.size": 9, "axes.titlesize": 9.5})
    cumulatives = [cumulative_indices(run, np, pb2) for run in runs]
    robot_ids = sorted({i for run in runs for i in run.robots})
    style = Style(plt, runs, robot_ids)
    figures = []

    def out(name):
        return os.path.join(args.out, name)

    titles = dict(FIGURES)
    plot_trajectories(plt, np, pb2, runs, style, out("trajectories.png"))
    figures.append("trajectories.png")
    if any(run.header.platforms for run in runs):
        plot_trajectories_3d(plt, np, pb2, runs, style, out("trajectories_3d.png"))
        figures.append("trajectories_3d.png")
    if plot_follower_errors(plt, np, pb2, runs, style, out("errors_followers.png")):
        figures.append("errors_followers.png")
    if plot_leader_errors(plt, np, pb2, runs, style, out("errors_leader.png")):
        figures.append("errors_leader.png")
    plot_torques(plt, np, pb2, runs, style, out("torques.png"))
    figures.append("torques.png")
    plot_disturbances(plt, np, pb2, runs, style, out("disturbances.png"))
    figures.append("disturbances.png")
    plot_indices(plt, np, pb2, runs, style, out("indices.png"), cumulatives)
    figures.append("indices.png")
    csv_files = []
    if args.csv:
        for run in runs:
            name = f"{run.label}_ticks.csv"
            rows = write_csv(run, pb2, out(name))
            csv_files.append(name)
            print(f"wrote {out(name)} ({rows} rows)")
    write_report(out("report.md"), runs, cumulatives, [(f, titles[f]) for f in figures],
                 csv_files, pb2)
    print(f"wrote {out('report.md')} and {len(figures)} figures: {', '.join(figures)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
