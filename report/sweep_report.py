#!/usr/bin/env python3
"""The table and plots of a parameter sweep (what `convoy sweep` runs with /usr/bin/python3 once
its runs have ended, and `convoy sweep --collect DIR` alone).

    sweep_report.py DIR

Reads DIR/sweep.json (written by `convoy sweep`: the base scenario, the swept fields and each
run's values) and DIR/runs/NAME/summary.json of every run that finished, and writes
  DIR/sweep.csv   one row per run and robot: the swept values, then every index J of summary.json
  DIR/sweep.md    one row per run: the swept values and the largest of each index over its robots
  DIR/plots/J_vs_FIELD.png   for each field swept over two or more values: each index (largest
                  over the robots) against the field's values, one line per combination of the
                  other such fields' values
Exit status: 0 every run is in the table, 1 some run has no summary.json (failed or not run
yet: named on stderr), 2 bad input (DIR/sweep.json missing or malformed).
"""
import csv
import json
import math
import os
import sys

INDICES = ["J_e_d", "J_e_alpha_theta", "J_e_q", "J_tau", "J_z_hat", "rms_e_d_last10s_m"]
UNITS = {"J_e_d": "m^2 s", "J_e_alpha_theta": "rad^2 s", "J_e_q": "m^2 s", "J_tau": "N^2 m^2 s",
         "J_z_hat": "(estimate)^2 s", "rms_e_d_last10s_m": "m"}


class BadInput(Exception):
    pass


def load_manifest(directory):
    path = os.path.join(directory, "sweep.json")
    try:
        with open(path, encoding="utf-8") as f:
            manifest = json.load(f)
    except OSError as e:
        raise BadInput(f"{path}: {e.strerror} (is {directory} the --out of a `convoy sweep`?)")
    except json.JSONDecodeError as e:
        raise BadInput(f"{path}:{e.lineno}:{e.colno}: not JSON: {e.msg}")
    for key in ("scenario", "fields", "runs"):
        if key not in manifest:
            raise BadInput(f"{path}: expected a field '{key}'")
    for i, run in enumerate(manifest["runs"]):
        if not isinstance(run, dict) or "name" not in run or "set" not in run:
            raise BadInput(f"{path}: runs[{i}]: expected {{\"name\": ..., \"set\": {{...}}}}")
        if sorted(run["set"]) != sorted(manifest["fields"]):
            raise BadInput(f"{path}: runs[{i}] sets {sorted(run['set'])}, expected {manifest['fields']}")
    return manifest


def load_summary(directory, name):
    path = os.path.join(directory, "runs", name, "summary.json")
    try:
        with open(path, encoding="utf-8") as f:
            return json.load(f)
    except (OSError, json.JSONDecodeError):
        return None


def largest(summary, index):
    values = [r[index] for r in summary["per_robot"] if isinstance(r.get(index), (int, float))]
    return max(values) if values else None


def number(text):
    try:
        value = float(text)
    except ValueError:
        return None
    return value if math.isfinite(value) else None


def text(value):
    return "" if value is None else f"{value:.6g}"


def write_csv(path, manifest, summaries):
    with open(path, "w", newline="", encoding="utf-8") as f:
        out = csv.writer(f)
        out.writerow(["run", *manifest["fields"], "robot_id", "role", *INDICES])
        for run in manifest["runs"]:
            summary = summaries.get(run["name"])
            if summary is None:
                continue
            for robot in summary["per_robot"]:
                out.writerow([run["name"], *(run["set"][f] for f in manifest["fields"]), robot["id"],
                              robot["role"], *("" if robot.get(i) is None else repr(robot[i]) for i in INDICES)])


def write_markdown(path, manifest, summaries):
    fields = manifest["fields"]
    lines = [f"# Sweep of {os.path.basename(manifest['scenario'])}", "",
             f"{len(manifest['runs'])} runs (`convoy sim`, {manifest.get('plant', 'model')} plant) over "
             + ", ".join(f"`{f}`" for f in fields) + ". Each index is the largest over the run's robots "
             "(sweep.csv has every robot); J as in summary.json (README: the paper's indices).", "",
             "| run | " + " | ".join(f"`{f}`" for f in fields) + " | " + " | ".join(INDICES) + " |",
             "|---|" + "---|" * (len(fields) + len(INDICES))]
    for run in manifest["runs"]:
        summary = summaries.get(run["name"])
        values = [run["set"][f] for f in fields]
        cells = ([text(largest(summary, i)) for i in INDICES] if summary is not None
                 else ["failed or not run"] + [""] * (len(INDICES) - 1))
        lines.append(f"| {run['name']} | " + " | ".join(values) + " | " + " | ".join(cells) + " |")
    with open(path, "w", encoding="utf-8") as f:
        f.write("\n".join(lines) + "\n")


def plot(directory, manifest, summaries):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fields = manifest["fields"]
    plots = os.path.join(directory, "plots")
    os.makedirs(plots, exist_ok=True)
    written = []
    distinct = {f: list(dict.fromkeys(run["set"][f] for run in manifest["runs"])) for f in fields}
    varied = [f for f in fields if len(distinct[f]) > 1]  # a field set to one value is not an axis
    for field in varied:
        values = distinct[field]
        numeric = all(number(v) is not None for v in values)
        position = {v: (number(v) if numeric else i) for i, v in enumerate(values)}
        others = [f for f in varied if f != field]
        groups = {}
        for run in manifest["runs"]:
            key = tuple(run["set"][f] for f in others)
            groups.setdefault(key, []).append(run)
        shown = [i for i in INDICES if any(summaries.get(r["name"]) is not None
                                           and largest(summaries[r["name"]], i) is not None
                                           for r in manifest["runs"])]
        if not shown:
            continue
        figure, axes = plt.subplots(len(shown), 1, figsize=(7, 2.4 * len(shown)), sharex=True,
                                    squeeze=False)
        for axis, index in zip(axes[:, 0], shown):
            for key, runs in groups.items():
                points = sorted((position[r["set"][field]], largest(summaries[r["name"]], index))
                                for r in runs if summaries.get(r["name"]) is not None
                                and largest(summaries[r["name"]], index) is not None)
                if not points:
                    continue
                label = ", ".join(f"{f}={v}" for f, v in zip(others, key)) or None
                axis.plot([p[0] for p in points], [p[1] for p in points], marker="o", label=label)
            axis.set_ylabel(f"{index}\n[{UNITS[index]}]", fontsize=8)
            if all((largest(summaries[r["name"]], index) or 0) > 0 for r in manifest["runs"]
                   if summaries.get(r["name"]) is not None):
                axis.set_yscale("log")
            axis.grid(True, alpha=0.3)
        if others and len(groups) > 1:
            axes[0, 0].legend(fontsize=7)
        last = axes[-1, 0]
        if not numeric:
            last.set_xticks(list(position.values()), list(position.keys()))
        last.set_xlabel(field)
        figure.suptitle(f"{os.path.basename(manifest['scenario'])}: the indices against {field} "
                        "(largest over the robots)", fontsize=9)
        figure.tight_layout()
        out = os.path.join(plots, f"J_vs_{field.replace('/', '_')}.png")
        figure.savefig(out, dpi=110)
        plt.close(figure)
        written.append(out)
    return written


def main(argv):
    if len(argv) != 2 or argv[1] in ("-h", "--help"):
        print(__doc__, file=sys.stderr if len(argv) != 2 else sys.stdout)
        return 0 if len(argv) == 2 else 2
    directory = argv[1]
    try:
        manifest = load_manifest(directory)
    except BadInput as e:
        print(f"convoy sweep: {e}", file=sys.stderr)
        return 2
    summaries = {run["name"]: load_summary(directory, run["name"]) for run in manifest["runs"]}
    missing = [run["name"] for run in manifest["runs"] if summaries[run["name"]] is None]
    try:
        write_csv(os.path.join(directory, "sweep.csv"), manifest, summaries)
        write_markdown(os.path.join(directory, "sweep.md"), manifest, summaries)
        written = plot(directory, manifest, summaries)
    except OSError as e:
        print(f"convoy sweep: cannot write into {directory}: {e.filename}: {e.strerror}", file=sys.stderr)
        return 1
    done = len(manifest["runs"]) - len(missing)
    print(f"convoy sweep: {done} of {len(manifest['runs'])} runs in {os.path.join(directory, 'sweep.md')}, "
          f"{os.path.join(directory, 'sweep.csv')} and {len(written)} plots in {os.path.join(directory, 'plots')}")
    if missing:
        print(f"convoy sweep: no summary.json (failed or not run yet) for {len(missing)} runs: "
              + ", ".join(missing[:20]) + (" ..." if len(missing) > 20 else ""), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
