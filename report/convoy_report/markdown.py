"""report.md: the runs (pose source, gaps, how the record ends), their events, the J tables
(recomputed from the record next to summary.json's), the indices at quarters of the run, the
comparison of several runs, and links to the figures and CSV files.
"""
import math

from .indices import INDICES
from .records import summary_robot, title_of


def fmt(value):
    """A table cell: 10 significant digits, "–" for None."""
    if value is None:
        return "–"
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    return f"{value:.10g}"


def rel_diff(a, b):
    """|a - b| relative to the larger magnitude; None if either is None."""
    if a is None or b is None:
        return None
    scale = max(abs(a), abs(b))
    return 0.0 if scale == 0 else abs(a - b) / scale


def j_table(run, cumulative, pb2):
    """Per robot: role, leaders, each final J from the record next to summary.json's, and the
    largest relative difference. cumulative: indices.cumulative_indices() of run."""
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
    """The final indices per robot (rows) per run (columns)."""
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
    """Writes report.md to path; figures: (file name, title) pairs, csv_files: file names."""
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
