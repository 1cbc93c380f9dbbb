#!/usr/bin/env python3
"""Integration tests of the live view (`convoy launch --view`, `convoy view`; ctest label
integration): a Foxglove WebSocket client built on the npm package @foxglove/ws-protocol
(tests/js/view_client.mjs) watches a real launch and every value it decodes is checked against
the plant's own ticks.csv and summary.json; the built-in page, loaded in headless Chromium, shows
the robots (the screenshot is kept in OUTPUT_DIR); bad view options are refused before
anything starts.

Usage: view_tests.py BIN_DIR SCENARIO_DIR JS_DIR OUTPUT_DIR TEST_NAME
"""
import csv
import json
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "support"))
import scratch  # noqa: E402  (tests/support)

BIN = SCENARIOS = JS = OUTPUT = None


class Failure(Exception):
    pass


def check(condition, message):
    if not condition:
        raise Failure(message)


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def read_ticks(out_dir):
    """ticks.csv as {(t in µs, robot id): row} (its t_s has 10 significant digits)."""
    with open(out_dir / "ticks.csv", newline="") as f:
        return {(micros(float(r["t_s"])), int(r["robot_id"])): r for r in csv.DictReader(f)}


def micros(t_s):
    return round(t_s * 1e6)


def close(a, b):
    return abs(a - b) <= 1e-9 * max(1.0, abs(b))


def stop(proc):
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def test_foxglove_client_sees_the_run():
    out = Path(tempfile.mkdtemp(prefix="convoy-view-")) / "run"
    port = free_port()
    launch = subprocess.Popen(
        [str(BIN / "convoy"), "launch", str(SCENARIOS / "paper-sim.pbtxt"), "--view",
         "--view-port", str(port), "--plant", "model", "--out", str(out), "--quiet"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    client = subprocess.Popen(["node", str(JS / "view_client.mjs"), f"ws://127.0.0.1:{port}", "120"],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        launch_out, launch_err = launch.communicate(timeout=240)
        client_out, client_err = client.communicate(timeout=60)
    finally:
        stop(launch)
        stop(client)
    print(f"launch exit {launch.returncode}; stderr tail:\n{launch_err[-1500:]}")
    check(launch.returncode == 0, f"the launch exited {launch.returncode}")
    check(client.returncode == 0, f"the client exited {client.returncode}: {client_err[-1000:]}")
    seen = json.loads(client_out)
    check("paper-sim" in seen["serverInfo"]["name"], f"serverInfo {seen['serverInfo']}")
    check(seen["closed"], "the server did not close the connection at the end of the run")
    topics = {c["topic"]: c for c in seen["channels"]}
    for topic in ("/convoy/robots", "/convoy/scene", "/convoy/events", "/convoy/robot_1",
                  "/convoy/robot_2"):
        check(topic in topics, f"no channel {topic}: {sorted(topics)}")
        channel = topics[topic]
        check(channel["encoding"] == "json" and channel["schemaEncoding"] == "jsonschema" and
              channel["schemaValid"], f"{topic}: {channel}")
    check(topics["/convoy/scene"]["schemaName"] == "foxglove.SceneUpdate", "scene schema name")

    ticks = read_ticks(out)
    summary = json.loads((out / "summary.json").read_text())
    states = seen["messages"]["/convoy/robots"]
    check(len(states) >= 10, f"only {len(states)} /convoy/robots messages")
    wall_s = summary["wall_s"]
    # At most 30 a second of wall time, and the final tick (always sent) last.
    check(len(states) <= 30 * wall_s + 5,
          f"{len(states)} /convoy/robots messages in {wall_s:.2f} s: more than 30 Hz")
    last_t = max(t for t, _ in ticks)
    check(micros(states[-1]["value"]["t_s"]) == last_t,
          f"the last message is at t = {states[-1]['value']['t_s']}, the run ended at {last_t}")
    previous = -1.0
    compared = 0
    for message in states:
        value = message["value"]
        t_s = value["t_s"]
        check(t_s > previous, f"t_s not increasing: {previous} then {t_s}")
        previous = t_s
        check(int(message["timestamp"]) == round(t_s * 1e9),
              f"timestamp {message['timestamp']} is not t_s {t_s} in ns")
        for robot in value["robots"]:
            row = ticks[(micros(t_s), robot["id"])]
            # paper-sim brakes no robot: every mode event would be in summary.json.
            check(robot["mode"] == "running" or any(
                      e.get("robot_id") == robot["id"] for e in summary.get("events", [])),
                  f"t={t_s} robot {robot['id']} mode {robot['mode']} without an event about it")
            check(robot["role"] == row["role"], f"t={t_s} robot {robot['id']} role {robot['role']}")
            for field, column in (("x_m", "x_m"), ("y_m", "y_m"), ("theta_rad", "theta_rad"),
                                  ("error1", "e1"), ("error2", "e2"), ("error3", "e3"),
                                  ("tau1_nm", "tau1_nm"), ("z_hat2", "z_hat2"), ("ref1", "ref1")):
                check(close(robot[field], float(row[column])),
                      f"t={t_s} robot {robot['id']} {field} {robot[field]} != ticks.csv {row[column]}")
                compared += 1
    # The per-robot channels carry the same states; the scene a box at every robot's pose.
    for robot_id in (1, 2):
        per_robot = seen["messages"][f"/convoy/robot_{robot_id}"]
        check(len(per_robot) == len(states), f"/convoy/robot_{robot_id}: {len(per_robot)} messages")
        for message in per_robot:
            row = ticks[(micros(message["value"]["t_s"]), robot_id)]
            check(close(message["value"]["x_m"], float(row["x_m"])), f"robot_{robot_id} x_m")
    scenes = seen["messages"]["/convoy/scene"]
    check(len(scenes) == len(states), f"{len(scenes)} scene updates for {len(states)} ticks")
    for scene, state in zip(scenes, states):
        for entity, robot in zip(scene["value"]["entities"], state["value"]["robots"]):
            position = entity["cubes"][0]["pose"]["position"]
            check(entity["id"] == f"robot_{robot['id']}" and close(position["x"], robot["x_m"]) and
                  close(position["y"], robot["y_m"]), f"scene entity {entity['id']} off its robot")
            check(len(entity["spheres"]) == 1, f"{entity['id']}: no reference sphere")
    # Every event the client saw is one of the run's (summary.json lists them all).
    run_events = {(e["kind"], e.get("robot_id", 0)) for e in summary.get("events", [])}
    events = [m["value"] for m in seen["messages"]["/convoy/events"]]
    check(any(e["kind"] == "convoy_admitted" for e in events),
          f"no convoy_admitted event among {events}")
    for event in events:
        check((event["kind"], event["robot_id"]) in run_events,
              f"event {event} is not in summary.json's {sorted(run_events)}")
    print(f"a @foxglove/ws-protocol client saw {len(states)} ticks in {wall_s:.2f} s "
          f"({len(states) / wall_s:.1f} Hz), {compared} values equal to ticks.csv, "
          f"{len(events)} events, {len(scenes)} scene updates; the server closed at the end")


def test_bad_view_options_are_refused():
    out = Path(tempfile.mkdtemp(prefix="convoy-view-bad-"))
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        proc = subprocess.run([str(BIN / "convoy"), "launch", str(SCENARIOS / "paper-sim.pbtxt"),
                               "--view", "--view-port", str(port), "--out", str(out / "a")],
                              capture_output=True, text=True, timeout=60)
    print(proc.stderr)
    check(proc.returncode == 2, f"a taken port: exit {proc.returncode}")
    check(f"127.0.0.1:{port}" in proc.stderr and "in use" in proc.stderr,
          f"a taken port: stderr does not name it: {proc.stderr!r}")
    check(not (out / "a" / "logs").exists(), "a taken port: processes were started")
    for args, expect in ((["--view-port", "0"], "--view-port"),
                         (["--view-address", "not-an-address"], "--view-address")):
        proc = subprocess.run([str(BIN / "convoy"), "view", str(SCENARIOS / "paper-sim.pbtxt"),
                               *args, "--out", str(out / "b")],
                              capture_output=True, text=True, timeout=60)
        check(proc.returncode == 2 and expect in proc.stderr,
              f"{args}: exit {proc.returncode}, stderr {proc.stderr!r}")
    print("a taken port, port 0 and a bad address are refused with exit 2, nothing started")


def screenshot(url, path, wait_s):
    """Headless Chromium's screenshot of url after the page has run for wait_s of real time
    (tests/js/screenshot.mjs, over the DevTools protocol), and what the page's script reports."""
    check(shutil.which("chromium") is not None, "chromium is not installed (deploy/setup does)")
    proc = subprocess.run(["node", str(JS / "screenshot.mjs"), url, str(path), str(int(wait_s * 1000))],
                          capture_output=True, text=True, timeout=120)
    check(proc.returncode == 0 and path.exists(), f"screenshot.mjs exit {proc.returncode}: "
                                                  f"{proc.stderr[-1500:]}")
    return json.loads(proc.stdout)


def png_pixels(path):
    """(width, height, rows of RGB tuples) of an 8-bit RGB or RGBA, non-interlaced PNG (what
    Chromium writes), decoded here so the test needs no imaging library."""
    import struct
    import zlib
    data = path.read_bytes()
    check(data[:8] == b"\x89PNG\r\n\x1a\n", f"{path} is not a PNG")
    at, idat, header = 8, b"", None
    while at < len(data):
        length, kind = struct.unpack(">I4s", data[at:at + 8])
        body = data[at + 8:at + 8 + length]
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat += body
        at += 12 + length
    width, height, depth, colour, _, _, interlace = header
    check(depth == 8 and colour in (2, 6) and interlace == 0, f"{path}: PNG kind {header}")
    channels = 3 if colour == 2 else 4
    raw, stride = zlib.decompress(idat), width * channels
    rows, previous = [], bytearray(stride)
    for y in range(height):
        kind, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - channels] if i >= channels else 0
            b, c = previous[i], previous[i - channels] if i >= channels else 0
            if kind == 1:
                line[i] = (line[i] + a) & 0xFF
            elif kind == 2:
                line[i] = (line[i] + b) & 0xFF
            elif kind == 3:
                line[i] = (line[i] + (a + b) // 2) & 0xFF
            elif kind == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 0xFF
        rows.append([tuple(line[x * channels:x * channels + 3]) for x in range(width)])
        previous = line
    return width, height, rows


def colour_pixels(rows, rgb, tolerance=40):
    """Pixels of colour rgb below the header (the legend's coloured squares are in it)."""
    return sum(1 for row in rows[HEADER_PX:] for pixel in row
               if max(abs(p - q) for p, q in zip(pixel, rgb)) <= tolerance)


HEADER_PX = 36  # the page's header line (view/web/index.html) at a 1100x700 window


def test_built_in_page_shows_the_robots():
    work = Path(tempfile.mkdtemp(prefix="convoy-view-page-"))
    # paper-sim for 12 s of real time: long enough to load the page and watch it for 5 s.
    text = (SCENARIOS / "paper-sim.pbtxt").read_text()
    scenario = work / "paper-sim-12s.pbtxt"
    scenario.write_text(text.replace("duration_s: 60", "duration_s: 12", 1))
    port = free_port()
    view = subprocess.Popen([str(BIN / "convoy"), "view", str(scenario), "--view-port", str(port),
                             "--plant", "model", "--out", str(work / "run"), "--quiet"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        page = None
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and view.poll() is None:
            try:
                page = urllib.request.urlopen(f"http://127.0.0.1:{port}/", timeout=2).read()
                break
            except OSError:
                time.sleep(0.2)
        check(page is not None and b"convoy view" in page, f"no page at port {port}")
        script = urllib.request.urlopen(f"http://127.0.0.1:{port}/view.js", timeout=5).read()
        check(b"foxglove.websocket.v1" in script, "view.js is not the built-in script")
        OUTPUT.mkdir(parents=True, exist_ok=True)
        shot = OUTPUT / "view_page.png"
        page_saw = screenshot(f"http://127.0.0.1:{port}/", shot, wait_s=5)
        _, err = view.communicate(timeout=120)
    finally:
        stop(view)
    check(view.returncode == 0, f"convoy view exited {view.returncode}: {err[-1500:]}")
    _, _, rows = png_pixels(shot)
    leader = colour_pixels(rows, (0xE0, 0x50, 0x50))
    follower = colour_pixels(rows, (0x50, 0x80, 0xE0))
    print(f"screenshot {shot}: {leader} leader-red and {follower} follower-blue pixels; the page "
          f"had {page_saw['ticks']} ticks, up to t = {page_saw['t_s']:.2f} s")
    check(page_saw["ticks"] >= 30, f"the page received only {page_saw['ticks']} ticks in 5 s")
    # Events came before the page did; the server replays them to a late subscriber.
    check("convoy_admitted" in page_saw["events"],
          f"the page's event log lacks convoy_admitted: {page_saw['events']!r}")
    # Each robot is a box of at least 12x12 px (more at the page's 3 m minimum extent).
    check(leader > 150 and follower > 150,
          f"the screenshot shows no robots ({leader} red, {follower} blue pixels): {shot}")


def main():
    global BIN, SCENARIOS, JS, OUTPUT
    BIN, SCENARIOS, JS, OUTPUT = (Path(p) for p in sys.argv[1:5])
    name = sys.argv[5]
    return scratch.run_test(name, globals()["test_" + name], Failure)


if __name__ == "__main__":
    sys.exit(main())
