"""The report's figures (matplotlib): trajectories in the plane, the followers' formation errors,
the leader's tracking errors, wheel torques with their saturation limits, the disturbance
estimates and the indices J over time (Fig. 3-7, 11-12, 14, 16-17, 19-21 of the paper), plus
trajectories_3d.png (figures_3d) for runs on inclined platforms. write_figures() writes them all.
"""
import os

import numpy as np

from . import figures_3d, scenario_text
from .indices import INDICES
from .plot_style import (MAX_SUBPLOT_ROBOTS, RUN_COLOURS, RUN_STYLES, Style, add_colourbar,
                         legend_for_runs, masked, new_leader_references, plt)
from .records import poses_phrase, title_of

# (file name, title in report.md), in report.md's order
FIGURES = [("trajectories.png", "Trajectories in the plane"),
           ("trajectories_3d.png", "Trajectories on the inclined platform(s), in 3D (Fig. 15)"),
           ("errors_followers.png", "Formation errors per follower (e_d, e_α, e_θ)"),
           ("errors_leader.png", "Leader tracking errors (e_x, e_y, e_θ)"),
           ("torques.png", "Wheel torques with the saturation limits"),
           ("disturbances.png", "GPIO disturbance estimates ẑ"),
           ("indices.png", "Cumulative performance indices J over time")]


def write_figures(runs, cumulatives, out_dir, pb2):
    """Writes the figures that apply to runs into out_dir; returns their (name, title) in
    report.md's order. cumulatives: per run, indices.cumulative_indices()."""
    plt.rcParams.update({"font.size": 9, "axes.titlesize": 9.5})
    style = Style(runs, sorted({i for run in runs for i in run.robots}))
    figures = []

    def out(name):
        return os.path.join(out_dir, name)

    plot_trajectories(pb2, runs, style, out("trajectories.png"))
    figures.append("trajectories.png")
    if any(run.header.platforms for run in runs):
        figures_3d.plot_trajectories_3d(pb2, runs, style, out("trajectories_3d.png"))
        figures.append("trajectories_3d.png")
    if plot_follower_errors(pb2, runs, style, out("errors_followers.png")):
        figures.append("errors_followers.png")
    if plot_leader_errors(pb2, runs, style, out("errors_leader.png")):
        figures.append("errors_leader.png")
    plot_torques(pb2, runs, style, out("torques.png"))
    figures.append("torques.png")
    plot_disturbances(pb2, runs, style, out("disturbances.png"))
    figures.append("disturbances.png")
    plot_indices(runs, style, out("indices.png"), cumulatives)
    figures.append("indices.png")
    titles = dict(FIGURES)
    return [(name, titles[name]) for name in figures]


def plot_trajectories(pb2, runs, style, path):
    fig, ax = plt.subplots(figsize=(8, 7.5), layout="constrained")
    reference_done = []
    many = len(style.robot_ids) > 10
    for k, run in enumerate(runs):
        for robot_id, s in sorted(run.robots.items()):
            x, y = s.values["x_m"], s.values["y_m"]
            present = ~np.isnan(x)
            if not present.any():
                continue
            is_leader = (s.role == pb2.ROLE_LEADER).any()
            colour, label = style.path(k, run, robot_id, is_leader)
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
        for robot_id, rx, ry in new_leader_references(run, pb2, reference_done):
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


def time_grid(runs, style, path, ids, panels, suptitle, role_of_ids, decorate=None):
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
        add_colourbar(fig, axes[:, 0].tolist(), style, ids)
    fig.suptitle(f"{suptitle}\n{title_of(runs)}")
    fig.savefig(path, dpi=100)
    plt.close(fig)


def all_ids_with_role(runs, role):
    return sorted({i for run in runs for i in run.ids_with_role(role)})


def plot_follower_errors(pb2, runs, style, path):
    ids = all_ids_with_role(runs, pb2.ROLE_FOLLOWER)

    def component(field):
        return lambda run, s: masked(s.values[field], s.role == pb2.ROLE_FOLLOWER)

    panels = [("e_d distance error", "m", component("error1")),
              ("e_α formation-angle error", "rad", component("error2")),
              ("e_θ orientation error", "rad", component("error3"))]
    roles = {i: " (follower)" for i in ids}
    if not ids:
        return False
    time_grid(runs, style, path, ids, panels,
              f"Formation errors per follower ({poses_phrase(runs)})", roles)
    return True


def plot_leader_errors(pb2, runs, style, path):
    ids = all_ids_with_role(runs, pb2.ROLE_LEADER)
    if not ids:
        return False

    def component(field):
        return lambda run, s: masked(s.values[field], s.role == pb2.ROLE_LEADER)

    panels = [("e_x tracking error", "m", component("error1")),
              ("e_y tracking error", "m", component("error2")),
              ("e_θ orientation error", "rad", component("error3"))]
    time_grid(runs, style, path, ids, panels,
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


def plot_torques(pb2, runs, style, path):
    ids = sorted({i for run in runs for i in run.robots})
    limits = {}
    for run in runs:
        for i in run.robots:
            limits.setdefault(i, set()).add(run.torque_limit_nm.get(i, run.default_torque_limit_nm))

    def panel(w):
        field = f"tau{w}_nm"
        return (f"τ{w} (wheel {w})", "N·m", lambda run, s: s.values[field])

    panels = [panel(w) for w in (1, 2, 3)]
    all_limits = set().union(*limits.values()) if limits else {scenario_text.DEFAULT_TORQUE_LIMIT_NM}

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

    time_grid(runs, style, path, ids, panels,
              "Wheel torques (saturation limits dotted)", robot_roles(runs, pb2),
              decorate=decorate)


def plot_disturbances(pb2, runs, style, path):
    ids = sorted({i for run in runs for i in run.robots})
    roles = robot_roles(runs, pb2)
    only_leaders = all(roles.get(i) == " (leader)" for i in ids)
    only_followers = all(roles.get(i) != " (leader)" for i in ids)
    unit2 = "m/s²" if only_leaders else ("rad/s²" if only_followers else "m/s² | rad/s²")

    def active(s):
        return (s.role == pb2.ROLE_LEADER) | (s.role == pb2.ROLE_FOLLOWER)

    def component(field):
        return lambda run, s: masked(s.values[field], active(s))

    leader, follower = " (leader)", " (follower)"
    panels = [({None: "ẑ1 linear (x | d)", leader: "ẑ1 linear (x)", follower: "ẑ1 linear (d)"},
               "m/s²", component("z_hat1")),
              ({None: "ẑ2 linear (y | α)", leader: "ẑ2 linear (y)", follower: "ẑ2 (α)"},
               {None: unit2, leader: "m/s²", follower: "rad/s²"}, component("z_hat2")),
              ("ẑ3 angular (θ)", "rad/s²", component("z_hat3"))]
    time_grid(runs, style, path, ids, panels,
              "GPIO disturbance estimates ẑ (leader axes x, y, θ; follower axes d, α, θ)",
              roles)


def plot_indices(runs, style, path, cumulatives):
    ids = sorted({i for run in runs for i in run.robots})
    fig, axes = plt.subplots(2, 3, figsize=(15, 8.5), layout="constrained")
    axes = axes.ravel()
    for p, (key, title, unit) in enumerate(INDICES):
        ax = axes[p]
        for k, run in enumerate(runs):
            for robot_id in sorted(run.robots):
                series = cumulatives[k][robot_id][key]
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
            c = cumulatives[k].get(robot_id)
            finals.append(c["J_tau"][-1] if c else np.nan)
        ax.bar(np.arange(len(ids)) + (k - (len(runs) - 1) / 2) * width, finals, width,
               color=RUN_COLOURS[k % len(RUN_COLOURS)], label=run.legend)
    ax.set_xticks(np.arange(len(ids)), [str(i) for i in ids])
    ax.set_xlabel("robot id")
    ax.set_ylabel("J(τ) [N²·m²·s]")
    ax.set_title("J(τ) at the end of the run")
    ax.legend(fontsize="small")
    ax.grid(True, axis="y", alpha=0.3)
    add_colourbar(fig, axes[:5].tolist(), style, ids)
    fig.suptitle(f"Cumulative performance indices J = Σ (·)² dt\n{title_of(runs)}")
    fig.savefig(path, dpi=100)
    plt.close(fig)
