#!/usr/bin/env python3
"""Test of `convoy report` (report/run_report.py through the convoy binary).

    test_report.py --convoy BIN --scenario deploy/scenarios/paper-sim.pbtxt
                   --incline-scenario deploy/scenarios/exp2-incline.pbtxt
                   --report-script report/run_report.py --python-dir DIR

Runs `convoy sim` on 10 s copies of the paper scenario (GPIO-ADRC and the sliding-mode
baseline, the latter with --report), then `convoy report` on both runs (comparison) and on one
run with --csv, and checks: every figure is a PNG of more than 10 kB, report.md's J table
matches summary.json within 1e-6 relative, the CSV has one row per robot per tick; a missing
record fails naming the file, a cut-off record tail is a warning; none of these flat runs gets
trajectories_3d.png.

The inclined platform: a 15 s copy of exp2-incline on the Bullet plant (the leader enters the
platform at t = 5 s) with --report gets trajectories_3d.png too; with copies of its record
rewritten as a `convoy-record` one (pose_source "measured", no footer) and as one from before
pose_source (empty), report.md's Runs table shows each run's pose source and gaps. (The
report's arithmetic, the height function among it, is test_report_units.py's.)

With --launch (a multi-process test of its own): `convoy launch --report` of the 10 s paper copy
on the model plant, i.e. the report of a record convoy-record wrote from DDS; its J table must
match the plant's summary.json (the paper's poses are noise-free), summary.json's recording
section must show every tick and no gap, and the Runs table must say "measured".
"""
import argparse
import csv
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import zlib

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
MIN_PNG_BYTES = 10_000
FIGURES = ["trajectories.png", "errors_followers.png", "errors_leader.png", "torques.png",
           "disturbances.png", "indices.png"]
FIGURE_3D = "trajectories_3d.png"  # only for runs on inclined platforms
INCLINE_DURATION_S = 15  # the leader is on exp2's platform during t in [5, 25] s
# report.md column title -> summary.json key
INDEX_COLUMNS = {"J(e_d)": "J_e_d", "J(e_α,e_θ)": "J_e_alpha_theta", "J(e_q)": "J_e_q",
                 "J(τ)": "J_tau", "J(ẑ)": "J_z_hat"}
REL_TOLERANCE = 1e-6


class Checker:
    def __init__(self):
        self.failures = []

    def check(self, condition, message):
        if not condition:
            self.failures.append(message)
            print(f"FAIL: {message}")
        return condition


def run(cmd, expect=0, check=None):
    print("$ " + " ".join(cmd), flush=True)
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=240)
    if proc.stdout:
        print(proc.stdout, end="")
    if proc.stderr:
        print(proc.stderr, end="", file=sys.stderr)
    if check is not None:
        check.check(proc.returncode == expect,
                    f"{' '.join(cmd)}: exit {proc.returncode}, expected {expect}")
    return proc


def write_scenarios(source, directory):
    with open(source, encoding="utf-8") as f:
        text = f.read()
    short, n = re.subn(r"(?m)^duration_s:\s*[0-9.eE+-]+", "duration_s: 10", text)
    assert n == 1, "paper-sim.pbtxt has no top-level duration_s"
    sliding, n = re.subn(r"(?m)^(\s*)type:\s*ADRC\b", r"\1type: SLIDING_MODE", short)
    assert n == 1, "paper-sim.pbtxt has no controller type ADRC"
    sliding = re.sub(r'(?m)^name:\s*"paper-sim"', 'name: "paper-sim-sm"', sliding)
    paths = {}
    for name, content in (("adrc", short), ("sm", sliding)):
        paths[name] = os.path.join(directory, f"paper-sim-10s-{name}.pbtxt")
        with open(paths[name], "w", encoding="utf-8") as f:
            f.write(content)
    return paths


def write_incline_scenario(source, directory):
    with open(source, encoding="utf-8") as f:
        text = f.read()
    assert "inclined_platform" in text, f"{source} has no inclined_platform"
    short, n = re.subn(r"(?m)^duration_s:\s*[0-9.eE+-]+", f"duration_s: {INCLINE_DURATION_S}",
                       text)
    assert n == 1, f"{source} has no top-level duration_s"
    path = os.path.join(directory, f"exp2-incline-{INCLINE_DURATION_S}s.pbtxt")
    with open(path, "w", encoding="utf-8") as f:
        f.write(short)
    return path


def rewrite_record(source_dir, target_dir, reader, pb2, pose_source, keep_footer,
                   edit_header=None):
    """A copy of a run directory whose record's header has pose_source (and, without
    keep_footer, no footer: as a recorder that was killed; edit_header(header) changes it
    further). Framing as in record_io.hpp. The copy has no run.mcap, so the report reads this
    run.record (its fallback for run folders without one)."""
    shutil.copytree(source_dir, target_dir)
    shutil.rmtree(os.path.join(target_dir, "report"), ignore_errors=True)
    os.remove(os.path.join(target_dir, "run.mcap"))
    path = os.path.join(target_dir, "run.record")
    result = reader.read_records(path, pb2)
    assert result.status == "end", result.error
    with open(path, "wb") as f:
        f.write(reader.MAGIC)
        for record in result.records:
            if record.HasField("header"):
                record.header.pose_source = pose_source
                if edit_header is not None:
                    edit_header(record.header)
            elif record.HasField("footer") and not keep_footer:
                continue
            payload = record.SerializeToString()
            f.write(reader.ENTRY_HEADER.pack(len(payload), zlib.crc32(payload)))
            f.write(payload)


def runs_table(report_md):
    """report.md's Runs table: {run directory: row dict}."""
    rows, header = {}, None
    in_runs = False
    for line in report_md.splitlines():
        if line.startswith("## "):
            in_runs = line.strip() == "## Runs"
            continue
        if not in_runs or not line.startswith("|"):
            continue
        cells = [cell.strip() for cell in line.strip().strip("|").split("|")]
        if header is None:
            header = cells
        elif not set(line) <= set("|-"):
            row = dict(zip(header, cells))
            rows[row["run"].strip("`")] = row
    return rows


def check_no_3d(out, c):
    """A run without platforms gets no 3D figure."""
    path = os.path.join(out, FIGURE_3D)
    c.check(not os.path.exists(path), f"{path} written for runs without inclined platforms")
    with open(os.path.join(out, "report.md"), encoding="utf-8") as f:
        c.check(FIGURE_3D not in f.read(), f"{out}/report.md links {FIGURE_3D}")


def check_figures(out, c, names=FIGURES):
    for name in names:
        path = os.path.join(out, name)
        if not c.check(os.path.isfile(path), f"{path} missing"):
            continue
        with open(path, "rb") as f:
            head = f.read(len(PNG_SIGNATURE))
        c.check(head == PNG_SIGNATURE, f"{path}: not a PNG (starts with {head!r})")
        size = os.path.getsize(path)
        c.check(size > MIN_PNG_BYTES, f"{path}: {size} bytes, expected > {MIN_PNG_BYTES}")


def parse_j_tables(report_md):
    """{section title: [row dicts]} for the tables under '### ' headings of '## Indices'."""
    tables, section, header = {}, None, None
    in_indices = False
    for line in report_md.splitlines():
        if line.startswith("## "):
            in_indices = line.strip() == "## Indices"
            section = None
            continue
        if not in_indices:
            continue
        if line.startswith("### "):
            section, header = line[4:].strip(), None
            tables[section] = []
            continue
        if section is None or not line.startswith("|"):
            if section is not None and header is not None and not line.startswith("|"):
                section = None  # the J table ended; the over-time table follows
            continue
        cells = [cell.strip() for cell in line.strip().strip("|").split("|")]
        if header is None:
            header = cells
        elif not set(line) <= set("|-"):
            tables[section].append(dict(zip(header, cells)))
    return tables


def value_of(cell):
    return None if cell in ("–", "-", "") else float(cell)


def check_j_table(out, run_dirs, c):
    path = os.path.join(out, "report.md")
    if not c.check(os.path.isfile(path), f"{path} missing"):
        return
    with open(path, encoding="utf-8") as f:
        report = f.read()
    tables = parse_j_tables(report)
    c.check(len(tables) == len(run_dirs),
            f"{path}: {len(tables)} J tables, expected {len(run_dirs)} ({list(tables)})")
    for run_dir in run_dirs:
        with open(os.path.join(run_dir, "summary.json"), encoding="utf-8") as f:
            summary = json.load(f)
        label = os.path.basename(run_dir)
        section = next((s for s in tables if s.startswith(label + " ")), None)
        if not c.check(section is not None, f"{path}: no J table for {label}"):
            continue
        rows = {row["robot"]: row for row in tables[section]}
        c.check(len(rows) == len(summary["per_robot"]),
                f"{path} {label}: {len(rows)} robots, summary.json has "
                f"{len(summary['per_robot'])}")
        compared = 0
        for robot in summary["per_robot"]:
            row = rows.get(str(robot["id"]))
            if not c.check(row is not None, f"{path} {label}: no row for robot {robot['id']}"):
                continue
            for title, key in INDEX_COLUMNS.items():
                column = next((h for h in row if h.startswith(title + " [")), None)
                if not c.check(column is not None, f"{path}: no column {title}"):
                    continue
                mine, theirs = value_of(row[column]), robot[key]
                if theirs is None or mine is None:
                    c.check(mine is None and theirs is None,
                            f"{label} robot {robot['id']} {key}: report {mine}, summary {theirs}")
                    continue
                rel = abs(mine - theirs) / max(abs(theirs), 1e-300)
                c.check(rel <= REL_TOLERANCE,
                        f"{label} robot {robot['id']} {key}: report {mine}, summary {theirs} "
                        f"(relative {rel:.2e})")
                compared += 1
        # paper-sim: the leader has J(e_q), J(tau), J(z_hat), the follower the other four.
        c.check(compared >= 7, f"{label}: only {compared} indices compared")
    if len(run_dirs) > 1:
        c.check("## Comparison" in report, f"{path}: no comparison table")
    for name in FIGURES:
        c.check(f"]({name})" in report, f"{path}: no link to {name}")


def check_launch_record(args, work, c):
    """`convoy launch --report` of the 10 s paper copy on the model plant: the report of a record
    that convoy-record wrote from DDS (measured poses: noise-free in paper-sim, so its indices
    must equal the plant's true ones in summary.json), and summary.json's recording section."""
    scenario = write_scenarios(args.scenario, work)["adrc"]
    out = os.path.join(work, "launch")
    run([args.convoy, "launch", scenario, "--out", out, "--plant", "model", "--mode",
         "lockstep", "--quiet", "--report"], check=c)
    with open(os.path.join(out, "summary.json"), encoding="utf-8") as f:
        summary = json.load(f)
    recording = summary.get("recording")
    if c.check(recording is not None, f"{out}/summary.json: no recording section"):
        c.check(recording["recorder"] == "convoy-record" and
                recording["ticks_written"] == summary["ticks"] == 1000 and
                recording["total_gaps"] == 0,
                f"{out}/summary.json: recording {recording}, expected 1000 ticks and no gap")
    report_dir = os.path.join(out, "report")
    check_figures(report_dir, c)
    check_j_table(report_dir, [out], c)
    check_no_3d(report_dir, c)
    with open(os.path.join(report_dir, "report.md"), encoding="utf-8") as f:
        row = runs_table(f.read()).get(out)
    if c.check(row is not None, f"{report_dir}/report.md: no Runs row for {out}"):
        c.check(row.get("pose source") == "measured" and row.get("gaps") == "0",
                f"{out}: pose source {row.get('pose source')!r} and gaps {row.get('gaps')!r}, "
                "expected 'measured' and '0'")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--convoy", required=True, help="the convoy binary")
    parser.add_argument("--scenario", required=True, help="deploy/scenarios/paper-sim.pbtxt")
    parser.add_argument("--incline-scenario", required=True,
                        help="deploy/scenarios/exp2-incline.pbtxt")
    parser.add_argument("--report-script", required=True,
                        help="report/run_report.py (its package reads the records)")
    parser.add_argument("--python-dir", required=True, help="BUILD/python (record_pb2.py)")
    parser.add_argument("--keep", help="work in this directory and keep it")
    parser.add_argument("--launch", action="store_true",
                        help="only the report of a `convoy launch` record (multi-process)")
    args = parser.parse_args()
    c = Checker()
    tmp = None
    if args.keep:
        work = args.keep
        os.makedirs(work, exist_ok=True)
    else:
        tmp = tempfile.TemporaryDirectory(prefix="convoy-report-test-")
        work = tmp.name
    try:
        sys.path.insert(0, os.path.dirname(os.path.abspath(args.report_script)))
        from convoy_report import records
        reader = records.load_read_record()
        pb2 = reader.load_pb2(args.python_dir)
        if args.launch:
            check_launch_record(args, work, c)
            return verdict(c)
        scenarios = write_scenarios(args.scenario, work)
        adrc = os.path.join(work, "runs", "adrc")
        sm = os.path.join(work, "runs", "sm")
        run([args.convoy, "sim", scenarios["adrc"], "--out", adrc, "--quiet"], check=c)
        # --report: the report of the run into DIR/report.
        run([args.convoy, "sim", scenarios["sm"], "--out", sm, "--quiet", "--report"], check=c)
        check_figures(os.path.join(sm, "report"), c)
        check_j_table(os.path.join(sm, "report"), [sm], c)
        check_no_3d(os.path.join(sm, "report"), c)

        # Comparison of both runs.
        compare = os.path.join(work, "compare")
        run([args.convoy, "report", adrc, sm, "--out", compare], check=c)
        check_figures(compare, c)
        check_j_table(compare, [adrc, sm], c)
        check_no_3d(compare, c)
        with open(os.path.join(compare, "report.md"), encoding="utf-8") as f:
            text = f.read()
        c.check("sliding_mode" in text and "adrc" in text,
                "comparison report.md does not name both controllers")

        # One run, with the CSV.
        single = os.path.join(work, "single")
        run([args.convoy, "report", adrc, "--out", single, "--csv"], check=c)
        check_figures(single, c)
        check_j_table(single, [adrc], c)
        check_no_3d(single, c)
        csv_path = os.path.join(single, "adrc_ticks.csv")
        if c.check(os.path.isfile(csv_path), f"{csv_path} missing"):
            with open(csv_path, newline="", encoding="utf-8") as f:
                rows = list(csv.reader(f))
            with open(os.path.join(adrc, "summary.json"), encoding="utf-8") as f:
                summary = json.load(f)
            expected = summary["ticks"] * summary["robots"]
            c.check(len(rows) - 1 == expected,
                    f"{csv_path}: {len(rows) - 1} rows, expected {expected}")
            header = rows[0]
            for column in ("t_s", "robot_id", "x_m", "tau1_nm", "z_hat3_rad_s2",
                           "e_hat2_1_mps", "saturated", "step_status"):
                c.check(column in header, f"{csv_path}: no column {column}")
            c.check(all(len(r) == len(header) for r in rows[1:]),
                    f"{csv_path}: rows of unequal length")

        # The inclined platform (Bullet plant: the model plant has no platforms).
        incline = os.path.join(work, "runs", "incline")
        run([args.convoy, "sim", write_incline_scenario(args.incline_scenario, work), "--plant",
             "bullet", "--out", incline, "--quiet", "--report"], check=c)
        incline_out = os.path.join(incline, "report")
        check_figures(incline_out, c, FIGURES + [FIGURE_3D])
        check_j_table(incline_out, [incline], c)
        with open(os.path.join(incline_out, "report.md"), encoding="utf-8") as f:
            c.check(f"]({FIGURE_3D})" in f.read(), f"{incline_out}/report.md: no link to "
                    f"{FIGURE_3D}")
        # As convoy-record would write it (killed: no footer), and as an old record.
        measured = os.path.join(work, "runs", "measured")
        rewrite_record(incline, measured, reader, pb2, "measured", keep_footer=False)
        old = os.path.join(work, "runs", "old")
        rewrite_record(incline, old, reader, pb2, "", keep_footer=True)
        sources = os.path.join(work, "sources")
        run([args.convoy, "report", incline, measured, old, "--out", sources], check=c)
        check_figures(sources, c, [FIGURE_3D])
        with open(os.path.join(sources, "report.md"), encoding="utf-8") as f:
            rows = runs_table(f.read())
        for run_dir, source, gaps in ((incline, "true", "0"), (measured, "measured", "–"),
                                      (old, "true", "0")):
            row = rows.get(run_dir)
            if not c.check(row is not None, f"{sources}/report.md: no Runs row for {run_dir} "
                           f"({list(rows)})"):
                continue
            c.check(row.get("pose source") == source,
                    f"{run_dir}: pose source {row.get('pose source')!r}, expected {source!r}")
            c.check(row.get("gaps") == gaps,
                    f"{run_dir}: gaps {row.get('gaps')!r}, expected {gaps!r}")

        # No record: a clear failure naming the file.
        empty = os.path.join(work, "runs", "empty")
        os.makedirs(empty, exist_ok=True)
        proc = run([args.convoy, "report", empty, "--out", os.path.join(work, "none")],
                   expect=2, check=c)
        c.check(os.path.join(empty, "run.record") in proc.stderr,
                f"missing record: stderr does not name {empty}/run.record: {proc.stderr!r}")

        # A hostile header listing 200 000 robots: refused with a clear error, not a MemoryError.
        def many_robots(header):
            template = header.robots[0]
            for i in range(200_000):
                robot = header.robots.add()
                robot.CopyFrom(template)
                robot.id = 1_000_000 + i
        crowded = os.path.join(work, "runs", "crowded")
        rewrite_record(adrc, crowded, reader, pb2, "", keep_footer=True, edit_header=many_robots)
        proc = run([args.convoy, "report", crowded, "--out", os.path.join(work, "crowded-report")],
                   expect=2, check=c)
        c.check("robots, more than the 1024 a scenario may have" in proc.stderr,
                f"crowded record: stderr does not refuse the robot count: {proc.stderr!r}")

        # A cut-off tail, of run.mcap (what the report reads; 5000 bytes are inside its
        # summary) and of run.record alone (an older run folder): a warning naming the file,
        # the report is still written.
        for name, drop in (("run.mcap", None), ("run.record", "run.mcap")):
            cut = os.path.join(work, "runs", "cut-" + name)
            shutil.copytree(adrc, cut)
            if drop:
                os.remove(os.path.join(cut, drop))
            record = os.path.join(cut, name)
            os.truncate(record, os.path.getsize(record) - 5000)
            cut_out = os.path.join(work, "cut-report-" + name)
            proc = run([args.convoy, "report", cut, "--out", cut_out], check=c)
            c.check("warning" in proc.stderr and "truncated" in proc.stderr and
                    record in proc.stderr,
                    f"cut-off {name}: no truncation warning naming it: {proc.stderr!r}")
            check_figures(cut_out, c)
    finally:
        if tmp is not None:
            tmp.cleanup()
    return verdict(c)


def verdict(c):
    if c.failures:
        print(f"{len(c.failures)} check(s) failed")
        return 1
    print("all checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
