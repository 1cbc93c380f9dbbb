#!/usr/bin/env python3
"""Integration tests of `convoy sweep` (ctest label: integration): real sims in child
processes, the table and plots from report/sweep_report.py, the emitted job file, and bad input.

Usage: sweep_tests.py BIN_DIR SCENARIO_DIR TEST_NAME
"""
import csv
import json
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "support"))
import scratch  # noqa: E402  (tests/support)

BIN, SCENARIOS = None, None


class Failure(Exception):
    pass


def check(condition, message):
    if not condition:
        raise Failure(message)


def convoy(*args, timeout_s=300):
    cmd = [str(BIN / "convoy"), *map(str, args)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout_s)
    print(f"$ {' '.join(cmd)}\n  -> exit {proc.returncode}")
    if proc.stderr.strip():
        print("  stderr:\n    " + proc.stderr.strip().replace("\n", "\n    "))
    return proc


GRID = ["--set", "controller.type=ADRC,SLIDING_MODE", "--set", "robot_defaults.formation.d_m=0.3,0.5",
        "--set", "duration_s=10"]


def per_robot(summary):
    return {r["id"]: {k: v for k, v in r.items() if k.startswith("J_")} for r in summary["per_robot"]}


def test_sweep_runs_the_grid_and_each_run_is_the_sim_of_its_values():
    out = Path(tempfile.mkdtemp(prefix="convoy-sweep-")) / "sweep"
    proc = convoy("sweep", SCENARIOS / "paper-sim.pbtxt", *GRID, "--jobs", 2, "--out", out)
    check(proc.returncode == 0, f"exit {proc.returncode}")
    manifest = json.loads((out / "sweep.json").read_text())
    check(manifest["fields"] == ["controller.type", "robot_defaults.formation.d_m", "duration_s"],
          f"fields {manifest['fields']}")
    sets = [(r["set"]["controller.type"], r["set"]["robot_defaults.formation.d_m"]) for r in manifest["runs"]]
    check(sets == [("ADRC", "0.3"), ("ADRC", "0.5"), ("SLIDING_MODE", "0.3"), ("SLIDING_MODE", "0.5")],
          f"grid order {sets}")
    # Each run is exactly `convoy sim` of its values (the sims are deterministic).
    for run in manifest["runs"]:
        summary = json.loads((out / "runs" / run["name"] / "summary.json").read_text())
        check(summary["ticks"] == 1000, f"{run['name']}: {summary['ticks']} ticks, expected 10 s")
        check(summary["controller"] == ("adrc" if run["set"]["controller.type"] == "ADRC" else "sliding_mode"),
              f"{run['name']}: controller {summary['controller']}")
        single = Path(tempfile.mkdtemp(prefix="convoy-sweep-single-"))
        args = [a for f, v in run["set"].items() for a in ("--set", f"{f}={v}")]
        check(convoy("sim", SCENARIOS / "paper-sim.pbtxt", *args, "--out", single, "--quiet", "--no-csv",
                     "--no-record").returncode == 0, "the single sim ran")
        alone = json.loads((single / "summary.json").read_text())
        check(per_robot(summary) == per_robot(alone),
              f"{run['name']}: sweep {per_robot(summary)} vs sim {per_robot(alone)}")
    # d* is the follower's reference: its distance index differs between the two values.
    j = {(r["set"]["controller.type"], r["set"]["robot_defaults.formation.d_m"]):
         json.loads((out / "runs" / r["name"] / "summary.json").read_text())["per_robot"][1]["J_e_d"]
         for r in manifest["runs"]}
    check(j[("ADRC", "0.3")] != j[("ADRC", "0.5")], f"J_e_d does not depend on d*: {j}")

    with open(out / "sweep.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    check(len(rows) == 8, f"{len(rows)} rows in sweep.csv, expected 4 runs x 2 robots")
    follower = [r for r in rows if r["robot_id"] == "2"]
    check([float(r["J_e_d"]) for r in follower] == [j[s] for s in sets],
          f"sweep.csv's J_e_d {[r['J_e_d'] for r in follower]} vs the summaries {j}")
    table = (out / "sweep.md").read_text()
    check(all(f"| run-000{i} | " in table for i in range(1, 5)) and "failed" not in table,
          f"sweep.md:\n{table}")
    for field in ["controller.type", "robot_defaults.formation.d_m"]:
        plot = out / "plots" / f"J_vs_{field}.png"
        check(plot.exists() and plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", f"{plot} is a PNG")
    check(not (out / "plots" / "J_vs_duration_s.png").exists(), "no plot against a field of one value")
    print(f"  J_e_d of the follower: {j}")


def test_emitted_jobs_run_elsewhere_and_are_collected():
    out = Path(tempfile.mkdtemp(prefix="convoy-sweep-")) / "sweep"
    jobs = out.parent / "jobs.txt"
    proc = convoy("sweep", SCENARIOS / "paper-sim.pbtxt", "--set", "controller.type=ADRC,SLIDING_MODE",
                  "--set", "duration_s=5", "--out", out, "--emit-jobs", jobs)
    check(proc.returncode == 0, f"exit {proc.returncode}")
    commands = jobs.read_text().splitlines()
    check(len(commands) == 2 and all(" sim " in c for c in commands), f"jobs.txt: {commands}")
    check(not list((out / "runs").glob("*/summary.json")), "--emit-jobs ran nothing")
    proc = convoy("sweep", "--collect", out)
    check(proc.returncode == 1 and "run-0001, run-0002" in proc.stderr,
          f"collecting before the runs: exit {proc.returncode}, {proc.stderr!r}")
    for command in commands:  # as a scheduler would: each line by a shell
        check(subprocess.run(["sh", "-c", command], timeout=120).returncode == 0, f"ran: {command}")
    proc = convoy("sweep", "--collect", out)
    check(proc.returncode == 0, f"collect: exit {proc.returncode}")
    check("2 of 2 runs" in proc.stdout, f"collect says: {proc.stdout!r}")
    check("failed" not in (out / "sweep.md").read_text(), "every run in the table")


def test_bad_sweeps_are_refused_before_anything_runs():
    base = Path(tempfile.mkdtemp(prefix="convoy-sweep-bad-"))
    cases = [
        (["--set", "controller.kind=ADRC"], "no field 'kind' in Controller (its fields: type"),
        (["--set", "step_s=0.01,fast"], "field step_s: expected a finite number, got 'fast'"),
        (["--set", "step_s=0.01,-0.01"], "with step_s=-0.01"),  # the loader's own check
        (["--set", "step_s=0.01", "--set", "step_s=0.02"], "--set step_s is given twice"),
        ([], "expected at least one --set"),
    ]
    for i, (args, expected) in enumerate(cases):
        out = base / f"out{i}"
        proc = convoy("sweep", SCENARIOS / "paper-sim.pbtxt", *args, "--out", out)
        check(proc.returncode == 2, f"{args}: exit {proc.returncode}, expected 2")
        check(expected in proc.stderr, f"{args}: expected {expected!r} in {proc.stderr!r}")
        check(not (out / "runs").exists(), f"{args}: nothing may start")
    proc = convoy("sweep", "--collect", base)
    check(proc.returncode == 2 and "sweep.json" in proc.stderr, f"--collect of a non-sweep: {proc.stderr!r}")
    proc = convoy("sweep", SCENARIOS / "paper-sim.pbtxt", "--set", "step_s=0.01")
    check(proc.returncode == 2 and "--out DIR" in proc.stderr, f"no --out: {proc.stderr!r}")
    proc = convoy("sim", SCENARIOS / "paper-sim.pbtxt", "--set", "robot[5].id=3", "--out", base / "sim")
    check(proc.returncode == 2 and "'robot' has 2 blocks in the scenario, no [5]" in proc.stderr,
          f"convoy sim --set out of range: {proc.stderr!r}")


def main():
    global BIN, SCENARIOS
    BIN, SCENARIOS, name = Path(sys.argv[1]), Path(sys.argv[2]), sys.argv[3]
    test = globals().get("test_" + name)
    if test is None:
        print(f"unknown test {name}", file=sys.stderr)
        return 2
    return scratch.run_test(name, test, (Failure, subprocess.TimeoutExpired))


if __name__ == "__main__":
    sys.exit(main())
