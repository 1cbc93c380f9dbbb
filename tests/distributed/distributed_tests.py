#!/usr/bin/env python3
"""Distributed integration tests (ctest label: distributed): `convoy launch --hosts netns`.

Each test runs a scenario whose robots are separate hosts (a network namespace each, veth links
into one switch, UDP only, the discovery server on the base station), injects the scenario's
network or process faults, and checks the figures of summary.json and ticks.csv against the
issue's table. Every test prints the figures it checks, so that a failure explains itself, and
checks at the end that the launch left no network namespace behind. Root only (namespaces and
nft rules); run serially.

Usage: distributed_tests.py BIN_DIR SCENARIO_DIR TEST_NAME
"""
import csv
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


def convoy_namespaces():
    out = subprocess.run(["ip", "netns", "list"], capture_output=True, text=True).stdout
    return sorted(line.split()[0] for line in out.splitlines() if line.startswith("convoy-"))


def launch(scenario, *args, timeout_s=400, expect_rc=0):
    out = Path(tempfile.mkdtemp(prefix="convoy-dist-"))
    cmd = [str(BIN / "convoy"), "launch", str(scenario), "--out", str(out), "--hosts", "netns",
           "--quiet", *args]
    started = time.monotonic()
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout_s)
    wall = time.monotonic() - started
    print(f"$ {' '.join(cmd)}\n  -> exit {proc.returncode} in {wall:.1f} s")
    if proc.stderr.strip():
        print("  stderr:\n    " + proc.stderr.strip().replace("\n", "\n    "))
    left = convoy_namespaces()
    check(not left, f"the launch left network namespaces behind: {left}")
    if expect_rc is not None and proc.returncode != expect_rc:
        for log in sorted((out / "logs").glob("*.log")):
            print(f"--- {log.name} (tail)\n" + "".join(log.read_text(errors="replace").splitlines(True)[-10:]))
        raise Failure(f"expected exit {expect_rc}, got {proc.returncode}")
    summary_file = out / "summary.json"
    summary = json.loads(summary_file.read_text()) if summary_file.exists() else None
    return proc, summary, out


def events(summary, kind=None, robot_id=None):
    return [e for e in summary["events"]
            if (kind is None or e["kind"] == kind) and (robot_id is None or e["robot_id"] == robot_id)]


def first_time(summary, kind, robot_id=None, after_s=-1.0):
    times = [e["t_s"] for e in events(summary, kind, robot_id) if e["t_s"] >= after_s]
    return min(times) if times else None


def follower_rms(summary):
    """{robot id: rms e_d over the last 10 s} of the robots that end as followers."""
    return {r["id"]: r["rms_e_d_last10s_m"] for r in summary["per_robot"] if r["role"] == "follower"}


def print_rms(label, rms):
    worst = max(rms, key=lambda i: rms[i])
    print(f"  {label}: worst follower rms e_d over the last 10 s = {rms[worst]:.3e} m (robot {worst}); "
          + ", ".join(f"{i}: {v:.2e}" for i, v in sorted(rms.items())))
    return rms[worst]


def followers_converged(summary, limit_m, label="run"):
    rms = follower_rms(summary)
    worst = print_rms(label, rms)
    check(worst < limit_m, f"{label}: worst follower rms e_d over the last 10 s {worst:.3e} m, expected < {limit_m} m")
    return worst


def speeds(out_dir, robot_id):
    """[(t_s, speed m/s)] of a robot's true pose from ticks.csv, over 50 ms differences."""
    poses = []
    with open(out_dir / "ticks.csv") as f:
        for row in csv.DictReader(f):
            if int(row["robot_id"]) == robot_id:
                poses.append((float(row["t_s"]), float(row["x_m"]), float(row["y_m"])))
    result = []
    for (t0, x0, y0), (t1, x1, y1) in zip(poses, poses[5:]):
        result.append((t1, math.hypot(x1 - x0, y1 - y0) / (t1 - t0)))
    return result


def standstill_time(out_dir, robot_id, from_s, until_s, limit_mps=0.01):
    """The first time in [from_s, until_s] at which the robot's speed is below limit_mps (it
    braked to standstill; a later push by a neighbour is a collision, not driving)."""
    for t, v in speeds(out_dir, robot_id):
        if from_s <= t <= until_s and v < limit_mps:
            return t
    return None


def no_loss_reference():
    _, s, _ = launch(SCENARIOS / "distributed-10.pbtxt")
    check(not events(s, "robot_lost"), f"robots lost without a fault: {events(s, 'robot_lost')}")
    return followers_converged(s, 5e-3, "distributed-10 (no fault)")


def test_distributed10_converges():
    no_loss_reference()


def test_partition_brakes_rechains_and_rejoins():
    failures = []
    for attempt in range(1, 6):
        print(f"== run {attempt} of 5")
        try:
            partition_once()
        except Failure as failure:
            print(f"  run {attempt} FAILED: {failure}")
            failures.append(f"run {attempt}: {failure}")
    check(not failures, "; ".join(failures))


def partition_once():
    _, s, out = launch(SCENARIOS / "distributed-10-partition.pbtxt")
    cut = first_time(s, "fault_partition")
    heal = first_time(s, "fault_heal")
    check(cut is not None and heal is not None, f"no partition/heal events: {events(s)}")
    lost = first_time(s, "robot_lost", 5, after_s=cut - 0.1)
    still = standstill_time(out, 5, cut, heal)
    rejoined = first_time(s, "robot_rejoined", 5, after_s=cut)
    rechained = [e for e in events(s, "rechained", 6) if e["t_s"] >= cut - 0.1]
    print(f"  cut at {cut:.2f} s, healed at {heal:.2f} s; robot 5 at standstill "
          f"{'never' if still is None else f'{still - cut:.2f} s after the cut'}; declared lost "
          f"{'never' if lost is None else f'{lost - cut:.2f} s after the cut'}; rejoined "
          f"{'never' if rejoined is None else f'{rejoined - heal:.2f} s after the heal'}; "
          f"robot 6: {[e['detail'] for e in rechained]}")
    check(still is not None and still - cut <= 0.5,
          "robot 5 did not brake to standstill within 0.5 s of the cut")
    check(lost is not None and lost - cut <= 1.0, "the supervisor did not declare robot 5 lost within 1 s")
    check(any(e["detail"] == "follower of 5 -> follower of 4" for e in rechained),
          "robot 6 did not follow robot 4 while robot 5 was out")
    check(rejoined is not None, "robot 5 never rejoined after the heal")
    followers_converged(s, 5e-3, "after the heal")


def test_loss10_loses_no_robot_and_stays_within_twice_the_clean_run():
    reference = no_loss_reference()
    _, s, _ = launch(SCENARIOS / "distributed-10-loss.pbtxt")
    lost = events(s, "robot_lost")
    check(not lost, f"robots declared lost under 10 % loss: {lost}")
    worst = print_rms("10 % loss", follower_rms(s))
    print(f"  ratio to the clean run: {worst / reference:.2f}")
    check(worst <= 2 * reference, f"worst rms {worst:.3e} m > 2 x the clean run's {reference:.3e} m")


def test_loss30_holds_or_brakes_and_reports():
    proc, s, out = launch(TEST_SCENARIOS / "d5-loss-30.pbtxt", expect_rc=None)
    check(s is not None, f"no summary.json (exit {proc.returncode})")
    rms = follower_rms(s)
    print_rms("30 % loss", rms)
    diverged = {e["robot_id"] for e in events(s, "diverged")}
    bad = {i for i, v in rms.items() if v is None or v >= 5e-2}
    print(f"  robots over 5 cm: {sorted(bad)}; robots that reported divergence: {sorted(diverged)}; "
          f"exit {proc.returncode}")
    if not bad:
        check(proc.returncode == 0 or diverged, f"all held but the launch exited {proc.returncode}")
        return
    if not bad <= diverged:
        # What the silent robots went through, so that the failure explains itself.
        for robot_id in sorted(bad - diverged):
            print(f"  robot {robot_id}'s events: {events(s, robot_id=robot_id)}")
            log = out / "logs" / f"agent-{robot_id}.log"
            if log.exists():
                print(f"--- {log.name} (tail)\n" + "".join(log.read_text(errors="replace").splitlines(True)[-20:]))
    check(bad <= diverged, f"silent divergence: robots {sorted(bad - diverged)} over 5 cm without a report")
    check(proc.returncode != 0, "a convoy that came apart exited 0")


def test_base_station_cut_off_every_agent_brakes_then_resumes():
    _, s, out = launch(TEST_SCENARIOS / "d5-base-cut.pbtxt")
    cut, heal = first_time(s, "fault_partition"), first_time(s, "fault_heal")
    check(cut is not None and heal is not None, f"no partition/heal events: {events(s)}")
    for robot_id in range(1, 6):
        still = standstill_time(out, robot_id, cut, heal)
        print(f"  robot {robot_id}: standstill "
              f"{'never' if still is None else f'{still - cut:.2f} s after the cut'}")
        check(still is not None and still - cut <= 1.0,
              f"robot {robot_id} kept driving while the base station was cut off")
    followers_converged(s, 5e-3, "after the heal")


def test_supervisor_stall_declares_nobody_lost():
    _, s, _ = launch(TEST_SCENARIOS / "d5-supervisor-stall.pbtxt")
    stop = first_time(s, "fault_stop")
    lost, rechained = events(s, "robot_lost"), events(s, "rechained")
    print(f"  supervisor stopped at {stop} s for 3 s; robot_lost {len(lost)}, rechained {len(rechained)}; "
          f"stall events: {[e['detail'] for e in events(s, 'supervisor_stall')]}")
    check(stop is not None, "the supervisor was never stopped")
    check(not lost and not rechained, f"a stalled supervisor re-chained the convoy: {lost + rechained}")
    followers_converged(s, 5e-3)


def test_supervisor_dies_and_the_standby_takes_over():
    _, s, _ = launch(TEST_SCENARIOS / "d5-supervisor-dies.pbtxt")
    killed = first_time(s, "fault_kill")
    takeover = first_time(s, "supervisor_takeover")
    print(f"  primary killed at {killed} s; standby took over at {takeover} s")
    check(killed is not None and takeover is not None, f"no kill/takeover events: {events(s)}")
    check(takeover - killed <= 1.0, f"takeover {takeover - killed:.2f} s after the primary's death, expected <= 1 s")
    check(not events(s, "robot_lost"), f"robots lost in the takeover: {events(s, 'robot_lost')}")
    followers_converged(s, 5e-3)


def test_robot_host_down_is_rechained_and_rejoins():
    _, s, _ = launch(TEST_SCENARIOS / "d5-host-down.pbtxt")
    down, up = first_time(s, "fault_host_down"), first_time(s, "fault_host_up")
    lost = first_time(s, "robot_lost", 3, after_s=down - 0.1)
    rejoined = first_time(s, "robot_rejoined", 3, after_s=up)
    print(f"  host r3 down at {down} s, up at {up} s; robot 3 lost at {lost} s, rejoined at {rejoined} s; "
          f"robot 4: {[e['detail'] for e in events(s, 'rechained', 4)]}")
    check(lost is not None and lost - down <= 1.0, "robot 3 not declared lost within 1 s of its host's death")
    check(any(e["detail"] == "follower of 3 -> follower of 2" for e in events(s, "rechained", 4)),
          "robot 4 did not follow robot 2")
    check(rejoined is not None, "robot 3 never rejoined after its host came back")
    followers_converged(s, 5e-3, "after the rejoin")


def test_lockstep_partition_stops_waiting_and_recovers():
    # The model plant (Eq. 2, no contacts): cut off for 4 s of wall time, some 150 s of sim time
    # here. Until lockstep braked a robot silent for plant.torque_timeout_ms of sim time, robot 3
    # drove on its last torque all that while, and on the Bullet plant, in one of 9 CI runs,
    # robots 5 and 2 were each knocked off their path (robot 5's speed halved within a tick),
    # most likely by robot 3 (its poses are not recorded while it is out): their divergence
    # watchdogs braked them, exit 1. This test is about the plant's deadline and the re-chain,
    # not contacts.
    _, s, _ = launch(TEST_SCENARIOS / "d5-lockstep-partition.pbtxt", "--plant", "model")
    check(s["ticks"] == 48000, f"the run finished all its ticks: {s['ticks']}")
    cut, heal = first_time(s, "fault_partition"), first_time(s, "fault_heal")
    misses = events(s, "deadline_miss", 3)
    stats = [e["detail"] for e in events(s, "lockstep_stats")]
    print(f"  cut at sim {cut} s, healed at sim {heal} s; {len(misses)} deadline-miss events of robot 3; "
          f"lost {first_time(s, 'robot_lost', 3)}, rejoined {first_time(s, 'robot_rejoined', 3)}; {stats}")
    check(first_time(s, "robot_lost", 3) is not None, "robot 3 was never declared lost")
    check(first_time(s, "robot_rejoined", 3) is not None, "robot 3 never rejoined")
    check(first_time(s, "torque_timeout", 3) is not None,
          "robot 3's wheels were not braked while it was cut off (no torque_timeout event)")
    followers_converged(s, 5e-3, "after the heal")


def start_launch(scenario):
    out = Path(tempfile.mkdtemp(prefix="convoy-dist-kill-"))
    proc = subprocess.Popen([str(BIN / "convoy"), "launch", str(scenario), "--out", str(out),
                             "--hosts", "netns", "--quiet"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline and not (out / "logs" / "plant.log").exists():
        time.sleep(0.2)
    time.sleep(2)
    return proc, out


def pids_in(namespace):
    out = subprocess.run(["ip", "netns", "pids", namespace], capture_output=True, text=True).stdout
    return out.split()


def test_secured_hosts_find_each_other_by_initial_peers():
    """`--secure` across network namespaces: no discovery server (Fast DDS 2.9.1 cannot secure
    one) but SIMPLE discovery announced to every host's address. The paper convoy on three
    hosts, lockstep, equals `convoy sim` to 1e-9 with a complete record; the plain run over the
    discovery server on the same hosts is the cost's baseline."""
    work = Path(tempfile.mkdtemp(prefix="convoy-dist-sec-"))
    store = work / "keystore"
    subprocess.run([str(BIN / "convoy"), "security", "init", str(store), "--robots", "2"],
                   check=True, capture_output=True, timeout=120)
    scenario = work / "paper-hosts.pbtxt"
    scenario.write_text((SCENARIOS / "paper-sim.pbtxt").read_text() +
                        'host { name: "base" base_station: true }\nhost { name: "r1" robot: 1 }\n'
                        'host { name: "r2" robot: 2 }\n')
    sim_out = work / "sim"
    subprocess.run([str(BIN / "convoy"), "sim", str(SCENARIOS / "paper-sim.pbtxt"), "--out", str(sim_out),
                    "--plant", "model", "--quiet", "--no-csv"], check=True, capture_output=True, timeout=300)
    simulated = json.loads((sim_out / "summary.json").read_text())
    rates = {}
    for name, extra in (("plain", []), ("secured", ["--secure", str(store)])):
        _, s, out = launch(scenario, "--plant", "model", "--mode", "lockstep", *extra)
        plant = (out / "logs" / "plant.log").read_text()
        stats = next(l for l in plant.splitlines() if "ticks_per_s" in l)
        rates[name] = stats
        check(s["recording"] and s["recording"]["total_gaps"] == 0, f"{name}: record {s['recording']}")
        check(not events(s, "deadline_miss"), f"{name}: deadline misses {events(s, 'deadline_miss')}")
        for got, want in zip(s["per_robot"], simulated["per_robot"]):
            for key, value in want.items():
                if isinstance(value, float):
                    rel = abs(got[key] - value) / max(abs(value), 1e-300)
                    check(rel <= 1e-9, f"{name}: robot {want['id']} {key}: {got[key]!r} vs sim {value!r}")
        if name == "secured":
            profiles = (out / "logs" / "dds_profiles.xml").read_text()
            check("convoy_initial_peers" in profiles, "no initial-peers profile in the run's profiles file")
            check(not any("discovery" in p.name for p in (out / "logs").glob("*.log")),
                  "a secured launch started a discovery server")
    for name, stats in rates.items():
        figures = " ".join(f for f in stats.split("; ") if f.startswith(("ticks_per_s", "round_trip")))
        print(f"  {name}: {figures}")


def test_interrupt_and_sigkill_leave_no_namespace():
    # Ctrl-C (SIGINT): the launcher stops everything and removes its network.
    proc, _ = start_launch(TEST_SCENARIOS / "d5-supervisor-stall.pbtxt")
    ours = [n for n in convoy_namespaces() if n.startswith(f"convoy-{proc.pid}-")]
    check(len(ours) == 7, f"5 robot hosts, the base station and the switch: {ours}")
    proc.send_signal(signal.SIGINT)
    proc.communicate(timeout=60)
    print(f"  SIGINT: exit {proc.returncode}; namespaces left: {convoy_namespaces()}")
    check(proc.returncode == 130, f"exit 130 on interrupt, got {proc.returncode}")
    check(not convoy_namespaces(), f"namespaces left after SIGINT: {convoy_namespaces()}")
    # SIGKILL: nothing can clean up at once; `convoy clean` removes what the dead launcher left,
    # processes in them included, and nothing else.
    proc, _ = start_launch(TEST_SCENARIOS / "d5-supervisor-stall.pbtxt")
    os.kill(proc.pid, signal.SIGKILL)
    proc.communicate(timeout=30)
    left = convoy_namespaces()
    print(f"  SIGKILL: namespaces left behind: {len(left)}")
    check(left, "expected the dead launcher's namespaces until convoy clean")
    clean = subprocess.run([str(BIN / "convoy"), "clean"], capture_output=True, text=True, timeout=60)
    print("  convoy clean: " + clean.stdout.strip().replace("\n", "\n    "))
    check(clean.returncode == 0, f"convoy clean exited {clean.returncode}: {clean.stderr}")
    check(not convoy_namespaces(), f"namespaces left after convoy clean: {convoy_namespaces()}")
    # Killed (SIGKILL) by convoy clean; they may take a moment to be gone (zombies of a dead
    # parent do not count: they run nothing).
    def running():
        pids = subprocess.run(["pgrep", "-f", "convoy-(agent|plant|supervisor|record)"],
                              capture_output=True, text=True).stdout.split()
        alive = []
        for pid in pids:
            try:
                state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
            except (OSError, IndexError):
                continue
            if state != "Z":
                alive.append(pid)
        return alive
    deadline = time.monotonic() + 10
    while running() and time.monotonic() < deadline:
        time.sleep(0.2)
    check(not running(), f"processes of the killed launch still running: {running()}")


def main():
    global BIN, SCENARIOS
    BIN, SCENARIOS, name = Path(sys.argv[1]), Path(sys.argv[2]), sys.argv[3]
    if os.geteuid() != 0:
        print("SKIPPED: --hosts netns needs root (network namespaces and nft rules)")
        return 77
    test = globals().get("test_" + name)
    if test is None:
        print(f"unknown test {name}", file=sys.stderr)
        return 2
    return scratch.run_test(name, test, Failure)


if __name__ == "__main__":
    sys.exit(main())
