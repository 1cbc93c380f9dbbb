#!/usr/bin/env python3
"""Benchmarks of the distributed convoy (`convoy launch`), printed as figures (not a test).

  1. Loop round trip plant -> agent -> plant for N = 1 (lockstep, the plant's own timing of
     "poses written -> every answer in") against a raw Fast DDS ping-pong of the same message
     types (convoy_dds_pingpong) run in the same invocation: ratio of medians.
  2. Lockstep ticks per second, free running, dt = 5 ms, N = 1, 2, 4, 8, 16, 32 (model plant, so
     the figure is the middleware and process cost), and per-robot cost relative to N = 4.
  3. Real-time mode at 200 Hz, N = 16: tick period p50/p99 and the deadline-miss rate.
  4. Time until every participant is matched (the plant's tick 0 answered by all agents, which
     needs plant <-> agent and supervisor -> agent matching), N = 8, 32, and N = 100 (100 agents
     on one host, with the discovery server, started in waves of 16; a tree of chains of 5,
     tree_scenario) run to completion at dt = 10 ms: ticks/s, false losses and re-chainings.
  5. The recorder's cost: lockstep ticks/s with and without the recorder (--no-record), N = 4
     (600 s of sim time) and 32 (60 s), five pairs of launches in alternating order, medians.
  6. Agent process memory and threads (VmHWM, threads), sampled from /proc during an N = 4 run.
  7. One control step (observer + ADRC), from convoy_control_bench.
  8. The live view's cost: lockstep ticks/s with --view and a Foxglove client subscribed to
     every channel (BUILD/js/view_client.mjs) against the same launch without, N = 4 and 32.

Every launch is the default one (recorder on) unless a line says otherwise. Figures are
printed, not asserted: compare them as ratios within one invocation.

Usage: tests/bench/launch_bench.py [--bin build/bin] [--quick] [--only 1,2,...]
"""
import argparse
import json
import math
import re
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path


def chain_scenario(n, duration_s, step_s=0.005, mode="LOCKSTEP"):
    lines = [f'name: "bench-chain-{n}"', f"step_s: {step_s}", f"duration_s: {duration_s}",
             "plant_substeps: 5",
             "leader_trajectory { lissajous { amplitude_x_m: 1 amplitude_y_m: 1 "
             "omega_x_rad_s: 0.20943951023931953 omega_y_rad_s: 0.41887902047863906 } }",
             "robot_defaults { formation { d_m: 0.5 alpha_rad: 0.7853981633974483 theta_rad: 0 } }",
             f"plant {{ mode: {mode} lockstep_deadline_ms: 1000 }}"]
    for k in range(1, n + 1):
        s = 0.5 * (k - 1)
        leader = f" leader_id: {k - 1}" if k > 1 else ""
        lines.append(f"robot {{ id: {k}{leader} initial_pose {{ x_m: {1 - s * math.cos(math.pi / 4):.4f} "
                     f"y_m: {s * math.sin(math.pi / 4):.4f} theta_rad: 0 }} }}")
    path = Path(tempfile.mkdtemp(prefix="convoy-bench-")) / f"chain-{n}.pbtxt"
    path.write_text("\n".join(lines) + "\n")
    return path


def tree_scenario(n, duration_s, step_s, branch_length=5):
    """Robot 1 leads; the others follow it in branches of `branch_length` robots (a chain each),
    the branches spread around the leader by their formation angle. One chain of 100 does not
    hold on the model plant: in `convoy sim` 65 of its robots, from robot 22 on, end with an rms
    e_d over 1 m in the last 10 s (robot 45: 211 m), and 70 with the leader on a straight line.
    As a tree of chains of 5 the largest is 4.4 mm; each follower still reads two poses a tick,
    so the middleware's load is the same."""
    lines = [f'name: "bench-tree-{n}"', f"step_s: {step_s}", f"duration_s: {duration_s}",
             "plant_substeps: 5",
             "leader_trajectory { lissajous { amplitude_x_m: 1 amplitude_y_m: 1 "
             "omega_x_rad_s: 0.20943951023931953 omega_y_rad_s: 0.41887902047863906 } }",
             "robot_defaults { formation { d_m: 0.5 alpha_rad: 0.7853981633974483 theta_rad: 0 } }",
             "plant { mode: LOCKSTEP lockstep_deadline_ms: 1000 }",
             "robot { id: 1 initial_pose { x_m: 1 y_m: 0 theta_rad: 0 } }"]
    followers = list(range(2, n + 1))
    branches = [followers[i:i + branch_length] for i in range(0, len(followers), branch_length)]
    d_m = 1.0  # the branches' first robots 0.31 m apart around the leader (radius 0.15 m)
    for b, ids in enumerate(branches):
        # alpha = theta_F - atan2(y_L - y_F, x_L - x_F) (Eq. 3-5) with theta_F = 0: the follower
        # stands at (x_L - d cos alpha, y_L + d sin alpha).
        alpha = math.pi / 4 + 2 * math.pi * b / len(branches)
        x, y, leader = 1.0, 0.0, 1
        for k in ids:
            x, y = x - d_m * math.cos(alpha), y + d_m * math.sin(alpha)
            lines.append(f"robot {{ id: {k} leader_id: {leader} formation {{ d_m: {d_m} "
                         f"alpha_rad: {alpha:.17g} theta_rad: 0 }} "
                         f"initial_pose {{ x_m: {x:.6f} y_m: {y:.6f} theta_rad: 0 }} }}")
            leader = k
    path = Path(tempfile.mkdtemp(prefix="convoy-bench-")) / f"tree-{n}.pbtxt"
    path.write_text("\n".join(lines) + "\n")
    return path


class ProcessSampler:
    """Peak RSS (VmHWM), proportional set size (Pss: shared library pages divided among the
    processes that map them) and thread count of the processes whose command line names `marker`
    and runs `program`, sampled from /proc every 0.2 s while a launch runs."""

    def __init__(self, program, marker=""):
        self.program, self.marker = program, marker
        self.peak_kb, self.pss_kb, self.threads = {}, {}, {}
        self.rss_by_mapping = {}  # pid -> {mapping: kB}, at the sample of its largest VmRSS
        self._largest_rss_kb = {}
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def __enter__(self):
        self._thread.start()
        return self

    def largest_by_mapping(self):
        """The resident MB per mapping (100 kB and more) of the process with the largest VmHWM."""
        worst = max(self.peak_kb, key=self.peak_kb.get)
        mappings = sorted(self.rss_by_mapping.get(worst, {}).items(), key=lambda kv: -kv[1])
        return ", ".join(f"{name} {kb / 1024:.2f}" for name, kb in mappings if kb >= 100)

    def __exit__(self, *exc):
        self._stop.set()
        self._thread.join()

    def _run(self):
        while not self._stop.wait(0.2):
            for proc in Path("/proc").iterdir():
                if not proc.name.isdigit():
                    continue
                try:
                    argv = (proc / "cmdline").read_bytes().split(b"\0")
                    if not argv or not argv[0].endswith(self.program.encode()):
                        continue
                    if not any(self.marker.encode() in a for a in argv):
                        continue
                    fields = dict(line.split(":", 1) for line in (proc / "status").read_text().splitlines())
                    rollup = dict(line.split(":", 1) for line in (proc / "smaps_rollup").read_text().splitlines()[1:])
                except (OSError, ValueError):
                    continue  # gone meanwhile
                pid = int(proc.name)
                self.peak_kb[pid] = int(fields["VmHWM"].split()[0])
                rss_kb = int(fields["VmRSS"].split()[0])
                if rss_kb > self._largest_rss_kb.get(pid, 0):
                    self._largest_rss_kb[pid] = rss_kb
                    self.rss_by_mapping[pid] = rss_by_mapping(proc) or self.rss_by_mapping.get(pid, {})
                self.pss_kb[pid] = max(self.pss_kb.get(pid, 0), int(rollup["Pss"].split()[0]))
                self.threads[pid] = max(self.threads.get(pid, 0), int(fields["Threads"]))


def rss_by_mapping(proc):
    """A process's resident kB per mapping from /proc/PID/smaps: shared libraries and the
    executable by file name, '[heap]', 'anonymous' (thread stacks, other arenas), '/dev/shm'
    (the Fast DDS shared-memory transport's segments and ports)."""
    totals, name = {}, None
    try:
        lines = (proc / "smaps").read_text().splitlines()
    except OSError:
        return {}
    for line in lines:
        fields = line.split()
        if re.match(r"^[0-9a-f]+-[0-9a-f]+ ", line):
            path = fields[5] if len(fields) > 5 else ""
            name = ("/dev/shm" if path.startswith("/dev/shm/") else
                    Path(path).name if path.startswith("/") else path or "anonymous")
        elif fields and fields[0] == "Rss:" and name is not None:
            totals[name] = totals.get(name, 0) + int(fields[1])
    return totals


def launch(bin_dir, scenario, *args, timeout_s=900):
    out = scenario.parent / "out"
    cmd = [str(bin_dir / "convoy"), "launch", str(scenario), "--out", str(out), "--quiet", *args]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout_s)
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed ({proc.returncode}):\n{proc.stderr}")
    summary = json.loads((out / "summary.json").read_text())
    stats = next(e["detail"] for e in summary["events"] if e["kind"].endswith("_stats"))
    return summary, stats


def how_far(scenario_dir):
    """What a failed launch's logs say: the plant's last progress line, the supervisor's epoch and
    its robot_lost lines."""
    logs = scenario_dir / "out" / "logs"
    try:
        plant = (logs / "plant.log").read_text().splitlines()
        supervisor = (logs / "supervisor.log").read_text()
    except OSError as error:
        return f"no logs ({error})"
    progress = next((line.strip() for line in reversed(plant) if "real time" in line), "no tick")
    epochs = [int(e) for e in re.findall(r"epoch (\d+)", supervisor)]
    return (f"plant: {progress}; supervisor: epoch {max(epochs, default=0)}, "
            f"{supervisor.count('robot_lost')} robot_lost lines")


scenario_dir_of_last_launch = [None]


def count_events(summary, kind):
    return sum(1 for e in summary["events"] if e["kind"] == kind)


def number(pattern, text):
    match = re.search(pattern, text)
    if not match:
        raise RuntimeError(f"'{pattern}' not found in: {text}")
    return float(match.group(1))


def pingpong(bin_dir, round_trips):
    # --host-local: the transports a launch on one host gives its processes (shared memory only).
    proc = subprocess.run([str(bin_dir / "convoy_dds_pingpong"), "--round-trips", str(round_trips),
                           "--host-local"],
                          capture_output=True, text=True, timeout=300, check=True)
    return number(r"median\D*([\d.]+)", proc.stdout), proc.stdout.strip()


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--bin", default=str(Path(__file__).resolve().parents[2] / "build" / "bin"))
    parser.add_argument("--quick", action="store_true", help="shorter runs, N = 100 skipped")
    parser.add_argument("--only", default="1,2,3,4,5,6,7,8", help="the parts to run, e.g. 1,5")
    args = parser.parse_args()
    bin_dir = Path(args.bin)
    parts = {int(p) for p in args.only.split(",")}
    duration = 5 if args.quick else 10

    if 1 in parts:
        print("1. loop round trip, N = 1 (lockstep) vs raw Fast DDS ping-pong, same invocation")
        raw_median, raw_text = pingpong(bin_dir, 2000 if args.quick else 5000)
        _, stats = launch(bin_dir, chain_scenario(1, duration), "--plant", "model")
        loop_p50 = number(r"round_trip p50 ([\d.]+) us", stats)
        loop_p99 = number(r"p99 ([\d.]+) us", stats)
        print(f"   raw ping-pong: {raw_text.splitlines()[-1]}")
        print(f"   convoy loop:   p50 {loop_p50:.1f} us, p99 {loop_p99:.1f} us")
        print(f"   ratio of medians (target <= 1.2): {loop_p50 / raw_median:.2f}")

    if 2 in parts:
        print(f"\n2. lockstep ticks/s, free running, dt = 5 ms, {duration} s of sim time, model plant")
        per_robot = {}
        for n in (1, 2, 4, 8, 16, 32):
            started = time.monotonic()
            _, stats = launch(bin_dir, chain_scenario(n, duration), "--plant", "model")
            tps = number(r"ticks_per_s ([\d.]+)", stats)
            per_robot[n] = 1e6 / (tps * n)
            misses = number(r"deadline_misses (\d+)", stats)
            print(f"   N = {n:2d}: {tps:8.1f} ticks/s ({tps * 0.005:5.2f}x real time), "
                  f"{per_robot[n]:7.1f} us per robot-tick, misses {misses:.0f}, "
                  f"launch wall {time.monotonic() - started:.1f} s")
        print(f"   N = 32 target >= 600 ticks/s; per-robot cost N = 32 / N = 4 (target <= 1.5): "
              f"{per_robot[32] / per_robot[4]:.2f}")

    if 3 in parts:
        print("\n3. real time, 200 Hz, N = 16")
        _, stats = launch(bin_dir, chain_scenario(16, duration, mode="REAL_TIME"), "--plant", "model")
        ticks = duration / 0.005
        misses = number(r"deadline_misses (\d+)", stats)
        print(f"   {stats.split('; deadline')[0]}")
        print(f"   deadline-miss rate (target < 0.1 %): {misses / (ticks * 16):.4%} of robot-ticks "
              f"({misses:.0f}); tick period p99 target < 2 ms")

    if 4 in parts:
        print("\n4. time until all participants are matched (tick 0 answered by every agent)")
        for n in (8, 32):
            try:
                _, stats = launch(bin_dir, chain_scenario(n, 1), "--plant", "model")
            except RuntimeError as failure:
                print(f"   N = {n:3d}: FAILED: {str(failure).splitlines()[-1]}")
                continue
            startup_s = number(r"startup_s ([\d.]+)", stats)
            server = ", discovery server" if n > 16 else ""
            print(f"   N = {n:3d} agents (+ plant, supervisor, recorder, launcher{server}): {startup_s:.2f} s")
        if not args.quick:
            n, step_s = 100, 0.01
            started = time.monotonic()
            try:
                scenario = tree_scenario(n, 10, step_s)
                scenario_dir_of_last_launch[0] = scenario.parent
                summary, stats = launch(bin_dir, scenario, "--plant", "model", timeout_s=1200)
            except (RuntimeError, subprocess.TimeoutExpired) as failure:
                print(f"   N = 100: FAILED after {time.monotonic() - started:.0f} s: "
                      f"{str(failure).splitlines()[-1]}")
                print(f"   where it got: {how_far(scenario_dir_of_last_launch[0])}")
            else:
                tps = number(r"ticks_per_s ([\d.]+)", stats)
                startup_s = number(r"startup_s ([\d.]+)", stats)
                misses = number(r"deadline_misses (\d+)", stats)
                admitted = next((e["detail"] for e in summary["events"]
                                 if e["kind"] == "convoy_admitted"), None)
                # The supervisor's own account: its events reach summary.json only if its
                # writer matched the plant's reader.
                supervisor_log = scenario.parent / "out" / "logs" / "supervisor.log"
                supervisor_lost = supervisor_log.read_text().count("] robot_lost ")
                admitted_s = number(r"([\d.]+) s after start", admitted) if admitted else None
                admission = (f"admitted {admitted_s:.1f} s after the supervisor's start"
                             if admitted else
                             "NOT ADMITTED (no convoy_admitted event reached the plant: it ran on "
                             "after its admission wait)")
                print(f"   N = 100 agents, dt = 10 ms, 10 s: {admission}; "
                      f"the plant's tick 0 answered {startup_s:.2f} s after its start "
                      f"(target <= 10 s); "
                      f"{tps:.1f} ticks/s ({tps * step_s:.2f}x real time, target >= 100); "
                      f"robot_lost {count_events(summary, 'robot_lost')}, rechained "
                      f"{count_events(summary, 'rechained')} (target 0 and 0); supervisor.log: "
                      f"{supervisor_lost} robot_lost; deadline misses "
                      f"{misses:.0f}; launch wall {time.monotonic() - started:.0f} s")

    if 5 in parts:
        # A lockstep N = 4 run of 10 s of sim time is 0.3 s of loop: one launch of each gave 7-27 %,
        # and 60 s (1.5 s of loop) still 6-16 % between invocations. 600 s is some 15 s of loop;
        # five pairs in alternating order, and the median of each side.
        rounds = 1 if args.quick else 5
        print(f"\n5. the recorder's cost: lockstep ticks/s with and without it, model plant, "
              f"{rounds} pair(s) of launches in alternating order, medians")
        for n, sim_s in ((4, 60 * duration), (32, 6 * duration)):
            rates = {"recorded": [], "--no-record": []}
            for r in range(rounds):
                order = (("recorded", []), ("--no-record", ["--no-record"]))
                for label, extra in (order if r % 2 == 0 else order[::-1]):
                    _, stats = launch(bin_dir, chain_scenario(n, sim_s), "--plant", "model", *extra)
                    rates[label].append(number(r"ticks_per_s ([\d.]+)", stats))
            recorded, bare = (sorted(rates[k])[len(rates[k]) // 2] for k in ("recorded", "--no-record"))
            runs = "; ".join(f"{k} {', '.join(f'{v:.0f}' for v in vs)}" for k, vs in rates.items())
            print(f"   N = {n:2d}, {sim_s} s of sim time: {recorded:.1f} ticks/s recorded, {bare:.1f} "
                  f"without: the recorder costs {1 - recorded / bare:.1%} (target <= 5 %) [{runs}]")

    if 6 in parts:
        print("\n6. agent processes: peak RSS and threads (N = 4, lockstep)")
        scenario = chain_scenario(4, max(duration, 10))
        with ProcessSampler("convoy-agent", str(scenario)) as sampler:
            launch(bin_dir, scenario, "--plant", "model")
        # The floor, same invocation: a participant of the same Fast DDS and edge with one reader
        # and one writer of the convoy's types (the ping-pong's pong), without the agent's code.
        with ProcessSampler("convoy_dds_pingpong") as bare:
            pingpong(bin_dir, 3000)
        if sampler.peak_kb:
            peak = max(sampler.peak_kb.values()) / 1024
            pss = max(sampler.pss_kb.values()) / 1024
            print(f"   {len(sampler.peak_kb)} agents: VmHWM max {peak:.1f} MB (target <= 20 MB), "
                  f"Pss max {pss:.1f} MB, threads max {max(sampler.threads.values())}")
            print(f"   where it is (resident MB at its largest sample): {sampler.largest_by_mapping()}")
        else:
            print("   no agent process was seen (the run was too short to sample)")
        if bare.peak_kb:
            floor = max(bare.peak_kb.values()) / 1024
            print(f"   baseline: a bare participant (convoy_dds_pingpong, one reader, one writer): "
                  f"VmHWM {floor:.1f} MB, threads {max(bare.threads.values())}")
            print(f"   where it is: {bare.largest_by_mapping()}")

    if 7 in parts:
        print("\n7. one control step (convoy_control_bench)")
        proc = subprocess.run([str(bin_dir / "convoy_control_bench"), "--benchmark_format=json",
                               "--benchmark_filter=Step/adrc|StepGpio|LibmCalls", "--benchmark_repetitions=3",
                               "--benchmark_report_aggregates_only=true"],
                              capture_output=True, text=True, timeout=300, check=True)
        for bench in json.loads(proc.stdout)["benchmarks"]:
            if bench.get("aggregate_name") == "median":
                what = {"BM_FollowerStep/adrc": " (target <= 50 ns)",
                        "BM_StepGpio": " (the observer's update alone)",
                        "BM_FollowerLibmCalls": " (the follower step's atan2, sin, cos, sqrt alone)"}
                print(f"   {bench['run_name']}: {bench['cpu_time']:.1f} {bench['time_unit']}"
                      f"{what.get(bench['run_name'], '')}")
    if 8 in parts:
        print("\n8. the live view's cost: lockstep ticks/s with --view and a subscribed client")
        client_script = bin_dir.parent / "js" / "view_client.mjs"
        for n in (4, 32):
            rates = {}
            for label in ("plain", "viewed"):
                extra, client = [], None
                if label == "viewed":
                    import socket
                    with socket.socket() as probe:
                        probe.bind(("127.0.0.1", 0))
                        port = probe.getsockname()[1]
                    extra = ["--view", "--view-port", str(port)]
                    client = subprocess.Popen(["node", str(client_script), f"ws://127.0.0.1:{port}",
                                               "600"], stdout=subprocess.PIPE, text=True)
                _, stats = launch(bin_dir, chain_scenario(n, duration), "--plant", "model", *extra)
                rates[label] = number(r"ticks_per_s ([\d.]+)", stats)
                if client is not None:
                    seen = json.loads(client.communicate(timeout=60)[0] or "{}")
                    received = len(seen.get("messages", {}).get("/convoy/robots", []))
            cost = 1 - rates["viewed"] / rates["plain"]
            print(f"   N = {n:2d}: {rates['viewed']:.1f} ticks/s viewed ({received} ticks reached the "
                  f"client), {rates['plain']:.1f} without: the view costs {cost:.1%}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
