"""The command line of convoy report (report/run_report.py; `convoy report` runs it):

    run_report.py DIR [DIR2 ...] --out OUT [--csv] [--python-dir BUILD/python]

Each DIR is the output folder of a run (`convoy sim` or `convoy launch`): DIR/run.mcap, or
DIR/run.record in a folder without one (one is required; see idl/record/record.proto) and DIR/summary.json (optional; its indices are shown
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
used), 2 bad input (no record, no ticks, a header whose scenario text does not parse, no
record_pb2 or scenario_pb2, no matplotlib).
"""
import argparse
import importlib
import os
import re
import sys


def run_labels(directories):
    """A label per run directory (its name, made safe for file names; numbered if repeated)."""
    names = [os.path.basename(os.path.normpath(d)) or d for d in directories]
    labels = []
    for i, name in enumerate(names):
        label = re.sub(r"[^A-Za-z0-9._-]+", "_", name)
        if names.count(name) > 1:
            label = f"{label}-{i + 1}"
        labels.append(label)
    return labels


def parse_arguments(argv):
    parser = argparse.ArgumentParser(
        description="The paper's figures and a Markdown report from convoy run records "
                    "(DIR/run.mcap or run.record + DIR/summary.json). Two or more runs are overlaid and "
                    "compared.")
    parser.add_argument("dirs", nargs="+", metavar="DIR", help="run output directory")
    parser.add_argument("--out", "-o", required=True, help="output directory (created)")
    parser.add_argument("--csv", action="store_true",
                        help="also write OUT/<run>_ticks.csv (one row per robot per tick)")
    parser.add_argument("--python-dir", help="folder of the generated record_pb2.py "
                                             "(BUILD/python)")
    return parser.parse_args(argv)


def main(argv=None):
    args = parse_arguments(argv)
    # matplotlib and numpy first, so that a missing one gets the install hint: plot_style
    # imports them (matplotlib with the Agg backend) and nothing of this package.
    try:
        importlib.import_module(".plot_style", __package__)
    except ImportError as error:
        print(f"convoy report: {error} for {sys.executable}: install the Debian package "
              "python3-matplotlib and run with /usr/bin/python3", file=sys.stderr)
        return 2
    from . import csv_export, figures, indices, markdown, records, scenario_text
    try:
        reader = records.load_read_record()
        try:
            pb2 = reader.load_pb2(args.python_dir)
            scenario_pb2 = scenario_text.load_scenario_pb2(os.path.dirname(pb2.__file__))
        except ImportError as error:
            raise records.ReportError(str(error)) from error
        labels = run_labels(args.dirs)
        runs = [records.read_run(d, label, reader, pb2, scenario_pb2)
                for d, label in zip(args.dirs, labels)]
    except records.ReportError as error:
        print(f"convoy report: {error}", file=sys.stderr)
        return 2
    os.makedirs(args.out, exist_ok=True)
    cumulatives = [indices.cumulative_indices(run, pb2) for run in runs]
    figure_list = figures.write_figures(runs, cumulatives, args.out, pb2)
    csv_files = []
    if args.csv:
        for run in runs:
            name = f"{run.label}_ticks.csv"
            path = os.path.join(args.out, name)
            rows = csv_export.write_csv(run, pb2, path)
            csv_files.append(name)
            print(f"wrote {path} ({rows} rows)")
    report_path = os.path.join(args.out, "report.md")
    markdown.write_report(report_path, runs, cumulatives, figure_list, csv_files, pb2)
    print(f"wrote {report_path} and {len(figure_list)} figures: "
          f"{', '.join(name for name, _ in figure_list)}")
    return 0
