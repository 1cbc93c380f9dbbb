#!/usr/bin/env python3
"""Multi-process integration tests of `convoy launch` (ctest label: integration).

Each test launches a scenario as real processes (plant, supervisor, one agent per robot, each
its own Fast DDS participant) and asserts on the run's recorded figures and events
(summary.json); on a log line only where nothing else holds the fact (the supervisor's judgement
after the plant's summary is written, a driver's board). The launcher gives every launch a DDS domain no other launch
on the host holds; every run has a hard wall-clock timeout.

Usage: launch_tests.py BIN_DIR SCENARIO_DIR TEST_NAME
"""
import json
import math
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "support"))
import scratch  # noqa: E402  (tests/support)

BIN, SCENARIOS, TEST_SCENARIOS = None, None, Path(__file__).resolve().parent / "scenarios"


class Failure(Exception):
    pass


def check(condition, message):
    if not condition:
        raise Failure(message)


LAUNCHED = []  # the out directories of this test's launches, for the failure report


def report_launches():
    """After a failed check: what each launch's summary and logs say (the CI keeps only this)."""
    for out in LAUNCHED:
        summary = out / "summary.json"
        if summary.exists():
            s = json.loads(summary.read_text())
            print(f"--- {out}: events (deadline misses left out)")
            for e in s["events"]:
                if e["kind"] != "deadline_miss":
                    print(f"  t={e['t_s']:.2f} {e['kind']} robot {e['robot_id']}: {e['detail'][:200]}")
        for log in sorted((out / "logs").glob("*.log")):
            lines = log.read_text(errors="replace").splitlines(True)
            print(f"--- {log.name} ({len(lines)} lines, the first 5 and the last 10)\n" +
                  "".join(lines[:5] + (["  ...\n"] if len(lines) > 15 else []) + lines[5:][-10:]))


def launch(scenario, *args, timeout_s=240, expect_rc=0):
    out = Path(tempfile.mkdtemp(prefix="convoy-it-"))
    LAUNCHED.append(out)
    cmd = [str(BIN / "convoy"), "launch", str(scenario), "--out", str(out), "--quiet", *args]
    started = time.monotonic()
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout_s)
    wall = time.monotonic() - started
    print(f"$ {' '.join(cmd)}\n  -> exit {proc.returncode} in {wall:.1f} s")
    if proc.stderr.strip():
        print("  stderr:\n    " + proc.stderr.strip().replace("\n", "\n    "))
    if expect_rc is not None and proc.returncode != expect_rc:
        raise Failure(f"expected exit {expect_rc}, got {proc.returncode}")
    summary = json.loads((out / "summary.json").read_text()) if (out / "summary.json").exists() else None
    return proc, summary, out


def sim(scenario, plant):
    out = Path(tempfile.mkdtemp(prefix="convoy-it-sim-"))
    subprocess.run([str(BIN / "convoy"), "sim", str(scenario), "--out", str(out), "--plant", plant,
                    "--quiet", "--no-csv"], check=True, timeout=120)
    return json.loads((out / "summary.json").read_text())


def robot(summary, robot_id):
    return next(r for r in summary["per_robot"] if r["id"] == robot_id)


def events(summary, kind=None):
    return [e for e in summary["events"] if kind is None or e["kind"] == kind]


def followers_converged(summary, limit_m):
    for r in summary["per_robot"]:
        if r["role"] == "follower":
            check(r["rms_e_d_last10s_m"] is not None and r["rms_e_d_last10s_m"] < limit_m,
                  f"robot {r['id']}: rms e_d over the last 10 s = {r['rms_e_d_last10s_m']} m, expected < {limit_m}")


def recorded_without_gaps(summary, recorder):
    """The issue's rule: on a lockstep run the record has every robot at every tick."""
    rec = summary["recording"]
    check(rec is not None, f"summary.json has no recording section; events: {summary['events']}")
    check(rec["recorder"] == recorder, f"recorded by {rec['recorder']}, expected {recorder}")
    check(rec["ticks_written"] == summary["ticks"],
          f"{rec['ticks_written']} ticks recorded of {summary['ticks']}")
    check(rec["total_gaps"] == 0 and all(g["gaps"] == 0 for g in rec["gaps_per_robot"]),
          f"gaps in the record: {rec['gaps_per_robot']}")
    check(sorted(g["id"] for g in rec["gaps_per_robot"]) == sorted(r["id"] for r in summary["per_robot"]),
          f"gaps of every robot: {rec['gaps_per_robot']}")


def supervisor_judged_no_loss(out):
    """A clean run: the supervisor declared no robot lost and re-chained nobody, also not as the
    agents stopped at the end (after the plant's last status; its log goes on after the plant's
    summary.json is written, so only the log shows it)."""
    log = (out / "logs" / "supervisor.log").read_text()
    lines = [l for l in log.splitlines() if "robot_lost" in l or "rechained" in l]
    check(not lines, f"the supervisor judged losses in a clean run: {lines[:4]}")
    check("the plant finished the run" in log, "supervisor.log: the plant's end of the run not seen")


def test_paper_converges_as_processes():
    _, s, out = launch(SCENARIOS / "paper-sim.pbtxt")
    check(s["mode"] == "launch" and s["plant"] == "bullet", f"mode/plant: {s['mode']}/{s['plant']}")
    check(s["ticks"] == 6000, f"ticks {s['ticks']}")
    followers_converged(s, 1e-3)
    leader = robot(s, 1)
    check(leader["rms_e_q_last10s_m"] < 1e-3, f"leader rms e_q {leader['rms_e_q_last10s_m']}")
    check(not events(s, "deadline_miss"), f"deadline misses: {events(s, 'deadline_miss')}")
    # Nobody braked: not during the run, nor while the plant waited for the recorder at the end.
    check(not events(s, "safe_stop"), f"safe stops in a clean run: {events(s, 'safe_stop')}")
    recorded_without_gaps(s, "convoy-record")
    supervisor_judged_no_loss(out)
    print(f"  follower rms e_d last 10 s = {robot(s, 2)['rms_e_d_last10s_m']:.3e} m")


def check_launch_equals_sim(launched, simulated, floor=1e-300):
    """Every per-robot figure of a lockstep launch equals the in-process sim's within 1e-9,
    relative to the figure or to `floor`, whichever is larger (convoy-10's theta errors are
    rounding noise of 1e-18 rad, which differs by 10 % between the two)."""
    check(not events(launched, "deadline_miss"), "a deadline was missed: not comparable")
    recorded_without_gaps(launched, "convoy-record")
    recorded_without_gaps(simulated, "convoy sim")
    worst = 0.0
    for a, b in zip(launched["per_robot"], simulated["per_robot"]):
        for key, value in b.items():
            if isinstance(value, float):
                other = a[key]
                rel = abs(other - value) / max(abs(value), floor)
                worst = max(worst, rel)
                check(rel <= 1e-9, f"robot {b['id']} {key}: launch {other!r} vs sim {value!r} (rel {rel:.2e})")
            else:
                check(a[key] == value, f"robot {b['id']} {key}: launch {a[key]!r} vs sim {value!r}")
    print(f"  largest relative difference launch vs sim: {worst:.3e}")


def test_lockstep_launch_matches_sim():
    _, launched, out = launch(SCENARIOS / "paper-sim.pbtxt", "--plant", "model", "--mode", "lockstep")
    check_launch_equals_sim(launched, sim(SCENARIOS / "paper-sim.pbtxt", "model"))
    supervisor_judged_no_loss(out)


def test_agents_start_in_waves_once_the_previous_ones_are_assigned():
    # --agent-wave 4 (the default above 32 robots is 16): agents 1-4, then 5-8 once 1-4 have
    # their assignments, then 9-10; the run is the same run (lockstep: equal to the sim).
    out = Path(tempfile.mkdtemp(prefix="convoy-it-"))
    LAUNCHED.append(out)
    cmd = [str(BIN / "convoy"), "launch", str(SCENARIOS / "convoy-10.pbtxt"), "--out", str(out),
           "--plant", "model", "--mode", "lockstep", "--agent-wave", "4"]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=240)
    print(f"$ {' '.join(cmd)}\n  -> exit {proc.returncode}")
    check(proc.returncode == 0, f"exit {proc.returncode}: {proc.stderr[-2000:]}")
    waves = [line for line in proc.stderr.splitlines() if " assigned in " in line]
    check([w.split(" assigned in ")[0] for w in waves] ==
          ["convoy launch: agents 1..4", "convoy launch: agents 5..8", "convoy launch: agents 9..10"],
          f"the waves: {waves}")
    check("warning" not in proc.stderr, f"a warning: {proc.stderr[-2000:]}")
    print("  " + "\n  ".join(waves))
    launched = json.loads((out / "summary.json").read_text())
    check_launch_equals_sim(launched, sim(SCENARIOS / "convoy-10.pbtxt", "model"), floor=1e-6)
    # A wave size the launcher cannot use is refused before anything starts.
    bad = subprocess.run([str(BIN / "convoy"), "launch", str(SCENARIOS / "convoy-10.pbtxt"),
                          "--out", str(out / "bad"), "--agent-wave", "0"],
                         capture_output=True, text=True, timeout=30)
    check(bad.returncode == 2 and "--agent-wave" in bad.stderr and not (out / "bad").exists(),
          f"--agent-wave 0: exit {bad.returncode} ({bad.stderr!r})")


def test_convoy10_converges():
    _, s, _ = launch(SCENARIOS / "convoy-10.pbtxt")
    check(len(s["per_robot"]) == 10, "10 robots")
    followers_converged(s, 5e-3)
    recorded_without_gaps(s, "convoy-record")
    worst = max(r["rms_e_d_last10s_m"] for r in s["per_robot"] if r["role"] == "follower")
    print(f"  worst follower rms e_d last 10 s = {worst:.3e} m")


def test_convoy10_loss_rechains_and_reinserts():
    _, s, _ = launch(SCENARIOS / "convoy-10-loss.pbtxt")  # scripted loss: exit 0
    details = [(e["kind"], e["robot_id"], e["detail"]) for e in events(s)]
    for expected in [("robot_lost", 5, None), ("rechained", 6, "follower of 5 -> follower of 4"),
                     ("robot_rejoined", 5, None), ("rechained", 6, "follower of 4 -> follower of 5")]:
        check(any(k == expected[0] and r == expected[1] and (expected[2] is None or d == expected[2])
                  for k, r, d in details), f"missing event {expected}; events: {details}")
    lost_t = min(e["t_s"] for e in events(s, "robot_lost") if e["robot_id"] == 5)
    check(20.0 <= lost_t < 23.0, f"robot 5 lost at t = {lost_t} s, expected shortly after 20 s")
    followers_converged(s, 5e-3)
    check(robot(s, 6)["leader_id"] == 5, "robot 6 follows robot 5 again at the end")


def test_deadline_keeps_lockstep_going_while_an_agent_is_stopped():
    # While agent 2 is paused the lockstep plant goes on without it and its robot drifts under
    # the paper's psi (tens of metres): its divergence watchdog may then brake it, which makes
    # the run fail (exit 1) with a diverged event for robot 2, and for no other reason.
    proc, s, _ = launch(TEST_SCENARIOS / "paper-stop-agent.pbtxt", expect_rc=None)
    check(s is not None, f"no summary.json (exit {proc.returncode})")
    diverged = sorted({e["robot_id"] for e in events(s, "diverged")})
    print(f"  exit {proc.returncode}; robots whose watchdog tripped: {diverged}")
    check((proc.returncode, diverged) in [(0, []), (1, [2])],
          f"exit {proc.returncode} with diverged robots {diverged}: expected 0 with none or 1 with robot 2")
    check(s["ticks"] == 2000, f"the run finished all its ticks: {s['ticks']}")
    check(events(s, "deadline_miss"), "the stopped agent's ticks were counted as deadline misses")
    check(events(s, "robot_lost") and events(s, "robot_rejoined"),
          f"the stopped robot was declared lost and rejoined: {events(s)}")


def test_unscripted_agent_death_fails_the_launch():
    # 600 s of sim time: the kill below must land while the run still runs. The scenario's 60 s
    # take about 2 s in lockstep on the model plant: once, on the CI machine, the plant had
    # written summary.json (no process_died event in it) before agent 7 was killed.
    scenario = shortened(SCENARIOS / "convoy-10.pbtxt", 600)
    out = Path(tempfile.mkdtemp(prefix="convoy-it-kill-"))
    LAUNCHED.append(out)
    proc = subprocess.Popen([str(BIN / "convoy"), "launch", str(scenario), "--out", str(out), "--quiet"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 60
        victim = None
        while victim is None and time.monotonic() < deadline:
            time.sleep(0.5)
            ps = subprocess.run(["pgrep", "-P", str(proc.pid), "-f", "convoy-agent --robot-id 7 "],
                                capture_output=True, text=True).stdout.split()
            if ps and (out / "logs" / "plant.log").exists():
                victim = int(ps[0])
        check(victim is not None, "agent 7 never started")
        time.sleep(3)
        os.kill(victim, signal.SIGKILL)
        _, err = proc.communicate(timeout=240)
    finally:
        if proc.poll() is None:
            proc.kill()
    print(err)
    check(proc.returncode == 1, f"expected exit 1 for an unscripted loss, got {proc.returncode}")
    check("agent 7 died" in err, "the death is reported with the process name")
    s = json.loads((out / "summary.json").read_text())
    check(any(e["kind"] == "process_died" and e["robot_id"] == 7 for e in s["events"]), "process_died event")
    check(any(e["kind"] == "rechained" and e["robot_id"] == 8 for e in s["events"]), "robot 8 re-chained")


def shortened(scenario, seconds):
    """A copy of `scenario` that runs `seconds` (its duration_s line replaced)."""
    text = scenario.read_text()
    line = next(l for l in text.splitlines() if l.startswith("duration_s:"))
    copy = Path(tempfile.mkdtemp(prefix="convoy-it-scn-")) / scenario.name
    copy.write_text(text.replace(line, f"duration_s: {seconds}", 1))
    return copy


def test_hil_converges_within_twice_the_direct_path():
    # The acceptance, on 20 s of the paper's convoy (the figure is over the last 10 s):
    # through convoy-driver and the plant's simulated boards (PWM frames, then two ODrives per
    # robot), and in the same real-time plant without them.
    _, direct, _ = launch(shortened(SCENARIOS / "paper-sim.pbtxt", 20), "--mode", "realtime")
    direct_e = robot(direct, 2)["rms_e_d_last10s_m"]
    print(f"  direct path: follower rms e_d last 10 s {direct_e:.3e} m")
    for name, protocol in (("paper-hil.pbtxt", "convoy-pwm/1"), ("paper-hil-odrive.pbtxt", "ODrive ASCII")):
        _, hil, out = launch(shortened(SCENARIOS / name, 20))
        hil_e = robot(hil, 2)["rms_e_d_last10s_m"]
        print(f"  {name}: follower rms e_d last 10 s {hil_e:.3e} m (ratio to direct {hil_e / direct_e:.2f})")
        followers_converged(hil, 2e-3)
        check(hil_e <= 2 * direct_e, f"{name}: {hil_e} m is more than twice the direct {direct_e} m")
        recorded_without_gaps(hil, "convoy-record")
        check(not events(hil, "safe_stop"), f"{name}: an agent lost its board: {events(hil, 'safe_stop')}")
        # Every tick went through the boards: the drivers' commands reached them, none was
        # refused, and no board timed out.
        stats = events(hil, "realtime_stats")[0]["detail"]
        check("boards: " in stats, f"{name}: the plant ran no simulated boards: {stats}")
        boards = stats.split("boards: ", 1)[1]
        for robot_id in (1, 2):
            part = next(p for p in boards.split("; ") if p.startswith(f"robot {robot_id}:"))
            commands = int(part.split(": ", 1)[1].split(" commands")[0])
            check(commands >= hil["ticks"], f"{name}: robot {robot_id}: {commands} commands for {hil['ticks']} ticks")
            check(" 0 bad frames, 0 board timeouts" in part, f"{name}: robot {robot_id}'s boards: {part}")
            log = (out / "logs" / f"driver-{robot_id}.log").read_text()
            check(protocol in log and "opened" in log, f"{name}: driver-{robot_id}.log: {log}")
        print(f"    boards: {boards}")


def without_blocks(text, name):
    """`text` (a scenario) without its `name { ... }` blocks (braces matched)."""
    out, i = [], 0
    while (start := text.find(name + " {", i)) >= 0:
        depth, j = 0, text.index("{", start)
        while True:
            depth += {"{": 1, "}": -1}.get(text[j], 0)
            j += 1
            if depth == 0:
                break
        out.append(text[i:start])
        i = j
    return "".join(out) + text[i:]


def test_hil_killed_driver_is_restarted_and_its_robot_recovers():
    # convoy-driver is killed mid-run: its board times out, its agent safe-stops ("motor board
    # unavailable"); the launch restarts it as a robot's service manager would (Restart=
    # on-failure), the driver reopens the board, the agent runs again and the convoy converges.
    out = Path(tempfile.mkdtemp(prefix="convoy-it-hil-"))
    LAUNCHED.append(out)
    # Without the paper's disturbances: under them (a constant 4 m/s^2) a robot whose wheels
    # are unpowered for a second drifts metres away, and its divergence watchdog rightly ends
    # the run. Here it stands while its driver is gone and rejoins within seconds.
    scenario = shortened(SCENARIOS / "paper-hil.pbtxt", 20)
    scenario.write_text(without_blocks(scenario.read_text(), "disturbance"))
    proc = subprocess.Popen([str(BIN / "convoy"), "launch", str(scenario), "--out", str(out),
                             "--quiet"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        driver = None
        deadline = time.monotonic() + 20
        while driver is None and time.monotonic() < deadline:
            time.sleep(0.5)
            for pid in subprocess.run(["pgrep", "-P", str(proc.pid)], capture_output=True,
                                      text=True).stdout.split():
                cmdline = Path(f"/proc/{pid}/cmdline").read_bytes().split(b"\0")
                if cmdline[0].endswith(b"convoy-driver") and b"2" == cmdline[cmdline.index(b"--robot-id") + 1]:
                    driver = int(pid)
        check(driver is not None, "driver 2 never started")
        time.sleep(3)  # the run is under way
        os.kill(driver, signal.SIGKILL)
        _, stderr = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    print("  stderr:\n    " + stderr.strip().replace("\n", "\n    "))
    check(proc.returncode == 0, f"the launch exited {proc.returncode}")
    check("driver 2 died" in stderr and "restarted driver 2" in stderr,
          f"the launcher names the dead driver and its restart: {stderr}")
    s = json.loads((out / "summary.json").read_text())
    stops = [e for e in events(s) if e["robot_id"] == 2 and e["kind"] in ("safe_stop", "safe_stop_left")]
    check(len(stops) >= 2 and stops[0]["kind"] == "safe_stop" and "motor board unavailable" in stops[0]["detail"]
          and stops[-1]["kind"] == "safe_stop_left",
          f"agent 2 safe-stops for its board and runs again: {stops}")
    followers_converged(s, 2e-3)
    log = (out / "logs" / "driver-2.log").read_text()
    check(log.count("convoy-driver 2: opened") == 2, f"driver-2.log: two starts, each opening its board: {log}")
    print(f"  agent 2: {stops[0]['detail']} at t = {stops[0]['t_s']:.2f} s, running again at "
          f"t = {stops[-1]['t_s']:.2f} s; follower rms e_d last 10 s "
          f"{robot(s, 2)['rms_e_d_last10s_m']:.3e} m")


def test_bad_scenario_is_rejected_before_anything_starts():
    bad = Path(tempfile.mkdtemp()) / "bad.pbtxt"
    bad.write_text((SCENARIOS / "paper-sim.pbtxt").read_text().replace("mass_kg: 1.82", "mass_kg: -1"))
    proc, _, out = launch(bad, expect_rc=2)
    check(f"{bad}:" in proc.stderr and "mass_kg" in proc.stderr, f"file:line and field named: {proc.stderr}")
    check(not (out / "logs" / "plant.log").exists(), "no process was started")


def test_bad_command_lines_exit_two_with_a_message():
    # Every program: an unknown flag and a malformed value are bad input (exit 2, the README's
    # code, not CLI11's own 105-109) with CLI11's message on stderr; --help is 0.
    paper = str(SCENARIOS / "paper-sim.pbtxt")
    programs = {"convoy": ["ctl"], "convoy-plant": ["--scenario", paper],
                "convoy-agent": ["--scenario", paper, "--robot-id", "1"],
                "convoy-supervisor": ["--scenario", paper],
                "convoy-record": ["--scenario", paper, "--out", "/nonexistent/run.record"],
                "convoy-driver": ["--scenario", str(SCENARIOS / "paper-hil.pbtxt"), "--robot-id", "1",
                                  "--device", "/nonexistent/tty"]}
    for program, required in programs.items():
        exe = str(BIN / program)
        for bad in (["--no-such-flag"], ["--domain", "not-a-number"],
                    ["--profiles-file", "/nonexistent.xml"]):
            args = [*required, *bad] + (["list"] if program == "convoy" else [])
            proc = subprocess.run([exe, *args], capture_output=True, text=True, timeout=30)
            check(proc.returncode == 2, f"{program} {' '.join(args)}: exit {proc.returncode}, "
                                        f"expected 2 ({proc.stderr!r})")
            check(bad[0] in proc.stderr, f"{program} names {bad[0]}: {proc.stderr!r}")
        proc = subprocess.run([exe, "--help"], capture_output=True, text=True, timeout=30)
        check(proc.returncode == 0, f"{program} --help: exit {proc.returncode}")
    # Numbers that CLI11's own checks let through: nan, inf, and a negative time limit.
    numbers = [("convoy-supervisor", ["--scenario", paper], "--startup-grace-s", ["nan", "-1"]),
               ("convoy-record", ["--scenario", paper, "--out", "/nonexistent/run.record"],
                "--finish-grace-s", ["nan", "inf"]),
               ("convoy", ["ctl", "list"], "--listen-s", ["nan", "0"]),
               ("convoy", ["launch", paper, "--out", "/nonexistent/out"], "--timeout-s",
                ["-1", "nan", "0"])]
    for program, required, flag, values in numbers:
        for value in values:
            args = [*required[:2], flag, value, *required[2:]] if program == "convoy" \
                else [*required, flag, value]
            proc = subprocess.run([str(BIN / program), *args], capture_output=True, text=True,
                                  timeout=30)
            check(proc.returncode == 2 and flag in proc.stderr and "expected a finite number" in proc.stderr,
                  f"{program} {' '.join(args)}: exit {proc.returncode}, expected 2 naming {flag} ({proc.stderr!r})")
    # Hardware in the loop runs on the wall clock: lockstep is refused before anything starts.
    out = Path(tempfile.mkdtemp(prefix="convoy-it-"))
    proc = subprocess.run([str(BIN / "convoy"), "launch", str(SCENARIOS / "paper-hil.pbtxt"), "--out",
                           str(out), "--mode", "lockstep"], capture_output=True, text=True, timeout=30)
    check(proc.returncode == 2 and "motor driver" in proc.stderr and not (out / "logs").exists(),
          f"paper-hil --mode lockstep: exit {proc.returncode} ({proc.stderr!r})")
    print(f"  {len(programs)} programs: a bad flag, a bad value and a missing profiles file exit 2, "
          f"--help exits 0; nan, inf and out-of-range numbers exit 2 naming the option")


def test_no_record_launch_runs_without_a_recorder():
    short = Path(tempfile.mkdtemp()) / "paper-2s.pbtxt"
    short.write_text((SCENARIOS / "paper-sim.pbtxt").read_text().replace("duration_s: 60", "duration_s: 2"))
    proc, s, out = launch(short, "--plant", "model", "--no-record")
    check(s["ticks"] == 200 and s["recording"] is None, f"ticks {s['ticks']}, recording {s['recording']}")
    check(not (out / "run.record").exists() and not (out / "logs" / "recorder.log").exists(),
          "no recorder was started")
    check(not events(s, "recording_unreported"), "the plant did not wait for a recorder")
    proc, _, _ = launch(short, "--no-record", "--report", expect_rc=2)
    check("--report needs the run record" in proc.stderr, f"--report without a record: {proc.stderr}")


def test_interrupt_stops_everything_cleanly():
    out = Path(tempfile.mkdtemp(prefix="convoy-it-int-"))
    LAUNCHED.append(out)
    shm_before = set(os.listdir("/dev/shm"))
    # Real time: 60 s of it, so the run is still going when interrupted (a lockstep convoy-10
    # runs its 60 s of sim time in about 5 s).
    proc = subprocess.Popen([str(BIN / "convoy"), "launch", str(SCENARIOS / "convoy-10.pbtxt"),
                             "--mode", "realtime", "--out", str(out), "--quiet"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    children = []
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline and len(children) < 12:
        time.sleep(0.5)
        children = subprocess.run(["pgrep", "-P", str(proc.pid)], capture_output=True,
                                  text=True).stdout.split()
    check(len(children) >= 12, f"plant, supervisor and 10 agents running: {children}")
    time.sleep(2)  # the agents' participants up and matched
    proc.send_signal(signal.SIGINT)
    proc.communicate(timeout=30)
    check(proc.returncode == 130, f"exit 130 on interrupt, got {proc.returncode}")
    alive = [pid for pid in children if Path(f"/proc/{pid}").exists()]
    check(not alive, f"stray processes: {alive}")
    leaked = [f for f in set(os.listdir("/dev/shm")) - shm_before if f.startswith("fastrtps")]
    check(not leaked, f"stale shared-memory segments: {leaked}")


def main():
    global BIN, SCENARIOS
    BIN, SCENARIOS, name = Path(sys.argv[1]), Path(sys.argv[2]), sys.argv[3]
    test = globals().get("test_" + name)
    if test is None:
        print(f"unknown test {name}", file=sys.stderr)
        return 2
    return scratch.run_test(name, test, (Failure, subprocess.TimeoutExpired), report_launches)


if __name__ == "__main__":
    sys.exit(main())
