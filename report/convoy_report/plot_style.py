"""What the figures share (matplotlib): the colours and line styles of runs and robots, their
legends and colour bar, and the leader references q* to draw once per run.
"""
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402 (after the backend is chosen)
import numpy as np  # noqa: E402
from matplotlib.colors import BoundaryNorm, ListedColormap  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402

MAX_SUBPLOT_ROBOTS = 6  # beyond this, robots are overlaid with a colour map
RUN_STYLES = ["-", "--", "-.", ":"]
RUN_COLOURS = ["tab:blue", "tab:red", "tab:green", "tab:purple", "tab:orange", "tab:brown"]


class Style:
    """Colours and line styles: per run when there are several, per robot within a run (tab10
    up to MAX_SUBPLOT_ROBOTS robots, else the viridis colour map, the same in every figure)."""

    def __init__(self, runs, robot_ids):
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

    def path(self, run_index, run, robot_id, is_leader):
        """Colour and legend label (or None) of robot_id's path in the trajectory figures."""
        if self.multi:
            label = f"{run.label}: robot {robot_id}" if len(run.robots) <= 4 else None
            return RUN_COLOURS[run_index % len(RUN_COLOURS)], label
        many = len(self.robot_ids) > 10
        role = "leader" if is_leader else "follower"
        return self.robot_colour[robot_id], None if many else f"robot {robot_id} ({role})"


def masked(values, mask):
    return np.where(mask, values, np.nan)


def new_leader_references(run, pb2, drawn):
    """(robot id, x, y) of the leader reference q* of each robot that leads in run, NaN off its
    leader ticks (there its ref is q*), except those equal to one in drawn: the x arrays of the
    references drawn so far, which each one returned is appended to."""
    for robot_id in run.ids_with_role(pb2.ROLE_LEADER):
        s = run.robots[robot_id]
        leading = s.role == pb2.ROLE_LEADER
        rx = masked(s.values["ref1"], leading)
        ry = masked(s.values["ref2"], leading)
        if any(r.shape == rx.shape and np.allclose(r, rx, equal_nan=True) for r in drawn):
            continue
        drawn.append(rx)
        yield robot_id, rx, ry


def add_colourbar(fig, axes, style, ids):
    """A discrete colour bar of the robots' colours, labelled with their ids."""
    if not style.colour_map or not ids:
        return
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
