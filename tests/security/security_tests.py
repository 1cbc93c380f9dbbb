#!/usr/bin/env python3
"""DDS Security integration tests (ctest labels: integration, security).

Each test makes a keystore with `convoy security init` in a temporary directory and runs real
processes: a secured `convoy launch` (model plant, lockstep, so that a run is deterministic and
`convoy sim` of the same scenario is its reference to 1e-9), attacked by `convoy-intruder`, a
participant that listens on every topic and forges torques, assignments, commands and poses.
Assertions are on the run's figures (summary.json), the plant's and the recorder's counters and
the intruder's own account of what it received and what the access control let it create.

Usage: security_tests.py BIN_DIR SCENARIO_DIR KEYSTORE_TOOL TEST_NAME
"""
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "support"))
import scratch  # noqa: E402  (tests/support)

BIN = SCENARIOS = TOOL = None
SCENARIO = "paper-sim.pbtxt"  # leader 1, follower 2
# The launch's domain, which the intruders must know: above the range the DDS tests claim
# (150..229); the launcher refuses one that another launch holds.
DOMAIN = str(230 + os.getpid() % 3)


class Failure(Exception):
    pass


def check(condition, message):
    if not condition:
        raise Failure(message)


def keystore(robots=3, name="keystore"):
    store = Path(tempfile.mkdtemp(prefix="convoy-sec-")) / name
    run([sys.executable, str(TOOL), "init", str(store), "--robots", str(robots)])
    return store


def run(cmd, expect_rc=0, timeout_s=120):
    proc = subprocess.run([str(c) for c in cmd], capture_output=True, text=True, timeout=timeout_s)
    if expect_rc is not None and proc.returncode != expect_rc:
        raise Failure(f"$ {' '.join(map(str, cmd))}\n-> exit {proc.returncode}, expected {expect_rc}\n"
                      f"stdout: {proc.stdout[-2000:]}\nstderr: {proc.stderr[-2000:]}")
    return proc


def launch_cmd(out, *args, scenario=None):
    return [BIN / "convoy", "launch", scenario or SCENARIOS / SCENARIO, "--out", out, "--quiet", "--plant", "model",
            "--mode", "lockstep", "--domain", DOMAIN, *args]


def print_log_tails(out):
    for log in sorted((out / "logs").glob("*.log")):
        print(f"--- {log.name} (tail)\n" + "".join(log.read_text(errors="replace").splitlines(True)[-15:]))


def launch(*args, intruders=(), scenario=None, timeout_s=300):
    """Runs a launch (of `scenario`, default the paper's); each intruder (a list of
    convoy-intruder arguments) starts once the plant runs. Returns (summary, out_dir,
    [intruder JSON], plant stats line)."""
    out = Path(tempfile.mkdtemp(prefix="convoy-sec-run-"))
    cmd = launch_cmd(out, *args, scenario=scenario)
    started = time.monotonic()
    proc = subprocess.Popen([str(c) for c in cmd], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    reports = []
    attackers = []
    try:
        if intruders:
            plant_log = out / "logs" / "plant.log"
            while "t = " not in (plant_log.read_text(errors="replace") if plant_log.exists() else ""):
                check(proc.poll() is None, f"the launch ended before its plant ran (exit {proc.returncode})")
                check(time.monotonic() - started < 120, "the plant did not start within 120 s")
                time.sleep(0.05)
            attackers = [subprocess.Popen([str(BIN / "convoy-intruder"), "--domain", DOMAIN, *a],
                                          stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
                         for a in intruders]
            for attacker, a in zip(attackers, intruders):
                stdout, stderr = attacker.communicate(timeout=120)
                check(attacker.returncode == 0, f"convoy-intruder {a}: exit {attacker.returncode}: {stderr}")
                reports.append(report_of(stdout))
            # The attack overlapped the run: the plant was still stepping when it ended.
            check(proc.poll() is None, "the launch ended before the intruders did: the attack did "
                                       "not overlap the run (make the run longer)")
        stdout, stderr = proc.communicate(timeout=timeout_s)
    except Failure:
        print_log_tails(out)
        raise
    finally:
        for leftover in [proc, *attackers]:
            if leftover.poll() is None:
                leftover.kill()
                leftover.wait()
    wall = time.monotonic() - started
    print(f"$ {' '.join(map(str, cmd))}\n  -> exit {proc.returncode} in {wall:.1f} s")
    if proc.returncode != 0:
        print_log_tails(out)
        raise Failure(f"launch exit {proc.returncode}: {stderr}")
    plant_stats = next(l for l in (out / "logs" / "plant.log").read_text().splitlines() if "ticks_per_s" in l)
    return json.loads((out / "summary.json").read_text()), out, reports, plant_stats


def report_of(stdout):
    """convoy-intruder's JSON: its last line (Fast DDS logs its refusals on stdout before it)."""
    return json.loads(stdout.strip().splitlines()[-1])


def stat(line, name):
    return float(re.search(rf"\b{name} ([0-9.]+)", line).group(1))


def sim_summary(scenario=None):
    out = Path(tempfile.mkdtemp(prefix="convoy-sec-sim-"))
    run([BIN / "convoy", "sim", scenario or SCENARIOS / SCENARIO, "--out", out, "--plant", "model", "--quiet",
         "--no-csv"])
    return json.loads((out / "summary.json").read_text())


def equals_sim(launched, simulated, out):
    """The lockstep launch (its summary, and `out` its folder, whose logs a failure prints) did
    exactly what the in-process sim does: every figure to 1e-9."""
    try:
        return _equals_sim(launched, simulated)
    except Failure:
        print_log_tails(out)
        raise


def _equals_sim(launched, simulated):
    check(not [e for e in launched["events"] if e["kind"] == "deadline_miss"], "deadline misses")
    rec = launched["recording"]
    check(rec is not None and rec["total_gaps"] == 0, f"record gaps: {rec and rec['gaps_per_robot']}")
    worst = 0.0
    for a, b in zip(launched["per_robot"], simulated["per_robot"]):
        for key, value in b.items():
            if isinstance(value, float):
                rel = abs(a[key] - value) / max(abs(value), 1e-300)
                worst = max(worst, rel)
                check(rel <= 1e-9, f"robot {b['id']} {key}: launch {a[key]!r} vs sim {value!r}")
            else:
                check(a[key] == value, f"robot {b['id']} {key}: launch {a[key]!r} vs sim {value!r}")
    return worst


def test_secured_launch_converges_like_the_plain_one():
    store = keystore()
    # Refused before anything starts: a discovery server (Fast DDS 2.9.1 cannot secure one), and
    # a keystore without an identity the scenario needs (here robot 2's agent).
    out = Path(tempfile.mkdtemp(prefix="convoy-sec-bad-"))
    proc = run(launch_cmd(out, "--secure", store, "--discovery", "server"), expect_rc=2)
    check("cannot use a discovery server" in proc.stderr, f"no reason given: {proc.stderr}")
    partial = Path(shutil.copytree(store, store.parent / "partial"))
    shutil.rmtree(partial / "participants" / "convoy-agent-2")
    proc = run(launch_cmd(out, "--secure", partial), expect_rc=2)
    check("convoy-agent-2/cert.pem is missing" in proc.stderr and "add-robot" in proc.stderr,
          f"no reason given: {proc.stderr}")
    check(not (out / "logs").exists(), "a refused launch started processes")
    simulated = sim_summary()
    plain, plain_out, _, plain_stats = launch()
    secured, out, _, secured_stats = launch("--secure", store)
    worst_plain = equals_sim(plain, simulated, plain_out)
    worst_secured = equals_sim(secured, simulated, out)
    follower = next(r for r in secured["per_robot"] if r["id"] == 2)
    check(follower["rms_e_d_last10s_m"] < 1e-3, f"follower rms e_d {follower['rms_e_d_last10s_m']}")
    # Every process of the secured run used its own identity of the keystore.
    for log in ("plant", "supervisor", "recorder", "agent-1", "agent-2"):
        check((out / "logs" / f"{log}.log").exists(), f"no {log}.log")
    print(f"  plain:   rel. difference to sim {worst_plain:.1e}; {plain_stats}")
    print(f"  secured: rel. difference to sim {worst_secured:.1e}; {secured_stats}")
    print(f"  follower rms e_d last 10 s: plain {next(r for r in plain['per_robot'] if r['id'] == 2)['rms_e_d_last10s_m']:.6e} m,"
          f" secured {follower['rms_e_d_last10s_m']:.6e} m")
    print(f"  cost of security: lockstep ticks/s {stat(plain_stats, 'ticks_per_s'):.0f} plain vs "
          f"{stat(secured_stats, 'ticks_per_s'):.0f} secured; round trip p50 "
          f"{stat(plain_stats, 'p50'):.0f} us vs {stat(secured_stats, 'p50'):.0f} us")


def nothing_received(report, who):
    for topic, r in report["received"].items():
        check(r["samples"] == 0 and r["matched_writers"] == 0,
              f"{who} received {r['samples']} {topic} samples from {r['matched_writers']} writers")
    for name, w in report["writers"].items():
        check(w["matched_readers"] == 0, f"{who}'s {name} writer matched {w['matched_readers']} readers")


def secured_scenario(store, base=None):
    """The paper's scenario (or `base`) with a security block naming `store` (relative to the
    file)."""
    path = store.parent / "paper-secure.pbtxt"
    path.write_text((base or SCENARIOS / SCENARIO).read_text() + f'\nsecurity {{ keystore: "{store.name}" }}\n')
    return path


def attack_scenario(directory):
    """The paper's scenario run for 180 s instead of 60 (18000 lockstep ticks): long enough that
    a 5 s attack overlaps a secured lockstep launch (about 1500 ticks/s on 2 cores)."""
    path = directory / "paper-attack.pbtxt"
    text = (SCENARIOS / SCENARIO).read_text()
    longer = re.sub(r"^duration_s: 60\b.*$", "duration_s: 180", text, flags=re.M)
    check(longer != text, f"{SCENARIO} no longer says duration_s: 60")
    path.write_text(longer)
    return path


def test_unauthenticated_participant_gets_nothing_and_changes_nothing():
    """Secured by the scenario's security block (no --secure)."""
    store = keystore()
    foreign = keystore(name="foreign")  # a consistent keystore of another CA
    long_run = attack_scenario(store.parent)
    simulated = sim_summary(long_run)
    summary, out, reports, stats = launch(
        scenario=secured_scenario(store, long_run),
        intruders=[["--duration-s", "5"],
                   # Robot 2's agent, as a keystore of another CA would have it.
                   ["--duration-s", "5", "--keystore", foreign, "--identity", "convoy-agent-2",
                    "--victim", "2", "--own-robot", "2"]])
    plain, other_ca = reports
    for report, who in ((plain, "a plain participant"), (other_ca, "agent 2 of another CA")):
        check(report["participant"] == "created", f"{who}: {report}")
        # It did write forged torques for robot 2, in robot 2's partition.
        check(report["writers"]["torques_victim_partition"]["written"] > 100, f"{who} wrote: {report['writers']}")
        nothing_received(report, who)
    # The plain one also wrote the epoch 2^32-1 assignment, a remove command, poses and frames.
    check(all(plain["writers"][w]["written"] > 0
              for w in ("assignment", "command", "pose", "pose_frame")),
          f"the plain participant wrote: {plain['writers']}")
    worst = equals_sim(summary, simulated, out)
    check(stat(stats, "foreign_robot") == 0, f"the plant saw foreign torques: {stats}")
    print(f"  plain intruder wrote {plain['writers']['torques_victim_partition']['written']} torques, "
          f"{plain['writers']['assignment']['written']} assignments, {plain['writers']['command']['written']} "
          f"commands; received nothing. Run vs sim: {worst:.1e}")


def test_authenticated_agent_cannot_act_for_another_robot():
    """Agent 3 (an identity of the convoy's keystore) goes for robot 2. What a reader does with a
    robot's sample that comes through another robot's partition (the second line of defence,
    for an agent that is in the convoy) is tested in-process: tests/dds/dds_partition_test.cpp."""
    store = keystore()
    long_run = attack_scenario(store.parent)
    simulated = sim_summary(long_run)
    summary, out, reports, stats = launch(
        "--secure", store, scenario=long_run,
        intruders=[["--duration-s", "5", "--keystore", store, "--identity", "convoy-agent-3",
                    "--victim", "2", "--own-robot", "3"]])
    report = reports[0]
    check(report["participant"] == "created", f"agent 3: {report}")
    w = report["writers"]
    # The access control refuses what its permissions do not grant: robot 2's partition,
    # assignments, commands, poses, pose frames.
    for refused in ("torques_victim_partition", "assignment", "command", "pose", "pose_frame"):
        check(not w[refused]["created"], f"agent 3 could create a {refused} writer: {w[refused]}")
    # Its own partition is granted; it saw robot 2's poses (it may read poses) and answered them
    # with forged torques for robot 2 from there. Robot 3 is not in this convoy: no reader reads
    # its partition, so they went nowhere.
    own = w["torques_own_partition"]
    check(own["created"] and own["written"] > 100, f"agent 3: {w}")
    check(report["saw_victim_pose"], "agent 3 never saw robot 2's pose")
    check(own["matched_readers"] == 0, f"agent 3's torques matched readers: {own}")
    check(stat(stats, "foreign_robot") == 0, f"the plant got torques from another partition: {stats}")
    worst = equals_sim(summary, simulated, out)
    print(f"  agent 3: refused writers {[k for k in w if not w[k]['created']]}; it wrote "
          f"{own['written']} forged torques for robot 2 in its own partition, which no reader "
          f"reads; run vs sim {worst:.1e}; rejoins after a stuck handshake: {report['rejoins']}")
    for name in ("torques_victim_partition", "assignment"):
        print(f"  {name}: {w[name]['error'][:160]}")


def refused(store, identity, why):
    proc = run([BIN / "convoy-intruder", "--domain", DOMAIN, "--keystore", store, "--identity", identity,
                "--duration-s", "0.1"], expect_rc=None)
    check(proc.returncode == 3, f"{why}: the participant was not refused (exit {proc.returncode})\n{proc.stdout}")
    log = proc.stdout + proc.stderr
    return log


def test_bad_credentials_are_refused_with_a_clear_cause():
    store = keystore(robots=2)
    # The control: the untouched identity joins.
    ok = run([BIN / "convoy-intruder", "--domain", DOMAIN, "--keystore", store, "--identity", "convoy-agent-1",
              "--duration-s", "0.1"])
    check(report_of(ok.stdout)["participant"] == "created", ok.stdout)
    cases = {}
    # 1. Permissions signed by the identity CA (CVE-2023-24010: the two CAs are kept apart).
    s = Path(shutil.copytree(store, store.parent / "identity-signed"))
    run([sys.executable, TOOL, "sign-permissions", s, "convoy-agent-1", "--signer", "identity-ca"])
    cases["permissions signed by the identity CA"] = (
        s, "convoy-agent-1", "permissions.p7s: its signature does not verify against the permissions CA")
    # 2. An expired certificate.
    s = Path(shutil.copytree(store, store.parent / "expired"))
    run([sys.executable, TOOL, "add-robot", s, "9", "--not-before", "2020-01-01T00:00:00",
         "--not-after", "2021-01-01T00:00:00"])
    cases["an expired certificate"] = (s, "convoy-agent-9", "certificate has expired")
    # 3. A certificate (and its key) from another CA.
    s = Path(shutil.copytree(store, store.parent / "other-ca"))
    other = keystore(robots=1, name="other")
    for f in ("cert.pem", "key.pem"):
        shutil.copy(other / "participants" / "convoy-agent-1" / f, s / "participants" / "convoy-agent-1" / f)
    cases["a certificate of another CA"] = (s, "convoy-agent-1", "is not valid for the identity CA")
    # 4. A tampered governance file (join access control switched off inside the signed text).
    s = Path(shutil.copytree(store, store.parent / "tampered"))
    p7s = (s / "governance.p7s").read_text()
    check("<enable_join_access_control>true" in p7s, "governance.p7s does not hold the clear text")
    (s / "governance.p7s").write_text(p7s.replace("<enable_join_access_control>true",
                                                  "<enable_join_access_control>false"))
    cases["a tampered governance file"] = (
        s, "convoy-agent-1", "governance.p7s: its signature does not verify against the permissions CA")
    for why, (s, identity, cause) in cases.items():
        log = refused(s, identity, why)
        # The process's error line (stderr) names the file and the cause.
        lines = [l for l in log.splitlines() if l.startswith("convoy-intruder: ") and cause in l]
        check(lines, f"{why}: no error line names the cause ({cause}):\n{log}")
        print(f"  {why}: refused: ...{lines[0].split(': Fast DDS refused')[-1][:220]}")


def test_read_only_identities_cannot_write():
    store = keystore(robots=2)
    for identity in ("convoy-record", "convoy-view"):
        proc = run([BIN / "convoy-intruder", "--domain", DOMAIN, "--keystore", store, "--identity", identity,
                    "--duration-s", "0.2"])
        report = report_of(proc.stdout)
        check(report["participant"] == "created", f"{identity}: {report}")
        created = [name for name, w in report["writers"].items() if w["created"]]
        check(not created, f"{identity} could create writers: {created}")
        readers = [t for t, r in report["received"].items() if r["reader"] == "created"]
        # The recorder reads the plant's forwarded answers, not the agents' torques; the viewer
        # reads everything.
        expected = ("assignment", "event") + (("torques",) if identity == "convoy-view" else ())
        check(all(t in readers for t in expected), f"{identity} could not even read: {report['received']}")
        print(f"  {identity}: every writer refused ({', '.join(report['writers'])}); readers {readers}")


def convoy_processes(launcher_pid):
    """{name: pid} of the launch's children (plant, agents, supervisor, recorder)."""
    found = {}
    for task in Path(f"/proc/{launcher_pid}/task").iterdir():
        for child in (task / "children").read_text().split():
            try:
                argv = Path(f"/proc/{child}/cmdline").read_bytes().split(b"\0")
            except OSError:
                continue  # gone meanwhile
            name = Path(argv[0].decode()).name
            if "--robot-id" in [a.decode() for a in argv]:
                name += "-" + argv[argv.index(b"--robot-id") + 1].decode()
            found[name] = int(child)
    return found


def rss_kb(pids):
    out = {}
    for name, pid in pids.items():
        status = Path(f"/proc/{pid}/status").read_text()
        out[name] = int(re.search(r"VmRSS:\s+(\d+) kB", status).group(1))
    return out


def test_a_flood_leaves_the_convoy_converging_and_memory_bounded():
    """Plain DDS, real time: a participant floods every topic for 12 s with samples no convoy
    process may keep (a new made-up robot id in every round, NaN poses and torques, poses (alone
    and in pose frames) and torques of ticks the plant has not published, commands and
    assignments for made-up robots).
    The follower still converges, the supervisor answers a bounded number of bad commands, and
    no process's memory keeps growing: after the readers' bounds are reached (the first second),
    RSS grows by at most 1.5 MB over the last 8 s of the flood. (Forged poses or torques of a
    real robot with plausible values are a forgery plain DDS cannot tell from the real one:
    that takes --secure, tested above.)"""
    scenario = Path(tempfile.mkdtemp(prefix="convoy-sec-flood-")) / "paper-flood.pbtxt"
    text = (SCENARIOS / SCENARIO).read_text()
    scenario.write_text(re.sub(r"^duration_s: 60\b.*$", "duration_s: 25", text, flags=re.M))
    out = scenario.parent / "out"
    cmd = [BIN / "convoy", "launch", scenario, "--out", out, "--quiet", "--plant", "model",
           "--mode", "realtime", "--domain", DOMAIN]
    proc = subprocess.Popen([str(c) for c in cmd], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    flood = None
    try:
        plant_log = out / "logs" / "plant.log"
        started = time.monotonic()
        while "t = " not in (plant_log.read_text(errors="replace") if plant_log.exists() else ""):
            check(proc.poll() is None, f"the launch ended before its plant ran (exit {proc.returncode})")
            check(time.monotonic() - started < 120, "the plant did not start within 120 s")
            time.sleep(0.05)
        pids = convoy_processes(proc.pid)
        check(len(pids) >= 5, f"expected plant, 2 agents, supervisor and recorder, found {pids}")
        before = rss_kb(pids)
        flood = subprocess.Popen([str(BIN / "convoy-intruder"), "--domain", DOMAIN, "--flood",
                                  "--duration-s", "12"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        time.sleep(4)
        early = rss_kb(pids)
        stdout, stderr = flood.communicate(timeout=60)
        check(flood.returncode == 0, f"convoy-intruder --flood: exit {flood.returncode}: {stderr}")
        after = rss_kb(pids)
        stdout_launch, stderr_launch = proc.communicate(timeout=120)
    finally:
        for leftover in (proc, flood):
            if leftover is not None and leftover.poll() is None:
                leftover.kill()
                leftover.wait()
    report = report_of(stdout)
    check(proc.returncode == 0, f"launch exit {proc.returncode}: {stderr_launch}")
    rate = report["flood"]["samples_per_s"]
    print(f"  flood: {report['flood']['samples']} samples in {report['flood']['seconds']:.1f} s "
          f"= {rate:.0f} samples/s")
    for name in sorted(pids):
        print(f"  {name:24s} RSS {before[name]:7d} kB before, {early[name]:7d} kB at 4 s, "
              f"{after[name]:7d} kB at 12 s of the flood")
    # A flood past every bound (1024 instances and robots per reader, the supervisor's queue of
    # 4096, the recorder's inbox of 16384), whatever the machine's load lets it reach per second.
    check(report["flood"]["samples"] > 20000, f"the flood sent only {report['flood']['samples']} samples")
    for name in pids:
        check(after[name] - early[name] <= 1536,
              f"{name}: RSS grew {after[name] - early[name]} kB over the last 8 s of the flood")
    summary = json.loads((out / "summary.json").read_text())
    follower = next(r for r in summary["per_robot"] if r["id"] == 2)
    check(follower["rms_e_d_last10s_m"] < 2e-3, f"the follower did not converge: {follower}")
    rejections = [e for e in summary["events"] if e["kind"] == "command_rejected"]
    check(len(rejections) <= 10 * 14, f"{len(rejections)} command_rejected events (at most 10 a second)")
    print(f"  follower rms e_d over the last 10 s {follower['rms_e_d_last10s_m'] * 1e3:.3f} mm; "
          f"{len(rejections)} command_rejected events; {len(summary['events'])} events in all")


def main():
    global BIN, SCENARIOS, TOOL
    BIN, SCENARIOS, TOOL, name = Path(sys.argv[1]), Path(sys.argv[2]), Path(sys.argv[3]), sys.argv[4]
    test = globals().get("test_" + name)
    if test is None:
        print(f"unknown test {name}", file=sys.stderr)
        return 2
    return scratch.run_test(name, test, Failure)


if __name__ == "__main__":
    sys.exit(main())
