"""trajectories_3d.png (matplotlib; Fig. 15 of the paper): every run's paths lifted onto the
ground surface of its inclined platforms (geometry), the platforms drawn as tilted surfaces,
z stretched as geometry.z_exaggeration() says.
"""
import math

import numpy as np
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from mpl_toolkits.mplot3d.art3d import Poly3DCollection

from .geometry import (heading_name, platform_key, platform_plane, surface_height,
                       view_azimuth_deg, visible_rects, z_exaggeration)
from .plot_style import RUN_STYLES, new_leader_references, plt
from .records import poses_phrase, title_of

PLATFORM_COLOURS = ["tan", "lightsteelblue", "palegreen", "plum"]


def plot_trajectories_3d(pb2, runs, style, path):
    """Every run's paths on its own ground surface (a run without platforms stays at z = 0),
    the platforms of all runs drawn translucent over the paths' extent."""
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
        for _, rx, ry in new_leader_references(run, pb2, reference_done):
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
        colour, label = style.path(k, run, robot_id, is_leader)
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
